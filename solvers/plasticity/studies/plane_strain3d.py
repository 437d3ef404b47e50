"""The 3D solver against the 2D one: a plate spanning a slab between smooth walls (the
plane-strain limit) and, beside it, a square plate of the same length, both at the shipped
table's settings (glass beads, L = 3.81 cm at 7.62 cm, 0.2 m/s, rough, zero thickness).

Run:  python -m solvers.plasticity.studies.plane_strain3d [--cells N] [--ppc P] [--travel T]
      [--square] [BETA_DEG,GAMMA_DEG ...]

Prints one line per case: the 2D alpha, the 3D slab's, their ratio (1 to round-off: the slab
is plane strain by symmetry), and with ``--square`` the square plate's alpha and its ratio to
the plane-strain value.
"""

import argparse
import time

import numpy as np

from ..case import rfp
from ..case3d import rfp3d
from ..material import GLASS_BEADS

LENGTH, DEPTH = 0.0381, 0.0762


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cases", nargs="*", default=["0,90", "30,0", "90,0"],
                    help="beta,gamma in degrees")
    ap.add_argument("--cells", type=int, default=4, help="cells per plate length")
    ap.add_argument("--ppc", type=int, default=2, help="points per cell per direction")
    ap.add_argument("--travel", type=float, default=0.3, help="travel, fraction of L")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--square", action="store_true", help="also run the square plate (slow)")
    a = ap.parse_args(argv)
    kw = dict(length=LENGTH, depth=DEPTH, cells_per_length=a.cells, travel=a.travel,
              threads=a.threads, n_batches=8, ppc=a.ppc)
    for case in a.cases:
        beta, gamma = (np.radians(float(v)) for v in case.split(","))
        t0 = time.perf_counter()
        r2 = rfp(beta, gamma, GLASS_BEADS, **kw)
        t2 = time.perf_counter() - t0
        r3 = rfp3d(beta, gamma, GLASS_BEADS, **kw)
        line = (f"({case}) deg, {a.cells} cells, ppc {a.ppc}: 2D alpha = ({r2.alpha_x:.6g}, "
                f"{r2.alpha_z:.6g}) +- ({r2.stderr_x:.2g}, {r2.stderr_z:.2g}) N/m^3 [{t2:.1f} s]; "
                f"3D slab / 2D - 1 = ({r3.alpha_x / r2.alpha_x - 1:.2e}, "
                f"{r3.alpha_z / r2.alpha_z - 1:.2e}) [{r3.metadata['wall_time']:.1f} s]")
        if a.square:
            sq = rfp3d(beta, gamma, GLASS_BEADS, width=LENGTH, **kw)
            line += (f"; square plate alpha = ({sq.alpha_x:.5g}, {sq.alpha_z:.5g}) +- "
                     f"({sq.stderr_x:.2g}, {sq.stderr_z:.2g}), alpha_z / plane strain = "
                     f"{sq.alpha_z / r2.alpha_z:.3f} [{sq.metadata['wall_time']:.1f} s, "
                     f"{sq.metadata['n_points']} points]")
        print(line, flush=True)


if __name__ == "__main__":
    main()
