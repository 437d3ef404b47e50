"""3D plasticity MPM: each kernel against a slow numpy reference, the shared constitutive update,
geostatic equilibrium, and the plane-strain limit against the 2D solver."""

import numpy as np
import pytest

from solvers.plasticity import GLASS_BEADS, InputError
from solvers.plasticity import kernels as K
from solvers.plasticity import kernels3d as K3
from solvers.plasticity.shapes3d import Box, Plate3D, rotation_xz
from solvers.plasticity.simulation3d import Bed3D, Intruder3D, Simulation3D

import plasticity_naive as naive

DX = 0.01
CELLS = (5, 4, 4)  # a small grid laid out as Simulation3D lays it out: 3 ghost layers
SHAPE = tuple(c + 7 for c in CELLS)
ORIGIN = np.full(3, -3 * DX)
WALLS = np.array([3, 3 + CELLS[0], 3, 3 + CELLS[1], 3], np.int64)
NO_BODIES = (np.zeros((0, 3)), np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros((0, 3)),
             np.zeros((0, 3, 3)), np.zeros((0, 3)), np.zeros(0, np.int64), np.zeros(0, np.int64),
             np.zeros((0, 8)), np.zeros(0))


def _random_rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def _points(rng, n):
    return rng.uniform(0, 1, (n, 3)) * np.array(CELLS) * DX


def _sym6(S):
    return np.array([S[0, 0], S[1, 1], S[2, 2], S[1, 2], S[0, 2], S[0, 1]])


def _full(s6):
    sxx, syy, szz, syz, sxz, sxy = s6
    return np.array([[sxx, sxy, sxz], [sxy, syy, syz], [sxz, syz, szz]])


def test_stress_update_matches_naive_3x3():
    """The one constitutive update both solvers call, against full 3x3 tensor algebra."""
    rng = np.random.default_rng(11)
    bulk, shear, mu = 2e6, 1.2e6, 0.38
    n_plastic = 0
    for _ in range(300):
        P0 = rng.uniform(100, 1e4)
        A = rng.normal(0, 0.3 * P0, (3, 3))
        S = -P0 * np.eye(3) + 0.5 * (A + A.T)
        L = rng.normal(0, 1.0, (3, 3))
        J = np.exp(-rng.uniform(-2e-3, 6e-3))
        *s_new, plastic = K._stress_update(*_sym6(S), *L.ravel(), J, 1e-4, bulk, shear, mu)
        n_plastic += plastic
        ref = naive.constitutive_point3(S, L, J, 1e-4, bulk, shear, mu)
        np.testing.assert_allclose(s_new, _sym6(ref), rtol=1e-10, atol=1e-9 * P0)
    assert 30 < n_plastic < 300  # both branches exercised


def test_p2g_matches_naive():
    rng = np.random.default_rng(12)
    n = 200
    x = _points(rng, n)
    x = x[np.argsort(x[:, 0])]  # sorted by x, as the driver sorts them: each block a slab
    v, C = rng.normal(0, 1, (n, 3)), rng.normal(0, 5, (n, 3, 3))
    mass, vol = rng.uniform(0.5, 2, n), rng.uniform(0.5, 2, n) * 1e-6
    stress = rng.normal(0, 1e3, (n, 6))
    dt = 1e-4
    blocks = 3  # the per-block buffers, their slabs (NaN outside) and the reduction are checked
    grid = np.zeros(SHAPE + (4,))
    v_star = np.zeros(SHAPE + (4,))  # v_star and a zero lane
    grid1 = np.zeros(SHAPE + (K3.F1_SIZE,))
    none = NO_BODIES
    K3._p2g(x, v, C, mass, vol, np.ones(n), stress, ORIGIN, DX, dt, blocks, grid, v_star,
            np.full((blocks,) + SHAPE + (K3.BUF_CHANNELS,), np.nan),
            np.zeros((blocks, 2), np.int64), none, np.zeros(0), (0,) * 6,
            np.zeros(n, np.int64), grid1, np.zeros((blocks,) + SHAPE + (K3.F1_SIZE,)))
    ref_m, ref_p, ref_vs = naive.p2g_3d(x, v, C, mass, vol, stress, ORIGIN, DX, dt, SHAPE)
    np.testing.assert_allclose(grid[..., 0], ref_m, rtol=0, atol=1e-13 * mass.sum())
    np.testing.assert_allclose(grid[..., 1:], ref_p, rtol=0, atol=1e-12 * np.abs(ref_p).max())
    np.testing.assert_allclose(v_star[..., :3], ref_vs, rtol=1e-10, atol=1e-12)
    assert np.all(v_star[..., 3] == 0.0)


