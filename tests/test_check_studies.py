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


def _case_at(dx, force, error=(1.0, 1.0)):
    """A one-part checker case dict run at spacing ``dx`` with ``force`` (N/m)."""
    return {"name": "circle 0 deg", "medium": "granular", "parameters": {}, "part_names": ["body"],
            "part_forces_in_whole": [list(force)], "stderr_whole": [list(error)],
            "part_forces_alone": [list(force)], "stderr_alone": [list(error)],
            "force": list(force), "perimeter": {"bins": []},
            "simulation_meta": {"dx": dx}}


@pytest.mark.parametrize("order", [1.0, 2.0])
def test_direct_forces_on_an_exact_power_law_extrapolate_to_its_intercept(order):
    from solvers.check.studies.grid_limit_forces import extrapolate_case

    f0, b = np.array([-600.0, 120.0]), np.array([3e4, -1e4])
    dx = [0.0047625, 0.003175, 0.00238125]
    out = extrapolate_case([_case_at(h, f0 + b * h ** order) for h in dx], order)
    np.testing.assert_allclose(out["force"], f0, rtol=1e-9)
    np.testing.assert_allclose(out["part_forces_alone"][0], f0, rtol=1e-9)
    assert out["simulation_meta"]["dx"] == min(dx)  # the finest run's pose and settings
    assert "perimeter" not in out  # the finest run's tractions are not the limit's
    assert max(out["simulation_meta"]["grid_limit"]["chi2"]) < 1e-12
    # an intercept is less certain than the points it comes from
    assert min(out["stderr_whole"][0]) > 1.0


def test_direct_forces_off_the_model_show_in_chi_square_and_repeats_are_refused():
    from solvers.check.studies.grid_limit_forces import extrapolate_case

    dx = [0.0047625, 0.003175, 0.00238125]
    curved = [_case_at(h, (-600.0 + 5e6 * h ** 2, 100.0)) for h in dx]  # second order
    chi2 = extrapolate_case(curved, 1.0)["simulation_meta"]["grid_limit"]["chi2"]
    assert chi2[0] > 10 and chi2[1] < 1e-12
    with pytest.raises(ValueError, match="distinct spacings"):
        extrapolate_case([_case_at(0.003, (1.0, 1.0)), _case_at(0.003, (1.0, 1.0))])


PERIMETER_RUN = (Path(__file__).resolve().parents[1] / "solvers/check/studies/results"
                 / "field_circle_16cells_flip_session10_rft_16cells_faces_cubic/results.json")


def _circle_case(direction):
    from solvers.check.studies.perimeter_agreement import perimeter_cases

    return dict(perimeter_cases(PERIMETER_RUN))[f"circle {direction} deg"]


def _with_rft_tractions(result, traction):
    rft = dataclasses.replace(result.rft, elements=dict(result.rft.elements, traction=traction))
    return dataclasses.replace(result, rft=rft)


def test_rft_binned_onto_the_simulation_bins_is_a_length_weighted_mean():
    from solvers.check.studies.perimeter_agreement import rft_on_bins

    traction = np.array([[1.0, 0.0], [3.0, 2.0], [5.0, 4.0], [-1.0, 1.0]])
    binned = rft_on_bins([0.5, 1.5], [1.0, 1.0], np.array([0.2, 0.7, 1.1, 1.9]),
                         np.array([1.0, 3.0, 1.0, 1.0]), traction)
    np.testing.assert_allclose(binned, [[2.5, 1.5], [2.0, 2.5]])
    with pytest.raises(ValueError, match="holds no RFT element"):
        rft_on_bins([0.5, 1.5, 2.5], [1.0] * 3, np.array([0.2, 0.3, 2.2]), np.ones(3),
                    traction[:3])
    with pytest.raises(ValueError, match="outside"):
        rft_on_bins([0.5, 1.5], [1.0, 1.0], np.array([0.2, 2.1]), np.ones(2), traction[:2])


@pytest.mark.parametrize("direction", [-90, 45])
def test_rft_equal_to_the_simulation_misses_nothing_and_a_tangential_offset_only_tangentially(
        direction):
    from solvers.check.report import outline_frame
    from solvers.check.studies.perimeter_agreement import bin_of, perimeter_agreement

    result = _circle_case(direction)
    per, e = result.whole.perimeter, result.rft.elements
    which = bin_of(per["s"], per["bin_length"], e["s"])
    _, tangent = outline_frame(e["s"], e["normal"], per["s"])
    simulated = np.asarray(per["traction"])[which]
    same = perimeter_agreement(_with_rft_tractions(result, simulated))
    for component in ("normal", "tangential"):
        assert same[component]["resultant"] < 1e-12 and same[component]["profile"] < 1e-12
    # the simulated resultant splits into its normal and tangential parts
    np.testing.assert_allclose(np.add(same["normal"]["force"], same["tangential"]["force"]),
                               per["force"], rtol=1e-9)
    offset = 500.0  # Pa along the outline's tangent
    shifted = perimeter_agreement(_with_rft_tractions(result, simulated + offset * tangent[which]))
    assert shifted["normal"]["profile"] < 1e-12
    length = np.asarray(per["bin_length"])
    expected = offset * length.sum() / np.sum(np.linalg.norm(per["traction"], axis=1) * length)
    assert shifted["tangential"]["profile"] == pytest.approx(expected, rel=1e-9)
