"""Fill a table job's pending cases with the same cases already computed into another table.

A 15 deg table holds the 30 deg grid's nodes. When a 30 deg table of the same solver, medium and
settings exists (e.g. ``face_table``'s plate law), its cases need not be run again: this copies
them into the pending cases of the job's file, values, standard errors and wall times, and
records the source in the file's ``reused_cases`` attribute. The job then resumes with the rest.

Same computation is not taken on trust: the two tables must agree, to ``--rtol``, on every case
both have done (at least ``--min-common``: let the job compute a few of the shared nodes first).
That check, not the settings' spelling, is what allows the copy, because the two tools record
different subsets of the settings.

Run (from the repository root, with no job writing TARGET)::

    python -m solvers.plasticity.studies.reuse_cases SOURCE.h5 TARGET.h5
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from rft.tables.schema import DONE, PENDING, TableError, TableWriter, read_table


def shared_nodes(source, target):
    """Index pairs ((i_s, j_s), (i_t, j_t)) of the (beta, gamma) nodes both grids hold."""
    def match(a, b):
        return [(k, int(np.argmin(abs(b - x)))) for k, x in enumerate(a)
                if np.min(abs(b - x)) < 1e-9]
    betas, gammas = match(source.beta, target.beta), match(source.gamma, target.gamma)
    return [((i, j), (k, m)) for i, k in betas for j, m in gammas]


def reuse(source_path, target_path, *, rtol=1e-6, min_common=2):
    """Copy ``source``'s done cases into ``target``'s pending ones; returns how many were copied.

    Raises
    ------
    TableError
        Different media or 3D tables, fewer than ``min_common`` cases done in both, or a case
        done in both whose alpha differs by more than ``rtol`` of the table's largest |alpha|.
    """
    source, target = read_table(source_path), read_table(target_path)
    if source.psi is not None or target.psi is not None:
        raise TableError("reuse_cases takes 2D tables only")
    if source.medium != target.medium:
        raise TableError(f"media differ: {source.medium} against {target.medium}")
    pairs = shared_nodes(source, target)
    common = [(s, t) for s, t in pairs if source.status[s] == DONE and target.status[t] == DONE]
    if len(common) < min_common:
        raise TableError(f"only {len(common)} cases are done in both tables; let the job compute "
                         f"at least {min_common} of the shared nodes first")
    scale = np.nanmax(np.abs(target.alpha[target.status == DONE]))
    worst = max(np.max(np.abs(source.alpha[s] - target.alpha[t])) for s, t in common) / scale
    if worst > rtol:
        raise TableError(f"a case done in both differs by {worst:.2e} of max |alpha| (> {rtol}): "
                         "not the same computation")
    todo = [(s, t) for s, t in pairs if source.status[s] == DONE and target.status[t] == PENDING]
    with TableWriter(target_path) as writer:
        writer.touch(reused_cases=json.dumps({
            "source": str(source_path), "cases": len(todo), "checked_cases": len(common),
            "largest_difference_over_max_alpha": worst}))
        for s, t in todo:
            writer.done(*t, alpha=source.alpha[s], stderr=source.stderr[s],
                        wall_time=float(source.wall_time[s]))
    print(f"{target_path}: {len(todo)} cases copied from {source_path} "
          f"({len(common)} computed in both agree to {worst:.1e} of max |alpha|)")
    return len(todo)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source")
    parser.add_argument("target")
    parser.add_argument("--rtol", type=float, default=1e-6)
    parser.add_argument("--min-common", type=int, default=2)
    args = parser.parse_args(argv)
    reuse(args.source, args.target, rtol=args.rtol, min_common=args.min_common)


if __name__ == "__main__":
    main()
