"""The shipped grid-limit tables (tables/glass_beads_lp_grid_limit.h5, the plate law, and
tables/glass_beads_lp_grid_limit_faces.h5, the one-face law of the same runs) against their
sources.

They are derived, not simulated: three committed tables of the same plates at 8, 12 and 16 cells
per plate length, extrapolated to zero grid spacing (``rft tables grid-limit``) and symmetrised.
The tests rebuild them from those files with the README's recipe, and check what the derivation
promises: a first-order fit that the data do not reject, errors no smaller than the finest
table's, and the symmetries.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

import rft
from rft.backends.table import LOWER_ALPHA, LOWER_STDERR
from rft.tables.grid_limit import grid_limit
from rft.tables.schema import DONE, read_table
from rft.tables.symmetry import symmetrize

ROOT = Path(__file__).resolve().parents[1]
NAMES = ("glass_beads_lp_grid_limit", "glass_beads_lp_grid_limit_faces")


@pytest.fixture(scope="module", params=NAMES)
def name(request):
    return request.param


@pytest.fixture(scope="module")
def table(name):
    return read_table(ROOT / "tables" / f"{name}.h5")


def _laws(t):
    """The table's laws with their errors: the plate's, or a one-face table's two faces."""
    laws = [(t.alpha, t.stderr)]
    if LOWER_ALPHA in t.extra:
        laws.append((t.extra[LOWER_ALPHA], t.extra[LOWER_STDERR]))
    return laws


@pytest.fixture(scope="module")
def sources(table):
    paths = json.loads(table.attrs["grid_limit_sources"])
    return [read_table(ROOT / p) for p in paths]


def _at(t, beta, gamma):
    """The plate's alpha at (beta, gamma) deg (a one-face table: its two faces summed)."""
    i = int(np.argmin(abs(np.degrees(t.beta) - beta)))
    j = int(np.argmin(abs(np.degrees(t.gamma) - gamma)))
    return sum(law[i, j] for law, _ in _laws(t))


def test_found_by_name_complete_and_its_sources_are_in_the_project(name, table, sources):
    backend = rft.get_backend("table", name=name)
    assert Path(backend.table.path).resolve() == (ROOT / "tables" / f"{name}.h5").resolve()
    assert backend.one_face == name.endswith("_faces")
    assert np.all(table.status == DONE)
    assert table.settings["grid_limit_cells_per_length"] == [8, 12, 16]
    assert [s.settings["cells_per_length"] for s in sources] == [8, 12, 16]


def test_the_readme_recipe_rebuilds_the_shipped_numbers(name, table, sources):
    section = (ROOT / "tables" / "README.md").read_text()
    section = re.search(rf"^## {name}\.h5.*?(?=^## |\Z)", section, flags=re.S | re.M).group(0)
    assert "rft tables grid-limit" in section and "rft tables symmetrize" in section
    for path in json.loads(table.attrs["grid_limit_sources"]):
        assert path in section
    # sources symmetrised first give a symmetric fit (its raw_* are the fit of their raw_*);
    # measured sources are fitted, then symmetrised
    symmetrised = ["symmetrized" in t.attrs for t in sources]
    assert len(set(symmetrised)) == 1, "mixed symmetrised and measured sources"
    rebuilt = grid_limit(sources) if symmetrised[0] else symmetrize(grid_limit(sources))
    scale = np.abs(table.alpha).max()
    for (value, error), (shipped, shipped_error) in zip(_laws(rebuilt), _laws(table),
                                                         strict=True):
        np.testing.assert_allclose(value, shipped, rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(error, shipped_error, rtol=1e-9)


def test_the_first_order_model_fits_and_the_errors_grow_by_extrapolating(table, sources):
    chi2 = table.extra["grid_limit_chi2"]
    # one degree of freedom: 5 % of entries above 3.84 if the model holds; allow scatter
    assert np.mean(chi2 > 3.84) < 0.15
    finest = sources[-1]
    moved = table.stderr > 0  # alpha_x = 0 by symmetry has no error
    # an intercept from h = L/8 .. L/16 costs about 2-4x the finest table's error
    assert np.median(table.stderr[moved] / finest.stderr[moved]) > 1.5


def test_edge_on_plate_ratio_and_mirror_symmetry(table):
    """alpha_z(90, 90) / alpha_z(0, 90) (the plate moving along itself against pushed flat):
    the issue asks for <= 0.25; mirror pairs at gamma = +-90 deg exact, alpha_x(0, +-90) = 0
    (of each face, for a one-face table)."""
    assert _at(table, 90, 90)[1] / _at(table, 0, 90)[1] <= 0.25
    zero = int(np.argmin(abs(table.beta)))
    for law, _ in _laws(table):
        for j in (0, table.gamma.size - 1):
            np.testing.assert_array_equal(law[::-1, j, 1], law[:, j, 1])
            np.testing.assert_array_equal(law[::-1, j, 0], -law[:, j, 0])
            assert law[zero, j, 0] == 0.0


def test_the_one_face_table_sums_to_the_plate_table():
    """The same runs split by face: the faces' sum is the plate law within the plate table's
    error (each entry is fitted apart, so not to round-off)."""
    plate = read_table(ROOT / "tables" / "glass_beads_lp_grid_limit.h5")
    faces = read_table(ROOT / "tables" / "glass_beads_lp_grid_limit_faces.h5")
    total = faces.alpha + faces.extra[LOWER_ALPHA]
    # on the faces table's nodes (the plate table's grid may be finer)
    i = [int(np.argmin(abs(plate.beta - b))) for b in faces.beta]
    j = [int(np.argmin(abs(plate.gamma - g))) for g in faces.gamma]
    np.testing.assert_allclose(plate.beta[i], faces.beta, atol=1e-12)
    np.testing.assert_allclose(plate.gamma[j], faces.gamma, atol=1e-12)
    alpha, stderr = plate.alpha[np.ix_(i, j)], plate.stderr[np.ix_(i, j)]
    assert np.all(np.abs(total - alpha) <= stderr + 1e-9 * np.abs(alpha).max())


def test_a_symmetric_body_pushed_straight_down_gets_no_sideways_force(name):
    import trimesh

    plate = rft.Body(trimesh.creation.box(extents=(0.05, 0.05, 0.002)))
    w = rft.wrench(plate, rft.get_backend("table", name=name),
                   position=(0.0, 0.0, -0.05), velocity=(0.0, 0.0, -0.01))
    assert w.force[2] > 0
    assert abs(w.force[0]) < 1e-12 * w.force[2] and abs(w.force[1]) < 1e-12 * w.force[2]