def test_g2p_matches_naive():
    rng = np.random.default_rng(13)
    n = 150
    x = _points(rng, n)
    v = rng.normal(0, 1, (n, 3))
    grid = np.zeros(SHAPE + (4,))
    grid[..., 1:] = rng.normal(0, 1, SHAPE + (3,))
    v_star = np.zeros(SHAPE + (4,))  # v_star and a zero lane
    v_star[..., :3] = rng.normal(0, 1, SHAPE + (3,))
    flip, dt = 0.99, 1e-3
    ref_v, ref_C, ref_x, ref_dlogJ = naive.g2p_3d(x, v, grid[..., 1:], v_star[..., :3], flip,
                                                  ORIGIN, DX, dt)
    C, dlogJ, status = np.zeros((n, 3, 3)), np.zeros(n), np.zeros((2, 4))
    none = NO_BODIES
    K3._g2p(x, v, C, dlogJ, grid, v_star, flip, ORIGIN, DX, dt, 2, ORIGIN + DX,
            ORIGIN + (np.array(SHAPE) - 2) * DX, status, np.zeros(n, np.int64),
            np.zeros(SHAPE + (K3.F1_SIZE,)), none, np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0))
    np.testing.assert_allclose(v, ref_v, rtol=0, atol=1e-12)
    np.testing.assert_allclose(C, ref_C, rtol=0, atol=1e-9)
    np.testing.assert_allclose(x, ref_x, rtol=0, atol=1e-15)
    np.testing.assert_allclose(dlogJ, ref_dlogJ, rtol=1e-9, atol=1e-14)
    assert status[:, 1].sum() == 0 and status[:, 2].sum() == 0


def test_wall_fold_equals_explicit_mirror_images():
    """Folding the ghost nodes at the four side walls and the floor gives what the mirror
    images of the points (edges and corners included) would put on the real nodes."""
    rng = np.random.default_rng(14)
    n = 300
    x, v, mass = _points(rng, n), rng.normal(0, 1, (n, 3)), rng.uniform(0.5, 2, n)
    m, p = naive.scatter_mass_momentum(x, v, mass, ORIGIN, DX, SHAPE)
    grid = np.concatenate([m[..., None], p], axis=-1)
    K3._fold_walls(grid, WALLS, K3.MAIN_AXIS)
    W, B = CELLS[0] * DX, CELLS[1] * DX
    xi, vi, mi = naive.mirror_images(x, v, mass, 0.0, W, 0.0, y_lo=0.0, y_hi=B)
    pad = max(CELLS) + 4
    ref_m, ref_p = naive.scatter_mass_momentum(xi, vi, mi, ORIGIN - pad * DX, DX,
                                               tuple(s + 2 * pad for s in SHAPE))
    real = tuple(slice(WALLS[2 * a], WALLS[2 * a + 1] + 1) for a in range(2)) + (slice(3, SHAPE[2]),)
    real_ref = tuple(slice(r.start + pad, r.stop + pad) for r in real)
    np.testing.assert_allclose(grid[real][..., 0], ref_m[real_ref], rtol=0, atol=1e-12 * mass.sum())
    np.testing.assert_allclose(grid[real][..., 1:], ref_p[real_ref], rtol=0, atol=1e-12 * mass.sum())
    ghost = np.ones(SHAPE, bool)
    ghost[real] = False
    assert np.all(grid[ghost] == 0.0)


def test_ghost_velocities_are_mirror_images():
    """After the update every ghost node holds its real mirror node's velocity with the
    normal components of the walls crossed reversed; wall nodes keep no normal velocity."""
    rng = np.random.default_rng(15)
    grid = rng.normal(0, 1, SHAPE + (4,))
    before = grid.copy()
    K3._mirror_ghosts(grid, WALLS, K3.MAIN_AXIS, 1, 4)
    walls = [(WALLS[0], WALLS[1]), (WALLS[2], WALLS[3]), (WALLS[4], None)]
    for idx in np.ndindex(SHAPE):
        mirror, sign = list(idx), np.ones(3)
        for a, (lo, hi) in enumerate(walls):
            if idx[a] < lo:
                mirror[a], sign[a] = 2 * lo - idx[a], -1.0
            elif hi is not None and idx[a] > hi:
                mirror[a], sign[a] = 2 * hi - idx[a], -1.0
        expected = before[tuple(mirror)][1:].copy()
        for a, (lo, hi) in enumerate(walls):
            if mirror[a] in (lo, hi):
                expected[a] = 0.0
        np.testing.assert_array_equal(grid[idx][1:], sign * expected, err_msg=str(idx))


