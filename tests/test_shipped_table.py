"""The shipped glass-bead table against its README, its symmetries and a fresh recomputation.

These tests read ``tables/glass_beads_lp.h5`` as committed (complete or not: only the cases marked
done are used) and ``tables/README.md``.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import numpy as np
import pytest

from rft.tables.schema import DONE, SCHEMA_VERSION, angle_grid, psi_grid, read_table
from solvers.sweep.cli import _settings, build_parser
from solvers.sweep.cases import plasticity_case, qualified_name, resolve_settings
from solvers.sweep.job import _differences

TABLES = Path(__file__).resolve().parents[1] / "tables"
TABLE = TABLES / "glass_beads_lp.h5"


@pytest.fixture(scope="module")
def table():
    return read_table(TABLE)


def readme_section_of(file_name):
    """The section of tables/README.md headed ``## FILE_NAME``, up to the next such heading."""
    text = (TABLES / "README.md").read_text()
    match = re.search(rf"^## {re.escape(file_name)}.*?(?=^## |\Z)", text, flags=re.S | re.M)
    assert match, f"tables/README.md has no section for {file_name}"
    return match.group(0)


@pytest.fixture(scope="module")
def readme_section():
    return readme_section_of(TABLE.name)


def _readme_command(section):
    """The ``rft tables generate`` command of the README section, as argv after ``generate``."""
    block = re.search(r"^ {4,}(?:\S+=\S+ )*\S*rft tables (generate .*?)(?:\n\s*\n|\Z)", section,
                      flags=re.S | re.M)
    assert block, "no `rft tables generate` command in the README section"
    return shlex.split(block.group(1).replace("\\\n", " "))[1:]


def test_the_file_carries_checksums_and_points_inside_the_project(table):
    """Schema 2 (fletcher32 on every dataset); its convention attribute names the project's own
    docs/conventions.md."""
    import h5py

    assert table.attrs["schema_version"] == SCHEMA_VERSION
    with h5py.File(TABLE, "r") as f:
        assert all(f[k].fletcher32 for k in ("beta", "gamma", "alpha", "stderr", "status"))
        for axis in ("beta", "gamma"):
            convention = f[axis].attrs["convention"]
            assert "docs/conventions.md" in convention and "shared" + "/" not in convention
    assert (TABLES.parent / "docs" / "conventions.md").is_file()


def readme_command_differences(table, section, case_function, psi_axis=False):
    """(the README command's output file, what its job's resume check finds different from
    ``table``'s record: [] when rerunning the command would resume the file)."""
    args = build_parser().parse_args(_readme_command(section))
    medium = {"mu_c": args.mu, "rho_c": args.rho_c, "g": args.g}
    settings = resolve_settings(case_function, _settings(args))
    beta, gamma = angle_grid(args.beta_step, args.gamma_step)
    psi = psi_grid(args.psi_step) if psi_axis else None
    return Path(args.out), _differences(table, medium, settings, qualified_name(case_function),
                                        beta, gamma, psi)


def test_the_readme_command_resumes_this_file(table, readme_section):
    """Rerun today, the README's command resumes this file: the job's check finds no setting
    that differs (so every case counts as done). The README names the commit that made it."""
    out, differences = readme_command_differences(table, readme_section, plasticity_case)
    assert out.name == TABLE.name
    assert differences == []
    assert table.attrs["git_commit"][:7] in readme_section
    assert "resumes where it stopped" in readme_section


def test_readme_settings_text_matches_the_file(table, readme_section):
    s = table.settings
    facts = {  # README phrase -> the recorded value it states
        r"(\d+) cells per plate length": s["cells_per_length"],
        r"plate ([\d.]+) cm": 100 * s["length"],
        r"at ([\d.]+) cm centre depth": 100 * s["depth"],
        r"contact, ([\d.]+) m/s": s["speed"],
        r"travel ([\d.]+) L": s["travel"],
        r"mu_c = ([\d.]+)": table.medium["mu_c"],
        r"rho_c = ([\d.]+) kg/m\^3": table.medium["rho_c"],
        r"(\d+) x \d+ = \d+ cases": table.beta.size,
    }
    for phrase, value in facts.items():
        found = re.search(phrase.replace(" ", r"\s+"), readme_section)  # lines wrap anywhere
        assert found, f"README section does not state {phrase!r}"
        assert float(found.group(1)) == pytest.approx(value, rel=1e-9), phrase
    assert s["preset"] in readme_section and table.attrs["case_function"]


def test_readme_wall_time_matches_the_file(table, readme_section):
    """The README's seconds per case agree with the wall times the file recorded (within 25 %:
    the machine is shared, so case times vary)."""
    found = re.search(r"about (\d+) s a case", readme_section)
    assert found, "README section does not give the seconds per case"
    done = table.status == DONE
    assert np.nanmean(table.wall_time[done]) == pytest.approx(float(found.group(1)), rel=0.25)


