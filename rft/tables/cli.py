"""``rft tables``: generate, inspect, fit and plot RFP tables.

    rft tables generate --out FILE --mu MU --rho-c RHO [--g G] [--beta-step DEG --gamma-step DEG]
                        [--length L --depth D --thickness T --cells-per-length N --speed V
                         --travel S] [-s KEY=VALUE ...] [--workers N | --scheduler ADDRESS]
                        [--threads] [--retry-failed] [--overwrite] [--case-function MODULE:NAME]
                        [--no-progress]
    rft tables show FILE [--json]
    rft tables fit FILE [--json]
    rft tables plot FILE -o FIG.png [--dpi N]
    rft tables list

``generate`` resumes FILE when it exists (the same command after an interruption computes only
the missing cases) and refuses FILE when it was made with other settings. Exit status: 0 when the
table is complete, 1 when cases failed or remain, 2 on an error, 130 when interrupted.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys

__all__ = ["main", "build_parser"]

# Solver settings with their own options (others through -s KEY=VALUE); None = solver default.
_SOLVER_OPTIONS = (
    ("length", float, "plate length (m)"),
    ("depth", float, "plate depth below the surface (m)"),
    ("thickness", float, "plate thickness (m)"),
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
        retry_failed=args.retry_failed,
        overwrite=args.overwrite, progress=not args.no_progress)
    print(f"{report.path}: {report.done} done, {report.failed} failed, {report.pending} pending; "
          f"{report.ran} cases run in {report.elapsed:.1f} s")
    return 0 if report.complete else 1


def _cmd_show(args) -> int:
    from rft.tables.schema import read_table

    table = read_table(args.file, validate=False)
    problems = table.problems()
    if args.json:
        print(json.dumps({"path": table.path, "shape": list(table.shape), "counts": table.counts,
                          "medium": table.medium, "settings": table.settings,
                          "attrs": {k: v for k, v in table.attrs.items()
                                    if isinstance(v, (str, int, float, bool))},
                          "valid": not problems, "problems": problems}))
    else:
        print(table.summary())
    return 0 if not problems else 1


def _cmd_fit(args) -> int:
    from rft.backends.li2013 import GENERIC
    from rft.tables.fit import fit_fourier

    fit = fit_fourier(args.file)
    if args.json:
        print(json.dumps(fit.to_dict()))
        return 0
    print(f"Li 2013 Fourier fit of {args.file} ({fit.n_points} done cases)")
    print(f"  {'':6s} {'N/m^3':>12s} {'N/cm^3':>10s} {'/zeta':>8s} {'Li generic':>10s}")
    for key, value in fit.coefficients.items():
        print(f"  {key:6s} {value:12.5g} {value / 1e6:10.4g} {fit.generic[key]:8.3f} "
              f"{GENERIC[key]:10.3f}")
    print(f"  zeta = alpha_z(0, 90 deg) of the fit: {fit.zeta:.5g} N/m^3")
    print(f"  residual rms: alpha_x {fit.rms['x']:.4g}, alpha_z {fit.rms['z']:.4g} N/m^3 "
          f"({100 * fit.relative_rms:.2f} % of max |alpha|); max |residual|: "
          f"{max(fit.max_abs.values()):.4g} N/m^3")
    return 0


def _cmd_compare(args) -> int:
    from rft.tables.compare import compare_with_li

    c = compare_with_li(args.file)
    if args.json:
        print(json.dumps(c.to_dict()))
        return 0
    print(f"{args.file} against the Li 2013 generic fit ({c.n_points} done cases)")
    print(f"  zeta = alpha_z(0, 90 deg) = {c.zeta:.5g} N/m^3 = {c.zeta / 1e6:.4g} N/cm^3 "
          f"({c.zeta_source})")
    for name in ("x", "z"):
        print(f"  alpha_{name}/zeta - Li: rms {c.rms[name]:.3f}, max {c.max_abs[name]:.3f}; "
              f"opposite signs (|value| > {c.sign_tolerance}) at {len(c.sign_differs[name])} "
              f"cases" + (": " + " ".join(f"({b:g},{g:g})" for b, g in c.sign_differs[name])
                          if c.sign_differs[name] else ""))
    print("  zero crossings along gamma (deg), table | Li:")
    for name in ("x", "z"):
        for beta, mine, li in c.crossings[name]:
            if mine or li:
                print(f"    alpha_{name} beta {beta:6.1f}: "
                      f"{' '.join(f'{x:6.1f}' for x in mine) or '-':>20s} | "
                      f"{' '.join(f'{x:6.1f}' for x in li) or '-'}")
    return 0


def _cmd_plot(args) -> int:
    from rft.tables.plot import plot_table

    plot_table(args.file, args.output, dpi=args.dpi)
    print(f"wrote {args.output}")
    return 0


def _cmd_list(args) -> int:
    from rft.tables.shipped import search_path, shipped_tables

    tables = shipped_tables()
    for name, path in tables.items():
        print(f"{name:24s} {path}")
    if not tables:
        print("no tables found in: " + ", ".join(str(p) for p in search_path()))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="rft tables", description="RFP tables (HDF5).")
    sub = parser.add_subparsers(dest="command", required=True)

    gen = sub.add_parser("generate", help="compute a table on Dask (resumes an existing file)",
                         description="Compute an RFP table; rerun the same command to resume.")
    gen.add_argument("--out", required=True, help="table file (HDF5)")
    gen.add_argument("--mu", type=float, required=True, help="friction coefficient mu_c")
    gen.add_argument("--rho-c", type=float, required=True, help="critical density (kg/m^3)")
    gen.add_argument("--g", type=float, default=9.81, help="gravity (m/s^2, default 9.81)")
    gen.add_argument("--beta-step", type=float, default=15.0, metavar="DEG",
                     help="beta step in degrees, dividing 180 (default 15)")
    gen.add_argument("--gamma-step", type=float, default=15.0, metavar="DEG",
                     help="gamma step in degrees, dividing 180 (default 15)")
    solver = gen.add_argument_group("solver settings (default: the solver's own)")
    for option, kind, text in _SOLVER_OPTIONS:
        solver.add_argument(f"--{option}", type=kind, default=None, help=text)
    solver.add_argument("-s", "--set", action="append", metavar="KEY=VALUE",
                        help="any other solver setting, repeatable (e.g. -s E=2e6)")
    where = gen.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None,
                       help="worker processes of a local cluster (default: CPU count)")
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="address of a running Dask scheduler, e.g. tcp://host:8786")
    gen.add_argument("--threads", action="store_true",
                     help="local workers as threads of this process (cheap case functions)")
    gen.add_argument("--retry-failed", action="store_true", help="run failed cases again")
    gen.add_argument("--overwrite", action="store_true",
                     help="start FILE afresh (discards its cases)")
    gen.add_argument("--case-function", default=None, metavar="MODULE:NAME",
                     help="case function (default: the plasticity solver; "
                          "solvers.sweep.synthetic:li2013_case for a quick demonstration)")
    gen.add_argument("--no-progress", action="store_true", help="no progress bar")
    gen.set_defaults(func=_cmd_generate)

    show = sub.add_parser("show", help="summarise and validate a table")
    show.add_argument("file")
    show.add_argument("--json", action="store_true", help="print JSON")
    show.set_defaults(func=_cmd_show)

    fit = sub.add_parser("fit", help="least-squares Li 2013 Fourier fit of a table")
    fit.add_argument("file")
    fit.add_argument("--json", action="store_true", help="print JSON")
    fit.set_defaults(func=_cmd_fit)

    compare = sub.add_parser("compare", help="RMS and zero contours against the Li generic fit")
    compare.add_argument("file")
    compare.add_argument("--json", action="store_true", help="print JSON")
    compare.set_defaults(func=_cmd_compare)

    plot = sub.add_parser("plot", help="alpha_x, alpha_z maps beside the Li generic fit")
    plot.add_argument("file")
    plot.add_argument("-o", "--output", required=True, metavar="FIG.png", help="image file")
    plot.add_argument("--dpi", type=int, default=150)
    plot.set_defaults(func=_cmd_plot)

    listing = sub.add_parser("list", help="shipped tables (names for TableBackend(name=...))")
    listing.set_defaults(func=_cmd_list)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run ``rft tables`` with ``argv`` (the arguments after ``tables``)."""
    args = build_parser().parse_args(list(sys.argv[1:] if argv is None else argv))
    try:
        return args.func(args)
    except KeyboardInterrupt:
        return 130  # the job has said how to resume
    except (ValueError, TypeError, FileNotFoundError, FileExistsError, ImportError,
            KeyError) as err:
        # TableError and SettingsMismatch are ValueErrors: one clear message, no traceback.
        print(f"rft tables {args.command}: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
