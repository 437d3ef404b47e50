"""rfp cases on small grids: conventions, rate independence, scaling with rho_c g and L^2."""

import numpy as np
import pytest

from solvers.plasticity import GLASS_BEADS, Material, rfp
from solvers.plasticity.case import garden_hoe, plate_geometry

SMALL = dict(length=0.04, depth=0.06, cells_per_length=6, travel=0.4, threads=1,
             extrapolate_speed=False)


def test_plate_geometry_conventions():
    # horizontal plate pushed down: leading face is the bottom, r_hat = x
    t, n, v, r = plate_geometry(0.0, np.pi / 2)
    np.testing.assert_allclose(n, [0, -1], atol=1e-12)
    np.testing.assert_allclose(v, [0, -1], atol=1e-12)
    assert r == 1.0
    # vertical plate moving sideways: normal +x, beta = pi/2 (either face gives the same beta)
    t, n, v, r = plate_geometry(np.pi / 2, 0.0)
    np.testing.assert_allclose(n, [1, 0], atol=1e-12)
    # tilted plate moving straight down: the leading face is the lower one
    t, n, v, r = plate_geometry(np.pi / 4, np.pi / 2)
    np.testing.assert_allclose(n, [np.sqrt(0.5), -np.sqrt(0.5)], atol=1e-12)
    assert r == 1.0


@pytest.fixture(scope="module")
def push_down():
    return rfp(0.0, np.pi / 2, GLASS_BEADS, speed=0.2, **SMALL)


def test_push_down_sign_and_metadata(push_down):
    r = push_down
    assert r.alpha_z > 0 and abs(r.alpha_x) < 0.05 * r.alpha_z
    assert 0 < r.stderr_z < 0.1 * r.alpha_z
    assert r.window[0] >= 0.4 * r.metadata["travel"] - 1e-9
    for key in ("dx", "dt", "material", "bed", "wall_time", "rest_force", "speed"):
        assert key in r.metadata


@pytest.fixture(scope="module")
def extrapolated():
    """rfp's zero-speed extrapolation from 0.1 and 0.2 m/s (two runs)."""
    return rfp(0.0, np.pi / 2, GLASS_BEADS, speed=0.2, **dict(SMALL, extrapolate_speed=True))


def test_extrapolation_combines_the_two_runs(extrapolated, push_down):
    m = extrapolated.metadata
    assert m["extrapolated_from"] == (0.1, 0.2)
    fast = m["by_speed"][0.2]
    slow = m["by_speed"][0.1]
    assert fast[1] == push_down.alpha_z  # runs are deterministic at a fixed thread count
    assert extrapolated.alpha_z == pytest.approx(2 * slow[1] - fast[1], rel=1e-12)
    assert extrapolated.stderr_z == pytest.approx(np.hypot(2 * slow[3], fast[3]), rel=1e-12)


@pytest.fixture(scope="module")
def at_01():
    """The default quasi-static speed, 0.1 m/s, at CFL 0.3."""
    return rfp(0.0, np.pi / 2, GLASS_BEADS, speed=0.1, **SMALL)


def _agree(a, b, k=2.0):
    return abs(a.alpha_z - b.alpha_z) < k * np.hypot(a.stderr_z, b.stderr_z)


def test_rate_independence_at_two_quasi_static_speeds(at_01):
    """Raw alpha at 0.05 and 0.1 m/s agree within 2 standard errors of the difference."""
    slow = rfp(0.0, np.pi / 2, GLASS_BEADS, speed=0.05, **SMALL)
    assert _agree(slow, at_01), (slow.alpha_z, slow.stderr_z, at_01.alpha_z, at_01.stderr_z)


def test_alpha_independent_of_time_step(at_01):
    """Halving dt at fixed speed (CFL 0.3 -> 0.15, same E) changes alpha by less than 2 standard
    errors: the time integration has converged. With APIC alone (flip=0) it had not: on this small
    grid halving dt raised alpha by 7.7 % (1.9 standard errors; NOTES.md has the larger runs)."""
    fine = rfp(0.0, np.pi / 2, GLASS_BEADS, speed=0.1, cfl=0.15, **SMALL)
    assert _agree(fine, at_01), (fine.alpha_z, fine.stderr_z, at_01.alpha_z, at_01.stderr_z)


