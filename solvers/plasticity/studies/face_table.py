"""alpha of each face of the table's plate over a (beta, gamma) grid: the one-face law.

A table plate has grains on both faces, a body's surface element on one. This study runs the
table's case (``rfp`` with the production preset unless told otherwise) over an angle grid and
keeps, besides the plate's alpha, each face's share (``RFPResult.metadata["faces"]``,
:mod:`solvers.plasticity.faces`). One JSON line per case goes to the journal as it finishes, so
the job resumes where it stopped; ``--table FILE`` then writes the one-face table
(:mod:`rft.backends.table`: the plate's upper face in ``alpha``, its lower face in
``lower_alpha``, the plate's own alpha in ``plate_alpha``), which ``rft.get_backend("table",
path=FILE)`` reads as a one-face law.

Run (from the repository root)::

    NUMBA_NUM_THREADS=1 python -m solvers.plasticity.studies.face_table \\
        --step 30 --workers 2 --journal solvers/plasticity/studies/results/face_table_30deg.jsonl
    python -m solvers.plasticity.studies.face_table --step 30 \\
        --journal solvers/plasticity/studies/results/face_table_30deg.jsonl \\
        --table solvers/plasticity/studies/results/face_table_30deg.h5

Cases that are images of each other under the half-turn (beta = +-90 deg) are run once.
``--depth D`` runs the plates at centre depth D (m) instead of the shipped tables' 2 L; a journal
holds one depth.
"""

from __future__ import annotations

import argparse
import json
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

LENGTH, DEPTH = 0.0381, 0.0762  # the shipped table's plate (tables/README.md)


def _grid(step, gammas=None):
    angles = np.arange(-90.0, 90.0 + 1e-9, step)
    gammas = angles if gammas is None else gammas
    # beta = -90 and +90 deg are the same plate: run +90 only and copy it when writing tables
    return [(b, float(g)) for b in angles if b > -90.0 + 1e-9 for g in gammas]


def _run(beta, gamma, cells, preset, depth=DEPTH):
    from solvers.plasticity import rfp

    r = rfp(np.radians(beta), np.radians(gamma), length=LENGTH, depth=depth,
            cells_per_length=cells, preset=preset, threads=1)
    extra = {} if depth == DEPTH else {"depth": depth}  # journals before --depth have none
    return dict(beta=beta, gamma=gamma, cells=r.metadata["cells_per_length"], preset=preset,
                **extra, flip=r.metadata["flip"],
                alpha=[r.alpha_x, r.alpha_z], stderr=[r.stderr_x, r.stderr_z],
                faces=r.metadata["faces"], wall_time=r.metadata["wall_time"])


def _done(journal):
    if not journal.exists():
        return {}
    rows = [json.loads(line) for line in journal.read_text().splitlines() if line.strip()]
    return {(r["beta"], r["gamma"]): r for r in rows}


def run(step, journal, workers, cells, preset, gammas=None, depth=DEPTH):
    journal.parent.mkdir(parents=True, exist_ok=True)
    done = _done(journal)
    depths = {r.get("depth", DEPTH) for r in done.values()}
    if depths - {depth}:
        raise SystemExit(f"{journal} holds runs at depth {sorted(depths)} m, not {depth} m")
    from solvers.plasticity.simulation import FLIP, LEGACY_FLIP

    flips = {r.get("flip", LEGACY_FLIP) for r in done.values()}
    if flips - {FLIP}:
        raise SystemExit(f"{journal} holds runs made with the FLIP fraction {sorted(flips)}, "
                         f"not the solver's {FLIP}")
    todo = [c for c in _grid(step, gammas) if c not in done]
    print(f"{len(todo)} cases to run", flush=True)
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(_run, b, g, cells, preset, depth) for b, g in todo]
        for f in as_completed(futures):
            row = f.result()
            with journal.open("a") as out:
                out.write(json.dumps(row) + "\n")
            lead, trail = row["faces"]["leading"], row["faces"]["trailing"]
            print(f"({row['beta']:g}, {row['gamma']:g}) alpha {row['alpha'][0]:.0f} "
                  f"{row['alpha'][1]:.0f} leading {lead[0]:.0f} {lead[1]:.0f} trailing "
                  f"{trail[0]:.0f} {trail[1]:.0f} ({row['wall_time']:.0f} s)", flush=True)


def _upper_is_leading(beta, gamma, simulated_beta):
    """Whether the upper face at (beta, gamma) deg (normal (-sin beta, cos beta)) is the face
    that led in the run of the same plate at ``simulated_beta`` (``plate_geometry`` names the
    leading face; at beta = +-90 deg it names one of the faces of the same plate)."""
    from solvers.plasticity.case import plate_geometry

    _, lead, _, _ = plate_geometry(np.radians(simulated_beta), np.radians(gamma))
    b = np.radians(beta)
    return float(lead @ np.array([-np.sin(b), np.cos(b)])) > 0.0


