"""``rft tables generate``: compute an RFP table with the plasticity solver on Dask.

    rft tables generate --out FILE --mu MU --rho-c RHO [--g G] [--beta-step DEG --gamma-step DEG]
                        [--psi-step DEG] [--length L --depth D --thickness T --width W
                         --cells-per-length N --speed V --travel S] [-s KEY=VALUE ...]
                        [--workers N | --scheduler ADDRESS]
                        [--threads] [--retry-failed] [--overwrite] [--case-function MODULE:NAME]
                        [--case-timeout SECONDS] [--checkpoint-every SECONDS] [--no-progress]

``--psi-step`` makes a 3D table alpha(beta, gamma, psi) with the 3D solver (psi over [0, 90] deg;
only the cases the symmetries of :mod:`rft.tables.symmetry3d` do not give are computed).
Resumes FILE when it exists (the same command after an interruption computes only the missing
cases) and refuses FILE when it was made with other settings. Exit status: 0 when the table is
complete, 1 when cases failed or remain, 2 on an error, 130 when interrupted. ``main(argv)`` takes
the arguments after ``generate``; the ``rft`` command dispatches ``rft tables generate`` here.
"""

from __future__ import annotations

import argparse
import importlib
import sys

__all__ = ["main", "build_parser"]

from solvers.sweep.job import DEFAULT_CASE_TIMEOUT, DEFAULT_CHECKPOINT_EVERY

# Solver settings with their own options (others through -s KEY=VALUE); None = solver default.
_SOLVER_OPTIONS = (
    ("length", float, "plate length (m)"),
    ("depth", float, "plate depth below the surface (m)"),
    ("thickness", float, "plate thickness (m), 2D tables"),
    ("width", float, "plate width (m), 3D tables (default: the length, a square plate)"),
    ("cells-per-length", int, "grid cells per plate length"),
    ("speed", float, "intrusion speed (m/s)"),
    ("travel", float, "distance travelled per case (m)"),
)


def _case_function(spec):
    module, sep, name = (spec or "").partition(":")
    if not sep or not module or not name:
        raise ValueError(f"--case-function must be MODULE:NAME, got {spec!r}")
    try:
        return getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as err:
        raise ValueError(f"--case-function {spec}: {err}") from None


def _settings(args):
    from rft.cli import parse_params

    settings = parse_params(args.set)
    for option, _, _ in _SOLVER_OPTIONS:
        key = option.replace("-", "_")
        value = getattr(args, key)
        if value is not None:
            if key in settings:
                raise ValueError(f"setting {key} given twice (--{option} and -s)")
            settings[key] = value
    return settings


def _cmd_generate(args) -> int:
    from solvers.sweep import generate

    report = generate(
        args.out, mu_c=args.mu, rho_c=args.rho_c, g=args.g, beta_step=args.beta_step,
        gamma_step=args.gamma_step, settings=_settings(args),
        case_function=_case_function(args.case_function) if args.case_function else None,
        workers=args.workers, scheduler=args.scheduler, processes=not args.threads,
        retry_failed=args.retry_failed, overwrite=args.overwrite, progress=not args.no_progress,
        case_timeout=args.case_timeout if args.case_timeout > 0 else None,
        psi_step=args.psi_step,
        checkpoint_every=args.checkpoint_every if args.checkpoint_every > 0 else None)
    print(f"{report.path}: {report.done} done, {report.failed} failed, {report.pending} pending; "
          f"{report.ran} cases run in {report.elapsed:.1f} s")
    return 0 if report.complete else 1


def build_parser() -> argparse.ArgumentParser:
    gen = argparse.ArgumentParser(
        prog="rft tables generate",
        description="Compute an RFP table on Dask; rerun the same command to resume.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)  # help shows every default
    gen.add_argument("--out", required=True, help="table file (HDF5)")
    gen.add_argument("--mu", type=float, required=True, help="friction coefficient mu_c")
    gen.add_argument("--rho-c", type=float, required=True, help="critical density (kg/m^3)")
    gen.add_argument("--g", type=float, default=9.81, help="gravity (m/s^2)")
    gen.add_argument("--beta-step", type=float, default=15.0, metavar="DEG",
                     help="beta step in degrees, dividing 180")
    gen.add_argument("--gamma-step", type=float, default=15.0, metavar="DEG",
                     help="gamma step in degrees, dividing 180")
    gen.add_argument("--psi-step", type=float, default=None, metavar="DEG",
                     help="make a 3D table: psi step in degrees over [0, 90], dividing 90 "
                          "(default case function: the 3D solver)")
    solver = gen.add_argument_group("solver settings (None: the solver's own default)")
    for option, kind, text in _SOLVER_OPTIONS:
        solver.add_argument(f"--{option}", type=kind, default=None, help=text)
    solver.add_argument("-s", "--set", action="append", metavar="KEY=VALUE",
                        help="any other solver setting, repeatable (e.g. -s E=2e6)")
    where = gen.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None,
                       help="worker processes of a local cluster (None: CPU count)")
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="address of a running Dask scheduler, e.g. tcp://host:8786")
    gen.add_argument("--threads", action="store_true",
                     help="local workers as threads of this process (cheap case functions)")
    gen.add_argument("--retry-failed", action="store_true", help="run failed cases again")
    gen.add_argument("--overwrite", action="store_true",
                     help="start FILE afresh (discards its cases)")
    gen.add_argument("--case-function", default=None, metavar="MODULE:NAME",
                     help="case function (default: the plasticity solver, 2D or 3D; "
                          "solvers.sweep.synthetic:li2013_case, or rft3d_case with "
                          "--psi-step, for a quick demonstration)")
    gen.add_argument("--case-timeout", type=float, default=DEFAULT_CASE_TIMEOUT,
                     metavar="SECONDS",
                     help="a case running longer is recorded as failed and its worker "
                          "restarted (0: no limit)")
    gen.add_argument("--checkpoint-every", type=float, default=DEFAULT_CHECKPOINT_EVERY,
                     metavar="SECONDS",
                     help="a running 3D case saves itself this often to FILE.checkpoints/, and "
                          "a resumed job goes on from there (0: no checkpoints)")
    gen.add_argument("--no-progress", action="store_true", help="no progress bar")
    return gen



def main(argv: list[str] | None = None) -> int:
    """Run ``rft tables generate`` with ``argv`` (the arguments after ``generate``)."""
    from rft.tables.cli import run_reporting_errors

    args = build_parser().parse_args(list(sys.argv[1:] if argv is None else argv))
    return run_reporting_errors(_cmd_generate, args, "rft tables generate")


if __name__ == "__main__":
    sys.exit(main())
