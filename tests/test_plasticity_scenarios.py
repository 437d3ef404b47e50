"""Plasticity MPM scenarios: opening rule, free fall, Rankine earth pressure, robustness, parts."""

import numpy as np
import pytest

from solvers.plasticity import (GLASS_BEADS, Bed, Circle, InputError, Intruder, Material, Plate,
                                Polygon, Simulation, SimulationError, Union)
from solvers.plasticity import kernels as K
from solvers.plasticity.studies.rankine import rankine_case


def test_detached_block_falls_freely_without_stress():
    """Opening rule: grains that lose contact carry no stress and fall at g."""
    bed = Bed(width=0.06, height=0.03, dx=0.005, headroom=2.0)
    sim = Simulation(bed, GLASS_BEADS, [], start="ramp")
    sim.x[:, 1] += 0.03  # lift the whole stress-free bed 6 cells off the floor
    sim.gravity_scale = 1.0
    n = int(0.02 / sim.dt)
    for _ in range(n):
        sim.step()
    t = n * sim.dt
    np.testing.assert_allclose(sim.v[:, 1], -9.81 * t, rtol=1e-6)
    np.testing.assert_allclose(sim.v[:, 0], 0.0, atol=1e-9)
    assert np.all(sim.stress == 0.0)


def _principal_max(stress):
    sxx, szz, sxz, syy = stress.T
    c = 0.5 * (sxx + szz)
    r = np.hypot(0.5 * (sxx - szz), sxz)
    return np.maximum(c + r, syy)


def test_no_point_carries_tension_behind_a_rising_plate():
    bed = Bed(width=0.12, height=0.08, dx=0.005)
    plate = Intruder(Plate(0.03, 0.0125), position=(0.06, 0.04), velocity=(0.0, 0.3), ramp_time=0.005)
    sim = Simulation(bed, GLASS_BEADS, [plate])
    sim.settle()
    sim.run(0.03)
    P = sim.point_pressure()
    assert np.all(P >= 0.0)
    assert np.all(_principal_max(sim.stress) <= 1e-9 * P.max())
    assert np.any(sim.J >= 1.0)  # the wake opened


@pytest.mark.parametrize("mode", ["passive", "active"])
def test_rankine_earth_pressure(mode):
    """Smooth wall, 2 % lateral strain, 16 cells per H: F = 0.5 K rho g H^2 (K = K_p or
    K_a = 1 / K_p) within the issue's 3 %.

    Measured (studies/rankine.py, the wall at its quasi-static 0.0125 m/s): passive 0.979 /
    0.984 / 0.989, active 1.001 / 1.001 / 1.008 at 8 / 16 / 32 cells per H. At 0.05 m/s the bed
    rings (the force swings 0.87-1.02 of the exact value) and active read 0.957 at 16 cells.
    """
    ratio, info = rankine_case(mode, cells=16, threads=1)
    assert abs(ratio - 1) < 0.03, (ratio, info["ratio_first"], info["ratio_last"])


def test_rankine_force_is_quasi_static_at_the_study_speed():
    """Half the wall speed moves the active force by under 1 % (measured at 16 cells: 1.0010
    at 0.0125 m/s, 1.0000 at 0.00625 m/s; at 0.05 m/s it was 0.957), here at 8 cells to keep it
    short (1.0013 at 0.0125 m/s, 0.9953 at 0.00625, 0.9378 at 0.05)."""
    fast, _ = rankine_case("active", cells=8, threads=1)
    slow, _ = rankine_case("active", cells=8, threads=1, speed=0.00625)
    assert abs(slow / fast - 1) < 0.01, (fast, slow)


def test_composite_intruder_reports_each_part():
    bed = Bed(width=0.12, height=0.08, dx=0.005)
    two = Union([Circle(0.012, (-0.025, 0.0), part="left"), Circle(0.012, (0.025, 0.0), part="right")])
    one = Union([Circle(0.012, (-0.025, 0.0)), Circle(0.012, (0.025, 0.0))])
    forces = []
    for shape in (two, one):
        sim = Simulation(bed, GLASS_BEADS, [Intruder(shape, position=(0.06, 0.04), velocity=(0.0, -0.1),
                                                     ramp_time=0.002)], threads=1)
        sim.settle(duration=0.005)
        sim.run(0.005)
        t, f, _ = sim.force_history()
        forces.append(f[-1])
    assert [p for _, p in sim.part_names] == ["body"]
    assert forces[0].shape == (2, 2)
    np.testing.assert_allclose(forces[0].sum(axis=0), forces[1][0], rtol=1e-9, atol=1e-9)
    # mirror symmetry: the two parts feel mirror forces
    np.testing.assert_allclose(forces[0][0], forces[0][1] * [-1, 1], rtol=0.05, atol=0.02 * abs(forces[0][0, 1]))