def test_segment_hits_box_matches_brute_force():
    rng = np.random.default_rng(16)
    for half in ([0.03, 0.02, 0.01], [0.03, 0.02, 0.0]):
        half = np.array(half)
        pos = np.array([[0.1, 0.2, 0.3]])
        rot = _random_rotation(rng)[None]
        checked = hits = 0
        for _ in range(400):
            a, b = rng.uniform(-0.05, 0.05, (2, 3))
            ref = naive.segment_meets_box(a, b, half)
            if ref is None:
                continue
            wa, wb = pos[0] + rot[0] @ a, pos[0] + rot[0] @ b
            got = K3._segment_hits_box(*wa, *wb, 0, pos, rot, half[None])
            assert got == ref, (half, a, b)
            checked += 1
            hits += ref
        assert checked > 350 and 40 < hits < checked - 40


def test_plate_tie_break_puts_a_node_on_the_plate_on_its_normal_side():
    """As in 2D: a node exactly on a zero-thickness plate belongs to the side its normal points
    to; a point on the other side sees it through the plate, a point on that side does not."""
    pos, rot, half = np.zeros((1, 3)), np.eye(3)[None], np.array([[0.02, 0.02, 0.0]])
    node = (0.005, -0.003, 0.0)
    assert K3._segment_hits_box(0.004, 0.0, -0.004, *node, 0, pos, rot, half)
    assert not K3._segment_hits_box(0.004, 0.0, 0.004, *node, 0, pos, rot, half)


def test_box_sdf_matches_naive():
    rng = np.random.default_rng(17)
    half = np.array([0.03, 0.02, 0.01])
    pos, rot = np.array([[0.1, 0.2, 0.3]]), _random_rotation(rng)[None]
    for _ in range(200):
        b = rng.uniform(-0.06, 0.06, 3)
        q = np.abs(b) - half
        ref = np.linalg.norm(np.maximum(q, 0)) + min(q.max(), 0.0)
        d, *nrm = K3._box_sdf(*(pos[0] + rot[0] @ b), 0, pos, rot, half[None])
        assert d == pytest.approx(ref, abs=1e-14)
        # the normal is the distance's gradient: a small step along it moves d by the step
        h = 1e-7
        d2, *_ = K3._box_sdf(*(pos[0] + rot[0] @ b + h * np.array(nrm)), 0, pos, rot, half[None])
        assert d2 - d == pytest.approx(h, rel=1e-4)


def test_geostatic_3d_start():
    """Settled 3D bed: every point deeper than 2 cells (those at the four side walls and the
    floor included) within 1 % of rho_c g depth, horizontal stresses within 1 % of K0 times it,
    nothing opened. Measured: 0.63 % and 0.19 % at worst."""
    bed = Bed3D(width=0.06, breadth=0.06, height=0.08, dx=0.01)
    sim = Simulation3D(bed, GLASS_BEADS, [], threads=1)
    sim.settle(duration=20 * bed.height / sim.material.p_wave_speed)
    depth = bed.height - sim.x[:, 2]
    deep = depth > 2 * bed.dx
    szz = sim.stress[deep, K3.ZZ]
    ratio = -szz / (GLASS_BEADS.rho_c * 9.81 * depth[deep])
    assert np.all(sim.J < 1.0)
    assert np.max(np.abs(ratio - 1)) < 0.01
    for comp in (K3.XX, K3.YY):
        k0 = sim.stress[deep, comp] / szz
        assert np.max(np.abs(k0 / (1 - GLASS_BEADS.mu_c) - 1)) < 0.01


def test_input_checks_3d():
    with pytest.raises(InputError, match="whole number"):
        Bed3D(width=0.105, breadth=0.1, height=0.1, dx=0.01)
    with pytest.raises(InputError, match="more than one zero"):
        Box((0.1, 0.0, 0.0))
    with pytest.raises(InputError, match="rotation"):
        Intruder3D(Plate3D(0.02, 0.02), rotation=2 * np.eye(3))
    bed = Bed3D(width=0.1, breadth=0.1, height=0.1, dx=0.01)
    far = Intruder3D(Plate3D(0.02, 0.02), position=(0.5, 0.05, 0.05))
    with pytest.raises(InputError, match="outside the grid"):
        Simulation3D(bed, GLASS_BEADS, [far])
    assert np.allclose(rotation_xz(0.3)[:, 2], [-np.sin(0.3), 0, np.cos(0.3)])


def _slab_and_plane(mode="passive", cells=8, slab_cells=2, wall_rule_2d=False):
    from solvers.plasticity.studies.rankine import rankine_simulation
    s2, w2, _, _ = rankine_simulation(mode, cells=cells, threads=1)
    s3, w3, _, breadth = rankine_simulation(mode, cells=cells, threads=1, slab_cells=slab_cells)
    s3.field_wall_normal = wall_rule_2d
    return s2, w2, s3, w3, breadth


