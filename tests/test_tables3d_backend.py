"""3D tables in the table backend, and the symmetries of the 3D plate law they rely on.

The symmetries (rft.tables.symmetry3d) are checked against the 3D-RFT law of ``rft3d`` applied
to the plate's leading face (solvers.sweep.synthetic.rft3d_case), an independent law that is a
function of the plate and the motion only; the solver's own plate is checked in
tests/test_plasticity3d.py (S1) and by the script in solvers/sweep/README.md.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from _table_helpers import MEDIUM, leading_elements, rft3d_table
from rft.tables.symmetry3d import MIRROR, canonical, fold_angles, grid_plan
from solvers.sweep.synthetic import rft3d_case

H = math.pi / 2


def law(b, g, p):
    return np.array(rft3d_case(b, g, p, **MEDIUM)["alpha"])


@pytest.fixture(scope="module")
def table10(tmp_path_factory):
    path = tmp_path_factory.mktemp("t3") / "rft3d10.h5"
    return (path, *rft3d_table(path, step=10.0, psi_step=10.0))


# ------------------------------------------------------------------ symmetries of the law

def test_the_plate_law_obeys_each_stated_symmetry():
    rng = np.random.default_rng(0)
    scale = np.abs(law(0.0, H, 0.0)).max()
    for b, g, p in rng.uniform(-H, H, (200, 3)):
        close = dict(rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(law(b, g, -p), MIRROR @ law(b, g, p), **close)       # S1
        np.testing.assert_allclose(law(b, g, H), law(-b, g, -H), **close)               # S2
        np.testing.assert_allclose(law(-H, g, p), law(H, g, p), **close)                # S3
        for vertical in (H, -H):                                                         # S4
            c, s = math.cos(p), math.sin(p)
            at0 = law(b, vertical, 0.0)
            np.testing.assert_allclose(law(b, vertical, p),
                                       [at0[0] * c, at0[0] * s, at0[2]], **close)
            np.testing.assert_allclose(law(-b, vertical, 0.0), [-at0[0], -at0[1], at0[2]],
                                       **close)
        np.testing.assert_allclose(law(0.0, g, p), law(0.0, g, 0.0), **close)           # A


def test_a_law_without_the_mirror_is_caught():
    """The check above can fail: a law with an alpha_y that does not flip with psi."""
    def broken(b, g, p):
        return law(b, g, p) + np.array([0.0, 1e4, 0.0])
    b, g, p = 0.3, 0.4, 0.5
    assert np.abs(broken(b, g, -p) - MIRROR @ broken(b, g, p)).max() > 1e3


def test_canonical_and_fold_carry_the_law_back():
    rng = np.random.default_rng(1)
    scale = np.abs(law(0.0, H, 0.0)).max()
    for b, g, p in rng.uniform(-H, H, (200, 3)):
        for case in ((b, g, p), (b, H, p), (-H, g, p), (b, g, -H), (0.0, g, p)):
            target, T = canonical(*case)
            np.testing.assert_allclose(law(*case), T @ law(*target), rtol=0, atol=1e-9 * scale)
    for angles in rng.uniform(-8, 8, (200, 3)):
        b, g, p, T = fold_angles(*angles)
        assert max(abs(b), abs(g), abs(p)) <= H + 1e-12
        np.testing.assert_allclose(law(*angles), T @ law(b, g, p), rtol=0, atol=1e-9 * scale)


def test_grid_plan_counts_and_fills_a_table_exactly():
    from rft.tables.schema import angle_grid, psi_grid

    beta, gamma = angle_grid(15, 15)
    plan = grid_plan(beta, gamma, psi_grid(15))
    assert len(plan.source) == 13 * 13 * 7 and len(plan.computed) == 817  # module docstring
    beta, gamma = angle_grid(30, 30)
    psi = psi_grid(30)
    plan = grid_plan(beta, gamma, psi)
    assert len(plan.source) == 196 and len(plan.computed) == 103
    assert len(grid_plan(beta, gamma, np.radians([-90, -60, -30, 0, 30, 60, 90])).computed) == 103
    values = {c: law(beta[c[0]], gamma[c[1]], psi[c[2]]) for c in plan.source}
    for cell, (src, T) in plan.source.items():
        np.testing.assert_allclose(values[cell], T @ values[src], rtol=0, atol=1e-6)
    for cell, P in plan.projector.items():  # what a symmetry forces to zero is zero in the law
        np.testing.assert_allclose(P @ values[cell], values[cell], rtol=0, atol=1e-6)
    zero_y = [c for c, P in plan.projector.items() if P[1, 1] == 0.0]
    assert all(psi[c[2]] == 0.0 or abs(beta[c[0]]) == H or abs(gamma[c[1]]) == H
               or beta[c[0]] == 0.0 for c in zero_y)


def test_grid_plan_needs_a_symmetric_beta_axis():
    from rft.tables.schema import psi_grid

    beta = np.radians([-90, -30, 0, 45, 90])
    with pytest.raises(ValueError, match="beta symmetric about 0"):
        grid_plan(beta, np.radians([-90, 0, 90]), psi_grid(45))


# ------------------------------------------------------------------ the backend

def _reference(table, normals, velocities):
    """Slow numpy oracle of a 3D table backend: rft.angles' angles and frame, psi < 0 by the
    mirror, scipy's trilinear interpolation, the mean of both sides on beta's sign cut."""
    from scipy.interpolate import RegularGridInterpolator

    from rft.angles import element_angles, local_frame, on_beta_cut

    interp = RegularGridInterpolator((table.beta, table.gamma, table.psi), table.alpha)

    def lookup(b, g, p):
        flip = np.where(p < 0, -1.0, 1.0)
        out = interp(np.column_stack([b, g, np.abs(p)]))
        out[:, 1] *= flip
        return out

    beta, gamma, psi = element_angles(normals, velocities)
    r_hat, theta_hat, z_hat = local_frame(normals, velocities)
    a = lookup(beta, gamma, psi)
    cut = on_beta_cut(normals, velocities)
    a = np.where(cut[:, None], 0.5 * (a + lookup(-beta, gamma, -psi)), a)
    return -a[:, :1] * r_hat - a[:, 1:2] * theta_hat + a[:, 2:] * z_hat


def test_grid_values_and_the_mirrored_half(table10):
    from rft.backends.table import TableBackend

    path, beta, gamma, psi, values = table10
    backend = TableBackend(path)
    assert backend.is3d
    b, g, p = np.meshgrid(beta, gamma, psi, indexing="ij")
    got = np.stack(backend.rfp(b, g, psi=p), axis=-1)
    np.testing.assert_allclose(got, values, rtol=0, atol=1e-9 * np.abs(values).max())
    mirrored = np.stack(backend.rfp(b, g, psi=-p), axis=-1)
    np.testing.assert_allclose(mirrored, values * [1, -1, 1], rtol=0,
                               atol=1e-9 * np.abs(values).max())


def test_rfp_matches_scipy_between_grid_points_and_folds_any_angle(table10):
    from scipy.interpolate import RegularGridInterpolator

    from rft.backends.table import TableBackend

    path, beta, gamma, psi, values = table10
    backend = TableBackend(path)
    rng = np.random.default_rng(4)
    b, g = rng.uniform(-H, H, (2, 3000))
    p = rng.uniform(0, H, 3000)
    expected = RegularGridInterpolator((beta, gamma, psi), values)(np.column_stack([b, g, p]))
    got = np.stack(backend.rfp(b, g, psi=p), axis=-1)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9 * np.abs(values).max())
    for angles in rng.uniform(-8, 8, (100, 3)):
        fb, fg, fp, T = fold_angles(*angles)
        np.testing.assert_allclose(np.array(backend.rfp(*angles[:2], psi=angles[2])),
                                   T @ np.array(backend.rfp(fb, fg, psi=fp)), rtol=0,
                                   atol=1e-9 * np.abs(values).max())


def test_alpha_matches_the_numpy_reference(table10):
    from rft.backends.table import TableBackend
    from rft.tables.schema import read_table

    path = table10[0]
    backend = TableBackend(path)
    n, v = leading_elements(5000, np.random.default_rng(5))
    # elements on beta's sign cut: the normal's horizontal part perpendicular to the motion
    n[:50] = np.column_stack([np.zeros(50), np.full(50, 0.6), np.full(50, -0.8)])
    v[:50] = np.column_stack([np.ones(50), np.zeros(50), np.full(50, -0.5)])
    expected = _reference(read_table(path), n, v)
    np.testing.assert_allclose(backend.alpha(n, v), expected, rtol=0,
                               atol=1e-9 * np.abs(expected).max())


def test_converges_to_the_law_it_tabulates(tmp_path):
    """Trilinear interpolation is second order: the median error against rft3d itself falls by
    (15/10)^2 = 2.25 from a 15 to a 10 deg grid (measured 2.36; rft3d's own jumps, e.g. at
    n_z = 0, keep the largest errors from converging, so the median is compared)."""
    from rft.backends.rft3d import RFT3D
    from rft.backends.table import TableBackend

    n, v = leading_elements(4000, np.random.default_rng(3))
    exact = RFT3D(mu=MEDIUM["mu_c"], rho_c=MEDIUM["rho_c"], g=MEDIUM["g"]).alpha(n, v)
    medians = []
    for step in (15.0, 10.0):
        rft3d_table(tmp_path / f"t{step:g}.h5", step=step, psi_step=step)
        got = TableBackend(tmp_path / f"t{step:g}.h5").alpha(n, v)
        medians.append(np.median(np.linalg.norm(got - exact, axis=1)) / np.abs(exact).max())
    assert medians[1] < 0.006
    assert 1.8 < medians[0] / medians[1] < 3.0, medians


def test_mirror_image_elements_get_mirror_image_tractions(table10):
    from rft.backends.table import TableBackend

    backend = TableBackend(table10[0])
    rng = np.random.default_rng(6)
    n, v = leading_elements(2000, rng)
    v[:, 1] = 0.0  # motion in the x-z plane; mirror y -> -y
    keep = (np.einsum("ij,ij->i", n, v) > 1e-6) & (np.abs(v[:, 0]) > 1e-6)
    n, v = n[keep], v[keep]
    a, m = backend.alpha(n, v), backend.alpha(n * [1, -1, 1], v)
    np.testing.assert_allclose(m, a * [1, -1, 1], rtol=0, atol=1e-9 * np.abs(a).max())


def test_a_square_plate_through_the_engine(table10):
    """The issue's 5 cm square plate 5 cm deep: pushed straight down (a grid case) the 3D table
    of the rft3d plate law gives rft3d's force; dragged obliquely in the x-z plane it feels no
    sideways force, and turned by 30 deg about z its force turns with it."""
    import trimesh

    import rft
    from rft.pose import rotation_about

    plate = rft.Body(trimesh.creation.box(extents=(0.05, 0.05, 0.002)))
    table = rft.get_backend("table", path=str(table10[0]))
    exact = rft.get_backend("rft3d", mu=MEDIUM["mu_c"], rho_c=MEDIUM["rho_c"], g=MEDIUM["g"])
    down = dict(position=(0.0, 0.0, -0.05), velocity=(0.0, 0.0, -0.01))
    np.testing.assert_allclose(rft.wrench(plate, table, **down).force,
                               rft.wrench(plate, exact, **down).force, rtol=1e-9, atol=1e-12)
    oblique = dict(position=(0.0, 0.0, -0.05), velocity=(0.01, 0.0, -0.004))
    f = rft.wrench(plate, table, **oblique).force
    assert abs(f[1]) < 1e-9 * np.abs(f).max() and np.abs(f).max() > 1.0
    R = rotation_about((0.0, 0.0, 1.0), math.radians(30.0))
    turned = rft.wrench(plate, table, position=(0.0, 0.0, -0.05), rotation=R,
                        velocity=R @ np.array([0.01, 0.0, -0.004])).force
    np.testing.assert_allclose(turned, R @ f, rtol=0, atol=1e-9 * np.abs(f).max())


def test_3d_tables_refuse_cubic_and_name_missing_cases(tmp_path):
    from rft.backends.table import TableBackend
    from rft.tables.schema import TableWriter, angle_grid, create_table, psi_grid

    path = tmp_path / "t.h5"
    rft3d_table(path, step=45.0, psi_step=45.0)
    with pytest.raises(ValueError, match="3D table.*trilinear.*method='linear'"):
        TableBackend(path, method="cubic")
    part = tmp_path / "part.h5"
    beta, gamma = angle_grid(45, 45)
    psi = psi_grid(45)
    create_table(part, beta, gamma, psi=psi, medium=MEDIUM, settings={})
    with TableWriter(part) as w:
        for cell in np.ndindex(5, 5, 3):
            if cell[2] < 2:  # psi = 90 deg pending
                w.done(*cell, alpha=law(beta[cell[0]], gamma[cell[1]], psi[cell[2]]))
    backend = TableBackend(part, allow_incomplete=True)
    inside = backend.alpha([0.0, 0.0, -1.0], [0.3, 0.0, -1.0])  # psi = 0: all there
    assert np.all(np.isfinite(inside))
    with pytest.raises(ValueError, match=r"missing from .*psi = 9\d\.\d deg"):
        backend.alpha([0.0, 0.6, -0.8], [1.0, 0.0, -0.5])  # on beta's cut: psi = 90
