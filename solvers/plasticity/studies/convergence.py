"""Grid convergence of alpha for three plates: pushed down alpha_z(0, 90 deg), the vertical
plate dragged alpha_x(90, 0) and the horizontal plate dragged alpha(0, 0) (its drag alpha_x and
lift alpha_z). The shipped table's glass beads and plate (L = 3.81 cm, centre 7.62 cm deep),
0.2 m/s, zero-thickness plates with the field contact unless told otherwise.

Each run is one JSON line in ``--out`` (resumable: rerunning the command skips finished runs);
the table printed at the end gives each refinement's change and the limit of a weighted
least-squares line in dx through every grid (first-order convergence; its chi^2 says whether
the line fits).

Run:  python -m solvers.plasticity.studies.convergence [--cells 8 12 16 24] [--jobs 2]
          [--front 0.5] [--model field|node] [--thickness-cells T] [--flip F] [--out FILE]
"""

import argparse
from pathlib import Path

import numpy as np


from solvers.plasticity.simulation import CONTACT_FRONT, FLIP, LEGACY_FLIP
from solvers.plasticity.studies._runs import run_all

RESULTS = Path(__file__).parent / "results"
CASES = (("pushed down", 0.0, 90.0, "alpha_z"), ("vertical dragged", 90.0, 0.0, "alpha_x"),
         ("horizontal dragged", 0.0, 0.0, "alpha_x"), ("horizontal dragged lift", 0.0, 0.0, "alpha_z"))


def settings(beta, gamma, cells, model, front, thickness_cells, speed, flip=None):
    s = dict(beta_deg=beta, gamma_deg=gamma, cells_per_length=cells, speed=speed,
             contact_model=model)
    if flip is not None and flip != LEGACY_FLIP:  # the runs before session 10 record none
        s["flip"] = flip
    if model == "field":
        s["contact_front"] = front
    if thickness_cells is not None:
        s["thickness_cells"] = thickness_cells
    return s


def extrapolate(dx, value, stderr):
    """(limit, its standard error, chi^2 per degree of freedom) of the weighted least-squares
    line value = limit + c dx (first-order convergence) through every grid."""
    dx, value, weight = np.asarray(dx), np.asarray(value), 1.0 / np.asarray(stderr) ** 2
    design = np.column_stack([np.ones_like(dx), dx])
    cov = np.linalg.inv(design.T @ (design * weight[:, None]))
    fit = cov @ (design.T @ (weight * value))
    chi2 = float(np.sum(weight * (value - design @ fit) ** 2))
    return fit[0], float(np.sqrt(cov[0, 0])), chi2 / max(len(dx) - 2, 1)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=int, nargs="+", default=[8, 12, 16, 24])
    ap.add_argument("--model", default="field", choices=("field", "node"))
    ap.add_argument("--front", type=float, default=CONTACT_FRONT)
    ap.add_argument("--thickness-cells", type=float, default=None,
                    help="plate thickness in cells (default: the model's, 0 for field)")
    ap.add_argument("--speed", type=float, default=0.2)
    ap.add_argument("--flip", type=float, default=FLIP,
                    help="FLIP fraction (default: the solver's; recorded with each run)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", type=Path, default=None)
    a = ap.parse_args(argv)
    out = a.out or RESULTS / f"convergence_{a.model}.jsonl"
    plates = {(b, g) for _, b, g, _ in CASES}
    runs = [settings(b, g, c, a.model, a.front, a.thickness_cells, a.speed, a.flip)
            for (b, g) in sorted(plates) for c in a.cells]
    recs = run_all(runs, out, a.jobs)
    by = {(r["settings"]["beta_deg"], r["settings"]["gamma_deg"], r["settings"]["cells_per_length"]): r
          for r in recs}
    for name, b, g, comp in CASES:
        print(f"{name} {comp}({b:g}, {g:g}): cells  dx (mm)  value (N/cm^3)      change   wall s")
        rows = [by[(b, g, c)] for c in a.cells if (b, g, c) in by]
        prev = None
        for r in rows:
            v = r[comp]
            change = "" if prev is None else f"{100 * (v / prev - 1):+6.1f} %"
            prev = v
            print(f"   {r['settings']['cells_per_length']:5d} {1e3 * r['dx']:7.3f}  "
                  f"{v / 1e6:8.4f} +- {r['stderr_' + comp[-1]] / 1e6:.4f}  {change:>8s} "
                  f"{r['wall_s']:7.0f}")
        if len(rows) >= 3:
            lim, lim_se, chi2 = extrapolate([r["dx"] for r in rows], [r[comp] for r in rows],
                                            [r["stderr_" + comp[-1]] for r in rows])
            print(f"   limit (weighted linear fit in dx) {lim / 1e6:.4f} +- {lim_se / 1e6:.4f} "
                  f"(chi^2/dof {chi2:.1f}); each grid relative to it: "
                  + ", ".join(f"{r['settings']['cells_per_length']}: {100 * (r[comp] / lim - 1):+.1f} %"
                              for r in rows))


if __name__ == "__main__":
    main()