def write_table(step, journal, path, gammas=None, law="faces"):
    """The one-face table of the journal's cases (grid of ``step`` deg, complete): ``alpha`` the
    plate's upper face, ``lower_alpha`` its lower face (rft.backends.table), and the plate's
    own alpha kept as ``plate_alpha``."""
    from dataclasses import replace

    from rft.backends.table import FACE_LAW, LOWER_ALPHA, LOWER_STDERR, ONE_FACE
    from rft.tables.schema import PENDING, angle_grid, read_table, save_table, write_table as write

    rows = _done(journal)
    beta, gamma = angle_grid(step, step)
    if gammas is not None:  # a few columns only (the schema's gamma axis spans [-90, 90] deg)
        gamma = np.radians(sorted({-90.0, 90.0, *gammas}))
    shape = (beta.size, gamma.size, 2)
    upper, lower, upper_err, lower_err, plate, plate_err = (np.zeros(shape) for _ in range(6))
    wall = np.zeros(shape[:2])
    missing = []
    for i, b in enumerate(np.degrees(beta).round(9)):
        for j, g in enumerate(np.degrees(gamma).round(9)):
            simulated = 90.0 if b <= -90.0 else float(b)  # -90 deg: the same plate as +90
            row = rows.get((simulated, float(g)))
            if row is None:  # left pending (NaN) in the table
                missing.append((i, j))
                continue
            lead, trail = (np.array(row["faces"][k]) for k in ("leading", "trailing"))
            up, down = (lead, trail) if _upper_is_leading(b, g, simulated) else (trail, lead)
            upper[i, j], upper_err[i, j] = up[:2], up[2:]
            lower[i, j], lower_err[i, j] = down[:2], down[2:]
            plate[i, j], plate_err[i, j] = row["alpha"], row["stderr"]
            wall[i, j] = row["wall_time"]
    todo = np.isin(np.arange(beta.size * gamma.size).reshape(beta.size, gamma.size),
                   [i * gamma.size + j for i, j in missing])
    if todo.all():
        raise SystemExit(f"no case of the {step} deg grid is in {journal}")
    any_row = next(iter(rows.values()))
    settings = dict(preset=any_row["preset"], cells_per_length=any_row["cells"], length=LENGTH,
                    depth=any_row.get("depth", DEPTH), thickness=0.0, contact_model="field")
    write(path, beta, gamma, upper, medium=dict(mu_c=0.38, rho_c=1638.0, g=9.81),
          settings=settings, stderr=upper_err, wall_time=wall,
          case_function="solvers.plasticity.studies.face_table", overwrite=True)
    table = read_table(path)
    status = np.where(todo, PENDING, table.status).astype(table.status.dtype)
    for values in (upper, upper_err, lower, lower_err, plate, plate_err):
        values[todo] = np.nan
    if law == "plate":  # the same runs as a plate law (both faces summed by the solver)
        derived = replace(table, alpha=plate, stderr=plate_err, status=status)
    else:
        derived = replace(table, alpha=upper, stderr=upper_err, status=status,
                          extra={LOWER_ALPHA: lower, LOWER_STDERR: lower_err,
                                 "plate_alpha": plate, "plate_stderr": plate_err},
                          attrs=dict(table.attrs, **{FACE_LAW: ONE_FACE}))
    save_table(derived, path, overwrite=True)
    print(f"wrote {path}: {'one-face' if law != 'plate' else 'plate'} table, "
          f"{beta.size} x {gamma.size} cases, {int(todo.sum())} pending")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--step", type=float, default=30.0, help="angle step (deg)")
    ap.add_argument("--journal", type=Path, required=True, help="JSON-lines journal")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--cells", type=int, default=None, help="cells per plate length")
    ap.add_argument("--preset", default="production")
    ap.add_argument("--depth", type=float, default=DEPTH,
                    help="plate centre depth (m); the shipped tables' is 2 plate lengths")
    ap.add_argument("--gammas", default=None,
                    help="run only these gamma columns (deg, comma-separated)")
    ap.add_argument("--table", default=None, help="write the one-face table TABLE.h5 and stop")
    ap.add_argument("--law", choices=("faces", "plate"), default="faces",
                    help="with --table: the one-face law, or the plate law of the same runs")
    a = ap.parse_args(argv)
    if a.table:
        gammas = None if a.gammas is None else [float(g) for g in a.gammas.split(",")]
        write_table(a.step, a.journal, a.table, gammas, a.law)
    else:
        gammas = None if a.gammas is None else [float(g) for g in a.gammas.split(",")]
        run(a.step, a.journal, a.workers, a.cells, a.preset, gammas, a.depth)


if __name__ == "__main__":
    main()