def test_slab_between_smooth_walls_is_the_2d_solver_to_round_off():
    """A 3D slab two cells thick between smooth walls y = 0, y = B is plane strain by symmetry;
    with the 2D solver's rule for the second field on the wall planes
    (``field_wall_normal``) every 3D point moves as its 2D twin to round-off: the whole 3D step
    (27-node transfers, the five-wall fold, the box field contact, the 3x3 stress update) against
    the 2D solver, here for a Rankine wall block settling and then pushed into the bed.
    Measured over 400 steps: positions 1e-16 m, velocities 1e-14 m/s, stresses 1e-8 Pa."""
    s2, w2, s3, w3, B = _slab_and_plane(wall_rule_2d=True)
    w2.ramp_time = w3.ramp_time = 20 * s2.dt
    assert s3.dt == s2.dt and len(s3.x) == 4 * len(s2.x)
    twin = {(round(x / s2.bed.dx * 4), round(z / s2.bed.dx * 4)): i for i, (x, z) in enumerate(s2.x)}
    idx = np.array([twin[(round(x / s2.bed.dx * 4), round(z / s2.bed.dx * 4))] for x, _, z in s3.x])
    s2.damping_rate = s3.damping_rate = s2.material.p_wave_speed / s2.bed.height
    for step in range(160):
        if step == 80:  # settled a while; now move the wall
            s2.damping_rate = s3.damping_rate = 0.0
            s2.start_motion()
            s3.start_motion()
        s2.step()
        s3.step()
        np.testing.assert_allclose(s3.part_force[0, [0, 2]], s2.part_force[0] * B, rtol=1e-9, atol=1e-9)
    assert np.abs(s3.x[:, [0, 2]] - s2.x[idx]).max() < 1e-14
    assert np.abs(s3.v[:, [0, 2]] - s2.v[idx]).max() < 1e-11
    assert np.abs(s3.v[:, 1]).max() < 1e-13
    np.testing.assert_allclose(s3.stress[:, [K3.XX, K3.ZZ, K3.XZ, K3.YY]], s2.stress[idx], rtol=0,
                               atol=1e-9 * np.abs(s2.stress).max())
    assert np.abs(s3.stress[:, [K3.YZ, K3.XY]]).max() < 1e-9 * np.abs(s2.stress).max()
    assert s3.int_pos[0, 0] - 0.5 * 6 * s2.bed.dx > 0.5 * 60 * s2.dt * 0.05  # the wall moved


def test_rankine_passive_3d_slab():
    """The 3D solver's Rankine passive force on a smooth wall between smooth side walls, 8 cells
    per H, against 0.5 K_p rho g H^2 (the 2D test's 3 %) and against the 2D solver at the same
    resolution. Measured: 3D 0.9783, 2D 0.9786 of the exact force (slab 2 and 4 cells thick
    alike); the 3D default zeroes the second field's normal velocity on the wall planes, the
    only difference from the 2D solver here (previous test)."""
    from solvers.plasticity.studies.rankine import rankine_case
    # at the study's quasi-static speed the 2D force is the same (0.9786); the faster wall keeps
    # the 3D run short
    r3, d3 = rankine_case("passive", cells=8, threads=1, slab_cells=2, speed=0.05)
    r2, d2 = rankine_case("passive", cells=8, threads=1, speed=0.05)
    assert abs(r3 - 1) < 0.03, r3
    assert abs(r3 / r2 - 1) < 0.002, (r3, r2)


def test_plate_spanning_a_slab_gives_the_2d_alpha():
    """The plane-strain limit: a zero-thickness plate spanning a slab between smooth side walls,
    at 30 deg attack moving at 45 deg down, against the 2D solver's rfp at the same resolution
    (4 cells per length, one point per cell per direction, to keep it seconds). Its second field
    meets no wall but the side walls, where the y velocity it loses is zero by symmetry, so the
    two solvers agree to round-off. Measured: 3D / 2D - 1 = -1.2e-13 (alpha_x) and 1.1e-13
    (alpha_z) here; at 2 points per cell, (0, 90), (30, 0) and (90, 0) deg agree in all six
    printed digits (the issue asked 5 %)."""
    from solvers.plasticity import rfp
    from solvers.plasticity.case3d import rfp3d
    kw = dict(length=0.0381, depth=0.0762, cells_per_length=4, travel=0.3, threads=1,
              n_batches=8, ppc=1)
    beta, gamma = np.radians(30), np.radians(45)
    r2 = rfp(beta, gamma, GLASS_BEADS, **kw)
    r3 = rfp3d(beta, gamma, GLASS_BEADS, **kw)
    assert r3.alpha_z > 5e4 and r3.alpha_x > 2e4  # a real force, both components
    assert abs(r3.alpha_x / r2.alpha_x - 1) < 1e-6, (r3.alpha_x, r2.alpha_x)
    assert abs(r3.alpha_z / r2.alpha_z - 1) < 1e-6, (r3.alpha_z, r2.alpha_z)
    print(f"3D / 2D - 1: alpha_x {r3.alpha_x / r2.alpha_x - 1:.2e}, alpha_z {r3.alpha_z / r2.alpha_z - 1:.2e}")


