"""rft.tables.compare: a table against the Li generic fit (zeta, RMS, zero contours)."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from _table_helpers import MEDIUM, ZETA, li_table, li_values
from rft.tables.cli import main
from rft.tables.compare import compare_with_li, zero_crossings
from rft.tables.schema import TableError, angle_grid, read_table, write_table


def test_zero_crossings_of_a_line_and_a_cosine():
    axis = np.linspace(-1.0, 1.0, 11)
    assert zero_crossings(axis - 0.33, axis) == pytest.approx([0.33])  # linear: exact
    x = np.linspace(0, 2 * np.pi, 200)
    assert zero_crossings(np.cos(x), x) == pytest.approx([np.pi / 2, 3 * np.pi / 2], abs=1e-3)
    assert zero_crossings(np.ones(5), np.arange(5.0)) == []


def test_zero_crossings_skip_missing_samples_and_count_exact_zeros_once():
    axis = np.arange(6.0)
    values = np.array([-2.0, np.nan, np.nan, 1.0, 3.0, 5.0])
    assert zero_crossings(values, axis) == pytest.approx([2.0])  # between samples 0 and 3
    assert zero_crossings(np.array([-1.0, 0.0, 1.0]), np.arange(3.0)) == [1.0]
    assert zero_crossings(np.array([1.0, 0.0, 1.0]), np.arange(3.0)) == []  # touches, no cross


def test_li_table_matches_li_exactly(tmp_path):
    path = tmp_path / "li.h5"
    li_table(path, step=15.0)
    c = compare_with_li(path)
    assert c.zeta == pytest.approx(ZETA, rel=1e-12)
    assert c.zeta_source.startswith("table value")
    assert max(c.rms.values()) < 1e-12 and max(c.max_abs.values()) < 1e-12
    assert c.sign_differs == {"x": [], "z": []}
    for name in ("x", "z"):
        for _, mine, li in c.crossings[name]:
            assert mine == pytest.approx(li, abs=1e-9)
    assert c.n_points == 13 * 13


def test_a_flipped_case_is_found_and_counted_in_the_rms(tmp_path):
    beta, gamma = angle_grid(15.0, 15.0)
    values = li_values(beta, gamma)
    i, j = 8, 9  # (30, 45) deg: alpha_x flipped there still dissipates (a table must)
    assert abs(values[i, j, 0]) > 0.1 * ZETA
    values[i, j, 0] *= -1.0
    path = tmp_path / "flip.h5"
    write_table(path, beta, gamma, values, medium=MEDIUM, settings={}, case_function="test")
    c = compare_with_li(read_table(path))
    assert c.sign_differs["x"] == [(30.0, 45.0)] and c.sign_differs["z"] == []
    delta = 2 * abs(values[i, j, 0]) / ZETA  # the only nonzero difference
    assert c.rms["x"] == pytest.approx(delta / math.sqrt(beta.size * gamma.size), rel=1e-9)
    assert c.max_abs["x"] == pytest.approx(delta, rel=1e-9)
    mine, li = [(mine, li) for b, mine, li in c.crossings["x"] if b == 30.0][0]
    assert len(mine) == len(li) + 2  # Li's crossings, plus two around the flipped case


def test_cli_compare_prints_and_writes_json(tmp_path, capsys):
    path = tmp_path / "li.h5"
    li_table(path, step=15.0)
    assert main(["compare", str(path)]) == 0
    text = capsys.readouterr().out
    assert "zeta = alpha_z(0, 90 deg) = 2e+05 N/m^3" in text and "rms 0.000" in text
    assert main(["compare", str(path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["zeta"] == pytest.approx(ZETA) and data["n_points"] == 169


def test_a_table_without_a_positive_zeta_is_refused(tmp_path):
    beta, gamma = angle_grid(15.0, 15.0)
    values = -li_values(beta, gamma)  # alpha_z(0, 90 deg) < 0
    path = tmp_path / "neg.h5"
    write_table(path, beta, gamma, values, medium=MEDIUM, settings={}, case_function="test")
    with pytest.raises(TableError, match="not dissipative"):  # refused on reading already
        compare_with_li(path)
    with pytest.raises(ValueError, match="needs a positive number"):
        compare_with_li(read_table(path, validate=False))


# Li's generic fit at the landmarks, as published (docs: Li, Zhang & Goldman 2013, checked values
# of the generic fit; alpha_z(90, 90) by hand from the coefficients: A00 - A10 - B11 + B01 - Bm11
# = 0.206 - 0.169 - 0.212 + 0.358 - 0.055 = 0.128), to their three decimals.
LI_LANDMARKS = {"alpha_z(0, -90)": -0.25, "alpha_x(90, 0)": 0.370, "alpha_z(90, 0)": 0.037,
                "alpha_x(0, 0)": 0.136, "alpha_z(0, 0)": 0.375, "alpha_z(90, 90)": 0.128,
                "alpha_x(0, 90)": 0.0}


def test_landmarks_of_the_li_table_are_li_s_published_values(tmp_path):
    path = tmp_path / "li.h5"
    li_table(path, step=15.0)
    c = compare_with_li(path)
    assert set(c.landmarks) == set(LI_LANDMARKS)
    for name, published in LI_LANDMARKS.items():
        got = c.landmarks[name]
        assert got["li"] == pytest.approx(published, abs=6e-4)
        assert got["table"] == pytest.approx(got["li"], rel=1e-12, abs=1e-15)
        assert math.isnan(got["stderr"])  # li_table stores no errors


def test_landmarks_read_the_table_s_own_cases_with_their_errors(tmp_path):
    beta, gamma = angle_grid(15.0, 15.0)
    values = li_values(beta, gamma)
    stderr = np.full(values.shape, 0.001 * ZETA)
    i0, j0, i90 = 6, 6, 12  # beta 0, gamma 0, beta 90
    values[i0, j0] = (0.2 * ZETA, 0.05 * ZETA)  # a dragged plate with little lift
    stderr[i0, j0] = (0.01 * ZETA, 0.02 * ZETA)
    values[i90, 12, 1] = 0.5 * ZETA  # edge-on plate pushed down: too much force
    path = tmp_path / "t.h5"
    write_table(path, beta, gamma, values, medium=MEDIUM, settings={}, stderr=stderr)
    c = compare_with_li(path)
    assert c.landmarks["alpha_x(0, 0)"]["table"] == pytest.approx(0.2)
    assert c.landmarks["alpha_z(0, 0)"]["table"] == pytest.approx(0.05)
    assert c.landmarks["alpha_z(0, 0)"]["stderr"] == pytest.approx(0.02)
    assert c.landmarks["alpha_z(90, 90)"]["table"] == pytest.approx(0.5)
    assert c.landmarks["alpha_z(90, 90)"]["li"] == pytest.approx(0.128, abs=6e-4)


def test_landmarks_between_grid_points_are_interpolated(tmp_path):
    beta, gamma = angle_grid(20.0, 20.0)  # beta = 0 and gamma = 0 are not grid angles
    path = tmp_path / "li20.h5"
    write_table(path, beta, gamma, li_values(beta, gamma), medium=MEDIUM, settings={})
    c = compare_with_li(path)
    for name, got in c.landmarks.items():
        assert math.isnan(got["stderr"])
        # bilinear between 20 deg samples of a smooth law: within a few hundredths of zeta
        assert got["table"] == pytest.approx(got["li"], abs=0.05), name


def test_contour_offset_of_a_table_shifted_in_gamma(tmp_path):
    """alpha_z(b, g) = Li_z(b, g - 15 deg) on a 15 deg grid: the sampled line is Li's shifted by
    one step, so each row's crossing (linear between samples) moves up by exactly 15 deg."""
    from rft.backends.li2013 import rfp as li_rfp

    beta, gamma = angle_grid(15.0, 15.0)
    values = li_values(beta, gamma)
    b, g = np.meshgrid(beta, gamma, indexing="ij")
    values[..., 1] = ZETA * li_rfp(b, g - math.radians(15.0))[1]
    values[6, 12, 1] = ZETA  # keep zeta = alpha_z(0, 90) the same
    path = tmp_path / "shift.h5"
    write_table(path, beta, gamma, values, medium=MEDIUM, settings={})
    c = compare_with_li(read_table(path))
    gamma_deg = np.degrees(gamma)
    li_z = li_values(beta, gamma)[..., 1]
    # rows whose Li crossing, moved up one step, is still inside the grid
    expected = [float(np.round(np.degrees(beta[i]))) for i in range(beta.size)
                if [x for x in zero_crossings(li_z[i], gamma_deg) if x + 15.0 < 90.0]]
    assert len(expected) >= 10
    offsets = dict(c.offsets["z"])
    assert sorted(offsets) == sorted(expected)
    for bd in expected:
        assert offsets[bd] == pytest.approx(15.0, abs=1e-9), bd
    low, mean, high = c.offset_range("z")
    assert low == pytest.approx(15.0, abs=1e-9) and high == pytest.approx(15.0, abs=1e-9)
    assert max(abs(o) for _, o in c.offsets["x"]) < 1e-9  # alpha_x is Li's


def test_cli_compare_prints_the_contour_offset_and_the_ratios(tmp_path, capsys):
    path = tmp_path / "li.h5"
    li_table(path, step=15.0)
    assert main(["compare", str(path)]) == 0
    text = capsys.readouterr().out
    assert "alpha_z zero contour, table - Li: +0.0 to +0.0 deg" in text
    assert re.search(r"alpha_z\(0, 0\) +0\.375 +\|  0\.375", text)
    assert re.search(r"alpha_z\(90, 90\) +0\.128 +\|  0\.128", text)
    assert main(["compare", str(path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["landmarks"]["alpha_z(0, 0)"]["li"] == pytest.approx(0.375, abs=6e-4)
    assert data["contour_offset_range_deg"]["z"] == pytest.approx([0.0, 0.0, 0.0], abs=1e-9)
