"""Grid convergence of alpha: refine dx for the horizontal plate pushed down, alpha_z(0, pi/2),
and the vertical plate moving sideways, alpha(pi/2, 0). Glass beads, L = 0.05 m, depth 0.1 m.

The plate thickness is 2.5 cells by default (so it thins as dx shrinks); ``--fixed-thickness T``
holds it at T metres instead, separating the grid from the geometry.

Run:  python -m solvers.plasticity.studies.convergence [--cells 8 12 16] [--fixed-thickness T]
"""

import argparse

import numpy as np

from solvers.plasticity import GLASS_BEADS, rfp


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--cells", type=int, nargs="+", default=[8, 12, 16])
    ap.add_argument("--fixed-thickness", type=float, default=None)
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--speed", type=float, default=None,
                    help="m/s (default: the production preset)")
    a = ap.parse_args(argv)
    for name, b, g in (("alpha_z(0, pi/2)", 0.0, np.pi / 2), ("alpha(pi/2, 0)", np.pi / 2, 0.0)):
        print(f"{name}: cells/L  dx(mm)  thick(mm)  alpha_x (N/cm^3)     alpha_z (N/cm^3)     change   wall s")
        prev = None
        for c in a.cells:
            r = rfp(b, g, GLASS_BEADS, length=0.05, depth=0.1, cells_per_length=c,
                    thickness=a.fixed_thickness, threads=a.threads, speed=a.speed)
            main_c = r.alpha_z if g else r.alpha_x
            change = "" if prev is None else f"{100 * (main_c / prev - 1):+6.1f} %"
            prev = main_c
            m = r.metadata
            print(f"  {c:5d} {1e3 * m['dx']:7.3f} {1e3 * m['thickness']:9.2f}  "
                  f"{r.alpha_x / 1e6:8.4f}+-{r.stderr_x / 1e6:.4f}  {r.alpha_z / 1e6:8.4f}+-{r.stderr_z / 1e6:.4f}  "
                  f"{change:>8s} {m['wall_time']:7.1f}", flush=True)


if __name__ == "__main__":
    main()