def _turning_plate_pair(omega, steps):
    """A zero-thickness plate 6 cells long at 0.3 rad, spanning a slab two cells thick between
    smooth walls, moving at (0.02, -0.01) m/s and turning at ``omega`` (rad/s, counter-clockwise
    in the x-z plane), beside the plane-strain solver's plate doing the same; both settled
    alike and run ``steps`` steps. Returns the two simulations and the per-step forces (2D per
    metre; 3D divided by the slab's breadth)."""
    from solvers.plasticity import Bed, Intruder, Plate, Simulation

    dx = 0.005
    bed2 = Bed(width=0.1, height=0.06, dx=dx)
    bed3 = Bed3D(width=0.1, breadth=2 * dx, height=0.06, dx=dx)
    p2 = Intruder(Plate(0.03, 0.0), position=(0.05, 0.035), angle=0.3, velocity=(0.02, -0.01),
                  omega=omega)
    p3 = Intruder3D(Plate3D(0.03, 5 * dx), position=(0.05, dx, 0.035), rotation=rotation_xz(0.3),
                    velocity=(0.02, 0.0, -0.01), omega=(0.0, -omega, 0.0))
    s2 = Simulation(bed2, GLASS_BEADS, [p2], threads=1)
    # one step for both (the default step counts the turning surface at each body's bounding
    # radius, which the 3D plate's width makes larger)
    s3 = Simulation3D(bed3, GLASS_BEADS, [p3], threads=1, dt=s2.dt)
    s3.field_wall_normal = True  # the 2D solver's rule on the walls (previous tests)
    p2.ramp_time = p3.ramp_time = 10 * s2.dt
    s2.damping_rate = s3.damping_rate = s2.material.p_wave_speed / s2.bed.height
    for _ in range(40):
        s2.step()
        s3.step()
    s2.damping_rate = s3.damping_rate = 0.0
    s2.start_motion()
    s3.start_motion()
    forces = []
    for _ in range(steps):
        s2.step()
        s3.step()
        forces.append((s2.part_force[0].copy(), s3.part_force[0, [0, 2]] / (2 * dx)))
    return s2, s3, np.array(forces)


@pytest.fixture(scope="module")
def turning_pair():
    return _turning_plate_pair(4.0, 120)


def test_a_turning_plate_in_a_slab_is_the_2d_solver_to_round_off(turning_pair):
    """Rotating intruders: the 3D body turned by dt omega each step (a rotation vector, world
    frame) and its surface moving at v + omega x r, in the plane-strain slab, against the 2D
    solver's turning plate (omega counter-clockwise in x-z is (0, -omega, 0) in 3D): forces at
    every step and the plate's attitude agree to round-off. 4 rad/s moves the plate's ends at
    0.06 m/s, three times its translation; it turns 0.02 rad here. Measured: forces 4e-13 of
    their size apart."""
    s2, s3, f = turning_pair
    assert np.abs(f[-1, 0]).max() > 1.0  # a real force
    np.testing.assert_allclose(f[:, 1], f[:, 0], rtol=0, atol=1e-9 * np.abs(f[:, 0]).max())
    assert s2.int_angle[0] - 0.3 > 0.01
    np.testing.assert_allclose(s3.int_rot[0], rotation_xz(s2.int_angle[0]), atol=1e-12)


def test_a_turning_plate_feels_the_turn(turning_pair):
    """The turn is felt: without it the same plate gets a clearly different force (measured,
    N/m over the last 20 steps: (-47.6, 47.5) still, (-15.2, 28.6) turning)."""
    _, _, turning = turning_pair
    _, _, still = _turning_plate_pair(0.0, 120)
    change = np.linalg.norm(turning[-20:, 1].mean(axis=0) - still[-20:, 1].mean(axis=0))
    assert change > 0.2 * np.linalg.norm(still[-20:, 1].mean(axis=0)), (turning[-1], still[-1])


def _rest_force_of_square_plate(offset):
    L = 0.04
    dx = L / 4
    bed = Bed3D(width=12 * dx, breadth=12 * dx, height=10 * dx, dx=dx)
    depth = (5 + offset) * dx
    plate = Intruder3D(Plate3D(L, L), position=(6 * dx, 6 * dx, bed.height - depth))
    sim = Simulation3D(bed, GLASS_BEADS, [plate], threads=1)
    sim.settle()
    assert np.all(sim.static_force() == 0.0)
    return sim.rest_force[0], GLASS_BEADS.rho_c * 9.81 * depth * L * L


