"""Tests of the regularised-Stokeslet rigid-body solver (solvers.stokes).

Coarse meshes throughout (the whole file runs in well under a minute). The bounds quoted
are the measured errors at these resolutions plus a margin; the convergence study
(solvers/stokes/studies/convergence.py) shows they shrink under refinement.
"""

import warnings

import numpy as np
import pytest
import trimesh

from solvers.stokes import (StokesError, StokesProblem, resistance_matrix,
                            solve_rigid_motion, superposition_test)
from solvers.stokes import _kernels, meshes
from solvers.stokes.solver import SELF_GAUSS_POINTS

ETA = 1.7


# ----------------------------------------------------------------------------- oracles
def naive_stokeslet(r, eps):
    """Regularised Stokeslet (3, 3) at separation r (3,), written out term by term."""
    S = np.zeros((3, 3))
    d2 = r @ r + eps**2
    for i in range(3):
        for j in range(3):
            S[i, j] = ((r @ r + 2 * eps**2) / d2**1.5 if i == j else 0.0) + r[i] * r[j] / d2**1.5
    return S


def naive_self_integral(c, tri, eps, order=48):
    """Integral of S^eps(c - y) over triangle ``tri`` (3, 3) containing c.

    Each sub-triangle (c, va, vb) is mapped from the unit square with a Duffy transform
    y = c + s (va - c) + s t (vb - va), Jacobian s |(va - c) x (vb - va)|, which removes
    the 1/r singularity at c; then a tensor Gauss-Legendre rule, point by point. An
    independent check of the kernel's polar formula.
    """
    nodes, weights = np.polynomial.legendre.leggauss(order)
    nodes, weights = 0.5 * (nodes + 1), 0.5 * weights
    out = np.zeros((3, 3))
    for k in range(3):
        va, vb = tri[k], tri[(k + 1) % 3]
        jac = np.linalg.norm(np.cross(va - c, vb - va))
        for s, ws in zip(nodes, weights):
            for t, wt in zip(nodes, weights):
                y = c + s * (va - c) + s * t * (vb - va)
                out += naive_stokeslet(c - y, eps) * s * jac * ws * wt
    return out


def naive_subdivided(x, tri, m, eps):
    """m x m sub-triangle centroid rule, by explicit enumeration of the sub-triangles."""
    v0, v1, v2 = tri
    area = 0.5 * np.linalg.norm(np.cross(v1 - v0, v2 - v0))
    out = np.zeros((3, 3))
    count = 0
    for a in range(m):
        for b in range(m - a):
            corners = [(a, b), (a + 1, b), (a, b + 1)]
            subs = [corners]
            if a + b <= m - 2:
                subs.append([(a + 1, b), (a, b + 1), (a + 1, b + 1)])
            for sub in subs:
                s, t = np.mean(sub, axis=0) / m
                y = v0 + s * (v1 - v0) + t * (v2 - v0)
                out += naive_stokeslet(x - y, eps) * area / m**2
                count += 1
    assert count == m * m
    return out


def naive_matrix(problem):
    """The solver's matrix rebuilt with Python loops over (collocation point, element)."""
    n = problem.n_faces
    A = np.zeros((3 * n, 3 * n))
    for i in range(n):
        x = problem.centroids[i]
        for j in range(n):
            tri = problem.triangles[j]
            if i == j:
                block = naive_self_integral(x, tri, problem.eps, order=24)
            else:
                d = np.linalg.norm(x - problem.centroids[j])
                m = _kernels._subdivision_level(d, problem.sizes[j], problem.near_factor,
                                                problem.max_level)
                block = naive_subdivided(x, tri, m, problem.eps)
            if problem.free_surface_z is not None:
                image = tri.copy()
                image[:, 2] = 2 * problem.free_surface_z - image[:, 2]
                d = np.linalg.norm(x - image.mean(axis=0))
                m = _kernels._subdivision_level(d, problem.sizes[j], problem.near_factor,
                                                problem.max_level)
                block = block + naive_subdivided(x, image, m, problem.eps) @ np.diag([1, 1, -1])
            A[3 * i:3 * i + 3, 3 * j:3 * j + 3] = block
    return A / (8 * np.pi * problem.eta)