def test_unstable_run_raises_named_error_not_numbers():
    """A NaN anywhere (here injected into one point's stress) stops the run with a named cause.

    (Beyond-CFL steps do not serve here: radial return and the opening rule cap the stress, so a
    bed at rest survives even 8x the stable step.)"""
    bed = Bed(width=0.06, height=0.04, dx=0.005)
    sim = Simulation(bed, GLASS_BEADS, [])
    sim.stress[10, 0] = np.nan
    with pytest.raises(SimulationError) as err:
        for _ in range(5):
            sim.step()
    assert err.value.cause == "nan"
    assert "dt=" in str(err.value) and "dx=" in str(err.value) and err.value.step >= 0
    sim = Simulation(bed, GLASS_BEADS, [])
    sim.v[5] = (1e4, 0.0)
    with pytest.raises(SimulationError, match="runaway"):
        sim.step()


def test_point_leaving_the_grid_raises():
    bed = Bed(width=0.06, height=0.04, dx=0.005)
    sim = Simulation(bed, GLASS_BEADS, [])
    sim.v[0] = (0.0, 1e3)
    sim.x[0] = (0.03, sim.safe_hi[1] - 1e-4)
    with pytest.raises(SimulationError, match="left_domain|runaway"):
        sim.step()


def test_input_checks():
    bed = Bed(width=0.1, height=0.05, dx=0.005)
    with pytest.raises(InputError, match="under 2 cells"):  # the node contact needs 2 cells
        Simulation(bed, GLASS_BEADS, [Intruder(Plate(0.03, 0.006), position=(0.05, 0.03))],
                   contact_model="node")
    with pytest.raises(InputError, match="contact_model"):
        Simulation(bed, GLASS_BEADS, [], contact_model="penalty")
    with pytest.raises(InputError, match="outside the grid"):
        Simulation(bed, GLASS_BEADS, [Intruder(Plate(0.03, 0.012), position=(0.2, 0.03))])
    with pytest.raises(InputError, match="CFL"):
        Simulation(bed, GLASS_BEADS, [], dt=1.0)
    with pytest.raises(InputError, match="whole number"):
        Simulation(Bed(width=0.1013, height=0.05, dx=0.005), GLASS_BEADS, [])
    with pytest.raises(InputError):
        Material(mu_c=1.2)
    with pytest.raises(InputError):
        Intruder(Circle(0.01), contact="sticky")
    from solvers.plasticity import rfp
    with pytest.raises(InputError, match="gamma"):
        rfp(0.0, 2.0, length=0.05, depth=0.1)
    with pytest.raises(InputError, match="thickness"):
        rfp(0.0, 1.0, length=0.05, depth=0.1, thickness=0.001, contact_model="node")
    with pytest.raises(InputError, match="thickness"):
        rfp(0.0, 1.0, length=0.05, depth=0.1, thickness=-0.001)


def test_polygon_sdf_matches_brute_force():
    rng = np.random.default_rng(3)
    verts = np.array([[0, 0], [0.04, 0.0], [0.05, 0.03], [0.01, 0.02]])
    poly = Polygon(verts)
    (_, _, _, _, v), = poly.primitives()
    for p in rng.uniform(-0.02, 0.07, (200, 2)):
        d, nx, nz = K._sdf_polygon(p[0], p[1], v, 0, len(v))
        # brute force: distance to the edges, sign by ray casting
        best = np.inf
        for a, b in zip(v, np.roll(v, -1, axis=0)):
            t = np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0, 1)
            best = min(best, np.hypot(*(p - a - t * (b - a))))
        inside = False
        for a, b in zip(v, np.roll(v, -1, axis=0)):
            if (a[1] > p[1]) != (b[1] > p[1]):
                if p[0] < a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]):
                    inside = not inside
        assert d == pytest.approx(-best if inside else best, abs=1e-12)
        assert np.hypot(nx, nz) == pytest.approx(1.0)
