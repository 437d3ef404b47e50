"""Plasticity MPM core: kernels against naive references, geostatic equilibrium, opening rule."""

import numpy as np
import pytest

from solvers.plasticity import GLASS_BEADS, Bed, Simulation
from solvers.plasticity import kernels as K

import plasticity_naive as naive


def test_bspline_weights_match_naive():
    rng = np.random.default_rng(0)
    for xi in rng.uniform(0.6, 40.0, 200):
        base, fx, w0, w1, w2 = K._bspline_weights.py_func(xi)
        nb, nw = naive.bspline_weights(xi)
        assert base == nb
        np.testing.assert_allclose([w0, w1, w2], nw, atol=1e-14)
        assert abs(w0 + w1 + w2 - 1) < 1e-14


def test_constitutive_point_matches_naive():
    rng = np.random.default_rng(1)
    bulk, shear, mu = 2e6, 1.2e6, 0.38
    n_plastic = 0
    for _ in range(300):
        P0 = rng.uniform(100, 1e4)
        s = -P0 * np.array([1, 1, 0, 1.0]) + rng.normal(0, 0.3 * P0, 4) * np.array([1, 1, 1, 0.2])
        L = rng.normal(0, 1.0, (2, 2))
        J = np.exp(-rng.uniform(-2e-3, 6e-3))
        dt = 1e-4
        s_fast = s.copy()
        plastic = K._constitutive_point(s_fast, L[0, 0], L[0, 1], L[1, 0], L[1, 1], J, dt, bulk,
                                        shear, mu)
        n_plastic += plastic
        np.testing.assert_allclose(s_fast, naive.constitutive_point(s, L, J, dt, bulk, shear, mu),
                                   rtol=1e-10, atol=1e-9 * P0)
    assert 30 < n_plastic < 300  # both branches exercised


def test_constitutive_stays_on_or_inside_cone_and_opens():
    s = np.array([-1000.0, -1000.0, 800.0, -1000.0])
    K._constitutive_point(s, 0.0, 50.0, 0.0, 0.0, 0.9995, 1e-4, 2e6, 1e6, 0.38)
    P = -(s[0] + s[1] + s[3]) / 3
    dev = s.copy()
    dev[[0, 1, 3]] += P
    tau = np.sqrt(0.5 * (dev[0] ** 2 + dev[1] ** 2 + dev[3] ** 2) + dev[2] ** 2)
    assert tau <= 0.38 * P * (1 + 1e-12)
    assert P == pytest.approx(-2e6 * np.log(0.9995))
    # below rho_c (J > 1) the point is stress-free
    K._constitutive_point(s, 0.0, 0.0, 0.0, 0.0, 1.0001, 1e-4, 2e6, 1e6, 0.38)
    assert np.all(s == 0)


@pytest.mark.parametrize("start", ["geostatic", "ramp"])
def test_geostatic_vertical_stress(start):
    """Settled bed: sigma_zz = -rho g depth away from the walls.

    Bound: every point deeper than 2 cells and more than 2 cells from the side walls within
    1 % (geostatic start, K0 = 1 - mu_c) of rho_c g depth; with the seed's gravity ramp from a
    stress-free bed the averages over 2-cell layers within 1.5 % (shear stresses frozen in during
    the ramp scatter single points by tens of percent; their layer average is fixed by
    equilibrium).
    """
    bed = Bed(width=0.12, height=0.08, dx=0.005)
    sim = Simulation(bed, GLASS_BEADS, [], start=start)
    sim.settle(duration=(20 if start == "geostatic" else 40) * bed.height / sim.material.p_wave_speed)
    depth = bed.height - sim.x[:, 1]
    interior = (depth > 2 * bed.dx) & (sim.x[:, 1] > 2 * bed.dx) & (sim.x[:, 0] > 2 * bed.dx) & (sim.x[:, 0] < bed.width - 2 * bed.dx)
    rho = sim.material.rho_c / sim.J  # the density the point really has
    expected = GLASS_BEADS.rho_c * 9.81 * depth
    ratio = -sim.stress[interior, K.SZZ] / expected[interior]
    assert np.all(sim.J < 1.0)  # nothing opened
    if start == "geostatic":
        assert np.max(np.abs(ratio - 1)) < 0.01
    else:
        d = depth[interior]
        for lo in np.arange(2 * bed.dx, bed.height - 3.5 * bed.dx, 2 * bed.dx):  # floor: 2 cells
            sel = (d >= lo) & (d < lo + 2 * bed.dx)
            layer = np.mean(-sim.stress[interior, K.SZZ][sel]) / np.mean(expected[interior][sel])
            assert abs(layer - 1) < 0.015, (lo, layer)
    assert np.max(np.abs(rho / GLASS_BEADS.rho_c - 1)) < 0.01  # elastic strain well under 1 %