# ----------------------------------------------------------------------------- kernel
@pytest.mark.parametrize("eps", [0.0, 0.02, 0.3])
def test_self_integral_matches_duffy_quadrature(eps):
    tri = np.array([[0.0, 0.0, 0.0], [1.0, 0.1, 0.2], [0.3, 0.9, -0.4]])
    c = tri.mean(axis=0)
    fast = np.zeros((3, 3))
    gx, gw = np.polynomial.legendre.leggauss(SELF_GAUSS_POINTS)
    _kernels._self_element_integral(fast, c, tri[0], tri[1], tri[2], eps, gx, gw)
    np.testing.assert_allclose(fast, naive_self_integral(c, tri, eps), rtol=1e-6, atol=1e-6)


def test_self_integral_slender_triangle():
    """Aspect ratio 20 (rim cells of graded plates): the Duffy oracle needs order ~200."""
    tri = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 0.05, 0.0]])
    c = tri.mean(axis=0)
    fast = np.zeros((3, 3))
    gx, gw = np.polynomial.legendre.leggauss(SELF_GAUSS_POINTS)
    _kernels._self_element_integral(fast, c, tri[0], tri[1], tri[2], 0.0, gx, gw)
    np.testing.assert_allclose(fast, naive_self_integral(c, tri, 0.0, order=200), rtol=1e-5,
                               atol=1e-5)


@pytest.mark.parametrize("surface", [None, 0.9])
def test_assembled_matrix_matches_python_loops(surface):
    mesh = meshes.sphere(0.5, 0)   # 20 faces
    problem = StokesProblem(mesh, ETA, free_surface_z=surface, eps_rel=0.02)
    np.testing.assert_allclose(problem.assemble(), naive_matrix(problem), rtol=1e-6,
                               atol=1e-9)


def test_field_velocity_matches_python_loops():
    mesh = meshes.square_plate(0.3, 2)
    problem = StokesProblem(mesh, ETA, free_surface_z=0.2)
    rng = np.random.default_rng(3)
    density = rng.normal(size=(problem.n_faces, 3))
    points = np.array([[0.05, 0.02, 0.03], [0.4, -0.1, -0.2], [0.0, 0.0, 0.2]])
    expected = np.zeros_like(points)
    for p, x in enumerate(points):
        for j, tri in enumerate(problem.triangles):
            image = tri * [1, 1, -1] + [0, 0, 2 * 0.2]
            blocks = []
            for t, sign in ((tri, 1.0), (image, -1.0)):
                d = np.linalg.norm(x - t.mean(axis=0))
                m = _kernels._subdivision_level(d, problem.sizes[j], problem.near_factor,
                                                problem.max_level)
                blocks.append(naive_subdivided(x, t, m, problem.eps) @ np.diag([1, 1, sign]))
            expected[p] += (blocks[0] + blocks[1]) @ density[j]
    expected /= 8 * np.pi * ETA
    np.testing.assert_allclose(problem.velocity_at(points, density), expected, rtol=1e-10,
                               atol=1e-13)


# ----------------------------------------------------------------------------- exact drag
def test_sphere_drag_coarse():
    """320 faces: measured -1.2 % (O(h^2): -4.8 %, -1.2 %, -0.27 % at 80/320/1280 faces)."""
    a, U = 0.3, 0.7
    force = solve_rigid_motion(meshes.sphere(a, 2), [0, 0, U], eta=ETA).force
    exact = 6 * np.pi * ETA * a * U
    assert abs(-force[2] / exact - 1) < 0.02
    assert np.allclose(force[:2], 0, atol=1e-9 * exact)


def test_disk_broadside_and_edgewise_coarse():
    """384 faces (8 graded rings): measured -0.58 % broadside, -0.55 % edgewise."""
    a, U = 0.4, 1.3
    problem = StokesProblem(meshes.disk(a, 8), ETA)
    broadside = problem.solve([0, 0, U]).force
    edgewise = problem.solve([U, 0, 0]).force
    assert abs(-broadside[2] / (16 * ETA * a * U) - 1) < 0.01
    assert abs(-edgewise[0] / (32 / 3 * ETA * a * U) - 1) < 0.01