def _done(table, beta_deg, gamma_deg):
    i = int(np.argmin(abs(np.degrees(table.beta) - beta_deg)))
    j = int(np.argmin(abs(np.degrees(table.gamma) - gamma_deg)))
    if table.status[i, j] != DONE:
        pytest.skip(f"case ({beta_deg}, {gamma_deg}) deg not computed yet")
    return table.alpha[i, j], table.stderr[i, j]


def test_vertical_plate_at_plus_and_minus_90_is_one_case(table):
    """beta = -90 and +90 deg are the same plate: the solver must give the same numbers."""
    pairs = 0
    for g in np.degrees(table.gamma):
        i, j = 0, int(np.argmin(abs(np.degrees(table.gamma) - g)))
        if table.status[i, j] == DONE and table.status[-1, j] == DONE:
            np.testing.assert_allclose(table.alpha[0, j], table.alpha[-1, j], rtol=1e-9)
            pairs += 1
    assert pairs >= 2


def test_mirror_pairs_are_exact_and_the_measurements_behind_them_agree(table, readme_section):
    """Mirroring x -> -x maps (beta, +-90 deg) to (-beta, +-90 deg) with alpha_x -> -alpha_x.
    The stored (symmetrised) table obeys it to round-off, alpha_x(0, +-90) = 0 included; the
    measured values it was averaged from (raw_alpha) obey it within 3 combined standard errors
    for the tilted plates (30 deg), and the README's count of outliers is the file's."""
    beta = np.degrees(table.beta)
    scale = np.abs(table.alpha).max()
    for j in (0, table.gamma.size - 1):
        np.testing.assert_allclose(table.alpha[::-1, j, 1], table.alpha[:, j, 1], rtol=0,
                                   atol=1e-12 * scale)
        np.testing.assert_allclose(table.alpha[::-1, j, 0], -table.alpha[:, j, 0], rtol=0,
                                   atol=1e-12 * scale)
        assert table.alpha[int(np.argmin(abs(beta))), j, 0] == 0.0
    raw, raw_err = table.extra["raw_alpha"], table.extra["raw_stderr"]
    i, k = int(np.argmin(abs(beta - 30))), int(np.argmin(abs(beta + 30)))
    for j in (0, table.gamma.size - 1):
        bound = 3 * np.hypot(raw_err[i, j], raw_err[k, j])
        assert abs(raw[i, j, 0] + raw[k, j, 0]) <= bound[0]
        assert abs(raw[i, j, 1] - raw[k, j, 1]) <= bound[1]
    deviation = np.abs(raw - table.alpha) / raw_err
    found = re.search(r"(\d+) of the (\d+) measured values lie more than 3 standard",
                      " ".join(readme_section.split()))
    assert found, "README section does not count the outliers"
    assert int(found.group(1)) == np.sum(deviation > 3)
    assert int(found.group(2)) == np.sum(raw_err > 0)


def test_a_symmetric_body_pushed_straight_down_gets_no_sideways_force():
    """The issue's 5 cm square plate 5 cm deep, with the shipped table found by name (the
    session-3 table gave it F_x = -0.22 N against F_z = 27 N)."""
    import trimesh

    import rft

    plate = rft.Body(trimesh.creation.box(extents=(0.05, 0.05, 0.002)))
    w = rft.wrench(plate, rft.get_backend("table", name="glass_beads_lp"),
                   position=(0.0, 0.0, -0.05), velocity=(0.0, 0.0, -0.01))
    assert w.force[2] > 0
    assert abs(w.force[0]) < 1e-12 * w.force[2] and abs(w.force[1]) < 1e-12 * w.force[2]


def test_recompute_an_entry_at_reduced_settings(table):
    """One entry recomputed from scratch with the 'quick' preset (8 instead of 16 cells per length,
    travel 0.4 L), same medium, plate, speed and scheme, by the table's own case function. The
    bound, 20 % of |alpha|, is set by the convergence study: alpha is first order in dx and moves
    by 7-9 % from 8 to 12 cells (solvers/plasticity/NOTES.md); the 8- and 16-cell production
    tables differ by 7 % in this entry. The vertical plate moving sideways is the case the study
    measured."""
    stored, _ = _done(table, -90, 0)
    settings = dict(table.settings, preset="quick", cells_per_length=8, travel=0.4)
    result = plasticity_case(np.radians(-90.0), 0.0, **table.medium, **settings)
    fresh = np.array([result.alpha_x, result.alpha_z])
    assert np.linalg.norm(fresh - stored) <= 0.20 * np.linalg.norm(stored)
