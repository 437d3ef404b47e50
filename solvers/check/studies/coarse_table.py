"""A complete coarser table from a table job in progress: every other angle, symmetrised.

The table job computes its cases coarse first (``solvers.sweep.job``), so a part-done 15 deg
table holds the whole 30 deg sub-grid long before it is complete. This writes that sub-grid as
a table of its own, symmetrised (:func:`rft.tables.symmetry.symmetrize`), for a preliminary RFT
check before the full table exists. It refuses a sub-grid with a case not done.

Run:  python -m solvers.check.studies.coarse_table IN OUT [--every 2]
"""

import argparse
import dataclasses

import numpy as np

from rft.tables.schema import DONE, TableError, read_table, save_table
from rft.tables.symmetry import symmetrize


def coarse_table(table, every=2):
    """The table on every ``every``-th beta and gamma (both ends kept: the axes must span
    [-90, 90] deg in whole steps)."""
    keep_b = np.arange(0, table.beta.size, every)
    keep_g = np.arange(0, table.gamma.size, every)
    if keep_b[-1] != table.beta.size - 1 or keep_g[-1] != table.gamma.size - 1:
        raise TableError(f"every {every}th angle of a {table.beta.size} x {table.gamma.size} "
                         f"grid does not end on +90 deg")
    pick = np.ix_(keep_b, keep_g)
    missing = np.argwhere(table.status[pick] != DONE)
    if missing.size:
        raise TableError(f"the {keep_b.size} x {keep_g.size} sub-grid has {len(missing)} cases "
                         f"not done yet")
    sub = {name: getattr(table, name)[pick] for name in
           ("alpha", "stderr", "status", "error", "wall_time", "attempts")}
    attrs = dict(table.attrs, coarsened_from=str(table.path), coarsened_every=every)
    return dataclasses.replace(table, beta=table.beta[keep_b], gamma=table.gamma[keep_g],
                               attrs=attrs, extra={}, path=None, **sub)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("table")
    ap.add_argument("out")
    ap.add_argument("--every", type=int, default=2)
    a = ap.parse_args(argv)
    table = symmetrize(coarse_table(read_table(a.table), a.every))
    save_table(table, a.out, overwrite=True)
    print(f"wrote {a.out}: {table.beta.size} x {table.gamma.size}, largest asymmetry "
          f"{table.attrs.get('symmetry_max_asymmetry')} standard errors")


if __name__ == "__main__":
    main()