def test_sphere_resistance_matrix_isotropic_symmetric():
    a = 0.5
    R = resistance_matrix(meshes.sphere(a, 2), eta=ETA)
    K, C, W = R[:3, :3], R[3:, :3], R[3:, 3:]
    k_exact, w_exact = 6 * np.pi * ETA * a, 8 * np.pi * ETA * a**3
    # icosphere: the translation block is isotropic to ~1e-3 (mesh anisotropy)
    np.testing.assert_allclose(K, np.mean(np.diag(K)) * np.eye(3), atol=2e-3 * k_exact)
    np.testing.assert_allclose(W, np.mean(np.diag(W)) * np.eye(3), atol=2e-3 * w_exact)
    assert abs(np.mean(np.diag(K)) / k_exact - 1) < 0.02
    # rotation is the more sensitive to the inscribed polyhedron (arm^3): measured -3.9 %
    assert abs(np.mean(np.diag(W)) / w_exact - 1) < 0.05
    assert np.abs(C).max() < 1e-3 * k_exact * a
    np.testing.assert_allclose(R, R.T, atol=2e-3 * k_exact * max(a, a**2))
    assert np.all(np.linalg.eigvalsh(0.5 * (R + R.T)) > 0)


def test_rigid_velocity_reference_point_transfer():
    """Torque about p' and velocity of p' transform as rigid-body kinematics say."""
    mesh = meshes.v_intruder(0.2, 135, 20, "vertical", n=3)
    problem = StokesProblem(mesh, ETA)
    v, w = np.array([0.3, -0.2, 0.5]), np.array([0.4, 0.1, -0.7])
    p0, p1 = np.zeros(3), np.array([0.05, -0.1, 0.2])
    r0 = problem.solve(v, w, p0)
    r1 = problem.solve(v + np.cross(w, p1 - p0), w, p1)
    np.testing.assert_allclose(r1.force, r0.force, rtol=1e-10)
    np.testing.assert_allclose(r1.torque, r0.torque - np.cross(p1 - p0, r0.force),
                               rtol=1e-9, atol=1e-12)


# ----------------------------------------------------------------------------- symmetry
def test_mirrored_motion_gives_mirrored_force():
    """Reflect body and motion through y = 0: force reflects, torque (a pseudovector)
    reflects with an extra sign."""
    wings = meshes.v_intruder(0.2, 135, 25, "horizontal", n=3)
    M = np.diag([1.0, -1.0, 1.0])
    mirrored = [trimesh.Trimesh(w.vertices @ M, w.faces[:, ::-1], process=False) for w in wings]
    v, w = np.array([1.0, 0.4, -0.3]), np.array([0.2, -0.5, 0.3])
    a = solve_rigid_motion(wings, v, w, eta=ETA)
    b = solve_rigid_motion(mirrored, M @ v, -(M @ w), eta=ETA)
    # reversing the faces reverses the self-element Gauss nodes: agreement to the
    # angular quadrature's accuracy (~1e-7), not to round-off
    np.testing.assert_allclose(b.force, M @ a.force, rtol=1e-5, atol=1e-8)
    np.testing.assert_allclose(b.torque, -(M @ a.torque), rtol=1e-5, atol=1e-8)


def test_vertical_v_has_no_lateral_force():
    wings = meshes.v_intruder(0.2, 135, 40, "vertical", n=3)
    f = solve_rigid_motion(wings, [1, 0, 0], eta=ETA).force
    # exact by symmetry up to the self-element angular quadrature (~1e-7 on the
    # mirror-reversed rim triangles)
    assert abs(f[1]) < 1e-6 * np.linalg.norm(f)


# ----------------------------------------------------------------------------- free surface
def _solved_near_surface():
    mesh = meshes.v_intruder(0.2, 135, 30, "horizontal", n=3, center=(0, 0, -0.15))
    problem = StokesProblem(mesh, ETA, free_surface_z=0.0)
    result = problem.solve([1.0, 0.3, 0.6], [0.5, -0.2, 0.3], origin=(0, 0, -0.15))
    return problem, result


