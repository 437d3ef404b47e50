"""rft.tables.grid_limit: tables at several resolutions extrapolated to zero grid spacing.

The oracle is a law made to converge exactly like a first-order solver, alpha(h) = alpha_0 +
b h, with noise of known size on top: the fit must return alpha_0, errors that cover the truth
as often as they should, and a chi-square that flags a law converging at second order.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from _table_helpers import MEDIUM, ZETA, li_values
from rft.backends.table import FACE_LAW, LOWER_ALPHA, LOWER_STDERR, ONE_FACE
from rft.tables.cli import main
from rft.tables.grid_limit import grid_limit, grid_limit_file, grid_spacing
from rft.tables.schema import TableError, angle_grid, read_table, save_table, write_table

LENGTH = 0.04
SETTINGS = {"length": LENGTH, "depth": 0.08, "contact_model": "field"}
BETA, GAMMA = angle_grid(30.0, 30.0)
TRUTH = li_values(BETA, GAMMA)
H8 = LENGTH / 8
# a coarse first-order solver: 30 % above the limit at 8 cells (a relative error keeps the
# synthetic tables dissipative, as the schema demands)
SLOPE = 0.3 * TRUTH / H8


def _write(tmp_path, cells, values, stderr, **settings):
    path = tmp_path / f"t{cells}.h5"
    write_table(path, BETA, GAMMA, values, medium=MEDIUM, stderr=stderr, overwrite=True,
                settings=dict(SETTINGS, cells_per_length=cells, **settings))
    return path


def _first_order(tmp_path, cells=(8, 12, 16), noise=0.0, seed=0, power=1):
    rng = np.random.default_rng(seed)
    paths = []
    for c in cells:
        h = LENGTH / c
        sigma = np.full(TRUTH.shape, noise * ZETA) if noise else np.full(TRUTH.shape, 1e-6 * ZETA)
        values = TRUTH + SLOPE * H8 * (h / H8) ** power
        if noise:
            values = values + rng.normal(size=TRUTH.shape) * sigma
        paths.append(_write(tmp_path, c, values, sigma))
    return paths


def test_a_first_order_law_is_extrapolated_to_its_limit(tmp_path):
    limit = grid_limit(_first_order(tmp_path))
    np.testing.assert_allclose(limit.alpha, TRUTH, atol=1e-9 * ZETA)
    np.testing.assert_allclose(limit.extra["grid_limit_slope"], SLOPE, rtol=1e-9)
    assert np.nanmax(limit.extra["grid_limit_chi2"]) < 1e-6
    assert limit.settings["cells_per_length"] is None
    assert limit.settings["grid_limit_cells_per_length"] == [8, 12, 16]
    assert limit.medium == MEDIUM


def test_the_errors_cover_the_limit_as_often_as_standard_errors_should(tmp_path):
    limit = grid_limit(_first_order(tmp_path, noise=0.01))
    z = ((limit.alpha - TRUTH) / limit.stderr).ravel()
    assert 0.6 < np.mean(np.abs(z) < 1.0) < 0.76  # 68 % for Gaussian errors, 98 entries
    # three resolutions leave one degree of freedom: chi-square has mean 1
    assert 0.6 < np.mean(limit.extra["grid_limit_chi2"]) < 1.5
    # a straight-line intercept from h = 1/8..1/16 costs about 3-5x the single-table error
    assert 2.0 < np.median(limit.stderr) / (0.01 * ZETA) < 6.0


def test_chi_square_flags_a_law_that_does_not_converge_at_first_order(tmp_path):
    paths = _first_order(tmp_path, cells=(8, 12, 16, 24), noise=1e-4, power=2)
    chi2 = grid_limit(paths).extra["grid_limit_chi2"]
    assert np.median(chi2) > 30.0  # two degrees of freedom: 5.99 at the 95 % level


def test_a_one_face_table_is_extrapolated_face_by_face(tmp_path):
    paths = []
    for c in (8, 16):
        h = LENGTH / c
        path = _write(tmp_path, c, TRUTH + SLOPE * h, np.full(TRUTH.shape, 0.01 * ZETA))
        table = read_table(path)
        lower = {LOWER_ALPHA: 0.5 * TRUTH + 0.5 * SLOPE * h,
                 LOWER_STDERR: np.full(TRUTH.shape, 0.01 * ZETA)}
        save_table(replace(table, attrs=dict(table.attrs, **{FACE_LAW: ONE_FACE}), extra=lower),
                   path, overwrite=True)
        paths.append(path)
    out = tmp_path / "limit.h5"
    limit = grid_limit_file(paths, out)
    assert limit.attrs[FACE_LAW] == ONE_FACE
    np.testing.assert_allclose(limit.alpha, TRUTH, atol=1e-6 * ZETA)
    np.testing.assert_allclose(limit.extra[LOWER_ALPHA], 0.5 * TRUTH, atol=1e-6 * ZETA)
    assert np.all(np.isnan(limit.extra["grid_limit_chi2"]))  # two points: no chi-square
    import rft

    backend = rft.get_backend("table", path=out)
    assert backend.one_face


def test_tables_that_differ_in_more_than_resolution_are_refused(tmp_path):
    a = _write(tmp_path, 8, TRUTH, None)
    b = _write(tmp_path, 12, TRUTH, None, contact_model="node")
    with pytest.raises(TableError, match="contact_model"):
        grid_limit([a, b])
    with pytest.raises(TableError, match="two or more"):
        grid_limit([a])
    with pytest.raises(TableError, match="distinct grid spacings"):
        grid_limit([a, a])
    c = tmp_path / "no_cells.h5"
    write_table(c, BETA, GAMMA, TRUTH, medium=MEDIUM, settings={"length": LENGTH})
    with pytest.raises(TableError, match="grid spacing is unknown"):
        grid_spacing(read_table(c))


def test_the_cli_writes_the_limit_table(tmp_path, capsys):
    paths = _first_order(tmp_path)
    out = tmp_path / "limit.h5"
    assert main(["grid-limit", *map(str, paths), "-o", str(out)]) == 0
    np.testing.assert_allclose(read_table(out).alpha, TRUTH, atol=1e-9 * ZETA)
    assert "chi-square" in capsys.readouterr().out


def test_symmetrised_sources_give_a_symmetric_fit_without_one_source_statistics(tmp_path):
    """The fit of symmetrised tables is symmetric (mirror pairs at gamma = +-90 deg exact,
    alpha_x(0, +-90) = 0) and says so; a source's own symmetry statistics and copied-case
    record do not describe the fit and are not carried over. A mix of symmetrised and measured
    sources is refused: the fit's symmetry would be undefined."""
    from rft.tables.symmetry import symmetrize

    measured = [read_table(p) for p in _first_order(tmp_path, noise=0.02, seed=3)]
    sources = [symmetrize(replace(t, attrs=dict(t.attrs, reused_cases="{}"))) for t in measured]
    assert all("symmetry_max_asymmetry" in s.attrs for s in sources)
    fit = grid_limit(sources)
    assert "symmetrized" in fit.attrs and "before the fit" in fit.attrs["symmetrized"]
    assert not any(k.startswith("symmetry_") or k == "reused_cases" for k in fit.attrs)
    zero = int(np.argmin(abs(fit.beta)))
    for j in (0, fit.gamma.size - 1):
        np.testing.assert_array_equal(fit.alpha[::-1, j, 1], fit.alpha[:, j, 1])
        np.testing.assert_array_equal(fit.alpha[::-1, j, 0], -fit.alpha[:, j, 0])
        assert fit.alpha[zero, j, 0] == 0.0
    with pytest.raises(TableError, match="mix symmetrised and measured"):
        grid_limit([sources[0], measured[1], sources[2]])
