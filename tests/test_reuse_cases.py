"""solvers.plasticity.studies.reuse_cases: a coarse table's cases fill a finer job's pending ones
only where both tables computed the same thing."""

from __future__ import annotations

import numpy as np
import pytest

from _table_helpers import MEDIUM, li_values
from rft.tables.schema import DONE, PENDING, TableError, TableWriter, angle_grid, create_table, \
    read_table, write_table
from solvers.plasticity.studies.reuse_cases import reuse

SETTINGS = {"cells_per_length": 16, "length": 0.0381}


def _coarse(tmp_path, scale=1.0):
    beta, gamma = angle_grid(30.0, 30.0)
    path = tmp_path / "coarse.h5"
    write_table(path, beta, gamma, scale * li_values(beta, gamma), medium=MEDIUM,
                settings=SETTINGS, stderr=0.01 * np.abs(li_values(beta, gamma)) + 1.0,
                wall_time=np.full((beta.size, gamma.size), 70.0), overwrite=True)
    return path


def _fine_job(tmp_path, computed=((0, 0), (2, 4))):
    """A 15 deg job file with the cases ``computed`` (indices on its grid) done."""
    beta, gamma = angle_grid(15.0, 15.0)
    path = tmp_path / "fine.h5"
    create_table(path, beta, gamma, medium=MEDIUM, settings=SETTINGS, overwrite=True)
    values = li_values(beta, gamma)
    with TableWriter(path) as w:
        for i, j in computed:
            w.done(i, j, alpha=values[i, j], stderr=(1.0, 1.0), wall_time=5.0)
    return path, values


def test_shared_nodes_are_copied_and_the_rest_stay_pending(tmp_path):
    fine, values = _fine_job(tmp_path)
    assert reuse(_coarse(tmp_path), fine) == 7 * 7 - 2
    table = read_table(fine)
    on_coarse = np.zeros(table.status.shape, bool)
    on_coarse[::2, ::2] = True
    assert np.all(table.status[on_coarse] == DONE) and np.all(table.status[~on_coarse] == PENDING)
    np.testing.assert_allclose(table.alpha[on_coarse], values[on_coarse], rtol=1e-12, atol=1e-9)
    assert table.wall_time[0, 0] == 5.0 and table.wall_time[2, 2] == 70.0  # computed cases kept
    assert '"cases": 47' in table.attrs["reused_cases"]


def test_a_different_computation_is_refused(tmp_path):
    fine, _ = _fine_job(tmp_path)
    with pytest.raises(TableError, match="not the same computation"):
        reuse(_coarse(tmp_path, scale=1.001), fine)
    assert np.sum(read_table(fine).status == DONE) == 2  # nothing written


def test_too_few_cases_in_common_is_refused(tmp_path):
    fine, _ = _fine_job(tmp_path, computed=((0, 0),))
    with pytest.raises(TableError, match="only 1 cases are done in both"):
        reuse(_coarse(tmp_path), fine)