def test_image_system_free_surface_conditions():
    """On z = h: u_z = 0 and zero shear (u_x, u_y even about the plane, u_z odd)."""
    problem, result = _solved_near_surface()
    xy = np.array([[x, y] for x in np.linspace(-0.4, 0.4, 7) for y in np.linspace(-0.4, 0.4, 7)])
    on = np.column_stack([xy, np.zeros(len(xy))])
    density = -result.traction
    u_on = problem.velocity_at(on, density)
    scale = np.abs(u_on).max()
    assert scale > 0.05
    assert np.abs(u_on[:, 2]).max() < 1e-12 * scale
    d = 1e-3
    u_up = problem.velocity_at(on + [0, 0, d], density)
    u_dn = problem.velocity_at(on - [0, 0, d], density)
    np.testing.assert_allclose(u_up[:, :2], u_dn[:, :2], atol=1e-12 * scale)
    np.testing.assert_allclose(u_up[:, 2], -u_dn[:, 2], atol=1e-12 * scale)
    # one-sided shear from inside the fluid: O(d) (second derivative), not O(1)
    shear = (u_on[:, :2] - u_dn[:, :2]) / d
    assert np.abs(shear).max() < 0.05 * scale / 0.15


def test_sphere_below_free_surface_matches_reflections():
    """Sphere at depth D = 5a: F / 6 pi eta a U = 1 / (1 + 3a/8D) parallel and
    1 / (1 - 3a/4D) perpendicular to leading order (method of reflections, O((a/D)^3)
    corrections ~ 1 %); compared relative to the same mesh unbounded."""
    a, D = 0.2, 1.0
    mesh = meshes.sphere(a, 2, center=(0, 0, -D))
    free = StokesProblem(mesh, ETA, free_surface_z=0.0)
    unbounded = StokesProblem(mesh, ETA)
    par = free.solve([1, 0, 0]).force[0] / unbounded.solve([1, 0, 0]).force[0]
    perp = free.solve([0, 0, 1]).force[2] / unbounded.solve([0, 0, 1]).force[2]
    assert abs(par * (1 + 3 * a / (8 * D)) - 1) < 0.01
    assert abs(perp * (1 - 3 * a / (4 * D)) - 1) < 0.015


# ----------------------------------------------------------------------------- superposition
def test_one_part_has_zero_superposition_error():
    mesh = meshes.square_plate(0.2, 3)
    result = superposition_test([mesh], [1, 0.2, 0.5], [0.1, 0, 0.3], eta=ETA)
    assert result.error < 1e-12


def test_part_forces_sum_to_total():
    wings = meshes.v_intruder(0.2, 135, 10, "vertical", n=3)
    r = solve_rigid_motion(wings, [1, 0, 0.3], [0, 1, 0], eta=ETA)
    scale = np.linalg.norm(r.force)
    np.testing.assert_allclose(r.part_forces.sum(axis=0), r.force, atol=1e-12 * scale)
    np.testing.assert_allclose(r.part_torques.sum(axis=0), r.torque, atol=1e-12 * scale)


def test_far_apart_parts_add_to_order_a_over_distance():
    """Two spheres of radius a moving together at separation D interact through their
    Stokeslets: each sees a co-moving flow of (3/4)(a/D)(1 + cos^2) U, so the superposition
    error is about 3a/(2D) for motion along the line of centres -- it vanishes like a/D,
    not faster. Bound: error < 2 a / D and error * D constant to 10 %."""
    a = 0.1
    errors = []
    for D in (3.0, 6.0):
        parts = [meshes.sphere(a, 1, center=(-D / 2, 0, 0)),
                 meshes.sphere(a, 1, center=(D / 2, 0, 0))]
        err = superposition_test(parts, [1, 0, 0], eta=ETA).error
        assert err < 2 * a / D
        errors.append(err * D)
    assert abs(errors[1] / errors[0] - 1) < 0.1