def test_square_plate_at_rest_carries_little_net_force():
    """The 3D counterpart of the 2D at-rest test (test_plasticity_contact.py): a zero-thickness
    square plate (4 cells a side) in a geostatic bed. On a node plane the two faces' overburden
    cancels to -1.1 % (here; -1.0 % on a 16 x 16 x 12 cell bed, where 2D at the same 4 cells
    per length reads -1.2 %); off a node plane the side with a node within the contact front
    is held a layer further out, as in 2D: -23 % of the overburden at 0.37 cells here (16 x 16 x
    12 bed: -22 % / +17 % at 0.37 / 0.63 cells; 2D: -19 % / +9.4 %)."""
    on_plane, overburden = _rest_force_of_square_plate(0.0)
    assert np.abs(on_plane).max() < 0.02 * overburden, on_plane / overburden
    off, overburden = _rest_force_of_square_plate(0.37)
    assert np.abs(off[:2]).max() < 1e-9 * overburden  # no sideways force: the bed is symmetric
    assert -0.3 * overburden < off[2] < 0.0, off / overburden
    print("rest / overburden:", on_plane[2] / overburden, off[2] / overburden)


def test_stale_kernel_caches_are_flushed(tmp_path):
    """numba does not see a change in another file: the 3D kernels' caches are emptied when
    kernels.py (whose helpers they inline) is newer than them. Checked on a throw-away cached
    kernel and a dependency file made newer than its cache index."""
    import os
    import numba

    @numba.njit(cache=True)
    def _probe(a):
        return a + 1

    _probe(1)
    index = _probe._cache._cache_file._index_path
    assert os.path.exists(index) and _probe._cache._cache_file._load_index()
    dependency = tmp_path / "helpers.py"
    dependency.write_text("# newer than the cache\n")
    os.utime(dependency, (os.path.getmtime(index) + 10,) * 2)
    assert K3._flush_stale_caches([_probe], str(dependency)) == 1
    assert _probe._cache._cache_file._load_index() == {}
    os.utime(dependency, (os.path.getmtime(index) - 10,) * 2)
    assert K3._flush_stale_caches([_probe], str(dependency)) == 0
    assert len(K3._own_dispatchers()) >= 10  # the guard sees the module's kernels


def test_plate_turned_out_of_plane_mirrors_in_y():
    """psi and -psi are mirror images in y (the bed, the points and the grid are symmetric about
    its mid-plane): the force of a plate at beta = 30 deg turned by +-30 deg about the vertical,
    dragged along x, is (F_x, F_y, F_z) and (F_x, -F_y, F_z) to round-off at every step, with a
    real sideways part. rfp3d at 4 cells, ppc 1, (30, 0, +-30) deg: alpha_y = +-14521 N/m^3,
    alpha_x and alpha_z equal in all 8 printed digits."""
    from solvers.plasticity.shapes3d import rotation_z
    dx = 0.01
    forces = []
    for psi in (np.radians(30), -np.radians(30)):
        bed = Bed3D(width=12 * dx, breadth=12 * dx, height=10 * dx, dx=dx)
        plate = Intruder3D(Plate3D(4 * dx, 4 * dx), position=(6 * dx, 6 * dx, 5.3 * dx),
                           rotation=rotation_z(psi) @ rotation_xz(np.radians(30)),
                           velocity=(0.2, 0.0, 0.0), ramp_time=0.005)
        sim = Simulation3D(bed, GLASS_BEADS, [plate], threads=1)
        sim.settle(duration=100 * sim.dt)
        sim.run(250 * sim.dt, record_every=1)
        forces.append(sim.force_history()[1][:, 0])
    plus, minus = forces
    scale = np.abs(plus).max()
    np.testing.assert_allclose(minus * [1, -1, 1], plus, rtol=0, atol=1e-9 * scale)
    assert np.abs(plus[-50:, 1]).mean() > 0.02 * scale  # a real sideways force


