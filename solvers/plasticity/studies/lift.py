"""Drag-induced lift of a flat plate moving along itself, alpha_z(0, 0) / zeta: what decides it.

Li 2013's generic fit has alpha_z(0, 0) = 0.375 zeta and alpha_x(0, 0) = 0.136 zeta, with zeta
= alpha_z(0, pi/2), the plate pushed straight down. This study runs the shipped table's plate
(3.81 cm at 7.62 cm centre depth, zero thickness, rough, the field contact, 0.2 m/s, the
solver's FLIP fraction) at 8 cells per length and changes one thing at a time: thickness, wall
roughness, resolution, depth, speed, travel and the room around the plate. Each variant runs
both (0, 0) and (0, 90 deg), so the ratio is taken within the variant.

Run (from the repository root; runs already in the results file are skipped)::

    python -m solvers.plasticity.studies.lift --jobs 1 \\
        --out solvers/plasticity/studies/results/lift_flip_session10.jsonl
"""

from __future__ import annotations

import argparse

import numpy as np

from solvers.plasticity.simulation import FLIP
from solvers.plasticity.studies._runs import TABLE_PLATE, run_all, run_key

BASE = dict(cells_per_length=8, flip=FLIP)  # the fraction is recorded with each run
VARIANTS = {  # label -> the settings that differ from BASE
    "reference (8 cells)": {},
    "thickness 0.1 L": dict(thickness_cells=0.8),
    "thickness 0.25 L": dict(thickness_cells=2.0),
    "Coulomb mu_w = 1": dict(contact="coulomb", mu_w=1.0),
    "Coulomb mu_w = 0.4": dict(contact="coulomb", mu_w=0.4),
    "12 cells": dict(cells_per_length=12),
    "16 cells": dict(cells_per_length=16),
    "depth d/L = 4": dict(depth=2 * TABLE_PLATE["depth"]),
    "speed 0.05 m/s": dict(speed=0.05),
    "travel 1 L": dict(travel=1.0),
    "bed room x 2": dict(bed_room=2.0),
}
LI_LIFT, LI_DRAG = 0.375, 0.136


def runs_of(variant):
    """The (0, 0) and (0, 90) settings of one variant."""
    return [dict(BASE, **variant, beta_deg=0.0, gamma_deg=g) for g in (0.0, 90.0)]


def ratio_row(label, dragged, pushed):
    """One printed line: alpha(0, 0) and zeta in N/cm^3, and their ratios with errors."""
    zeta, se_zeta = pushed["alpha_z"], pushed["stderr_z"]
    cells = []
    for value, se in ((dragged["alpha_x"], dragged["stderr_x"]),
                      (dragged["alpha_z"], dragged["stderr_z"])):
        ratio = value / zeta
        cells.append(f"{ratio:6.3f} +- {abs(ratio) * np.hypot(se / value, se_zeta / zeta):.3f}")
    return (f"{label:22s} {dragged['alpha_x'] / 1e6:7.4f} {dragged['alpha_z'] / 1e6:7.4f} "
            f"{zeta / 1e6:7.4f}   {cells[0]}   {cells[1]}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", required=True, help="JSON-lines results file (resumed)")
    ap.add_argument("--jobs", type=int, default=1, help="worker processes")
    ap.add_argument("--only", help="comma-separated variant labels (default: all)")
    a = ap.parse_args(argv)
    labels = a.only.split(",") if a.only else list(VARIANTS)
    unknown = set(labels) - set(VARIANTS)
    if unknown:
        raise SystemExit(f"unknown variants {sorted(unknown)}; known: {list(VARIANTS)}")
    runs = [s for label in labels for s in runs_of(VARIANTS[label])]
    recorded = {run_key(r["settings"]): r for r in run_all(runs, a.out, jobs=a.jobs)}
    print(f"\n{'variant':22s} {'ax(0,0)':>7s} {'az(0,0)':>7s} {'zeta':>7s}   "
          f"{'drag / zeta':>14s}   {'lift / zeta':>14s}   (N/cm^3; Li {LI_DRAG} / {LI_LIFT})")
    for label in labels:
        dragged, pushed = (recorded.get(run_key(s)) for s in runs_of(VARIANTS[label]))
        if dragged and pushed:
            print(ratio_row(label, dragged, pushed))

if __name__ == "__main__":
    main()
