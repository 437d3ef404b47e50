"""rft.tables.symmetry on one-face tables: the orbits of a pair of face laws, and what they buy.

A one-face table holds the upper face's law in ``alpha`` and the lower face's in ``lower_alpha``.
The orbits are checked against a slow enumeration in another parametrisation (each face by the
angle of its outward normal on the full circle, where the half-turn is the identity and only the
mirror acts); the averaged table against a law built to obey the symmetries plus noise.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import trimesh

import rft
from _table_helpers import ZETA, one_face_table
from rft.backends.table import LOWER_ALPHA, LOWER_STDERR
from rft.tables.schema import read_table, save_table
from rft.tables.symmetry import grid_orbits, symmetrize, symmetrize_file

NOISE = 0.01  # of zeta


def _slow_face_orbits(beta_deg, gamma_deg):
    """Orbits of (face, beta, gamma) by brute force: a face is the angle theta of its normal on
    the circle (upper: theta = beta, lower: beta + 180); the mirror maps (theta, g) to
    (-theta, 180 - g) with the parity flipped; grid points are every (face, b, g) at a reached
    (theta, g) modulo 360."""
    def wrap(x):
        return (x + 180) % 360 - 180

    grid = [(f, b, g) for f in (0, 1) for b in beta_deg for g in gamma_deg]
    orbits, seen = [], set()
    for start in grid:
        if start in seen:
            continue
        f, b, g = start
        theta = wrap(b + 180 * f)
        reached = {(theta, wrap(g), 1), (wrap(-theta), wrap(180 - g), -1)}
        members = {}
        for ff, bb, gg in grid:
            for t, h, parity in reached:
                if wrap(bb + 180 * ff) == t and wrap(gg) == h:
                    members.setdefault((ff, bb, gg), set()).add(parity)
        seen.update(members)
        orbits.append(members)
    return orbits


@pytest.mark.parametrize("beta_deg, gamma_deg", [
    (list(range(-90, 91, 30)), list(range(-90, 91, 30))),
    ([-90, -50, -10, 10, 50, 90], [-90, -30, 0, 30, 90]),
    ([-90, 0, 90], [-90, 90]),
])
def test_face_orbits_match_a_slow_enumeration(beta_deg, gamma_deg):
    beta, gamma = np.radians(beta_deg), np.radians(gamma_deg)
    got = {}
    for orbit in grid_orbits(beta, gamma, faces=2):
        points = [(f, beta_deg[i], gamma_deg[j]) for f, i, j in orbit.members]
        got[frozenset(points)] = (orbit.odd_fixed, dict(zip(points, orbit.signs)), points[0])
    slow = _slow_face_orbits(beta_deg, gamma_deg)
    assert set(got) == {frozenset(m) for m in slow}
    for members in slow:
        odd_fixed, signs, rep = got[frozenset(members)]
        assert odd_fixed == any(len(p) == 2 for p in members.values())
        if not odd_fixed:
            (rep_parity,) = members[rep]
            for point, (parity,) in members.items():
                assert signs[point] == parity * rep_parity


def test_faces_must_be_one_or_two():
    beta = np.radians([-90.0, 0.0, 90.0])
    with pytest.raises(ValueError, match="faces must be 1"):
        grid_orbits(beta, beta, faces=3)


# ------------------------------------------------------------------ a symmetric one-face law

def _face_law(theta, g):
    """(..., 2) a smooth law of the face with normal angle theta, made mirror-symmetric: the
    mean of h and its mirror image (-h_x, h_z)(-theta, pi - g). h resists the motion
    (a positive multiple of (cos g, sin g), a table's dissipation check) plus a smaller part
    with no symmetry of its own."""
    def h(t, u):
        resist = 1.0 + 0.3 * np.sin(t + 0.3) * np.cos(u - 0.2)
        return (resist[..., None] * np.stack([np.cos(u), np.sin(u)], axis=-1)
                + 0.15 * np.stack([np.cos(2 * t) * np.sin(u), np.sin(t) * np.cos(u + 0.4)],
                                  axis=-1))

    direct, image = h(theta, g), h(-theta, math.pi - g)
    return 0.3 * ZETA * 0.5 * (direct + image * np.array([-1.0, 1.0]))


def _laws(step):
    b, g = np.meshgrid(np.radians(np.arange(-90.0, 90.1, step)),
                       np.radians(np.arange(-90.0, 90.1, step)), indexing="ij")
    return _face_law(b, g), _face_law(b + math.pi, g)  # upper, lower


@pytest.fixture(scope="module")
def one_face(tmp_path_factory):
    """(raw path, symmetrised path, truth upper, truth lower, raw table)."""
    folder = tmp_path_factory.mktemp("sym1")
    upper, lower = _laws(15.0)
    rng = np.random.default_rng(7)
    noisy_up = upper + rng.normal(scale=NOISE * ZETA, size=upper.shape)
    noisy_low = lower + rng.normal(scale=NOISE * ZETA, size=lower.shape)
    path = folder / "raw.h5"
    one_face_table(path, noisy_up, noisy_low, step=15.0)
    table = read_table(path)
    err = np.full(upper.shape, NOISE * ZETA)
    save_table(replace(table, stderr=err,
                       extra=dict(table.extra, **{LOWER_STDERR: err},
                                  plate_alpha=noisy_up + noisy_low,
                                  plate_stderr=np.sqrt(2) * err)), path, overwrite=True)
    symmetrize_file(path, folder / "sym.h5")
    return path, folder / "sym.h5", upper, lower, read_table(path)


def test_the_truth_obeys_the_face_symmetries():
    """The oracle law itself, on the grid: the relations the symmetrised table must meet."""
    up, low = _laws(15.0)
    np.testing.assert_allclose(up[0], low[-1], atol=1e-9 * ZETA)      # half-turn
    np.testing.assert_allclose(up[:, -1] * [-1, 1], up[::-1, -1], atol=1e-9 * ZETA)  # mirror
    np.testing.assert_allclose(up[-1, -1] * [-1, 1], low[-1, -1], atol=1e-9 * ZETA)  # M H
    assert abs(up[6, -1, 0]) < 1e-9 * ZETA and abs(low[6, 0, 0]) < 1e-9 * ZETA


def test_a_noisy_one_face_table_becomes_exactly_symmetric(one_face):
    _, sym_path, upper, lower, raw = one_face
    t = read_table(sym_path)
    up, low = t.alpha, t.extra[LOWER_ALPHA]
    zero, top = 6, t.gamma.size - 1
    # the half-turn turns the upper face into the lower one, to the bit
    assert np.array_equal(up[0], low[-1]) and np.array_equal(low[0], up[-1])
    assert np.array_equal(t.stderr[0], t.extra[LOWER_STDERR][-1])
    for law in (up, low):  # the mirror keeps each face, on the vertical-motion rows
        for j in (0, top):
            assert np.array_equal(law[:, j, 1], law[::-1, j, 1])
            assert np.array_equal(law[:, j, 0], -law[::-1, j, 0])
        assert law[zero, 0, 0] == law[zero, top, 0] == 0.0
    for j in (0, top):  # the vertical plate moving along itself: its faces mirror each other
        assert up[-1, j, 1] == low[-1, j, 1] and up[-1, j, 0] == -low[-1, j, 0]
    # a mean by hand: upper(-90, 0) and lower(90, 0) are one face
    j = 6
    assert up[0, j, 1] == pytest.approx(0.5 * (raw.alpha[0, j, 1]
                                               + raw.extra[LOWER_ALPHA][-1, j, 1]), rel=1e-15)
    # singletons untouched; raw values kept
    inner = np.s_[1:-1, 1:-1]
    assert np.array_equal(up[inner], raw.alpha[inner])
    assert np.array_equal(low[inner], raw.extra[LOWER_ALPHA][inner])
    assert np.array_equal(t.extra["raw_lower_alpha"], raw.extra[LOWER_ALPHA])
    # averaging noise over orbits brings the table nearer the truth where it acts
    edge = np.ones(up.shape[:2], bool)
    edge[inner] = False
    before = np.concatenate([(raw.alpha - upper)[edge], (raw.extra[LOWER_ALPHA] - lower)[edge]])
    after = np.concatenate([(up - upper)[edge], (low - lower)[edge]])
    assert np.sqrt(np.mean(after ** 2)) < 0.85 * np.sqrt(np.mean(before ** 2))
    # the plate law it carries gets the plate's orbits
    plate = t.extra["plate_alpha"]
    assert np.array_equal(plate[0], plate[-1]) and plate[zero, top, 0] == 0.0
    assert "raw_plate_alpha" in t.extra
    assert "both face laws" in t.attrs["symmetrized"]
    # by hand, 2 x 13 x 13 cases: each of the 11 rows with |gamma| < 90 has 2 pairs across the
    # half-turn and 22 singletons; each vertical-motion row has 5 mirror pairs per face, the
    # two faces at beta = 0 (alpha_x = 0) and one orbit of the four faces at beta = +-90 (whose
    # alpha_x alternates in sign, and need not vanish: each face of the vertical plate moving
    # along itself is pushed sideways, the two opposite)
    assert t.attrs["symmetry_orbits"] == 11 * 24 + 2 * (10 + 2 + 1) == 290
    assert t.attrs["symmetry_zero_alpha_x"] == 2 * 2


def test_a_one_face_table_without_lower_errors_is_refused(tmp_path):
    upper, lower = _laws(30.0)
    one_face_table(tmp_path / "bare.h5", upper, lower, step=30.0)
    with pytest.raises(ValueError, match="lower_stderr"):
        symmetrize(tmp_path / "bare.h5")


@pytest.mark.parametrize("mesh", [
    trimesh.creation.box(extents=(0.04, 0.03, 0.02)),
    trimesh.creation.cylinder(radius=0.01, height=0.04, sections=24),
], ids=["box", "cylinder"])
def test_symmetric_body_pushed_down_gets_no_sideways_force_from_a_one_face_table(one_face, mesh):
    raw_path, sym_path, *_ = one_face
    body = rft.Body(mesh)

    def push(path):
        return rft.wrench(body, rft.get_backend("table", path=path),
                          position=(0.0, 0.0, -0.05), velocity=(0.0, 0.0, -0.01))

    w = push(sym_path)
    assert w.force[2] > 0
    assert abs(w.force[0]) < 1e-12 * w.force[2] and abs(w.force[1]) < 1e-12 * w.force[2]
    u = push(raw_path)  # the raw table's horizontal faces feel its noisy alpha_x(0, 90)
    assert abs(u.force[0]) > 1e-4 * u.force[2]
