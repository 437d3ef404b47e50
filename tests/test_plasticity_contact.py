"""The field contact: same-side test, zero-thickness plates, the static (buoyancy) force."""

import numpy as np
import pytest

from plasticity_naive import segment_meets_shape
from solvers.plasticity import GLASS_BEADS, Bed, Circle, Intruder, Plate, Polygon, Simulation, rfp
from solvers.plasticity import kernels as K
from solvers.plasticity.shapes import pack, part_areas


@pytest.mark.parametrize("shape", [
    Polygon(np.array([[0, 0], [0.04, 0.0], [0.05, 0.03], [0.01, 0.02]])),
    Circle(0.015, centre=(0.02, 0.01)),
    Plate(0.05, 0.0, angle=0.3, centre=(0.02, 0.01)),
], ids=["polygon", "circle", "segment"])
def test_segment_hits_intruder_matches_brute_force(shape):
    rng = np.random.default_rng(7)
    p = pack([shape])
    pos, angle = np.array([[0.01, -0.02]]), np.array([0.4])
    # the brute force works in the body frame: map world end points into it
    c, s = np.cos(angle[0]), np.sin(angle[0])
    to_body = np.array([[c, s], [-s, c]])
    (prim,) = shape.primitives()
    checked = 0
    for a, b in rng.uniform(-0.05, 0.08, (400, 2, 2)):
        expect = segment_meets_shape(to_body @ (a - pos[0]), to_body @ (b - pos[0]), prim)
        if expect is None:
            continue
        got = K._segment_hits_intruder(a[0], a[1], b[0], b[1], 0, pos, angle, p["prim_start"],
                                       p["prim_count"], p["prim_kind"], p["prim_vstart"],
                                       p["prim_vcount"], p["prim_radius"], p["prim_centre"],
                                       p["verts"])
        assert got == expect, (a, b)
        checked += 1
    assert checked > 300


def test_segment_tie_break_puts_a_node_on_a_plate_on_one_side():
    """A node exactly on a zero-thickness plate is through it for the material on one side
    only (the right of its direction), so the two sides never share it."""
    p = pack([Plate(0.04, 0.0)])  # from (-0.02, 0) to (0.02, 0)
    args = (0, np.zeros((1, 2)), np.zeros(1), p["prim_start"], p["prim_count"], p["prim_kind"],
            p["prim_vstart"], p["prim_vcount"], p["prim_radius"], p["prim_centre"], p["verts"])
    below = K._segment_hits_intruder(0.001, -0.003, 0.0, 0.0, *args)
    above = K._segment_hits_intruder(0.001, 0.003, 0.0, 0.0, *args)
    assert below != above


def test_part_areas_and_buoyancy():
    assert part_areas(Plate(0.04, 0.01))["plate"] == pytest.approx(4e-4, rel=1e-3)
    assert part_areas(Circle(0.02))["body"] == pytest.approx(np.pi * 4e-4, rel=1e-3)
    assert part_areas(Plate(0.04, 0.0))["plate"] == 0.0
    bed = Bed(width=0.2, height=0.1, dx=0.005)
    sim = Simulation(bed, GLASS_BEADS, [Intruder(Circle(0.02), position=(0.1, 0.05))])
    rho_g = GLASS_BEADS.rho_c * 9.81
    np.testing.assert_allclose(sim.static_force(), [[0.0, rho_g * np.pi * 4e-4]], rtol=1e-3)


def _rest_force_of_thin_plate(offset):
    dx = 0.0381 / 8
    bed = Bed(width=60 * dx, height=40 * dx, dx=dx)
    depth = (16 + offset) * dx
    plate = Intruder(Plate(0.0381, 0.0), position=(30 * dx, bed.height - depth))
    sim = Simulation(bed, GLASS_BEADS, [plate], threads=1)
    sim.settle()
    assert np.all(sim.static_force() == 0.0)
    return sim.rest_force[0], GLASS_BEADS.rho_c * 9.81 * depth * 0.0381


def test_zero_thickness_plate_at_rest_carries_no_net_force():
    """A plate of no thickness displaces nothing: in a geostatic bed the grains above and below
    push equally (the overburden on each face, rho_c g d L, is 47 N/m here). On a node line
    they do to 0.5 %; off it the side with a node less than contact_front cells in front of
    the plate is held a row further out than the other, which leaves up to 8 % of the
    overburden (measured -7.5 % at 0.37 cells and +4.4 % at 0.63 cells), of opposite sign on
    either side of the half-cell offset, so it largely averages out as a moving plate sweeps
    the offsets (the pair: -3.2 %)."""
    on_line, overburden = _rest_force_of_thin_plate(0.0)
    assert np.abs(on_line).max() < 0.01 * overburden, on_line
    f1, _ = _rest_force_of_thin_plate(0.37)
    f2, _ = _rest_force_of_thin_plate(0.63)
    assert np.abs(f1).max() < 0.1 * overburden and np.abs(f2).max() < 0.1 * overburden, (f1, f2)
    assert np.abs(f1 + f2).max() < 0.05 * overburden, (f1, f2)


