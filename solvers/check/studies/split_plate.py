"""The plane-strain flat pair is one plate: where its superposition error comes from.

The checker's flat pair (``plane_v(180, 0)``, two zero-thickness wings end to end, vertical,
dragged along +x) is geometrically a single plate of twice the wing length. This study runs, in
one bed (the whole body's, as the checker does):

* the pair as the checker builds it (a union of two segments),
* the same plate as one segment of length 2 L,
* each half alone.

If the first two differ, the solver's union contact is at fault; if they agree, the
superposition error |F - F_halves| / |F| is a property of the plate's law in this model: a half
does not feel, as part of the plate, the force it feels alone.

Run (from the repository root; about 15 min on one core at the default grid)::

    NUMBA_NUM_THREADS=1 python -m solvers.check.studies.split_plate --dx 0.00635 \\
        --out solvers/check/studies/results/split_plate_2d.json
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np


def run(dx, *, length=0.0762, depth=0.15, travel=0.015):
    """Forces (N/m) of the flat pair as a union, as one segment, and of each half alone."""
    from solvers.check.cases import Part, plane_v
    from solvers.check.media import GranularMedium
    from solvers.plasticity import Plate

    case = plane_v(180.0, 0.0, length=length, thickness=0.0, depth=depth)
    medium = GranularMedium(dx=dx, travel=travel, threads=1)
    union = medium.simulate(case.parts, case.motion)
    # the wings run from the crease up and down: together the segment from -L to L
    single = medium.simulate([Part("plate", Plate(2 * length, 0.0, angle=np.pi / 2))],
                             case.motion, reference=union)
    halves = [medium.simulate([p], case.motion, reference=union) for p in case.parts]
    whole = union.part_forces.sum(axis=0)
    alone = np.array([h.part_forces.sum(axis=0) for h in halves])
    return {
        "dx": dx, "length": length, "depth": depth, "travel": travel,
        "union": whole.tolist(), "union_stderr": union.stderr.tolist(),
        "union_parts": union.part_forces.tolist(),
        "single": single.part_forces.sum(axis=0).tolist(),
        "single_stderr": single.stderr[0].tolist(),
        "halves_alone": alone.tolist(),
        "halves_alone_stderr": [h.stderr[0].tolist() for h in halves],
        "union_vs_single": float(np.linalg.norm(whole - single.part_forces.sum(axis=0))
                                 / np.linalg.norm(whole)),
        "superposition_error": float(np.linalg.norm(whole - alone.sum(axis=0))
                                     / np.linalg.norm(whole)),
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dx", type=float, default=0.00635, help="grid spacing (m)")
    ap.add_argument("--out", type=Path, required=True, help="JSON file written")
    a = ap.parse_args(argv)
    result = run(a.dx)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(result, indent=1) + "\n")
    print(f"union {np.round(result['union'], 1)}, single segment {np.round(result['single'], 1)} "
          f"(apart {result['union_vs_single']:.1e}); halves alone "
          f"{np.round(result['halves_alone'], 1).tolist()}; superposition "
          f"{100 * result['superposition_error']:.1f} %")


if __name__ == "__main__":
    main()
