"""Rigid intruder shapes of the 3D solver: boxes in the body frame, zero-thickness plates included.

A :class:`Box` is centred on the body origin with its edges along the body axes; an
:class:`~solvers.plasticity.simulation3d.Intruder3D` places it with a position and a rotation.
One zero edge makes a zero-thickness rectangular plate (the seed's rigid surface), which the
field contact handles like the 2D solver's zero-thickness segment.
"""

from dataclasses import dataclass

import numpy as np

from .errors import InputError


@dataclass
class Box:
    """Rectangular box of edge lengths ``size`` = (lx, ly, lz) along the body axes (m).

    At most one edge may be zero: a zero-thickness plate whose normal is that body axis.
    """

    size: tuple
    part: str = "body"

    def __post_init__(self):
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
        return float(np.linalg.norm(self.half))

    def min_feature(self):
        return float(min(self.size))

    def corners(self):
        """(8, 3) float: body-frame corners."""
        signs = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], float)
        return signs * self.half


def Plate3D(length, width, thickness=0.0, part="plate"):
    """Rectangular plate: ``length`` along body x, ``width`` along body y, ``thickness`` along
    body z (its normal). ``thickness=0`` is the zero-thickness plate."""
    if not (length > 0 and width > 0 and thickness >= 0):
        raise InputError(f"plate length and width must be > 0 and thickness >= 0, got "
                         f"{length}, {width}, {thickness}")
    return Box((length, width, thickness), part)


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