def test_alpha_scales_with_rho_c_exactly(push_down):
    """Doubling rho_c doubles E (chosen from rho_c g H), leaves c_p, dt and every step the same."""
    heavy = rfp(0.0, np.pi / 2, Material(mu_c=0.38, rho_c=2 * 1638.0), speed=0.2, **SMALL)
    assert heavy.alpha_z / 2 == pytest.approx(push_down.alpha_z, rel=1e-6)


def test_alpha_scales_with_g(push_down):
    """alpha / (rho_c g) is the same at 2 g (dt changes with c_p ~ sqrt(g): close, not bitwise)."""
    r2 = rfp(0.0, np.pi / 2, GLASS_BEADS, speed=0.2, gravity=2 * 9.81, **SMALL)
    a1, a2 = push_down.alpha_z, r2.alpha_z / 2
    assert abs(a2 - a1) < 3 * np.hypot(push_down.stderr_z, r2.stderr_z / 2) + 0.02 * a1


def test_garden_hoe_force_scales_as_L_squared():
    """Plate touching the surface: F / width = rho_c g L^2 Psi. With the speed Froude-scaled
    (V ~ sqrt(g L)) the discrete problem is exactly similar; at equal speed it still holds to a
    few percent (quasi-static)."""
    kw = dict(cells_per_length=6, travel=0.3, threads=1)
    f1, s1, _ = garden_hoe(np.pi / 2, 0.0, length=0.04, speed=0.1, **kw)
    f2, s2, _ = garden_hoe(np.pi / 2, 0.0, length=0.08, speed=0.1 * np.sqrt(2), **kw)
    np.testing.assert_allclose(f2 / 4, f1, rtol=1e-6, atol=1e-9 * abs(f1[0]))
    assert f1[0] < 0  # the grains resist the plate moving +x



@pytest.fixture(scope="module")
def drag_base():
    """The horizontal plate dragged, alpha(0, 0): its small lift was the rate-sensitive case."""
    return rfp(0.0, 0.0, GLASS_BEADS, speed=0.2, **SMALL)


def _agree_both(a, b, k=2.0):
    return (abs(a.alpha_x - b.alpha_x) < k * np.hypot(a.stderr_x, b.stderr_x)
            and abs(a.alpha_z - b.alpha_z) < k * np.hypot(a.stderr_z, b.stderr_z))


def test_plate_moving_along_itself_independent_of_time_step(drag_base):
    """Half the time step at the same speed gives the same alpha(0, 0)."""
    fine = rfp(0.0, 0.0, GLASS_BEADS, speed=0.2, cfl=0.15, **SMALL)
    # dt = cfl dx / (c + V)
    assert fine.metadata["dt"] == pytest.approx(drag_base.metadata["dt"] / 2, rel=1e-6)
    assert _agree_both(fine, drag_base), (fine.alpha_x, fine.alpha_z, drag_base.alpha_x,
                                          drag_base.alpha_z)


def test_plate_moving_along_itself_independent_of_speed():
    """Rate independence at a fixed time step: half the speed, same alpha(0, 0). (0.1 and 0.05
    m/s: at 0.2 m/s this shallow plate's drag carries about 5 % of inertia, ~ rho V^2 over
    rho g d = 0.07 here; NOTES.md, session 10.)"""
    fast = rfp(0.0, 0.0, GLASS_BEADS, speed=0.1, **SMALL)
    slow = rfp(0.0, 0.0, GLASS_BEADS, speed=0.05, **SMALL)
    assert slow.metadata["dt"] == pytest.approx(fast.metadata["dt"], rel=1e-2)
    assert _agree_both(slow, fast), (slow.alpha_x, slow.alpha_z, fast.alpha_x, fast.alpha_z)


