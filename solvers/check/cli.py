"""``rft check``: superposition and RFT checks of composite bodies, with reports.

    rft check run [--medium granular,viscous,granular3d] [--shapes v135,flat,circle,diamond]
                  [--phi-step DEG] [--directions DEG,...] [--report DIR] [--json FILE]
                  granular: [--table FILE [--table-method linear|cubic] | --li2013-zeta Z]
                            [--dx M] [--travel M]
                            [--length M] [--thickness M] [--depth M] [--radius M]
                            [--split] [--perimeter-bins N] [--threads N]
                  viscous:  [--n CELLS] [--eta PA_S] [--viscous-depth M | --unbounded]
                            [--alignment vertical|horizontal] [--patch-side M]
                  granular3d: [--table FILE (3D)] [--plate-side M] [--centroid-depth M]
                            [--cells-per-side N] [--ppc P] [--travel-sides T] [--speed V]
                            [--alignments vertical,horizontal] [--margin X] [--threads N]
    rft check scaling [--sizes M,...] [--dx M] [--table FILE] [--report DIR]

``main(argv)`` is the entry point (``rft check`` delegates here).
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

SHAPES = ("v135", "flat", "circle", "diamond")
HELP_FORMAT = argparse.ArgumentDefaultsHelpFormatter  # help shows every default
GROUP_NAMES = {"v135": "V 135 deg", "flat": "flat 180 deg", "circle": "circle",
               "diamond": "diamond"}


def _floats(text: str) -> list[float]:
    return [float(v) for v in text.split(",") if v.strip()]


def _names(text: str, allowed) -> list[str]:
    names = [v.strip() for v in text.split(",") if v.strip()]
    bad = sorted(set(names) - set(allowed))
    if bad:
        raise SystemExit(f"rft check: unknown {', '.join(bad)} (choose from {', '.join(allowed)})")
    return names


def _granular_backend(args):
    import rft

    if args.table:
        return rft.get_backend("table", path=args.table,
                               method=getattr(args, "table_method", "linear"))
    if args.li2013_zeta:
        return rft.get_backend("li2013", zeta=args.li2013_zeta)
    return None


# A table plate's thickness when its settings record None: the solver's default for the table's
# contact model (solvers.plasticity.rfp: zero with the field contact, 2.5 cells with the node
# contact). A table whose settings name no contact model predates the field contact: node.
NODE_CONTACT_THICKNESS_CELLS = 2.5


def table_resolution(args):
    """Fill ``args.dx``, ``args.thickness`` and ``args.contact_model`` from the table where not
    given.

    The direct simulations then run on the table's grid (its plate length / cells per length),
    with the table's contact model and with plates as thick as the table's: the recorded
    thickness, or where it is None the solver's default for that contact model (zero-thickness
    plates with the field contact, 2.5 cells with the node contact). A grid-limit table's dx is
    that of its finest table. Without a table: dx 0.005 m,
    the field contact and zero-thickness plates.
    """
    settings, medium = {}, {}
    if args.table:
        from rft.tables.schema import read_table

        table = read_table(args.table)
        settings, medium = dict(table.settings), dict(table.medium)
    if args.dx is None:
        # a grid-limit table (rft.tables.grid_limit) has no one resolution: use its finest
        cells = settings.get("cells_per_length") or max(
            settings.get("grid_limit_cells_per_length") or [0])
        if "length" in settings and cells:
            args.dx = float(settings["length"]) / float(cells)
        else:
            args.dx = 0.005
    if getattr(args, "contact_model", None) is None:
        args.contact_model = settings.get("contact_model", "node" if settings else "field")
    if getattr(args, "thickness", "absent") is None:
        thickness = settings.get("thickness")
        if thickness is not None:
            args.thickness = float(thickness)
        else:
            args.thickness = (0.0 if args.contact_model == "field"
                              else NODE_CONTACT_THICKNESS_CELLS * args.dx)
    return medium


def granular_medium(args):
    """GranularMedium from the command-line settings (and the table's, see table_resolution)."""
    from solvers.check.media import GranularMedium

    medium = table_resolution(args)
    material = None
    if "mu_c" in medium:
        from solvers.plasticity import Material

        material = Material(mu_c=float(medium["mu_c"]), rho_c=float(medium["rho_c"]))
    return GranularMedium(material=material, dx=args.dx, travel=args.travel,
                          margin=args.margin, backend=_granular_backend(args),
                          contact_model=args.contact_model,
                          perimeter_bins=args.perimeter_bins, threads=args.threads,
                          extrapolate_speed=args.extrapolate_speed, ppc=args.ppc)


def granular3d_material(args):
    """The 3D runs' material: the table's medium (its mu_c and rho_c) with ``--table``, else
    the seed's 3D V medium (:data:`solvers.check.granular3d.SEED_V_MATERIAL`)."""
    from solvers.check.granular3d import SEED_V_MATERIAL

    if not args.table:
        return SEED_V_MATERIAL
    from rft.tables.schema import read_table
    from solvers.plasticity import Material

    medium = read_table(args.table).medium
    return Material(mu_c=float(medium["mu_c"]), rho_c=float(medium["rho_c"]))


def granular3d_medium(args):
    """The 3D granular medium (:mod:`solvers.check.granular3d`): the 3D plasticity solver and
    RFT from ``--table`` (a 3D table; the runs then take its medium) or ``--li2013-zeta``, else
    ``rft3d`` for the seed's V medium."""
    from solvers.check.granular3d import plasticity_medium_3d

    return plasticity_medium_3d(backend=_granular_backend(args), material=granular3d_material(args),
                                cells_per_side=args.cells_per_side, ppc=args.ppc,
                                travel=args.travel_sides, margin=_margin3d(args),
                                threads=args.threads, checkpoints=_checkpoints(args))


def _checkpoints(args):
    """The folder of the running 3D simulations' checkpoints: beside the journal (none
    without one: nothing would resume the run)."""
    path = _journal_path(args)
    return None if path is None else f"{path}.checkpoints"


def _margin3d(args):
    """--margin, or the 3D solver's own default (one body extent): the 2D failure-room rule
    would make the 3D beds several times larger, and it is not measured in 3D."""
    from solvers.check.granular3d import PlasticitySolver3D

    return PlasticitySolver3D.margin if args.margin is None else args.margin


def viscous_medium(args):
    """ViscousMedium from the command-line settings."""
    from solvers.check.media import ViscousMedium

    return ViscousMedium(eta=args.eta, free_surface_z=None if args.unbounded else 0.0,
                         patch_side=args.patch_side)


def build_cases(shape, medium, args):
    """The checker cases of one shape in one medium (empty where the pair does not exist)."""
    from solvers.check import cases

    phis = np.arange(0.0, 360.0, args.phi_step)
    if shape in ("v135", "flat"):
        angle = 135.0 if shape == "v135" else 180.0
        if medium == "granular3d":
            if angle == 180.0:  # phi + 180: the same plate, its halves swapped
                phis = phis[phis < 180.0]
            return [case for alignment in _names(args.alignments, ("vertical", "horizontal"))
                    for case in cases.v_3d_sweep(angle, phis, alignment=alignment, n=args.n,
                                                 side=args.plate_side,
                                                 depth=args.centroid_depth, speed=args.speed)]
        if medium == "granular":
            return cases.plane_v_sweep(angle, phis, length=args.length,
                                       thickness=args.thickness, depth=args.depth)
        depth = 0.0 if args.unbounded else args.viscous_depth
        return cases.viscous_v_sweep(angle, phis, alignment=args.alignment, n=args.n,
                                     depth=depth)
    if medium != "granular":
        return []  # the seed's Fig. 3 shapes are plane-strain granular tests
    return cases.directions_sweep(shape, _floats(args.directions), depth=args.depth,
                                  halves=args.split,
                                  **({"radius": args.radius} if shape == "circle"
                                     else {"half_diagonal": args.radius}))


def _print_result(result):
    sup = f"{100 * result.superposition_error:6.1f} %" if result.alone else "     - "
    rft = "     -" if result.rft_error is None else f"{100 * result.rft_error:6.1f} %"
    force = " ".join(f"{x:10.4g}" for x in result.force)
    print(f"{result.medium:>9} {result.name:>28} {'lead' if result.all_leading else 'grey':>4} "
          f"F = {force}  superposition {sup}  RFT {rft}", flush=True)


def _cmd_run(args) -> int:
    from solvers.check.checker import check_sweep, summarise

    media = {"granular": granular_medium, "viscous": viscous_medium,
             "granular3d": granular3d_medium}
    names = _names(args.medium, media)
    if "granular" in names and "granular3d" in names and args.table:
        raise SystemExit("rft check: --table is a plane-strain table for granular and a 3D one "
                         "for granular3d; run the two media separately")
    if "granular" in names:
        table_resolution(args)
    sections = {}
    partial = _PartialReport(args, names, sections)
    for shape in _names(args.shapes, SHAPES):
        for name in names:
            case_list = build_cases(shape, name, args)
            if not case_list:
                continue
            running = sections.setdefault(GROUP_NAMES[shape], {}).setdefault(name, [])

            def progress(result, running=running):
                _print_result(result)
                running.append(result)
                partial.write()

            check_sweep(case_list, media[name](args), progress=progress,
                        journal=_journal(args, name))
    for group, by_medium in sections.items():
        for name, results in by_medium.items():
            s = summarise(results)
            print(f"{group:>14} {name:>9}: superposition {_fmt(s['superposition_error'])} "
                  f"(leading {_fmt(s['superposition_error_all_leading'])}), "
                  f"RFT {_fmt(s['rft_error'])} (leading {_fmt(s['rft_error_all_leading'])})")
    if args.report:
        from solvers.check.report import write_report

        paths = write_report(sections, args.report, notes=_settings_note(args, names))
        print(f"wrote {paths['markdown']}, {paths['json']} and {len(paths['plots'])} plots")
    if args.json:
        with open(args.json, "w") as handle:
            json.dump({g: {m: [r.as_dict() for r in rs] for m, rs in by.items()}
                       for g, by in sections.items()}, handle)
    return 0


PARTIAL_REPORT_EVERY = 300.0
"""Seconds of wall time between two partial reports of a running sweep (:class:`_PartialReport`)."""


class _PartialReport:
    """Rewrites ``--report`` while a sweep runs, at most every :data:`PARTIAL_REPORT_EVERY`
    seconds of wall time, so that a long 3D sweep has a report of the cases done so far (the
    journal alone resumes it; this is for reading). The final report is written by the caller."""

    def __init__(self, args, names, sections):
        self._args, self._names, self._sections = args, names, sections
        self._last = time.monotonic()

    def write(self):
        if not self._args.report or time.monotonic() - self._last < PARTIAL_REPORT_EVERY:
            return
        from solvers.check.report import write_report

        done = {g: {m: rs for m, rs in by.items() if rs} for g, by in self._sections.items()}
        notes = (_settings_note(self._args, self._names)
                 + "\n\n*Partial: the sweep is still running.*")
        write_report({g: by for g, by in done.items() if by}, self._args.report, notes=notes)
        self._last = time.monotonic()


# Settings that do not change a case's numbers: which cases a sweep holds, and how it runs.
_NOT_RESULT_KEYS = ("phi_step", "directions", "sizes", "alignments")


def _journal_path(args):
    return args.journal or (f"{args.report}/cases.jsonl" if args.report else None)


def _journal(args, medium):
    """The run's journal for ``medium`` (None without --journal or --report)."""
    path = _journal_path(args)
    if path is None:
        return None
    from solvers.check.journal import Journal

    keys = {"granular": GRANULAR_KEYS, "granular3d": GRANULAR3D_KEYS}.get(medium, VISCOUS_KEYS)
    values = vars(args)
    settings = {"medium": medium,
                **{k: values[k] for k in keys if k in values and k not in _NOT_RESULT_KEYS}}
    if medium == "granular3d":
        settings["margin"] = _margin3d(args)  # the margin the runs use
    if medium in ("granular", "granular3d"):
        from solvers.plasticity.simulation import FLIP

        # the solver's transfer sets the drag (session 10), so a journal made with another
        # default (none recorded: simulation.LEGACY_FLIP) is not resumed
        settings["flip"] = FLIP
    if medium in ("granular", "granular3d") and args.table:
        from rft.tables.schema import read_table

        settings["table_modified"] = read_table(args.table).attrs.get("modified")
        # recorded only when not the default, so that the journals made before the option
        # existed (linear interpolation) still resume
        if getattr(args, "table_method", "linear") != "linear":
            settings["table_method"] = args.table_method
    if medium == "granular" and getattr(args, "ppc", 2) != 2:
        # as table_method: the plane-strain journals made before 2D took --ppc ran 2
        settings["ppc"] = args.ppc
    return Journal(path, settings)


def _fmt(value):
    return "-" if value is None else f"{100 * value:.1f} %"


GRANULAR_KEYS = ("table", "li2013_zeta", "dx", "contact_model", "travel", "margin",
                 "extrapolate_speed", "length", "thickness", "depth", "radius", "split", "perimeter_bins", "phi_step",
                 "directions", "sizes")
VISCOUS_KEYS = ("n", "eta", "viscous_depth", "unbounded", "alignment", "patch_side",
                "phi_step")
GRANULAR3D_KEYS = ("table", "li2013_zeta", "plate_side", "centroid_depth", "cells_per_side", "ppc",
                   "travel_sides", "speed", "margin", "n", "phi_step", "alignments")


def _settings_note(args, media=("granular",)) -> str:
    """The settings of a run, per medium (``media``: their names), for the report."""
    values = vars(args)
    lines = []
    for medium, keys in (("granular", GRANULAR_KEYS), ("viscous", VISCOUS_KEYS),
                         ("granular3d", GRANULAR3D_KEYS)):
        if medium in media:
            shown = ", ".join(f"{k}={values[k]}" for k in keys if k in values)
            if medium == "granular" and "ppc" in values:  # not a journal key (_journal)
                shown += f", ppc={values['ppc']}"
            lines.append(f"{medium} settings: {shown}.")
    if values.get("table"):
        lines.append(f"Table interpolation: {values.get('table_method', 'linear')}.")
    if "granular" in media:
        lines.append("Granular forces are per metre of thickness (plane strain), from MPM at "
                     "the table's grid spacing; the RFT prediction uses the table, at each "
                     "case's mean position over its averaging window.")
    if "granular3d" in media:
        scale = (_seed_v_side() / args.plate_side) ** 3
        material = granular3d_material(args)
        lines.append(
            "granular3d: 3D MPM (solvers.plasticity.Simulation3D; zero-thickness plates, field "
            f"contact, rough) at {args.cells_per_side:g} cells per plate side and "
            f"{args.ppc}^3 points per cell, rho_c {material.rho_c:g} kg/m^3, mu_c "
            f"{material.mu_c:g} ({'the table' if args.table else 'the seed'}'s medium); forces "
            "in N on the simulated body. The force scales as rho_c g L^3 (solvers.check."
            f"granular3d): times {scale:.4g} for the seed's 20 cm plates. RFT: "
            + (f"the table {args.table}" if args.table else
               f"li2013 with zeta = {args.li2013_zeta:g} N/m^3" if args.li2013_zeta else
               "rft3d (3D-RFT closed form, Agarwal et al. 2023) for the same mu and rho_c")
            + ", at each case's mean position over its averaging window. The flat pair runs "
            "phi in [0, 180) only (phi + 180 is the same plate with its halves swapped).")
    return " ".join(lines)


def _cmd_scaling(args) -> int:
    from solvers.check.scaling import garden_hoe_scaling

    table_resolution(args)
    scaling = garden_hoe_scaling(_floats(args.sizes), dx=args.dx, backend=_granular_backend(args),
                                 threads=args.threads, contact_model=args.contact_model)
    for medium, s in scaling.items():
        print(f"{medium:>22}: L = {s['sizes_m']} m, F = {np.round(s['force'], 5).tolist()} "
              f"{s['unit']}, exponent {s['exponent']:.3f} (expected {s['expected']})")
    if args.report:
        from solvers.check.report import write_report

        note = (f"Granular hoe: table {args.table}, dx = {args.dx} m, L = {args.sizes} m, "
                "thickness and travel proportional to L (2.5 dx at the smallest L; travel "
                "0.25 L), the solver's default bed margin; viscous: the Stokes study's results.")
        paths = write_report({}, args.report, title="Garden-hoe scaling", notes=note,
                             extra={"scaling": scaling})
        print(f"wrote {paths['markdown']}, {paths['json']} and {len(paths['plots'])} plots")
    return 0


def _cmd_merge(args) -> int:
    """One report from the results.json files of several runs (sections merged; the cases of
    one shape and medium from several runs, e.g. one run per alignment, are put together, and
    a case two runs both hold is refused)."""
    from solvers.check.report import write_report
    from solvers.check.types import case_result_from_dict

    sections, notes, extra = {}, [], {}
    for path in args.results:
        with open(path) as handle:
            data = json.load(handle)
        for group, by_medium in data["sections"].items():
            for medium, rows in by_medium.items():
                merged = sections.setdefault(group, {}).setdefault(medium, [])
                names = {r.name for r in merged}
                for row in rows:
                    if row["name"] in names:
                        raise SystemExit(f"rft check merge: case {row['name']!r} ({medium}) "
                                         f"is in more than one of the results files")
                    merged.append(case_result_from_dict(row))
        extra.update(data.get("extra") or {})
        notes.append(f"* `{path}`: {data.get('notes', '').strip()}")
    paths = write_report(sections, args.report, title=args.title,
                         notes="Merged from:\n\n" + "\n".join(notes), extra=extra)
    print(f"wrote {paths['markdown']}, {paths['json']} and {len(paths['plots'])} plots")
    return 0


def _seed_v_side() -> float:
    from solvers.check.cases import SEED_V_SIDE

    return SEED_V_SIDE


def _add_granular(parser):
    g = parser.add_argument_group("granular (plane-strain MPM)")
    g.add_argument("--table", help="RFP table (HDF5) for the RFT prediction (granular3d: a 3D "
                                   "table; without one, rft3d)")
    g.add_argument("--table-method", choices=("linear", "cubic"), default="linear",
                   help="the table's interpolation (rft.get_backend('table', method=...)); "
                        "cubic suits coarse (30 deg) plane-strain tables; 3D tables are "
                        "trilinear only")
    g.add_argument("--li2013-zeta", type=float, default=None,
                   help="use the li2013 fit with this scale (N/m^3) instead of a table")
    g.add_argument("--dx", type=float, default=None,
                   help="grid spacing (m); None: the table's (plate length / cells per "
                        "length), else 0.005")
    g.add_argument("--contact-model", choices=("field", "node"), default=None,
                   help="the solver's contact model (Simulation(contact_model=...)); None: the "
                        "table's (a table that records none predates the field contact: node), "
                        "else field")
    g.add_argument("--travel", type=float, default=0.02, help="distance moved (m)")
    g.add_argument("--threads", type=int, default=None, help="numba threads per simulation")
    g.add_argument("--margin", type=float, default=None,
                   help="grains around the body, in body extents; default: the room the "
                        "table's plates get, growing with depth "
                        "(solvers.plasticity.case.failure_room; smaller beds change the "
                        "force, solvers/check/studies/README.md)")
    g.add_argument("--extrapolate-speed", action="store_true",
                   help="forces extrapolated to zero speed from V and V/2 (for tables made so)")
    return g


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="rft check", description=__doc__.splitlines()[0],
                                     formatter_class=HELP_FORMAT)
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", formatter_class=HELP_FORMAT,
                         help="superposition and RFT errors over sweeps of the seed's cases")
    run.add_argument("--medium", default="granular,viscous",
                     help="comma list of granular (plane strain), viscous, granular3d")
    run.add_argument("--shapes", default="v135,flat", help=f"comma list of {', '.join(SHAPES)}")
    run.add_argument("--phi-step", type=float, default=45.0, help="V orientation step (deg)")
    run.add_argument("--directions", default="-90,-45,0,45",
                     help="motion directions of circle and diamond (deg from +x, -90 = down)")
    run.add_argument("--report", help="folder for report.md, results.json and plots")
    run.add_argument("--json", help="also write every case to this JSON file")
    run.add_argument("--journal", metavar="FILE",
                     help="finished cases as JSON lines, written as each ends; a rerun with the "
                          "same settings takes them from here (None: REPORT/cases.jsonl)")
    g = _add_granular(run)
    g.add_argument("--length", type=float, default=0.0762, help="V wing length (m)")
    g.add_argument("--thickness", type=float, default=None,
                   help="V wing thickness (m), 0 for zero-thickness wings; None: the table's "
                        "plates' (its recorded thickness, else its contact model's default: 0 "
                        "with the field contact, 2.5 dx with the node contact)")
    g.add_argument("--depth", type=float, default=0.15, help="body centroid depth (m)")
    g.add_argument("--radius", type=float, default=0.03,
                   help="circle radius / diamond half-diagonal (m)")
    g.add_argument("--split", action="store_true",
                   help="circle and diamond as two halves (upper/lower, left/right), so their "
                        "superposition error is measured too")
    g.add_argument("--perimeter-bins", type=int, default=0,
                   help="bins of the simulated perimeter traction (0: none)")
    v = run.add_argument_group("viscous (Stokes BEM)")
    v.add_argument("--n", type=int, default=6, help="cells per plate side")
    v.add_argument("--eta", type=float, default=15.0, help="viscosity (Pa s); speed is 1 m/s")
    v.add_argument("--viscous-depth", type=float, default=0.6, help="centroid depth (m)")
    v.add_argument("--unbounded", action="store_true", help="no free surface")
    v.add_argument("--alignment", default="vertical", choices=("vertical", "horizontal"))
    g3 = run.add_argument_group(
        "granular3d (3D plasticity MPM of the seed's 3D V; --table is then a 3D table, without "
        "one rft3d; --n sets the RFT mesh, --margin and --threads as granular)")
    g3.add_argument("--plate-side", type=float, default=_seed_v_side(),
                    help="V plate side L (m); the force scales as L^3 at a fixed depth / L")
    g3.add_argument("--centroid-depth", type=float, default=0.6, help="V centroid depth (m)")
    g3.add_argument("--cells-per-side", type=float, default=4, help="grid cells per plate side")
    g3.add_argument("--ppc", type=int, default=2,
                    help="material points per cell per direction (granular too: the tables' "
                         "plates ran 2)")
    g3.add_argument("--travel-sides", type=float, default=0.4,
                    help="distance moved, in plate sides")
    g3.add_argument("--speed", type=float, default=0.2, help="speed (m/s)")
    g3.add_argument("--alignments", default="vertical,horizontal",
                    help="V alignments (the V's plane vertical x-z, or horizontal x-y)")
    v.add_argument("--patch-side", type=float, default=_seed_v_side(),
                   help="viscous-RFT patch side (m): by default the V's own plate side, the "
                        "size at which each plate alone is exact broadside; the garden-hoe "
                        "study's 0.01 m gives RFT errors near 2800 %% on them")
    run.set_defaults(func=_cmd_run)

    merge = sub.add_parser("merge", help="one report from several runs' results.json",
                           formatter_class=HELP_FORMAT)
    merge.add_argument("results", nargs="+", help="results.json files")
    merge.add_argument("--report", required=True, help="folder for the merged report")
    merge.add_argument("--title", default="RFT superposition check")
    merge.set_defaults(func=_cmd_merge)

    scaling = sub.add_parser("scaling", help="garden hoe: granular ~ L^2 per width, viscous ~ L",
                             formatter_class=HELP_FORMAT)
    scaling.add_argument("--sizes", default="0.02,0.03,0.04", help="plate sizes L (m)")
    scaling.add_argument("--report", help="folder for the report")
    _add_granular(scaling)
    scaling.set_defaults(func=_cmd_scaling)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run ``rft check`` with ``argv`` (default ``sys.argv[1:]``)."""
    args = build_parser().parse_args(list(sys.argv[1:] if argv is None else argv))
    return args.func(args) or 0


if __name__ == "__main__":
    sys.exit(main())