# ----------------------------------------------------------------------------- bad input
def test_bad_input_is_rejected():
    good = meshes.square_plate(0.2, 2)
    with pytest.raises(StokesError, match="eta"):
        StokesProblem(good, 0.0)
    with pytest.raises(StokesError, match="eta"):
        StokesProblem(good, -1.0)
    with pytest.raises(StokesError, match="eta"):
        StokesProblem(good, float("nan"))
    nan_mesh = good.copy()
    nan_mesh.vertices[3, 1] = np.nan
    with pytest.raises(StokesError, match="NaN"):
        StokesProblem(nan_mesh, ETA)
    degenerate = trimesh.Trimesh(
        np.vstack([good.vertices, good.vertices[:1]]),
        np.vstack([good.faces, [[0, len(good.vertices), 1]]]), process=False)
    with pytest.raises(StokesError, match="degenerate"):
        StokesProblem(degenerate, ETA)
    with pytest.raises(StokesError, match="non-empty"):
        StokesProblem(trimesh.Trimesh(np.zeros((0, 3)), np.zeros((0, 3), dtype=int)), ETA)
    with pytest.raises(StokesError, match="empty"):
        StokesProblem([], ETA)
    with pytest.raises(StokesError, match="crosses the free surface"):
        StokesProblem(meshes.sphere(0.5, 1), ETA, free_surface_z=0.2)
    with pytest.raises(StokesError, match="lie in the free surface"):
        StokesProblem(good, ETA, free_surface_z=0.0)
    problem = StokesProblem(good, ETA)
    with pytest.raises(StokesError, match="velocity"):
        problem.solve([np.nan, 0, 0])
    with pytest.raises(StokesError, match="shape"):
        problem.solve([1, 0])
    with pytest.raises(StokesError, match="GiB"):
        StokesProblem(good, ETA, max_matrix_bytes=1000)


def test_body_touching_the_surface_is_allowed():
    """A vertical plate with its top edge on the surface (the seed's garden hoe)."""
    plate = meshes.square_plate(0.2, 3)
    plate.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
    plate.apply_translation([0, 0, -0.1 - plate.vertices[:, 2].max() + 0.1])
    assert abs(plate.vertices[:, 2].max()) < 1e-12
    problem = StokesProblem(plate, ETA, free_surface_z=0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = problem.solve([0, 1, 0])          # tangent to the surface: well posed
    assert np.all(np.isfinite(r.force)) and r.force[1] < 0
    # moving down at the contact line: the flat surface cannot follow (force diverges)
    with pytest.warns(RuntimeWarning, match="contact points move normal"):
        problem.solve([0, 1, -0.5])


def test_image_equals_mirror_doubled_body():
    """Body under a free-slip plane = half of body + its mirror image in unbounded fluid
    for motions parallel to the plane (the mirror of a tangent motion is the same motion)."""
    wings = meshes.v_intruder(0.2, 135, 20, "horizontal", n=3, center=(0, 0, -0.2))
    mirrored = [trimesh.Trimesh(w.vertices * [1, 1, -1], w.faces[:, ::-1], process=False)
                for w in wings]
    v = np.array([1.0, -0.4, 0.0])
    half = solve_rigid_motion(wings, v, eta=ETA, free_surface_z=0.0, eps=1e-4)
    doubled = solve_rigid_motion(wings + mirrored, v, eta=ETA, eps=1e-4)
    np.testing.assert_allclose(half.force[:2], 0.5 * doubled.force[:2], rtol=1e-5)
    np.testing.assert_allclose(half.force[:2], doubled.part_forces[:2].sum(axis=0)[:2],
                               rtol=1e-5)


def test_leading_surface_classification():
    """Apex-first V: both wings lead; pitched 90 deg one wing is behind the other."""
    assert meshes.wings_both_leading(135, 0)
    assert meshes.wings_both_leading(135, 180)       # opening first: still no shadowing
    assert not meshes.wings_both_leading(135, 90)
    assert not meshes.wings_both_leading(180, 90)    # flat pair edge-on, in tandem
    assert meshes.wings_both_leading(180, 45)
