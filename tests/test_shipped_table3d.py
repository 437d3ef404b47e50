"""The shipped 3D glass-bead tables (tables/glass_beads_lp_3d_*.h5) against their README
sections, the symmetries they were swept with, and what they give a square plate."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from rft.tables.schema import DONE, read_table
from rft.tables.symmetry3d import MIRROR
from solvers.sweep.cases import plasticity_case3d

from test_shipped_table import readme_command_differences, readme_section_of

TABLES = Path(__file__).resolve().parents[1] / "tables"
SHIPPED_3D = ["glass_beads_lp_3d_4cells", "glass_beads_lp_3d_6cells"]


def test_every_shipped_3d_table_is_tested_here():
    names = sorted(p.stem for p in TABLES.glob("glass_beads_lp_3d_*.h5"))
    assert names == sorted(SHIPPED_3D)


@pytest.fixture(scope="module", params=SHIPPED_3D)
def name(request):
    return request.param


@pytest.fixture(scope="module")
def table(name):
    return read_table(TABLES / f"{name}.h5")


@pytest.fixture(scope="module")
def readme_section(name):
    return readme_section_of(f"{name}.h5")


def test_found_by_name_complete_with_a_psi_axis(name, table):
    import rft

    backend = rft.get_backend("table", name=name)
    assert backend.is3d
    np.testing.assert_allclose(np.degrees(table.psi), [0.0, 45.0, 90.0], atol=1e-9)
    assert np.all(table.status == DONE)
    assert np.all(np.isfinite(table.alpha)) and np.all(table.stderr >= 0)


def test_the_readme_command_resumes_this_file(name, table, readme_section):
    """The README's command, rerun today, finds no setting that differs from the file's record
    (so it resumes it, every case done); the README names the commit that made it."""
    out, differences = readme_command_differences(table, readme_section, plasticity_case3d,
                                                  psi_axis=True)
    assert out.name == f"{name}.h5"
    assert differences == []
    assert table.attrs["git_commit"][:7] in readme_section


def test_readme_wall_time_matches_the_file(table, readme_section):
    """The README's seconds per computed case agree with the recorded wall times (within 25 %,
    a shared machine); the cases filled by symmetry record none."""
    found = re.search(r"about (\d+) s a case", readme_section)
    assert found, "README section does not give the seconds per case"
    wall = table.wall_time[np.isfinite(table.wall_time) & (table.wall_time > 0)]
    assert np.mean(wall) == pytest.approx(float(found.group(1)), rel=0.25)


def _at(table, b, g, p):
    i, j, k = (int(np.argmin(abs(np.degrees(axis) - a)))
               for axis, a in ((table.beta, b), (table.gamma, g), (table.psi, p)))
    return table.alpha[i, j, k]


def test_the_stored_cases_obey_the_symmetries_of_the_sweep(table):
    """Each case the symmetries give (rft.tables.symmetry3d) is stored as its image, exactly:
    S2 (psi = 90: beta -> -beta with alpha_y flipped), S3 (beta = +-90 one plate), S4 (vertical
    motion: the horizontal force turns with psi) and A (a horizontal plate does not depend on
    psi)."""
    scale = np.abs(table.alpha).max()
    close = dict(rtol=0, atol=1e-12 * scale)
    steps = np.degrees(table.beta)
    for g in np.degrees(table.gamma):
        for b in steps:
            np.testing.assert_allclose(_at(table, b, g, 90), MIRROR @ _at(table, -b, g, 90), **close)
            for p in np.degrees(table.psi):
                np.testing.assert_allclose(_at(table, -90, g, p), _at(table, 90, g, p), **close)
                np.testing.assert_allclose(_at(table, 0, g, p), _at(table, 0, g, 0), **close)
    for g in (-90.0, 90.0):
        for b in steps:
            at0 = _at(table, b, g, 0)
            for p in np.degrees(table.psi):
                c, s = math.cos(math.radians(p)), math.sin(math.radians(p))
                np.testing.assert_allclose(_at(table, b, g, p), [at0[0] * c, at0[0] * s, at0[2]],
                                           **close)


def test_a_square_plate_pushed_down_gets_no_sideways_force_and_turns_its_force_with_it(name):
    """The issue's 5 cm square plate 5 cm deep, pushed down (no sideways force) and dragged
    obliquely after a turn of 30 deg about z (the force turns with it)."""
    import trimesh

    import rft
    from rft.pose import rotation_about

    plate = rft.Body(trimesh.creation.box(extents=(0.05, 0.05, 0.002)))
    law = rft.get_backend("table", name=name)
    down = rft.wrench(plate, law, position=(0.0, 0.0, -0.05), velocity=(0.0, 0.0, -0.01)).force
    assert down[2] > 0 and np.abs(down[:2]).max() < 1e-12 * down[2]
    oblique = np.array([0.01, 0.0, -0.004])
    f = rft.wrench(plate, law, position=(0.0, 0.0, -0.05), velocity=oblique).force
    R = rotation_about((0.0, 0.0, 1.0), math.radians(30.0))
    turned = rft.wrench(plate, law, position=(0.0, 0.0, -0.05), rotation=R,
                        velocity=R @ oblique).force
    np.testing.assert_allclose(turned, R @ f, rtol=0, atol=1e-9 * np.abs(f).max())