def test_union_of_two_plates_reports_each_part_and_keeps_the_mirror_symmetry():
    """A rigid union of boxes reports each part's force: two zero-thickness plates tilted at
    -+22.5 deg, mirror images about the bed's mid-plane x = 7 cells (points and nodes
    symmetric too), pushed down as one body: the parts' forces mirror each other to round-off
    at every step, and match two plates run as separate intruders.

    (A V of two such plates meeting at an apex, the seed's V, breaks this symmetry in both the
    2D and the 3D solver at this 1 cm grid, each arm's force off by up to 46 %, and the 2D V
    runs away at most placements: NOTES.md, "a runaway at a body's corner".)"""
    from solvers.plasticity.shapes3d import Union3D
    dx, L = 0.01, 0.03
    B = 4 * dx
    tilt = {"left": np.pi - np.radians(22.5), "right": np.radians(22.5)}
    offset = {"left": -3.5 * dx, "right": 3.5 * dx}
    plates = {part: Plate3D(L, 2 * dx, part=part, rotation=rotation_xz(a),
                            centre=(offset[part], 0.0, 0.0)) for part, a in tilt.items()}
    bed = dict(width=14 * dx, breadth=B, height=10 * dx, dx=dx)
    move = dict(velocity=(0.0, 0.0, -0.2), ramp_time=0.004)
    centre = np.array([7.0 * dx, 0.5 * B, 5.21 * dx])
    union = Simulation3D(Bed3D(**bed), GLASS_BEADS,
                         [Intruder3D(Union3D(list(plates.values())), position=centre, **move)], threads=1)
    apart = Simulation3D(Bed3D(**bed), GLASS_BEADS,
                         [Intruder3D(Plate3D(L, 2 * dx, rotation=rotation_xz(tilt[p])),
                                     position=centre + [offset[p], 0, 0], name=p, **move)
                          for p in tilt], threads=1)
    assert union.part_names == [("intruder", "left"), ("intruder", "right")]
    for sim in (union, apart):
        sim.settle(duration=60 * sim.dt)
        sim.run(200 * sim.dt, record_every=1)
    f = union.force_history()[1]
    scale = np.abs(f).max()
    np.testing.assert_allclose(f[:, 1], f[:, 0] * [-1, 1, 1], rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(apart.force_history()[1], f, rtol=0, atol=1e-9 * scale)
    assert f[-20:, 0, 2].mean() > 2.0  # a real force (N)


def _hoe(**kw):
    """The garden hoe of :mod:`solvers.plasticity.studies.scaling3d` at CI size: a vertical
    3 cm square plate, its top edge at the surface, pushed horizontally (3 cells per length)."""
    from solvers.plasticity.studies.scaling3d import hoe_force
    settings = dict(length=0.03, cells=3, ppc=1, travel=0.15, threads=1)
    settings.update(kw)
    return hoe_force(**settings)


def test_force_is_rho_g_L_cubed_times_a_shape_function_for_similar_discrete_problems():
    """The seed's dimensional argument, F = rho_c g L^3 Psi(shape, mu): rho_c doubled, g doubled
    at V sqrt 2, and the hoe and its bed doubled in size at V sqrt 2 (each keeps V dt / dx and
    V^2 / g L; the stiffness follows rho_c g H) give the same F / (rho_c g L^3). rho_c x 2 is
    the same discrete problem with every mass and stress doubled, bit for bit; the others
    differ by round-off in dt. Any absolute scale hidden in the solver (a tolerance in Pa or
    m/s, a fixed length) would break this; the studies' fixed-speed runs are the physics."""
    from solvers.plasticity import Material
    from solvers.plasticity.studies.scaling3d import exponent
    rho, g, V = GLASS_BEADS.rho_c, 9.81, 0.2
    base = np.array(_hoe()["force"])
    assert base[0] < -0.5 and abs(base[1]) < 1e-9 * abs(base[0])  # resists the push (N)
    heavy = np.array(_hoe(material=Material(GLASS_BEADS.mu_c, 2 * rho))["force"])
    np.testing.assert_allclose(heavy / 2, base, rtol=0, atol=1e-13 * abs(base[0]))
    strong = np.array(_hoe(gravity=2 * g, speed=V * np.sqrt(2))["force"])
    np.testing.assert_allclose(strong / 2, base, rtol=0, atol=1e-9 * abs(base[0]))
    big = np.array(_hoe(length=0.06, speed=V * np.sqrt(2))["force"])
    assert abs(exponent([0.03, 0.06], [base, big]) - 3.0) < 1e-9


def test_hoe_force_is_rate_independent_at_matched_v_over_dt():
    """Half the speed at half the CFL number (the same V / dt, 4x the steps) gives the same force
    within three combined standard errors. At 3 cells per length those are 10-25 % of the force
    (the force still grows with travel in the window), so this catches a gross rate dependence
    only; the study ``scaling3d rate`` gives the figure. In 2D the speed dependence at a fixed
    time step is a time-step error that depends on V / dt (NOTES.md)."""
    fast = _hoe(travel=0.3)
    slow = _hoe(travel=0.3, speed=0.1, cfl=0.15)
    f1, f2 = np.array(fast["force"]), np.array(slow["force"])
    s1, s2 = np.array(fast["stderr"]), np.array(slow["stderr"])
    assert slow["dt"] == pytest.approx(0.5 * fast["dt"], rel=0.01)
    for a in (0, 2):  # along the push and up
        assert s1[a] < 0.35 * abs(f1[a]) and s2[a] < 0.35 * abs(f2[a])  # not all noise
        assert abs(f1[a] - f2[a]) < 3.0 * np.hypot(s1[a], s2[a]), (a, f1, f2, s1, s2)


def _mesh_box(size):
    import trimesh
    from solvers.plasticity.shapes3d import Mesh3D
    return Mesh3D(trimesh.creation.box(size))


def _bodies_of(shape, position):
    bed = Bed3D(width=0.12, breadth=0.1, height=0.1, dx=DX, ppc=1)
    return Simulation3D(bed, GLASS_BEADS, [Intruder3D(shape, position=position)], threads=1)


def test_sampled_mesh_distance_and_side_tests_match_the_exact_box():
    """A trimesh box's sampled signed distance (lattice spacing h of half a cell) against the
    exact box distance, and the point-to-node segment test against the exact box clipping, at
    random points around it: trilinear interpolation of a distance is exact where the nearest
    surface point lies on a face, and off by a fraction of h near edges and corners."""
    size, position = (0.04, 0.03, 0.02), (0.0613, 0.0517, 0.0531)
    exact = _bodies_of(Box(size), position)._bodies
    mesh = _bodies_of(_mesh_box(size), position)._bodies
    assert mesh[7][0] == K3.PRIM_GRID and exact[7][0] == K3.PRIM_BOX
    rng = np.random.default_rng(5)
    pts = np.array(position) + rng.uniform(-1, 1, (4000, 3)) * (np.array(size) / 2 + 2.5 * DX)
    d_exact = np.array([K3._intruder_sdf(*p, 0, exact)[:4] for p in pts])
    d_mesh = np.array([K3._intruder_sdf(*p, 0, mesh)[:4] for p in pts])
    h = 0.5 * DX
    err = np.abs(d_mesh[:, 0] - d_exact[:, 0])
    outside = d_exact[:, 0] > 0
    # outside, the distance is convex and its interpolant overestimates it round edges and
    # corners (measured: at most 0.34 h, 99 % of points within 0.12 h); inside, the kink of
    # the distance on the medial axis costs up to h / 2 (the interpolant is still negative)
    assert err[outside].max() < 0.4 * h and np.percentile(err[outside], 99) < 0.15 * h
    assert err[~outside].max() < 0.55 * h
    inside_slab = np.abs(pts - position) < np.array(size) / 2 - h
    on_face = (d_exact[:, 0] > 0) & (inside_slab.sum(axis=1) == 2)
    assert err[on_face].max() < 1e-12  # a linear function is interpolated exactly
    cos = np.einsum("ij,ij->i", d_mesh[:, 1:], d_exact[:, 1:])
    assert np.median(cos) > 0.999 and np.mean(cos > 0.9) > 0.97
    ends = pts[:, None] + rng.uniform(-1, 1, (len(pts), 1, 3)) * 2.0 * DX
    hit_exact = np.array([K3._segment_hits_intruder(*a, *b[0], 0, exact) for a, b in zip(pts, ends)])
    hit_mesh = np.array([K3._segment_hits_intruder(*a, *b[0], 0, mesh) for a, b in zip(pts, ends)])
    assert 0.05 < hit_exact.mean() < 0.95, hit_exact.mean()
    # the sampled box is the box with its edges and corners rounded off (the interpolant
    # overestimates the distance there): some segments that graze an edge miss it (measured
    # 33 of the 392 that hit the box, 0.8 % of all), none that misses the box hits it
    assert np.mean(hit_exact != hit_mesh) < 0.01, np.mean(hit_exact != hit_mesh)
    assert not np.any(hit_mesh & ~hit_exact)


def test_trimesh_box_intruder_gives_the_box_force():
    """The same box as a trimesh mesh (:class:`Mesh3D`, sampled distance) and as a
    :class:`Box` (exact), pushed down 0.15 of its length through a bed at 1 cm: the mean
    vertical force of the second half of the push agrees within 3 % (0.8 % measured), the
    force history within 10 % of its peak at every sample."""
    size = (0.04, 0.03, 0.02)
    forces = []
    for shape in (Box(size), _mesh_box(size)):
        bed = Bed3D(width=0.12, breadth=0.1, height=0.1, dx=DX, ppc=1)
        sim = Simulation3D(bed, GLASS_BEADS, [Intruder3D(shape, position=(0.0613, 0.0517, 0.0531),
                                                         velocity=(0, 0, -0.2), ramp_time=2e-3)],
                           threads=1)
        sim.settle()
        sim.run(0.15 * 0.04 / 0.2, record_every=5)
        forces.append(sim.force_history()[1][:, 0])
    box, mesh = forces
    half = len(box) // 2
    assert box[half:, 2].mean() > 10.0  # a real force (N)
    assert mesh[half:, 2].mean() == pytest.approx(box[half:, 2].mean(), rel=0.03)
    assert np.abs(mesh - box).max() < 0.1 * np.abs(box).max()


def test_mesh_intruder_input_checks():
    import trimesh
    from solvers.plasticity.shapes3d import Mesh3D
    open_mesh = trimesh.creation.box((0.02, 0.02, 0.02))
    open_mesh.update_faces(np.arange(len(open_mesh.faces)) > 0)
    with pytest.raises(InputError, match="watertight"):
        Mesh3D(open_mesh)
    with pytest.raises(InputError, match="trimesh"):
        Mesh3D(np.zeros((3, 3)))
