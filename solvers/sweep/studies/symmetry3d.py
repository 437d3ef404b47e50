"""Check the symmetries of rft.tables.symmetry3d on the 3D solver itself, at a small size.

Each relation is checked on one pair of cases of :func:`solvers.plasticity.case3d.rfp3d`
(default: 4 cells per plate length, 1 particle per cell, travel 0.3 L, the table's plate): the
residual of the relation is printed in N/m^3 and in units of the pair's combined standard error.
S1 (the mirror) holds to rounding for this solver (tests/test_plasticity3d.py); the others relate
runs whose particles and grid sit differently around the plate, so they hold to the solver's
noise and discretisation, not to rounding. A is an assumption (a square plate turned by psi about
its own normal); its residual is the plate-shape effect a 3D table leaves out.

    python -m solvers.sweep.studies.symmetry3d [--cells 4] [--which S2 S3 S4 A]

One JSON object per relation on stdout. About 40 s a case on one core at the defaults.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

# (name, case, partner, T): the relation alpha(case) = T @ alpha(partner)
_H = 90.0


def _relations():
    from rft.tables.symmetry3d import canonical

    def rel(case, partner):
        target, T = canonical(*np.radians(case), horizontal_plate=False)
        assert np.allclose(np.degrees(target), partner), (case, target)
        return T

    return {
        "S1": ((30.0, 45.0, -30.0), (30.0, 45.0, 30.0), np.diag([1.0, -1.0, 1.0])),
        "S2": ((-30.0, 45.0, _H), (30.0, 45.0, _H), rel((-30.0, 45.0, _H), (30.0, 45.0, _H))),
        "S3": ((-_H, 45.0, 30.0), (_H, 45.0, 30.0), rel((-_H, 45.0, 30.0), (_H, 45.0, 30.0))),
        "S4": ((30.0, _H, 45.0), (30.0, _H, 0.0), rel((30.0, _H, 45.0), (30.0, _H, 0.0))),
        "A": ((0.0, 45.0, 45.0), (0.0, 45.0, 0.0), np.eye(3)),
    }


def _case(angles, args):
    from solvers.plasticity.case3d import rfp3d
    from solvers.plasticity.material import GLASS_BEADS

    b, g, p = np.radians(angles)
    r = rfp3d(b, g, GLASS_BEADS, length=args.length, width=args.length, depth=2 * args.length,
              psi=p, cells_per_length=args.cells, ppc=args.ppc, travel=args.travel,
              n_batches=8, threads=1)
    alpha = np.array([r.alpha_x, r.metadata["alpha_y"], r.alpha_z])
    stderr = np.array([r.stderr_x, r.metadata["stderr_y"], r.stderr_z])
    return alpha, stderr, r.metadata


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", type=int, default=4, help="cells per plate length")
    parser.add_argument("--ppc", type=int, default=1, help="particles per cell and axis")
    parser.add_argument("--travel", type=float, default=0.3, help="travel in plate lengths")
    parser.add_argument("--length", type=float, default=0.0381, help="plate side (m)")
    parser.add_argument("--which", nargs="+", default=["S2", "S3", "S4", "A"],
                        choices=["S1", "S2", "S3", "S4", "A"])
    args = parser.parse_args(argv)
    relations = _relations()
    for name in args.which:
        case, partner, T = relations[name]
        t0 = time.perf_counter()
        a, sa, meta = _case(case, args)
        b, sb, _ = _case(partner, args)
        residual = a - T @ b
        error = np.sqrt(sa ** 2 + (T ** 2) @ sb ** 2)
        print(json.dumps({
            "relation": name, "case_deg": case, "partner_deg": partner,
            "alpha": a.round(1).tolist(), "partner_alpha": b.round(1).tolist(),
            "mapped_partner": (T @ b).round(1).tolist(), "residual": residual.round(1).tolist(),
            "residual_in_stderr": (residual / error).round(2).tolist(),
            "residual_of_max_alpha": float(np.abs(residual).max() / np.abs(a).max()),
            "cells_per_length": args.cells, "ppc": args.ppc, "travel": args.travel,
            "n_points": meta["n_points"], "steps": meta["steps"],
            "wall_s_pair": round(time.perf_counter() - t0, 1)}), flush=True)


if __name__ == "__main__":
    main()
