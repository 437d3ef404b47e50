"""Rigid intruder shapes of the 3D solver: boxes in the body frame, zero-thickness plates
included, and their unions.

A :class:`Box` sits at ``centre`` in the body frame with its edges along the columns of
``rotation`` (default: the body axes); an :class:`~solvers.plasticity.simulation3d.Intruder3D`
places the body with a position and a rotation. One zero edge makes a zero-thickness rectangular
plate (the seed's rigid surface), which the field contact handles like the 2D solver's
zero-thickness segment. A :class:`Union3D` of boxes is one rigid body whose parts (the boxes'
``part`` names) report their forces separately, as the 2D ``Union`` does.
"""

from dataclasses import dataclass, field

import numpy as np

from .errors import InputError


@dataclass
class Box:
    """Rectangular box of edge lengths ``size`` = (lx, ly, lz) along the body axes (m).

    At most one edge may be zero: a zero-thickness plate whose normal is that body axis.
    """

    size: tuple
    part: str = "body"
    centre: tuple = (0.0, 0.0, 0.0)
    rotation: np.ndarray = None

    def __post_init__(self):
        c = np.asarray(self.centre, float)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise InputError(f"box centre must be three finite numbers, got {self.centre}")
        self.centre = tuple(c)
        self.rotation = _check_rotation(self.rotation)
        s = np.asarray(self.size, float)
        if s.shape != (3,) or not np.all(np.isfinite(s)) or np.any(s < 0):
            raise InputError(f"box size must be three finite lengths >= 0, got {self.size}")
        if np.sum(s == 0) > 1:
            raise InputError(f"box size {self.size} has more than one zero edge (a plate has one)")
        self.size = tuple(float(x) for x in s)

    @property
    def half(self):
        """(3,) float: half edge lengths."""
        return 0.5 * np.asarray(self.size)

    def volume(self):
        return float(np.prod(self.size))

    def bound_radius(self):
        """Radius of the sphere about the body origin that encloses the box."""
        return float(np.linalg.norm(self.centre) + np.linalg.norm(self.half))

    def boxes(self):
        return [self]

    def min_feature(self):
        return float(min(self.size))

    def corners(self):
        """(8, 3) float: body-frame corners."""
        signs = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], float)
        return np.asarray(self.centre) + (signs * self.half) @ self.rotation.T


@dataclass
class Union3D:
    """Union of boxes: one rigid body; parts keep their names (forces reported per part)."""

    shapes: list = field(default_factory=list)

    def __post_init__(self):
        if not self.shapes:
            raise InputError("a Union3D needs at least one box")

    def boxes(self):
        return [b for s in self.shapes for b in s.boxes()]

    def bound_radius(self):
        return max(b.bound_radius() for b in self.boxes())

    def min_feature(self):
        return min(b.min_feature() for b in self.boxes())

    def corners(self):
        return np.concatenate([b.corners() for b in self.boxes()])

    def volumes(self):
        """dict part -> summed box volume (overlaps counted twice)."""
        out = {}
        for b in self.boxes():
            out[b.part] = out.get(b.part, 0.0) + b.volume()
        return out


def _check_rotation(rotation):
    rot = np.eye(3) if rotation is None else np.asarray(rotation, float)
    if rot.shape != (3, 3) or not np.allclose(rot.T @ rot, np.eye(3), atol=1e-9) \
            or np.linalg.det(rot) < 0:
        raise InputError("a rotation must be a proper 3 x 3 rotation matrix")
    return rot


def Plate3D(length, width, thickness=0.0, part="plate", centre=(0.0, 0.0, 0.0), rotation=None):
    """Rectangular plate: ``length`` along its x, ``width`` along its y, ``thickness`` along its
    z (its normal), placed in the body frame by ``centre`` and ``rotation``. ``thickness=0`` is
    the zero-thickness plate."""
    if not (length > 0 and width > 0 and thickness >= 0):
        raise InputError(f"plate length and width must be > 0 and thickness >= 0, got "
                         f"{length}, {width}, {thickness}")
    return Box((length, width, thickness), part, centre, rotation)


def rotation_xz(angle):
    """(3, 3) rotation whose columns are the body axes in the world frame, for a body turned by
    ``angle`` (rad) in the x-z plane: body x -> (cos, 0, sin), body z -> (-sin, 0, cos), the
    frame of the 2D solver's ``Plate(..., angle)`` (its normal is body z)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


def rotation_z(angle):
    """(3, 3) rotation by ``angle`` (rad) about the vertical z axis (counter-clockwise seen from
    above): x -> (cos, sin, 0)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def volumes_of(shape):
    """dict part -> volume of a Box or Union3D (overlaps counted twice)."""
    return Union3D([shape]).volumes() if isinstance(shape, Box) else shape.volumes()