def test_zero_thickness_plate_keeps_the_two_sides_apart():
    """Pushed down through the bed, no grain from below the plate ends up above it within its
    span, few point steps are held back at the surface, and the plate meets a resistance
    comparable to a 2.5-cell plate's."""
    L, dx = 0.04, 0.04 / 6
    bed = Bed(width=48 * dx, height=30 * dx, dx=dx)
    plate = Intruder(Plate(L, 0.0), position=(24 * dx, bed.height - 9.5 * dx),
                     velocity=(0.0, -0.2))
    sim = Simulation(bed, GLASS_BEADS, [plate], threads=1)
    x0, z0 = sim.int_pos[0].copy()
    below = sim.x[:, 1] < z0
    sim.settle()
    sim.run(0.3 * L / 0.2 + 0.5 * plate.ramp_time)
    x, z = sim.int_pos[0]
    span = np.abs(sim.x[:, 0] - x) < 0.5 * L - 0.5 * dx
    assert np.all(sim.x[below & span, 1] < z)
    assert np.all(sim.x[~below & span, 1] > z)
    assert sim.held_points < 1e-3 * len(sim.x) * sim.step_count
    kw = dict(length=L, depth=0.06, cells_per_length=6, travel=0.4, threads=1, speed=0.2)
    thin = rfp(0.0, np.pi / 2, GLASS_BEADS, **kw)
    thick = rfp(0.0, np.pi / 2, GLASS_BEADS, thickness=2.5 * dx, **kw)
    assert 0.6 * thick.alpha_z < thin.alpha_z < 1.2 * thick.alpha_z, (thin.alpha_z, thick.alpha_z)


def test_node_contact_uses_no_second_field():
    """contact_model="node" is the scheme of sessions 1-3: no point scatters to a second
    field (a negative reach must switch it off, not square into a positive one)."""
    bed = Bed(width=0.2, height=0.1, dx=0.005)
    plate = Intruder(Plate(0.04, 0.0125), position=(0.1, 0.05), velocity=(0.0, -0.1))
    sim = Simulation(bed, GLASS_BEADS, [plate], threads=1, contact_model="node")
    for _ in range(3):
        sim.step()
    assert not sim.side_mask.any() and not sim.grid1[..., 0].any()


def _bodies(shape, position, velocity, omega=0.0):
    """The kernels' intruder tuple for one body (as Simulation builds it)."""
    p = pack([shape])
    return (np.array([position], float), np.zeros(1), p["prim_start"], p["prim_count"],
            p["prim_kind"], p["prim_part"], p["prim_vstart"], p["prim_vcount"], p["prim_radius"],
            p["prim_centre"], p["verts"], np.array([velocity], float), np.array([omega]))


def test_a_step_is_tested_relative_to_the_moving_body():
    """A plate rising at 1 m/s under a point at rest would overrun it in a step of 1e-3 s: the
    step counts as crossing, and the velocity the point is carried at is the plate's; a point
    rising with the plate does not cross it, nor one at rest above its reach of the step."""
    bodies = _bodies(Plate(0.04, 0.0), (0.0, 0.0), (0.0, 1.0))
    reach = np.array([0.05])
    dt = 1e-3
    hit, vbx, vbz = K._move_hits_intruder(0.001, 0.0005, 0.0, 0.0, dt, bodies, reach)
    assert hit and (vbx, vbz) == (0.0, 1.0)
    assert not K._move_hits_intruder(0.001, 0.0005, 0.0, dt * 1.0, dt, bodies, reach)[0]
    assert not K._move_hits_intruder(0.001, 0.0015, 0.0, 0.0, dt, bodies, reach)[0]
    # a turning body: its velocity at the point, omega x r, is what the point is carried at
    turning = _bodies(Plate(0.04, 0.0), (0.0, 0.0), (0.0, 0.0), omega=2.0)
    hit, vbx, vbz = K._move_hits_intruder(0.01, 1e-5, 0.0, 0.0, dt, turning, reach)
    assert hit and vbx == pytest.approx(-2.0 * 1e-5) and vbz == pytest.approx(2.0 * 0.01)
    assert not K._move_hits_intruder(-0.01, 1e-5, 0.0, 0.0, dt, turning, reach)[0]


def test_a_point_inside_a_body_is_put_back_on_its_surface():
    square = Polygon(np.array([[-0.01, -0.01], [0.01, -0.01], [0.01, 0.01], [-0.01, 0.01]]))
    bodies = _bodies(square, (0.0, 0.0), (0.0, 0.0))
    reach = np.array([0.05])
    px, pz, moved = K._out_of_intruder(0.004, 0.0099, bodies, reach)
    assert moved and px == pytest.approx(0.004) and 0.0 < pz - 0.01 < 1e-8
    assert K._out_of_intruder(0.004, 0.0101, bodies, reach) == (0.004, 0.0101, False)
    # a zero-thickness plate has no inside
    plate = _bodies(Plate(0.04, 0.0), (0.0, 0.0), (0.0, 0.0))
    assert K._out_of_intruder(0.004, -1e-7, plate, reach) == (0.004, -1e-7, False)
