"""alpha against the size of the bed around the table's plate: is the table's bed big enough?

``rfp`` sizes its bed with :func:`~solvers.plasticity.case.plate_bed_layout` (side margins of
max(2 L, 1.6 (depth + half height)), 2 L + depth / 2 below the plate). This study scales those
margins (the room to the side walls and to the floor; the depth is kept) and reruns a case, to
see whether the smooth walls and floor change alpha. One JSON line per run; a rerun of the same
command skips the runs already in ``--out``.

Run (from the repository root)::

    NUMBA_NUM_THREADS=1 python -m solvers.plasticity.studies.bed_size --cells 8 \\
        --cases 90:0,0:0 --scales 1,2 --out solvers/plasticity/studies/results/bed_size_8cells.jsonl
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from unittest import mock

import numpy as np

from solvers.plasticity import case

LENGTH, DEPTH = 0.0381, 0.0762
_LAYOUT = case.plate_bed_layout


def scaled_layout(scale):
    """``plate_bed_layout`` with the side and bottom room multiplied by ``scale``."""
    def layout(tangent, direction, length, depth, thickness, D, dx):
        width, height, x0, z0, headroom, margin = _LAYOUT(
            tangent, direction, length, depth, thickness, D, dx)
        extra_side = (scale - 1.0) * margin
        below = height - depth  # everything under the surface-to-plate-centre column
        extra_below = (scale - 1.0) * (below - 0.5 * length * abs(tangent[1]))
        width = int(np.ceil((width + 2 * extra_side) / dx)) * dx
        height = int(np.ceil((height + extra_below) / dx)) * dx
        return width, height, x0 + extra_side, height - depth, headroom, margin * scale
    return layout


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cells", type=int, default=8)
    ap.add_argument("--cases", default="90:0,0:0", help="beta:gamma (deg), ...")
    ap.add_argument("--scales", default="1,2", help="room multipliers, comma-separated")
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args(argv)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    done = set()
    if a.out.exists():  # resume: runs already in the file are not repeated
        for line in a.out.read_text().splitlines():
            row = json.loads(line)
            done.add((row["beta"], row["gamma"], row["scale"], row["cells"]))
    for item in a.cases.split(","):
        beta, gamma = (float(x) for x in item.split(":"))
        for scale in (float(s) for s in a.scales.split(",")):
            if (beta, gamma, scale, a.cells) in done:
                continue
            with mock.patch.object(case, "plate_bed_layout", scaled_layout(scale)):
                r = case.rfp(np.radians(beta), np.radians(gamma), length=LENGTH, depth=DEPTH,
                             cells_per_length=a.cells, preset="quick", threads=1)
            row = dict(beta=beta, gamma=gamma, scale=scale, cells=a.cells,
                       bed=r.metadata["bed"], alpha=[r.alpha_x, r.alpha_z],
                       stderr=[r.stderr_x, r.stderr_z], faces=r.metadata["faces"],
                       wall_time=r.metadata["wall_time"])
            with a.out.open("a") as out:
                out.write(json.dumps(row) + "\n")
            print(f"({beta:g}, {gamma:g}) room x{scale:g} bed {r.metadata['bed']}: alpha "
                  f"{r.alpha_x:.0f} +- {r.stderr_x:.0f}, {r.alpha_z:.0f} +- {r.stderr_z:.0f}",
                  flush=True)


if __name__ == "__main__":
    main()
