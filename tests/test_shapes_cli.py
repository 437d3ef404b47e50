"""Shapes, CLI argument parsing and the rotation boundary of the CLI."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rft.cli import parse_params, rotation_from_args
from rft.shapes import c_leg, plate


def test_c_leg_is_closed_half_ring():
    radius, width, thickness = 0.035, 0.01, 0.005
    mesh = c_leg(radius, width, thickness, sections=256)
    assert mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0
    exact = np.pi * radius * thickness * width  # half annulus area x width
    assert mesh.volume == pytest.approx(exact, rel=1e-3)
    # Hip at the origin, toe two radii below, bulging towards +x.
    assert mesh.bounds[1, 2] == pytest.approx(thickness / 2)
    assert mesh.bounds[0, 2] == pytest.approx(-2 * radius - thickness / 2)
    assert mesh.bounds[0, 0] == pytest.approx(0.0, abs=1e-12)


def test_c_leg_rejects_bad_dimensions():
    with pytest.raises(ValueError, match="thickness"):
        c_leg(radius=0.01, thickness=0.05)


def test_plate_extents():
    assert np.allclose(plate(0.2, 0.1, 0.01).extents, (0.2, 0.1, 0.01))


def test_parse_params_types():
    assert parse_params(["zeta=1e6", "medium=poppy_lp", "n=3", "flag=true", "mu-s=0.4"]) == {
        "zeta": 1e6, "medium": "poppy_lp", "n": 3, "flag": True, "mu_s": 0.4}
    with pytest.raises(SystemExit, match="KEY=VALUE"):
        parse_params(["zeta"])


def test_quaternion_is_wxyz_like_trimesh_and_not_scipy_order():
    rotation = Rotation.from_rotvec([0.3, -0.2, 0.9])
    x, y, z, w = rotation.as_quat()  # scipy order is (x, y, z, w)
    assert np.allclose(rotation_from_args(None, [w, x, y, z]), rotation.as_matrix())
    assert not np.allclose(rotation_from_args(None, [x, y, z, w]), rotation.as_matrix())


def test_rotation_matrix_and_conflicts():
    matrix = Rotation.from_rotvec([0, 0, 0.5]).as_matrix()
    assert np.allclose(rotation_from_args(matrix.ravel().tolist(), None), matrix)
    assert np.allclose(rotation_from_args(None, None), np.eye(3))
    with pytest.raises(SystemExit, match="not both"):
        rotation_from_args(matrix.ravel().tolist(), [1, 0, 0, 0])
    with pytest.raises(SystemExit, match="quaternion"):
        rotation_from_args(None, [0, 0, 0, 0])
