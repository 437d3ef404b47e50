"""Rigid intruder shapes of the 3D solver: boxes in the body frame, zero-thickness plates
included, and their unions.

A :class:`Box` sits at ``centre`` in the body frame with its edges along the columns of
``rotation`` (default: the body axes); an :class:`~solvers.plasticity.simulation3d.Intruder3D`
places the body with a position and a rotation. One zero edge makes a zero-thickness rectangular
plate (the seed's rigid surface), which the field contact handles like the 2D solver's
zero-thickness segment. A :class:`Mesh3D` is a closed triangle mesh (trimesh), whose signed
distance the solver samples once on a lattice. A :class:`Union3D` of these is one rigid body
whose parts (their ``part`` names) report their forces separately, as the 2D ``Union`` does.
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


@dataclass
class Mesh3D:
    """A closed triangle mesh as a rigid body, in its body frame.

    The solver samples the mesh's signed distance (``trimesh.proximity.signed_distance``) once,
    on a lattice of spacing ``spacing`` grid cells covering the mesh and the band of grid around
    it that the field contact reads, and interpolates it trilinearly (exact on the flat parts of
    a surface; within a fraction of the spacing near edges and corners). The mesh must be
    watertight; a part thinner than the spacing can be missed (zero-thickness plates are
    :class:`Box` es).

    Parameters
    ----------
    mesh : trimesh.Trimesh
        Closed (watertight) mesh, vertices in the body frame (m).
    part : str
        Part name for the force records.
    spacing : float
        Lattice spacing in grid cells (default 0.5).
    """

    mesh: object
    part: str = "body"
    spacing: float = 0.5
    kind = "grid"
    centre = (0.0, 0.0, 0.0)

    def __post_init__(self):
        import trimesh
        if not isinstance(self.mesh, trimesh.Trimesh):
            raise InputError(f"Mesh3D needs a trimesh.Trimesh, got {type(self.mesh).__name__}")
        if not self.mesh.is_watertight or not self.mesh.volume > 0:
            raise InputError("Mesh3D needs a closed (watertight) mesh with positive volume "
                             f"(watertight {self.mesh.is_watertight}, volume {self.mesh.volume:.3g})")
        if not self.spacing > 0:
            raise InputError(f"Mesh3D spacing must be > 0 cells, got {self.spacing}")
        self.rotation = np.eye(3)
        self._samples = {}

    @property
    def half(self):
        """(3,) float: half extents of the mesh's bounding box about the body origin."""
        return np.abs(self.mesh.bounds).max(axis=0)

    def volume(self):
        return float(self.mesh.volume)

    def bound_radius(self):
        return float(np.linalg.norm(self.mesh.vertices, axis=1).max())

    def boxes(self):
        return [self]

    def min_feature(self):
        return float(self.mesh.extents.min())

    def corners(self):
        """(8, 3) float: the corners of the mesh's bounding box."""
        lo, hi = self.mesh.bounds
        return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                         for z in (lo[2], hi[2])])

    def sample(self, dx, margin):
        """The signed distance (negative inside) on a lattice of spacing ``spacing * dx`` that
        covers the mesh's bounds grown by ``margin`` (m). Cached per (dx, margin).

        Returns (origin (3,), h, values (n0, n1, n2) float64)."""
        key = (float(dx), float(margin))
        if key not in self._samples:
            import trimesh
            h = self.spacing * dx
            lo, hi = self.mesh.bounds
            n = np.ceil((hi - lo + 2.0 * margin) / h).astype(int) + 1
            origin = 0.5 * (lo + hi) - 0.5 * (n - 1) * h
            axes = [origin[a] + h * np.arange(n[a]) for a in range(3)]
            pts = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
            # trimesh's signed distance is positive inside
            values = -trimesh.proximity.signed_distance(self.mesh, pts)
            self._samples[key] = (origin, h, np.ascontiguousarray(values.reshape(tuple(n))))
        return self._samples[key]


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
    """dict part -> volume of a Box, Mesh3D or Union3D (overlaps counted twice)."""
    return shape.volumes() if isinstance(shape, Union3D) else Union3D([shape]).volumes()


