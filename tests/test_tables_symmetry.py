"""rft.tables.symmetry: grid orbits, symmetrised tables, and what a symmetric body feels.

The orbits are checked against a slow enumeration (generator words applied in whole degrees
until nothing new appears); the engine tests push mirror-symmetric bodies straight down (and
almost straight down) with a noisy table before and after symmetrising it.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import trimesh

import rft
from _table_helpers import MEDIUM, ZETA, li_values
from rft.tables.cli import main
from rft.tables.schema import (
    DONE, PENDING, TableWriter, angle_grid, create_table, read_table, write_table)
from rft.tables.symmetry import grid_orbits, symmetrize, symmetrize_file

NOISE = 0.01  # of zeta: the scatter of a solver's table


# ------------------------------------------------------------------ orbits, slowly

def _wrap_deg(x):
    return (x + 180) % 360 - 180  # into [-180, 180)


def _slow_orbits(beta_deg, gamma_deg):
    """Orbits by brute force: apply the half-turn (b + 180, g) and the mirror (-b, 180 - g), in
    whole degrees on the torus, to every point reached until nothing new appears; keep the grid
    points, each with the parities (of mirrors) by which it was reached."""
    grid = {(b, g) for b in beta_deg for g in gamma_deg}

    def on_grid(b, g):  # beta is a plate orientation (mod 180): +-90 are both on the square
        return [(bb, g) for bb in (b, b - 180, b + 180, b - 360, b + 360)
                if (bb, g) in grid]

    orbits, seen = [], set()
    for start in sorted(grid):
        if start in seen:
            continue
        reached = {(_wrap_deg(start[0]), _wrap_deg(start[1]), 1)}
        frontier = list(reached)
        while frontier:
            b, g, parity = frontier.pop()
            for image in ((_wrap_deg(b + 180), g, parity),
                          (_wrap_deg(-b), _wrap_deg(180 - g), -parity)):
                if image not in reached:
                    reached.add(image)
                    frontier.append(image)
        members = {}
        for b, g, parity in reached:
            for point in on_grid(b, g):
                members.setdefault(point, set()).add(parity)
        seen.update(members)
        orbits.append(members)
    return orbits


@pytest.mark.parametrize("beta_deg, gamma_deg", [
    (list(range(-90, 91, 15)), list(range(-90, 91, 15))),
    ([-90, -50, -10, 10, 50, 90], [-90, -30, 0, 30, 90]),       # uneven, no beta = 0
    ([-90, 0, 90], [-90, 90]),
])
def test_orbits_match_a_slow_enumeration(beta_deg, gamma_deg):
    beta, gamma = np.radians(beta_deg), np.radians(gamma_deg)
    got = {}
    for orbit in grid_orbits(beta, gamma):
        points = [(beta_deg[i], gamma_deg[j]) for i, j in orbit.members]
        rep = points[0]
        got[frozenset(points)] = (orbit.odd_fixed,
                                  {p: s for p, s in zip(points, orbit.signs)}, rep)
    slow = _slow_orbits(beta_deg, gamma_deg)
    assert set(got) == {frozenset(m) for m in slow}
    for members in slow:
        odd_fixed, signs, rep = got[frozenset(members)]
        assert odd_fixed == any(len(p) == 2 for p in members.values())
        if not odd_fixed:  # sign of each member relative to the representative
            (rep_parity,) = members[rep]
            for point, (parity,) in members.items():
                assert signs[point] == parity * rep_parity
    # by hand: rows with |gamma| < 90 pair only beta = +-90 (nb - 1 orbits each); the two
    # vertical-motion rows pair b with -b (ceil(nb / 2) orbits each)
    nb, ng = len(beta_deg), len(gamma_deg)
    assert len(got) == (ng - 2) * (nb - 1) + 2 * math.ceil(nb / 2)


def test_orbits_on_the_production_grid():
    beta, gamma = angle_grid(15.0, 15.0)
    orbits = grid_orbits(beta, gamma)
    assert len(orbits) == 11 * 12 + 2 * 7 == 146
    fixed = {(round(math.degrees(beta[i])), round(math.degrees(gamma[j])))
             for o in orbits if o.odd_fixed for i, j in o.members}
    assert fixed == {(0, 90), (0, -90), (90, 90), (-90, 90), (90, -90), (-90, -90)}
    # pairs: beta = +-90 on the 11 rows with |gamma| < 90, and 6 mirror pairs on each vertical row
    assert sorted(len(o.members) for o in orbits).count(2) == 11 + 2 * 6


def test_an_unsymmetric_beta_axis_is_refused():
    beta = np.radians([-90.0, -40.0, 10.0, 90.0])
    with pytest.raises(ValueError, match="not symmetric about 0"):
        grid_orbits(beta, np.radians([-90.0, 0.0, 90.0]))


# ------------------------------------------------------------------ symmetrised tables

def _noisy_table(path, *, stderr=True, seed=3):
    """The Li fit (which obeys the symmetries) plus independent noise at every case, alpha_x
    at the mirror-fixed cases among it: a table as a solver leaves it."""
    beta, gamma = angle_grid(15.0, 15.0)
    rng = np.random.default_rng(seed)
    values = li_values(beta, gamma) + rng.normal(scale=NOISE * ZETA, size=(13, 13, 2))
    errors = np.full(values.shape, NOISE * ZETA) if stderr else None
    write_table(path, beta, gamma, values, medium=MEDIUM, settings={"thickness": None},
                stderr=errors, case_function="tests noisy li")
    return read_table(path)


@pytest.fixture(scope="module")
def tables(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sym")
    raw = _noisy_table(folder / "raw.h5")
    symmetrize_file(folder / "raw.h5", folder / "sym.h5")
    return folder / "raw.h5", folder / "sym.h5", raw


def _index(axis, deg):
    return int(np.argmin(np.abs(np.degrees(axis) - deg)))


def test_an_asymmetric_table_becomes_exactly_symmetric(tables):
    raw_path, sym_path, raw = tables
    t = read_table(sym_path)  # valid on reading
    g = np.round(np.degrees(t.gamma))
    x, z = t.alpha[..., 0], t.alpha[..., 1]
    # half-turn: beta = -90 and 90 are one plate (to the bit)
    assert np.array_equal(t.alpha[0], t.alpha[-1]) and np.array_equal(t.stderr[0], t.stderr[-1])
    for j in (0, g.size - 1):  # mirror on the vertical-motion rows
        assert np.array_equal(z[:, j], z[::-1, j])
        assert np.array_equal(x[:, j], -x[::-1, j])
    assert x[_index(t.beta, 0), -1] == 0.0 and x[_index(t.beta, 0), 0] == 0.0
    assert x[0, 0] == x[0, -1] == x[-1, 0] == x[-1, -1] == 0.0
    # the rest of the table is untouched, and the raw values are kept
    inner = np.s_[1:-1, 1:-1]
    assert np.array_equal(t.alpha[inner], raw.alpha[inner])
    assert np.array_equal(t.extra["raw_alpha"], raw.alpha)
    assert np.array_equal(t.extra["raw_stderr"], raw.stderr)
    assert np.array_equal(t.extra["raw_status"], raw.status)
    # the mean of a mirror pair, by hand: (30, 90) and (-30, 90)
    i, k, top = _index(t.beta, 30), _index(t.beta, -30), g.size - 1
    assert z[i, top] == pytest.approx(0.5 * (raw.alpha[i, top, 1] + raw.alpha[k, top, 1]),
                                      rel=1e-15)
    assert x[i, top] == pytest.approx(0.5 * (raw.alpha[i, top, 0] - raw.alpha[k, top, 0]),
                                      rel=1e-15)
    assert t.attrs["symmetry_orbits"] == 146 and t.attrs["symmetry_zero_alpha_x"] == 4
    assert t.attrs["symmetry_filled"] == 0 and "raw_alpha" in t.attrs["symmetrized"]
    assert t.attrs["case_function"] == "tests noisy li"  # the provenance stays


def test_errors_combine_the_members_and_their_spread(tables):
    _, sym_path, raw = tables
    t = read_table(sym_path)
    s = NOISE * ZETA
    top = t.gamma.size - 1
    i, k = _index(t.beta, 45), _index(t.beta, -45)
    for c, sign in ((0, -1.0), (1, 1.0)):
        d = raw.alpha[i, top, c] - sign * raw.alpha[k, top, c]
        expected = math.sqrt(s ** 2 + d ** 2 / 4)  # the members' (correlated) error, spread
        assert t.stderr[i, top, c] == pytest.approx(expected, rel=1e-12)
        assert t.stderr[i, top, c] >= abs(d) / 2  # covers each member's distance to the mean
    # where alpha_x must vanish the error covers the measured value
    zero = _index(t.beta, 0)
    for j in (0, top):
        assert t.stderr[zero, j, 0] >= abs(raw.alpha[zero, j, 0])
        assert t.stderr[zero, j, 0] == pytest.approx(math.hypot(raw.alpha[zero, j, 0], s))
    # a singleton keeps its value and error
    assert t.stderr[3, 4, 1] == raw.stderr[3, 4, 1]


def test_identical_members_are_not_counted_as_two_measurements(tmp_path):
    """beta = +-90 are one plate: a deterministic solver stores the same numbers twice, and
    their mean keeps their error (it is not divided by sqrt(2))."""
    beta, gamma = angle_grid(15.0, 15.0)
    values = li_values(beta, gamma)
    values[-1] = values[0]  # Li's fit has them equal to its round-off; make them bit-equal
    errors = np.full(values.shape, NOISE * ZETA)
    write_table(tmp_path / "same.h5", beta, gamma, values, medium=MEDIUM, settings={},
                stderr=errors)
    t = symmetrize(tmp_path / "same.h5")
    j = 4  # gamma = -30 deg: only the half-turn pairs the two
    assert np.array_equal(t.alpha[0, j], values[0, j])
    assert np.array_equal(t.stderr[0, j], errors[0, j])


def test_largest_asymmetry_is_recorded_in_standard_errors(tables):
    _, sym_path, raw = tables
    t = read_table(sym_path)
    ratios = []
    top = t.gamma.size - 1
    nb = t.beta.size
    for j in (0, top):
        for i in range(nb // 2):  # mirror pairs, in units of sqrt(2) sigma
            d = raw.alpha[i, j] - raw.alpha[nb - 1 - i, j] * [-1.0, 1.0]
            ratios += list(np.abs(d) / (math.sqrt(2) * NOISE * ZETA))
        ratios.append(abs(raw.alpha[nb // 2, j, 0]) / (NOISE * ZETA))  # alpha_x(0, +-90)
        ratios.append(abs(raw.alpha[0, j, 0]) / (NOISE * ZETA))  # alpha_x(+-90, +-90)
        ratios.append(abs(raw.alpha[-1, j, 0]) / (NOISE * ZETA))
    for j in range(1, top):  # beta = +-90 pairs
        ratios += list(np.abs(raw.alpha[0, j] - raw.alpha[-1, j]) / (math.sqrt(2) * NOISE * ZETA))
    assert t.attrs["symmetry_max_asymmetry"] == pytest.approx(max(ratios), rel=1e-12)
    assert t.attrs["symmetry_max_asymmetry_at"].startswith(("alpha_x at", "alpha_z at"))


def test_a_symmetric_table_stays_as_it_is(tmp_path):
    beta, gamma = angle_grid(15.0, 15.0)
    values = li_values(beta, gamma)  # Li's fit obeys the symmetries (to its round-off)
    write_table(tmp_path / "li.h5", beta, gamma, values, medium=MEDIUM, settings={})
    t = symmetrize_file(tmp_path / "li.h5", tmp_path / "sym.h5")
    np.testing.assert_allclose(t.alpha, values, rtol=0, atol=1e-12 * ZETA)
    # no errors known: equal members count as no asymmetry, the others are left out, said so
    assert t.attrs["symmetry_max_asymmetry"] == 0.0
    assert "without a known error left out" in t.attrs["symmetry_max_asymmetry_at"]
    noisy = symmetrize(_noisy_table(tmp_path / "noisy.h5", stderr=False))
    assert math.isnan(noisy.attrs["symmetry_max_asymmetry"])
    assert "unknown" in noisy.attrs["symmetry_max_asymmetry_at"]


def test_pending_members_are_filled_and_an_empty_orbit_stays_pending(tmp_path):
    beta, gamma = angle_grid(15.0, 15.0)
    values = li_values(beta, gamma)
    path = tmp_path / "part.h5"
    create_table(path, beta, gamma, medium=MEDIUM, settings={})
    top, i, k = gamma.size - 1, _index(beta, 60), _index(beta, -60)
    with TableWriter(path) as w:
        for a in range(beta.size):
            for b in range(gamma.size):
                if (a, b) not in ((k, top), (_index(beta, 15), 5)):
                    w.done(a, b, alpha=values[a, b], stderr=(1.0, 1.0))
    t = symmetrize(path)
    assert t.status[k, top] == DONE and t.attrs["symmetry_filled"] == 1
    assert t.alpha[k, top, 1] == t.alpha[i, top, 1] == values[i, top, 1]
    assert t.alpha[k, top, 0] == -values[i, top, 0]
    assert t.status[_index(beta, 15), 5] == PENDING  # a singleton with no done member
    assert t.extra["raw_status"][k, top] == PENDING


def test_symmetrising_twice_is_refused(tables, tmp_path):
    _, sym_path, _ = tables
    with pytest.raises(ValueError, match="symmetrised already"):
        symmetrize_file(sym_path, tmp_path / "again.h5")


def test_cli_symmetrize(tables, tmp_path, capsys):
    raw_path, _, _ = tables
    out = tmp_path / "cli.h5"
    assert main(["symmetrize", str(raw_path), str(out)]) == 0
    text = capsys.readouterr().out
    assert "146 orbits" in text and "4 with alpha_x = 0" in text and "standard errors" in text
    assert main(["symmetrize", str(raw_path), str(out)]) == 2  # exists: one clear line
    assert "exists" in capsys.readouterr().err
    assert main(["symmetrize", str(raw_path), str(out), "--overwrite", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["symmetry_orbits"] == 146
    assert main(["symmetrize", str(tmp_path / "missing.h5"), str(tmp_path / "x.h5")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main(["show", str(out)]) == 0  # a valid table, and says it was symmetrised
    text = capsys.readouterr().out
    assert "symmetrized" in text and "standard errors before" in text


@pytest.mark.parametrize("method", ["linear", "cubic"])
def test_interpolation_keeps_the_symmetry_between_grid_points(tables, method):
    raw_path, sym_path, _ = tables
    b = np.radians(np.linspace(-89.0, 89.0, 57))  # off the grid
    g = np.radians(np.linspace(-89.0, 89.0, 41))
    sym = rft.get_backend("table", path=sym_path, method=method)
    raw = rft.get_backend("table", path=raw_path, method=method)
    for gv in (-math.pi / 2, math.pi / 2):
        ax, az = sym.rfp(b, gv)
        mx, mz = sym.rfp(-b, gv)
        np.testing.assert_allclose(mz, az, rtol=0, atol=1e-12 * ZETA)
        np.testing.assert_allclose(mx, -ax, rtol=0, atol=1e-12 * ZETA)
        rx, rz = raw.rfp(b, gv)
        qx, qz = raw.rfp(-b, gv)
        assert np.abs(qz - rz).max() > 0.1 * NOISE * ZETA  # the raw table is not symmetric
    px, pz = sym.rfp(math.pi / 2, g)  # the last beta cell against the first
    qx, qz = sym.rfp(-math.pi / 2, g)
    np.testing.assert_allclose(np.c_[px, pz], np.c_[qx, qz], rtol=0, atol=1e-12 * ZETA)


# ------------------------------------------------------------------ symmetric bodies

def _bodies():
    two_boxes = trimesh.util.concatenate([  # mirror-symmetric in x, not in y
        trimesh.creation.box(extents=(0.04, 0.02, 0.01)),
        trimesh.creation.box(extents=(0.02, 0.01, 0.01),
                             transform=trimesh.transformations.translation_matrix(
                                 (0.0, 0.03, 0.015)))])
    return {"box": trimesh.creation.box(extents=(0.04, 0.03, 0.02)),
            "two boxes": two_boxes,
            "cylinder": trimesh.creation.cylinder(radius=0.01, height=0.04, sections=24),
            "sphere": trimesh.creation.icosphere(subdivisions=2, radius=0.015)}


def _push(body, backend, tilt=0.0):
    """Wrench of ``body`` 5 cm deep moving down at 1 cm/s, tilted by ``tilt`` rad towards +x."""
    v = 0.01 * np.array([math.sin(tilt), 0.0, -math.cos(tilt)])
    return rft.wrench(body, backend, position=(0.0, 0.0, -0.05), velocity=v)


@pytest.mark.parametrize("name", sorted(_bodies()))
def test_symmetric_body_pushed_straight_down_gets_no_sideways_force(tables, name):
    raw_path, sym_path, raw = tables
    body = rft.Body(_bodies()[name])
    size = float(np.ptp(body.vertices, axis=0).max())
    w = _push(body, rft.get_backend("table", path=sym_path))
    fz = w.force[2]
    assert fz > 0
    assert abs(w.force[0]) < 1e-12 * fz and abs(w.force[1]) < 1e-12 * fz
    assert abs(w.torque[2]) < 1e-12 * fz * size  # about the vertical axis
    u = _push(body, rft.get_backend("table", path=raw_path))
    top, zero = raw.gamma.size - 1, _index(raw.beta, 0)
    if name == "sphere":
        # no horizontal face: the frame of vertical motion follows each element's normal, so
        # mirror-image elements get mirror-image tractions from any table
        assert abs(u.force[0]) < 1e-12 * u.force[2]
    else:
        # horizontal bottom faces (vertical normal: r_hat = x_hat) feel -alpha_x(0, 90) of the
        # raw table at their (constant) depth; everything else cancels in mirror pairs
        bottom = body.normals[:, 2] < -1 + 1e-12
        depth = 0.05 - body.centroids[bottom, 2]
        expected = -raw.alpha[zero, top, 0] * np.sum(body.areas[bottom] * depth)
        assert abs(expected) > 1e-3 * u.force[2]
        assert u.force[0] == pytest.approx(expected, rel=1e-9)
        if name == "two boxes":  # bottoms at different y: a torque about the vertical axis
            arm = np.sum(body.areas[bottom] * depth * body.centroids[bottom, 1]) / np.sum(
                body.areas[bottom] * depth)
            assert u.torque[2] == pytest.approx(-arm * expected, rel=1e-9)
            assert abs(u.torque[2]) > 1e-6 * u.force[2] * size


@pytest.mark.parametrize("name", ["sphere", "cylinder"])
def test_force_is_continuous_as_the_motion_turns_vertical(tables, name):
    """Almost straight down, half the elements look up (-b, pi/2 - 0) instead of (b, pi/2): the
    force tends to the straight-down one only when the mirror pairs agree."""
    raw_path, sym_path, _ = tables
    body = rft.Body(_bodies()[name])
    tilt = 1e-9
    for path, symmetric in ((sym_path, True), (raw_path, False)):
        backend = rft.get_backend("table", path=path)
        down, almost = _push(body, backend), _push(body, backend, tilt)
        jump = np.abs(almost.force - down.force).max() / down.force[2]
        if symmetric:
            assert jump < 1e-6 and abs(almost.force[0]) < 1e-6 * almost.force[2]
        else:
            assert jump > 1e-3


def test_a_derived_file_keeps_the_schema_s_checksums_and_axes(tables, tmp_path):
    import dataclasses

    import h5py

    from rft.tables.schema import save_table

    _, sym_path, raw = tables
    with h5py.File(sym_path, "r") as f:
        for name in ("alpha", "stderr", "status", "raw_alpha", "raw_stderr", "raw_status"):
            assert f[name].fletcher32, name
        assert [list(d.keys()) for d in f["raw_alpha"].dims] == [["beta"], ["gamma"], ["component"]]
        assert f.attrs["schema_version"] == 2
    bad = dataclasses.replace(raw, extra={"alpha": raw.alpha})
    with pytest.raises(ValueError, match="schema's names"):
        save_table(bad, tmp_path / "bad.h5")
    with pytest.raises(FileExistsError):
        save_table(raw, sym_path)
