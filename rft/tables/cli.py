"""``rft tables``: inspect, fit, compare and plot RFP tables.

    rft tables show FILE [--json]
    rft tables fit FILE [--json]
    rft tables compare FILE [--json]
    rft tables plot FILE -o FIG.png [--dpi N]
    rft tables symmetrize IN OUT [--overwrite] [--json]
    rft tables list

``rft tables generate`` runs the solvers, so it lives in :mod:`solvers.sweep.cli`; the ``rft``
command dispatches it there (this package imports nothing from ``solvers``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys

__all__ = ["main", "build_parser"]

HELP_FORMAT = argparse.ArgumentDefaultsHelpFormatter  # every option's help shows its default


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
    for name in ("z", "x"):
        low, mean, high = c.offset_range(name)
        rows = len({b for b, _ in c.offsets[name]})
        print(f"  alpha_{name} zero contour, table - Li: {low:+.1f} to {high:+.1f} deg of gamma "
              f"(mean {mean:+.1f}) over {rows} beta rows")
    print("  ratios to zeta, table | Li:")
    for name, v in c.landmarks.items():
        error = f" +- {v['stderr']:.3f}" if math.isfinite(v["stderr"]) else ""
        print(f"    {name:16s} {v['table']:7.3f}{error:9s} | {v['li']:6.3f}")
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


def _cmd_symmetrize(args) -> int:
    from rft.tables.symmetry import symmetrize_file

    table = symmetrize_file(args.input, args.output, overwrite=args.overwrite)
    keys = ("symmetry_orbits", "symmetry_zero_alpha_x", "symmetry_filled",
            "symmetry_max_asymmetry", "symmetry_max_asymmetry_at")
    if args.json:
        print(json.dumps({"input": args.input, "output": args.output,
                          **{k: table.attrs[k] for k in keys}}))
        return 0
    a = table.attrs
    print(f"wrote {args.output}: {args.input} averaged over {a['symmetry_orbits']} orbits of "
          f"the half-turn and mirror symmetries ({a['symmetry_zero_alpha_x']} with alpha_x = 0, "
          f"{a['symmetry_filled']} cases filled by symmetry)")
    print(f"  largest asymmetry: {a['symmetry_max_asymmetry']:.3g} standard errors, "
          f"{a['symmetry_max_asymmetry_at']}")
    print("  measured values kept in raw_alpha, raw_stderr, raw_status")
    return 0


def _cmd_grid_limit(args) -> int:
    import numpy as np

    from rft.tables.grid_limit import grid_limit_file

    table = grid_limit_file(args.inputs, args.output, overwrite=args.overwrite)
    chi2 = table.extra["grid_limit_chi2"]
    summary = {"output": args.output, "inputs": args.inputs,
               "cells_per_length": table.settings["grid_limit_cells_per_length"],
               "chi2_median": float(np.nanmedian(chi2)) if np.isfinite(chi2).any() else None,
               "chi2_dof": len(args.inputs) - 2}
    if args.json:
        print(json.dumps(summary))
        return 0
    print(f"wrote {args.output}: {len(args.inputs)} tables at {summary['cells_per_length']} "
          "cells per length extrapolated to zero grid spacing (alpha = alpha_0 + b h)")
    if summary["chi2_median"] is None:
        print("  two resolutions: no chi-square (give three or more to test the first-order model)")
    else:
        print(f"  median chi-square per entry {summary['chi2_median']:.3g} "
              f"({summary['chi2_dof']} degrees of freedom; per entry in extra grid_limit_chi2)")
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
    parser = argparse.ArgumentParser(prog="rft tables", description="RFP tables (HDF5).",
                                     formatter_class=HELP_FORMAT)
    sub = parser.add_subparsers(dest="command", required=True)

    # Provided by solvers.sweep.cli (the job runs the solvers); `rft` dispatches it there.
    sub.add_parser("generate", help="compute a table on Dask, resumably "
                   "(see `rft tables generate -h`)", add_help=False)
    show = sub.add_parser("show", help="summarise and validate a table",
                          formatter_class=HELP_FORMAT)
    show.add_argument("file")
    show.add_argument("--json", action="store_true", help="print JSON")
    show.set_defaults(func=_cmd_show)

    fit = sub.add_parser("fit", help="least-squares Li 2013 Fourier fit of a table",
                         formatter_class=HELP_FORMAT)
    fit.add_argument("file")
    fit.add_argument("--json", action="store_true", help="print JSON")
    fit.set_defaults(func=_cmd_fit)

    compare = sub.add_parser("compare", help="RMS and zero contours against the Li generic fit",
                             formatter_class=HELP_FORMAT)
    compare.add_argument("file")
    compare.add_argument("--json", action="store_true", help="print JSON")
    compare.set_defaults(func=_cmd_compare)

    plot = sub.add_parser("plot", help="alpha_x, alpha_z maps beside the Li generic fit",
                          formatter_class=HELP_FORMAT)
    plot.add_argument("file")
    plot.add_argument("-o", "--output", required=True, metavar="FIG.png", help="image file")
    plot.add_argument("--dpi", type=int, default=150, help="image resolution (dots per inch)")
    plot.set_defaults(func=_cmd_plot)

    sym = sub.add_parser("symmetrize", help="average each orbit of the plate's half-turn and "
                         "mirror symmetries into a new table", formatter_class=HELP_FORMAT)
    sym.add_argument("input", metavar="IN", help="table file")
    sym.add_argument("output", metavar="OUT", help="new table file")
    sym.add_argument("--overwrite", action="store_true", help="replace OUT if it exists")
    sym.add_argument("--json", action="store_true", help="print JSON")
    sym.set_defaults(func=_cmd_symmetrize)

    limit = sub.add_parser("grid-limit", help="extrapolate tables made at several resolutions "
                           "to zero grid spacing (first order)", formatter_class=HELP_FORMAT)
    limit.add_argument("inputs", nargs="+", metavar="IN", help="tables differing only in "
                       "cells_per_length")
    limit.add_argument("-o", "--output", required=True, metavar="OUT", help="new table file")
    limit.add_argument("--overwrite", action="store_true", help="replace OUT if it exists")
    limit.add_argument("--json", action="store_true", help="print JSON")
    limit.set_defaults(func=_cmd_grid_limit)

    listing = sub.add_parser("list", help="shipped tables (names for TableBackend(name=...))",
                             formatter_class=HELP_FORMAT)
    listing.set_defaults(func=_cmd_list)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run ``rft tables`` with ``argv`` (the arguments after ``tables``)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["generate"]:
        # rft knows nothing of the solvers; the `rft` command dispatches `tables generate`.
        from rft.cli import main as rft_main

        return rft_main(["tables", *argv])
    args = build_parser().parse_args(argv)
    return run_reporting_errors(args.func, args, f"rft tables {args.command}")


def run_reporting_errors(func, args, prog: str) -> int:
    """``func(args)``, with input errors as one line on stderr (exit 2) and Ctrl-C as 130."""
    try:
        return func(args)
    except KeyboardInterrupt:
        return 130  # the job has said how to resume
    except (ValueError, TypeError, FileNotFoundError, FileExistsError, ImportError,
            KeyError) as err:
        # TableError and SettingsMismatch are ValueErrors: one clear message, no traceback.
        print(f"{prog}: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
