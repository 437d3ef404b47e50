"""The 3D table's square plate run under other settings: which one moves alpha?

A 3D table (``rft tables generate --psi-step``) and the 3D checker (``rft check run --medium
granular3d``) run the same solver with different settings: points per cell, the FLIP fraction
(tables made before session 10 used 0.99) and the depth over the plate side (the table's 2,
the seed's V 3). This study runs the table's plate (``rfp3d``, L = W = 3.81 cm) at a few cases
under each variant, one JSON line per run, so that a miss of RFT against the parts of a body
simulated alone can be put down to a setting or to the law.

Run (from the repository root)::

    NUMBA_NUM_THREADS=1 python -m solvers.plasticity.studies.settings3d --cells 4 \\
        --cases 90:0 --variants "ppc=2,flip=0.99,d=2;ppc=2,d=2;ppc=1,d=2;ppc=1,d=3" \\
        --out solvers/plasticity/studies/results/settings3d_4cells.jsonl

A variant sets ``ppc`` (points per cell per direction), ``flip`` and ``d`` (centre depth over
L); what it leaves out takes rfp3d's default (d: 2). Runs already in ``--out`` are skipped.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from ._runs import TABLE_PLATE

LENGTH = TABLE_PLATE["length"]
KEYS = {"ppc": int, "flip": float, "d": float}


def parse_variant(text):
    """{"ppc": int, "flip": float, "d": float} (those given) of ``"ppc=1,flip=0.99,d=3"``."""
    out = {}
    for item in filter(None, (s.strip() for s in text.split(","))):
        key, _, value = item.partition("=")
        if key not in KEYS or not value:
            raise SystemExit(f"settings3d: bad variant item {item!r} (keys: {', '.join(KEYS)})")
        out[key] = KEYS[key](value)
    return out


def run_key(beta, gamma, variant):
    return json.dumps([beta, gamma, sorted(variant.items())])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cells", type=int, default=4)
    ap.add_argument("--cases", default="90:0", help="beta:gamma (deg), comma-separated")
    ap.add_argument("--variants", required=True, help="semicolon-separated, e.g. 'ppc=1,d=3;ppc=2'")
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args(argv)
    from solvers.plasticity.case3d import rfp3d

    cases = [tuple(float(x) for x in c.split(":")) for c in a.cases.split(",")]
    variants = [parse_variant(v) for v in a.variants.split(";")]
    done = set()
    if a.out.exists():
        done = {json.loads(line)["key"] for line in a.out.read_text().splitlines() if line}
    for beta, gamma in cases:
        for variant in variants:
            key = run_key(beta, gamma, variant)
            if key in done:
                continue
            settings = {k: v for k, v in variant.items() if k != "d"}
            r = rfp3d(np.radians(beta), np.radians(gamma), length=LENGTH, width=LENGTH,
                      depth=variant.get("d", 2.0) * LENGTH, cells_per_length=a.cells,
                      travel=0.4, threads=1, **settings)
            m = r.metadata
            row = {"key": key, "beta": beta, "gamma": gamma, **variant, "cells": a.cells,
                   "ppc_used": m["ppc"], "flip_used": m["flip"], "depth": m["depth"],
                   "alpha": [r.alpha_x, m["alpha_y"], r.alpha_z],
                   "stderr": [r.stderr_x, m["stderr_y"], r.stderr_z],
                   "n_points": m["n_points"], "steps": m["steps"], "wall_s": m["wall_time"]}
            print(json.dumps(row), flush=True)
            with a.out.open("a") as handle:
                handle.write(json.dumps(row) + "\n")


if __name__ == "__main__":
    main()
