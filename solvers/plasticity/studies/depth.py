"""alpha against the plate's depth: is the law depth-proportional, as RFT assumes?

RFT scales a plate's alpha with the depth of each element; a table is made at one depth. This
study runs the table's plate (L = 3.81 cm) at several centre depths for a few cases and prints
alpha and each face's share (:mod:`solvers.plasticity.faces`), one JSON line per run.

Run (from the repository root)::

    NUMBA_NUM_THREADS=1 python -m solvers.plasticity.studies.depth --cells 8 \\
        --cases 0:90,90:0,0:-90,-45:-45 --depths 2,4 \\
        --out solvers/plasticity/studies/results/depth_8cells.jsonl

``--depths`` are d / L. Runs already in ``--out`` are skipped.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

LENGTH = 0.0381


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cells", type=int, default=8)
    ap.add_argument("--cases", default="0:90,90:0,0:-90,-45:-45", help="beta:gamma (deg), ...")
    ap.add_argument("--depths", default="2,4", help="centre depths over L, comma-separated")
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args(argv)
    from solvers.plasticity import rfp

    done = set()
    if a.out.exists():
        for line in a.out.read_text().splitlines():
            r = json.loads(line)
            done.add((r["beta"], r["gamma"], r["d_over_L"]))
    a.out.parent.mkdir(parents=True, exist_ok=True)
    for case in a.cases.split(","):
        beta, gamma = (float(x) for x in case.split(":"))
        for ratio in (float(x) for x in a.depths.split(",")):
            if (beta, gamma, ratio) in done:
                continue
            r = rfp(np.radians(beta), np.radians(gamma), length=LENGTH, depth=ratio * LENGTH,
                    cells_per_length=a.cells, preset="quick", threads=1)
            row = dict(beta=beta, gamma=gamma, d_over_L=ratio, cells=a.cells,
                       alpha=[r.alpha_x, r.alpha_z], stderr=[r.stderr_x, r.stderr_z],
                       faces=r.metadata["faces"], wall_time=r.metadata["wall_time"])
            with a.out.open("a") as out:
                out.write(json.dumps(row) + "\n")
            print(f"({beta:g}, {gamma:g}) d/L {ratio:g}: alpha {r.alpha_x:.0f} +- "
                  f"{r.stderr_x:.0f}, {r.alpha_z:.0f} +- {r.stderr_z:.0f}", flush=True)


if __name__ == "__main__":
    main()