def plate_from_mesh(mesh, part="plate", origin=(0.0, 0.0, 0.0), rtol=1e-6):
    """The zero-thickness :class:`Box` a flat rectangular triangle mesh describes.

    For open plate meshes (the checker's V wings, :func:`solvers.stokes.meshes.v_intruder`):
    the box's normal (body z) is the mesh's area-weighted face normal, its body x the rectangle
    edge closest to the world x axis (taken with a positive x component; ties go to y, then z),
    so a plate turned by :func:`rotation_xz` comes back with that rotation.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        Flat rectangle (any triangulation), vertices in the frame of ``origin`` (m).
    part : str
        Part name of the box.
    origin : (3,) float
        Body origin the box's centre is given from (m).
    rtol : float
        Tolerance, relative to the rectangle's size, of the flatness and rectangle tests.

    Returns
    -------
    Box
        ``size = (edge along body x, edge along body y, 0)``.

    Raises
    ------
    InputError
        If the mesh is empty, not flat, or not a filled rectangle.
    """
    v = np.asarray(mesh.vertices, float) - np.asarray(origin, float)
    area = float(mesh.area)
    if len(mesh.faces) == 0 or not area > 0:
        raise InputError(f"part {part!r}: a plate mesh needs faces with area, got {len(mesh.faces)} faces")
    normal = (mesh.face_normals * mesh.area_faces[:, None]).sum(axis=0)
    if np.linalg.norm(normal) < (1.0 - rtol) * area:
        raise InputError(f"part {part!r} is not a flat plate: its faces' normals do not agree")
    normal /= np.linalg.norm(normal)
    size = np.ptp(v, axis=0).max()
    if np.abs((v - v.mean(axis=0)) @ normal).max() > rtol * size:
        raise InputError(f"part {part!r} is not a flat plate: vertices lie off its plane")
    u = _edge_closest_to_x(mesh, normal)
    w = np.cross(normal, u)
    along = v @ np.column_stack([u, w])
    lo, hi = along.min(axis=0), along.max(axis=0)
    sides = hi - lo
    if abs(sides[0] * sides[1] - area) > 10 * rtol * area:
        raise InputError(f"part {part!r} is not a filled rectangle: area {area:.6g} m^2, its "
                         f"bounding rectangle {sides[0]:.6g} x {sides[1]:.6g} m")
    centre = 0.5 * (lo[0] + hi[0]) * u + 0.5 * (lo[1] + hi[1]) * w \
        + float(np.mean(v @ normal)) * normal
    return Box((float(sides[0]), float(sides[1]), 0.0), part, tuple(centre),
               np.column_stack([u, w, normal]))


def _edge_closest_to_x(mesh, normal):
    """Unit direction of the boundary edge of a flat mesh nearest to the world x axis, in the
    plane of ``normal``, with a positive x component (ties: y, then z)."""
    import trimesh

    boundary = trimesh.grouping.group_rows(mesh.edges_sorted, require_count=1)
    edges = mesh.vertices[mesh.edges_sorted[boundary, 1]] - mesh.vertices[mesh.edges_sorted[boundary, 0]]
    edges = edges - (edges @ normal)[:, None] * normal
    edges = edges[np.linalg.norm(edges, axis=1) > 0]
    edges /= np.linalg.norm(edges, axis=1)[:, None]
    # sign: each edge's first clearly non-zero component positive
    first = np.argmax(np.abs(edges) > 1e-9, axis=1)
    edges *= np.sign(edges[np.arange(len(edges)), first])[:, None]
    key = np.round(np.abs(edges), 9)
    best = np.lexsort((-key[:, 2], -key[:, 1], -key[:, 0]))[0]
    return edges[best]
