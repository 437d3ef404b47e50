"""alpha against the size of the bed around the table's plate: is the table's bed big enough?

``rfp`` sizes its bed with :func:`~solvers.plasticity.case.plate_bed_layout` (side margins of
max(2 L, 1.6 (depth + half height)), 2 L + depth / 2 below the plate). This study scales those
margins (the room to the side walls and to the floor; the depth is kept) and reruns a case, to
see whether the smooth walls and floor change alpha. One JSON line per run; a rerun of the same
command skips the runs already in ``--out``.

Run (from the repository root)::

    NUMBA_NUM_THREADS=1 python -m solvers.plasticity.studies.bed_size --cells 8 \\
        --cases 90:0,0:0 --scales 1,2 --out solvers/plasticity/studies/results/bed_size_8cells.jsonl

``--apply TABLE OUT`` (with ``--out`` the runs of scales 1 and 2 over TABLE's grid) writes OUT:
TABLE plus the bed effect measured here, alpha(2) - alpha(1) per case, a diagnostic of what a
table made in a bed twice as roomy would give (the effect is measured at ``--cells`` and the
``quick`` preset, not at the table's own settings), symmetrised.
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
    def layout(tangent, direction, length, depth, thickness, D, dx, bed_room=None):
        width, height, x0, z0, headroom, margin = _LAYOUT(
            tangent, direction, length, depth, thickness, D, dx, bed_room)
        extra_side = (scale - 1.0) * margin
        below = height - depth  # everything under the surface-to-plate-centre column
        extra_below = (scale - 1.0) * (below - 0.5 * length * abs(tangent[1]))
        width = int(np.ceil((width + 2 * extra_side) / dx)) * dx
        height = int(np.ceil((height + extra_below) / dx)) * dx
        return width, height, x0 + extra_side, height - depth, headroom, margin * scale
    return layout


def apply_bed_effect(rows, table_path, out):
    """``table_path`` plus the bed effect alpha(x2) - alpha(x1) of ``rows``, symmetrised, to
    ``out``; the effect's errors are added in quadrature. Every case of the table's grid with
    beta > -90 deg must have both runs (beta = -90 is the plate of +90)."""
    from dataclasses import replace

    from rft.tables.schema import read_table, save_table
    from rft.tables.symmetry import symmetrize

    runs = {(r["beta"], r["gamma"], r["scale"]): r for r in rows}
    table = read_table(table_path)
    if "symmetrized" in table.attrs:  # correct the values before their symmetric average
        table = replace(table, alpha=table.extra["raw_alpha"], stderr=table.extra["raw_stderr"],
                        attrs={k: v for k, v in table.attrs.items() if "symmetr" not in k},
                        extra={k: v for k, v in table.extra.items() if not k.startswith("raw_")})
    alpha, stderr = table.alpha.copy(), table.stderr.copy()
    for i, b in enumerate(np.round(np.degrees(table.beta))):
        for j, g in enumerate(np.round(np.degrees(table.gamma))):
            key = (90.0 if b == -90 else float(b), float(g))
            if (*key, 1.0) not in runs or (*key, 2.0) not in runs:
                raise SystemExit(f"no runs at scales 1 and 2 for (beta, gamma) = {key} deg")
            one, two = runs[(*key, 1.0)], runs[(*key, 2.0)]
            alpha[i, j] += np.subtract(two["alpha"], one["alpha"])
            stderr[i, j] = np.sqrt(stderr[i, j] ** 2 + np.square(two["stderr"])
                                   + np.square(one["stderr"]))
    attrs = dict(table.attrs, bed_effect=(f"alpha(2x room) - alpha(1x room) of {len(rows)} "
                                          "runs (solvers.plasticity.studies.bed_size) added"))
    save_table(symmetrize(replace(table, alpha=alpha, stderr=stderr, attrs=attrs)), out,
               overwrite=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cells", type=int, default=8)
    ap.add_argument("--cases", default="90:0,0:0", help="beta:gamma (deg), ...")
    ap.add_argument("--scales", default="1,2", help="room multipliers, comma-separated")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--apply", nargs=2, metavar=("TABLE", "OUT"),
                    help="write TABLE plus the bed effect of the runs in --out (no runs made)")
    a = ap.parse_args(argv)
    if a.apply:
        rows = [json.loads(line) for line in a.out.read_text().splitlines() if line.strip()]
        apply_bed_effect(rows, *a.apply)
        return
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