def test_an_apic_share_makes_the_drag_depend_on_speed_over_time_step(drag_base):
    """Why the FLIP fraction is 1 - 1e-5 (NOTES.md, session 10): with the old 0.99, the drag of
    the plate moving along itself grows with (1 - flip) (V / dt)^2, so at a fixed step a
    quarter of the speed reads 18 % less on this grid (measured 0.0405 -> 0.0333 N/cm^3), and
    both lie above the default's 0.031 (0.2 m/s) and 0.029 (0.05 m/s)."""
    fast = rfp(0.0, 0.0, GLASS_BEADS, speed=0.2, flip=0.99, **SMALL)
    slow = rfp(0.0, 0.0, GLASS_BEADS, speed=0.05, flip=0.99, **SMALL)
    assert fast.metadata["flip"] == 0.99
    assert slow.alpha_x < 0.9 * fast.alpha_x, (slow.alpha_x, fast.alpha_x)
    assert fast.alpha_x > 1.15 * drag_base.alpha_x, (fast.alpha_x, drag_base.alpha_x)


def test_coulomb_contact_with_a_high_wall_friction_is_rough(drag_base):
    """A wall friction above what the grains can carry (mu_w = 1 against mu_c = 0.38) makes the
    Coulomb contact rough: at 12 cells per length the plate moving along itself gets the rough
    contact's alpha (session 10: 0.0222 and 0.0221 N/cm^3; at 6 cells 14 % less, with FLIP 0.99
    33 % less). A small wall friction lets the grains slip along the faces."""
    fine = dict(SMALL, cells_per_length=12)
    rough = rfp(0.0, 0.0, GLASS_BEADS, speed=0.2, **fine)
    coulomb = rfp(0.0, 0.0, GLASS_BEADS, speed=0.2, contact="coulomb", mu_w=1.0, **fine)
    assert _agree_both(coulomb, rough), (coulomb.alpha_x, coulomb.alpha_z, rough.alpha_x,
                                         rough.alpha_z)
    slippery = rfp(0.0, 0.0, GLASS_BEADS, speed=0.2, contact="coulomb", mu_w=0.2, **SMALL)
    assert slippery.alpha_x < 0.7 * drag_base.alpha_x, (slippery.alpha_x, drag_base.alpha_x)


@pytest.mark.parametrize("gamma", [np.pi / 2, 0.0])
def test_alpha_independent_of_bed_preparation(gamma, push_down, drag_base):
    """The seed's gravity ramp and the K0 start give the same alpha: the static part is the
    buoyancy (zero for the zero-thickness plate), not a force measured after settling."""
    base = push_down if gamma else drag_base
    ramp = rfp(0.0, gamma, GLASS_BEADS, speed=0.2, start="ramp", **SMALL)
    assert ramp.metadata["start"] == "ramp"
    assert _agree_both(ramp, base), (ramp.alpha_x, ramp.alpha_z, base.alpha_x, base.alpha_z)


def test_bed_room_deepens_the_bed_and_is_recorded_only_when_set():
    """rfp(bed_room=k) leaves k times the rule's room beside and under the plate (the plate
    pushed down needs about 2x); the sweep records the setting only when given, so that the
    tables made before it existed still resume (their settings hold no such key)."""
    from solvers.plasticity.case import failure_room, plate_bed_layout
    from solvers.plasticity.errors import InputError
    from solvers.sweep import resolve_settings
    from solvers.sweep.cases import plasticity_case

    L, d, dx = 0.04, 0.08, 0.005
    args = ((1.0, 0.0), (0.0, -1.0), L, d, 0.0, 0.01, dx)
    rule, twice = plate_bed_layout(*args), plate_bed_layout(*args, bed_room=2.0)
    side, below = failure_room(L, d, 0.0)
    assert twice[1] - rule[1] == pytest.approx(below, abs=dx)      # height
    assert twice[0] - rule[0] == pytest.approx(2 * side, abs=dx)   # width: both sides
    assert twice[5] == pytest.approx(2 * rule[5])                  # room beside the plate
    assert twice[3] - rule[3] == pytest.approx(twice[1] - rule[1])
    assert "bed_room" not in resolve_settings(plasticity_case, {})
    assert resolve_settings(plasticity_case, {"bed_room": 2.0})["bed_room"] == 2.0
    with pytest.raises(InputError, match="bed_room must be > 0"):
        rfp(0.0, np.pi / 2, length=L, depth=d, cells_per_length=4, preset="quick",
            bed_room=0.0)
