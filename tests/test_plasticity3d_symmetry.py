"""The symmetries a 3D table relies on (rft.tables.symmetry3d), on the 3D solver itself.

Each pair of runs is the same physical problem twice (S2, S3) or its image under a symmetry of
the bed, the points and the grid (the mirror y -> -y; a quarter turn about the vertical axis of a
square bed), so the forces agree to round-off at every step of a short run; the sweep then
computes only one case of each pair. (S1, the mirror psi -> -psi, is
tests/test_plasticity3d.py::test_plate_turned_out_of_plane_mirrors_in_y.) At steady state, by
rfp3d at 4 cells per plate length: solvers/sweep/studies/symmetry3d.py.
"""

from __future__ import annotations

import numpy as np

from solvers.plasticity import GLASS_BEADS
from solvers.plasticity.shapes3d import Plate3D, rotation_xz, rotation_z
from solvers.plasticity.simulation3d import Bed3D, Intruder3D, Simulation3D

DX = 0.01
SPEED = 0.2


def _forces(beta_deg, psi_deg, gamma_deg):
    """Force history (steps, 3) of a 4 x 4 cell plate at (beta, psi) moving at gamma below +x in
    a 12 x 12 x 10 cell bed, 150 steps after a short settle."""
    bed = Bed3D(width=12 * DX, breadth=12 * DX, height=10 * DX, dx=DX)
    g = np.radians(gamma_deg)
    plate = Intruder3D(Plate3D(4 * DX, 4 * DX), position=(6 * DX, 6 * DX, 5.3 * DX),
                       rotation=rotation_z(np.radians(psi_deg)) @ rotation_xz(np.radians(beta_deg)),
                       velocity=(SPEED * np.cos(g), 0.0, -SPEED * np.sin(g)), ramp_time=0.005)
    sim = Simulation3D(bed, GLASS_BEADS, [plate], threads=1)
    sim.settle(duration=50 * sim.dt)
    sim.run(150 * sim.dt, record_every=1)
    return sim.force_history()[1][:, 0]


def _agree(a, b):
    scale = np.abs(a).max()
    assert scale > 0
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-9 * scale)


def test_s2_psi_90_at_minus_beta_is_the_mirror_image():
    """alpha(-beta, g, 90) = (alpha_x, -alpha_y, alpha_z)(beta, g, 90)."""
    plus, minus = _forces(30, 90, 45), _forces(-30, 90, 45)
    _agree(minus, plus * [1, -1, 1])
    assert np.abs(plus[-30:, 1]).mean() > 0.02 * np.abs(plus).max()  # a real sideways force


def test_s3_beta_plus_and_minus_90_are_one_plate():
    """alpha(-90, g, psi) = alpha(90, g, psi): the two faces of one vertical plate."""
    _agree(_forces(-90, 30, 45), _forces(90, 30, 45))


def test_s4_vertical_motion_turns_with_psi():
    """A quarter turn about the vertical axis through the centre of the square bed maps bed,
    points and grid onto themselves: the plate (beta, psi = 90) moving vertically feels the
    force of (beta, 0) turned by 90 deg, (F_x, F_y) -> (-F_y, F_x)."""
    at0, at90 = _forces(30, 0, 90), _forces(30, 90, 90)
    _agree(at90, np.column_stack([-at0[:, 1], at0[:, 0], at0[:, 2]]))
    assert np.abs(at0[-30:, 0]).mean() > 0.02 * np.abs(at0).max()  # a real horizontal force
