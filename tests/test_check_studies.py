"""The checker's study tools: a coarse table from a job in progress, rescoring from a journal."""

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from rft.tables.schema import DONE, PENDING, TableError, angle_grid, read_table, write_table
from solvers.check.studies.coarse_table import coarse_table
from solvers.check.studies.rescore_rft import load_results

RESULTS = Path(__file__).resolve().parents[1] / "solvers/check/studies/results"


@pytest.fixture
def fine_table(tmp_path):
    beta, gamma = angle_grid(15.0, 15.0)
    b, g = np.meshgrid(beta, gamma, indexing="ij")
    # dissipative (the traction opposes the motion) and varying with both angles
    alpha = 1e4 * np.stack([np.cos(g) * (1.0 + 0.3 * np.sin(b)), np.sin(g)], axis=-1)
    path = tmp_path / "fine.h5"
    write_table(path, beta, gamma, alpha, medium={"mu_c": 0.38, "rho_c": 1638.0, "g": 9.81},
                settings={"cells_per_length": 12})
    return read_table(path)


def test_coarse_table_is_every_other_angle(fine_table):
    sub = coarse_table(fine_table)
    np.testing.assert_allclose(np.degrees(sub.beta), np.arange(-90, 91, 30))
    np.testing.assert_allclose(np.degrees(sub.gamma), np.arange(-90, 91, 30))
    np.testing.assert_array_equal(sub.alpha, fine_table.alpha[::2, ::2])
    assert (sub.status == DONE).all() and sub.validate(require_complete=True)


def test_coarse_table_refuses_a_sub_grid_not_done(fine_table):
    status = fine_table.status.copy()
    status[2, 4] = PENDING
    alpha = fine_table.alpha.copy()
    alpha[2, 4] = np.nan
    partial = dataclasses.replace(fine_table, status=status, alpha=alpha)
    with pytest.raises(TableError, match="1 cases not done"):
        coarse_table(partial)
    status[2, 4], status[1, 3] = DONE, PENDING  # an odd angle left out does not matter
    alpha[2, 4] = fine_table.alpha[2, 4]
    assert coarse_table(dataclasses.replace(fine_table, status=status, alpha=alpha)).complete


def test_a_journal_reads_like_the_results_it_would_make(tmp_path):
    """A journal of the committed production run's cases gives the same sections and cases."""
    data = json.loads((RESULTS / "seed_check_production/results.json").read_text())
    journal = tmp_path / "cases.jsonl"
    with open(journal, "w") as handle:
        for group in data["sections"].values():
            for rows in group.values():
                for r in rows:
                    handle.write(json.dumps({"settings": {}, "result": r}) + "\n")
    loaded = load_results(journal)["sections"]
    assert set(loaded) == set(data["sections"])
    for group, by_medium in data["sections"].items():
        for medium, rows in by_medium.items():
            got = sorted(loaded[group][medium], key=lambda r: r["name"])
            assert got == sorted(rows, key=lambda r: r["name"])


def test_bed_effect_is_added_case_by_case_and_refused_when_a_run_is_missing(tmp_path):
    """studies.bed_size --apply: the table plus alpha(2x room) - alpha(1x room) of each case
    (beta = -90 deg takes the +90 deg plate's runs: the same plate), then symmetrised."""
    from _table_helpers import MEDIUM, li_values
    from solvers.plasticity.studies.bed_size import apply_bed_effect

    beta, gamma = angle_grid(30.0, 30.0)
    values = li_values(beta, gamma)
    table = tmp_path / "t.h5"
    write_table(table, beta, gamma, values, medium=MEDIUM, settings={"source": "tests"})
    rows = []
    for b in np.degrees(beta)[1:]:
        for g in np.degrees(gamma):
            lift = 1000.0 * np.cos(np.radians(b))  # mirror-symmetric in alpha_z: kept exactly
            rows += [dict(beta=float(round(b)), gamma=float(round(g)), scale=1.0,
                          alpha=[0.0, 5.0], stderr=[1.0, 1.0]),
                     dict(beta=float(round(b)), gamma=float(round(g)), scale=2.0,
                          alpha=[0.0, 5.0 + lift], stderr=[1.0, 1.0])]
    out = tmp_path / "out.h5"
    apply_bed_effect(rows, table, out)
    got = read_table(out)
    expected = values.copy()
    expected[..., 1] += 1000.0 * np.cos(beta)[:, None]
    np.testing.assert_allclose(got.alpha, expected, atol=1e-9 * np.abs(values).max())
    with pytest.raises(SystemExit, match="no runs"):
        apply_bed_effect(rows[2:], table, tmp_path / "again.h5")
