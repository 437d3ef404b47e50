"""Rigid-body Stokes flow around triangle meshes: regularised-Stokeslet boundary elements.

Method
------
Single-layer boundary integral (valid for closed bodies and for zero-thickness open plates):

    u(x) = 1 / (8 pi eta) * sum_j integral_{T_j} S^eps(x - y) g_j dS(y)      (+ image terms)

with piecewise-constant force density g_j on each triangle T_j (the force per area the body
exerts on the fluid; for a closed rigid body this is minus the traction, for an open plate
minus the traction jump across it) and collocation at the face centroids, where the no-slip
condition u = V + W x (x - origin) is imposed. S^eps is the regularised Stokeslet of
Cortez, Fauci & Medovikov (2005). The traction is represented coarsely (one vector per face)
and the kernel is integrated finely (sub-triangle rule whose level grows as a neighbour gets
closer, exact polar integration on the self element) -- the mesh-based form of the
"nearest-neighbour" idea of Gallagher & Smith (2018) and of Smith's (2009) regularised
Stokeslet boundary elements: the quadrature, not the force discretisation, resolves the
kernel, so eps can be small and its O(eps) error negligible.

Regularisation choice: ``eps = eps_rel * h_mean`` with ``h_mean`` the mean longest face
edge and ``eps_rel = 1e-3`` by default. The self element is integrated exactly for any eps
(eps = 0 included), and every other element is at least an inradius away from its
collocation point, so eps is not needed for stability; it is kept small and positive so
that coincident points (touching parts) stay finite, and its error is O(eps / L): measured
on a 320-face sphere, drag changes by +0.007 % (eps_rel = 1e-3), +0.08 % (1e-2),
+0.8 % (1e-1), +2.7 % (0.3) against eps = 0. With eps a fixed fraction of h the
regularisation error vanishes with h along with the discretisation error; the study
``solvers/stokes/studies/convergence.py`` prints both sweeps.

Free surface
------------
A flat free-slip plane z = h (fluid below) is represented by the mirror image of every
Stokeslet at (x, y, 2h - z) with strength (g_x, g_y, -g_z); this gives u_z = 0 and
du_x/dz = du_y/dz = 0 on the plane (checked in the tests). Bodies must lie in z <= h; they
may touch the plane along edges (the seed's garden hoe), but then only motions tangent to
the plane at the contact line are well posed (a warning is given otherwise: the flat surface
cannot rise or fall with the body, and the force grows without bound under refinement).

Cost
----
Memory: one dense (3N, 3N) float64 matrix, 72 N^2 bytes (N = number of faces; N = 2000 is
288 MB) plus the same for its LU factors. Time: assembly O(N^2) in numba (parallel over
collocation points), LU O(N^3) in LAPACK, then each motion is a cheap O(N^2) solve.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import warnings

import numpy as np
import scipy.linalg

from . import _kernels

__all__ = [
    "StokesError",
    "StokesProblem",
    "RigidMotionResult",
    "SuperpositionResult",
    "solve_rigid_motion",
    "resistance_matrix",
    "superposition_test",
]

#: Default regularisation length, as a fraction of the mean longest face edge.
DEFAULT_EPS_REL = 1e-3
#: Elements closer than NEAR_FACTOR * size are integrated with a refined sub-triangle rule.
DEFAULT_NEAR_FACTOR = 4.0
#: Cap on the sub-triangle level (MAX_LEVEL^2 quadrature points per near element).
DEFAULT_MAX_LEVEL = 16
#: Gauss-Legendre points per edge in the self-element angular integral (32: 1e-6 relative
#: accuracy for triangles of aspect ratio 20, round-off for well-shaped ones).
SELF_GAUSS_POINTS = 32
#: Default memory cap for the dense matrix and its LU factors, bytes.
DEFAULT_MAX_MATRIX_BYTES = 4 * 2**30


class StokesError(ValueError):
    """Invalid input to the Stokes solver (bad mesh, viscosity, motion or free surface)."""


@dataclass(frozen=True)
class RigidMotionResult:
    """Forces of the fluid on a rigid body in prescribed motion.

    Attributes
    ----------
    force : (3,) float
        Total force of the fluid on the body, N.
    torque : (3,) float
        Total torque of the fluid on the body about ``origin``, N m.
    origin : (3,) float
        Torque reference point (and point whose velocity is ``velocity``).
    traction : (n, 3) float
        Force per area of the fluid on each face, Pa (for an open plate: the sum over its
        two sides).
    face_centers : (n, 3) float
    face_areas : (n,) float
    face_part : (n,) int
        Index of the part each face belongs to.
    part_forces : (p, 3) float
        Force on each part while the whole body moves.
    part_torques : (p, 3) float
        Torque on each part about ``origin`` while the whole body moves.
    """

    force: np.ndarray
    torque: np.ndarray
    origin: np.ndarray
    traction: np.ndarray
    face_centers: np.ndarray
    face_areas: np.ndarray
    face_part: np.ndarray
    part_forces: np.ndarray
    part_torques: np.ndarray


@dataclass(frozen=True)
class SuperpositionResult:
    """Whole body against its parts moving alone.

    Attributes
    ----------
    force_whole : (3,) float
        Force on the composite body moving as one.
    part_forces_in_whole : (p, 3) float
        Force on each part while moving as part of the whole.
    part_forces_alone : (p, 3) float
        Force on each part moving alone with exactly the pose and motion it had in the whole.
    force_parts : (3,) float
        ``part_forces_alone.sum(axis=0)``.
    error : float
        ``|force_whole - force_parts| / |force_whole|``.
    """

    force_whole: np.ndarray
    part_forces_in_whole: np.ndarray
    part_forces_alone: np.ndarray
    force_parts: np.ndarray
    error: float
    extra: dict = field(default_factory=dict)


def _as_vector3(value, name):
    """Return ``value`` as a finite (3,) float array or raise StokesError."""
    arr = np.asarray(value, dtype=float)
    if arr.shape != (3,):
        raise StokesError(f"{name} must have shape (3,), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise StokesError(f"{name} must be finite, got {arr}")
    return arr


def _mesh_triangles(mesh, index):
    """(n, 3, 3) float triangles of a trimesh.Trimesh (or object with vertices/faces)."""
    try:
        vertices = np.asarray(mesh.vertices, dtype=float)
        faces = np.asarray(mesh.faces, dtype=np.int64)
    except AttributeError as exc:
        raise StokesError(f"part {index} is not a mesh (needs .vertices and .faces)") from exc
    if vertices.ndim != 2 or vertices.shape[1] != 3 or len(vertices) == 0:
        raise StokesError(f"part {index}: vertices must be a non-empty (n, 3) array")
    if faces.ndim != 2 or faces.shape[1] != 3 or len(faces) == 0:
        raise StokesError(f"part {index}: faces must be a non-empty (m, 3) array")
    if not np.all(np.isfinite(vertices)):
        raise StokesError(f"part {index}: vertices contain NaN or inf")
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise StokesError(f"part {index}: face indices out of range")
    return vertices[faces]


def _face_geometry(tris, part_of_face):
    """Centroids, areas, unit normals and sizes (longest edge) of (n, 3, 3) triangles."""
    e1 = tris[:, 1] - tris[:, 0]
    e2 = tris[:, 2] - tris[:, 0]
    e3 = tris[:, 2] - tris[:, 1]
    cross = np.cross(e1, e2)
    double_area = np.linalg.norm(cross, axis=1)
    sizes = np.sqrt(np.max([np.einsum("ij,ij->i", e, e) for e in (e1, e2, e3)], axis=0))
    # A face is degenerate when its area is tiny against its longest edge squared: the
    # polar self integral and the collocation point would then be meaningless.
    degenerate = double_area <= 1e-10 * np.maximum(sizes, 1e-300) ** 2
    if np.any(degenerate):
        bad = np.flatnonzero(degenerate)
        parts = sorted(set(part_of_face[bad].tolist()))
        raise StokesError(
            f"{bad.size} degenerate (zero-area) face(s), in part(s) {parts}; "
            "remove them (trimesh: mesh.update_faces(mesh.nondegenerate_faces()))")
    centroids = tris.mean(axis=1)
    normals = cross / double_area[:, None]
    return centroids, 0.5 * double_area, normals, sizes


class StokesProblem:
    """A rigid composite body in Stokes flow, assembled and factorised once.

    Parameters
    ----------
    parts : trimesh.Trimesh or sequence of trimesh.Trimesh
        The body's surface, world frame, metres. Parts move together as one rigid body;
        a thin plate is an open single-sheet mesh (zero thickness). Closed meshes should
        be thicker than their face size.
    eta : float
        Dynamic viscosity, Pa s (> 0).
    free_surface_z : float or None
        Height h of a flat free-slip surface with fluid in z < h; None for unbounded fluid.
    eps_rel : float
        Regularisation length as a fraction of the mean longest face edge.
    eps : float or None
        Absolute regularisation length, m (overrides ``eps_rel``).
    near_factor : float
        Elements within ``near_factor`` face sizes get a refined quadrature.
    max_level : int
        Largest sub-triangle level of the refined quadrature.
    max_matrix_bytes : int
        Refuse to assemble when the matrix and its LU factors would exceed this.

    Raises
    ------
    StokesError
        On NaN/inf vertices, empty or degenerate meshes, non-positive or non-finite eta,
        or a body crossing the free surface.
    """

    def __init__(self, parts, eta, *, free_surface_z=None, eps_rel=DEFAULT_EPS_REL,
                 eps=None, near_factor=DEFAULT_NEAR_FACTOR, max_level=DEFAULT_MAX_LEVEL,
                 max_matrix_bytes=DEFAULT_MAX_MATRIX_BYTES):
        eta = float(eta)
        if not np.isfinite(eta) or eta <= 0.0:
            raise StokesError(f"eta must be a positive finite viscosity (Pa s), got {eta}")
        if hasattr(parts, "vertices"):
            parts = [parts]
        parts = list(parts)
        if not parts:
            raise StokesError("parts is empty: give at least one mesh")
        tris = [_mesh_triangles(mesh, k) for k, mesh in enumerate(parts)]
        self.face_part = np.concatenate(
            [np.full(len(t), k, dtype=np.int64) for k, t in enumerate(tris)])
        self.triangles = np.ascontiguousarray(np.concatenate(tris))
        self.centroids, self.areas, self.normals, self.sizes = _face_geometry(
            self.triangles, self.face_part)
        self.n_parts = len(parts)
        self.eta = eta
        self.free_surface_z = self._check_free_surface(free_surface_z)
        self.eps = self._regularisation(eps, eps_rel)
        self.near_factor = float(near_factor)
        self.max_level = int(max_level)
        if self.near_factor <= 0 or self.max_level < 1:
            raise StokesError("near_factor must be > 0 and max_level >= 1")
        needed = 2 * self.matrix_bytes
        if needed > max_matrix_bytes:
            raise StokesError(
                f"{self.n_faces} faces need {needed / 2**30:.2f} GiB for the dense matrix "
                f"and its LU factors (limit {max_matrix_bytes / 2**30:.2f} GiB); coarsen "
                "the mesh or raise max_matrix_bytes")
        self._lu = None

    # ------------------------------------------------------------------ set-up helpers
    def _check_free_surface(self, free_surface_z):
        if free_surface_z is None:
            return None
        h = float(free_surface_z)
        if not np.isfinite(h):
            raise StokesError(f"free_surface_z must be finite or None, got {h}")
        z = self.triangles[..., 2]
        tol = 1e-9 * max(float(np.ptp(self.triangles)), 1.0)
        if np.any(z > h + tol):
            raise StokesError(
                f"body crosses the free surface z = {h}: highest vertex at z = {z.max()}; "
                "the image method needs the whole body in the fluid (z <= h)")
        touching = np.abs(z - h) <= tol
        # vertices on the surface: a contact line, where the body's velocity must be
        # tangent to the flat surface for the problem to be well posed (checked in solve)
        self._contact_points = self.triangles[touching]
        in_plane = np.all(touching, axis=1)
        if np.any(in_plane):
            raise StokesError(
                f"{int(in_plane.sum())} face(s) lie in the free surface z = {h}; "
                "a body may touch the surface along edges but not lie in it")
        return h

    def _check_contact_line(self, velocity, angular_velocity, origin):
        """Warn when a contact line on the free surface moves normal to it.

        The flat free surface cannot follow such a motion: the body's normal velocity
        jumps to its image's opposite value at the contact line, and the force diverges
        (logarithmically) under mesh refinement.
        """
        points = getattr(self, "_contact_points", None)
        if points is None or len(points) == 0:
            return
        u = velocity + np.cross(angular_velocity, points - origin)
        scale = max(float(np.abs(velocity).max()),
                    float(np.abs(angular_velocity).max() * np.ptp(self.triangles)), 1e-300)
        if np.abs(u[:, 2]).max() > 1e-9 * scale:
            warnings.warn(
                "the body touches the free surface and its contact points move normal to "
                "it; a flat free surface cannot follow, the result is mesh-dependent "
                "(diverges under refinement)", RuntimeWarning, stacklevel=3)

    def _regularisation(self, eps, eps_rel):
        if eps is None:
            eps_rel = float(eps_rel)
            if not np.isfinite(eps_rel) or eps_rel < 0:
                raise StokesError(f"eps_rel must be finite and >= 0, got {eps_rel}")
            return eps_rel * float(self.sizes.mean())
        eps = float(eps)
        if not np.isfinite(eps) or eps < 0:
            raise StokesError(f"eps must be finite and >= 0, got {eps}")
        return eps

    # ------------------------------------------------------------------ properties
    @property
    def n_faces(self):
        """Number of faces (unknown force vectors)."""
        return int(len(self.triangles))

    @property
    def matrix_bytes(self):
        """Bytes of the dense (3N, 3N) float64 matrix: 72 N^2."""
        return 72 * self.n_faces ** 2

    # ------------------------------------------------------------------ assembly / solve
    def assemble(self):
        """Dense single-layer matrix M, (3N, 3N) float: u(centroids) = M @ g.flat."""
        gauss_x, gauss_w = np.polynomial.legendre.leggauss(SELF_GAUSS_POINTS)
        use_image = self.free_surface_z is not None
        matrix = _kernels._assemble_single_layer(
            self.centroids, self.triangles, self.centroids, self.sizes, self.areas,
            self.eps, self.near_factor, self.max_level, gauss_x, gauss_w, use_image,
            0.0 if self.free_surface_z is None else self.free_surface_z)
        matrix *= 1.0 / (8.0 * np.pi * self.eta)
        return matrix

    def _factor(self):
        if self._lu is None:
            self._lu = scipy.linalg.lu_factor(self.assemble(), overwrite_a=True,
                                              check_finite=True)
        return self._lu

    def rigid_velocity(self, velocity, angular_velocity=None, origin=None):
        """Face-centroid velocities V + W x (c - origin), (n, 3) float."""
        velocity = _as_vector3(velocity, "velocity")
        angular_velocity = _as_vector3(
            np.zeros(3) if angular_velocity is None else angular_velocity,
            "angular_velocity")
        origin = _as_vector3(np.zeros(3) if origin is None else origin, "origin")
        return velocity + np.cross(angular_velocity, self.centroids - origin), origin

    def solve_density(self, face_velocity):
        """Force density on the fluid, (n, 3) float, for face velocities (n, 3) float.

        Several motions at once: pass (n, 3, k) and get (n, 3, k).
        """
        u = np.asarray(face_velocity, dtype=float)
        if u.shape[:2] != (self.n_faces, 3):
            raise StokesError(f"face_velocity must be ({self.n_faces}, 3[, k]), got {u.shape}")
        if not np.all(np.isfinite(u)):
            raise StokesError("face_velocity contains NaN or inf")
        rhs = u.reshape(3 * self.n_faces, -1)
        g = scipy.linalg.lu_solve(self._factor(), rhs)
        return g.reshape(u.shape)

    def solve(self, velocity, angular_velocity=None, origin=None):
        """Force and torque of the fluid on the body in rigid motion.

        Parameters
        ----------
        velocity : (3,) float
            Velocity of the point ``origin``, m/s (world frame).
        angular_velocity : (3,) float, optional
            rad/s, default zero.
        origin : (3,) float, optional
            Reference point for velocity and torque, default (0, 0, 0).

        Returns
        -------
        RigidMotionResult
        """
        face_velocity, origin = self.rigid_velocity(velocity, angular_velocity, origin)
        self._check_contact_line(_as_vector3(velocity, "velocity"),
                                 _as_vector3(np.zeros(3) if angular_velocity is None
                                             else angular_velocity, "angular_velocity"),
                                 origin)
        traction = -self.solve_density(face_velocity)
        return self._result(traction, origin)

    def _result(self, traction, origin):
        face_force = traction * self.areas[:, None]
        face_torque = np.cross(self.centroids - origin, face_force)
        part_forces = np.zeros((self.n_parts, 3))
        part_torques = np.zeros((self.n_parts, 3))
        np.add.at(part_forces, self.face_part, face_force)
        np.add.at(part_torques, self.face_part, face_torque)
        return RigidMotionResult(
            force=face_force.sum(axis=0), torque=face_torque.sum(axis=0), origin=origin,
            traction=traction, face_centers=self.centroids.copy(),
            face_areas=self.areas.copy(), face_part=self.face_part.copy(),
            part_forces=part_forces, part_torques=part_torques)

    def resistance_matrix(self, origin=None):
        """6x6 resistance matrix R about ``origin``: (F, T) = -R @ (V, W).

        Returns
        -------
        R : (6, 6) float
            Blocks [[K, C^T], [C, Omega]]: K translation (N s/m), C coupling (N s),
            Omega rotation (N m s). Symmetric positive definite in exact Stokes flow.
        """
        origin = _as_vector3(np.zeros(3) if origin is None else origin, "origin")
        u = np.zeros((self.n_faces, 3, 6))
        for k in range(3):
            u[:, k, k] = 1.0
            unit = np.zeros(3)
            unit[k] = 1.0
            u[:, :, 3 + k] = np.cross(unit, self.centroids - origin)
        g = self.solve_density(u)                      # (n, 3, 6): density on the fluid
        face_force = g * self.areas[:, None, None]     # force on the fluid = -force on body
        R = np.empty((6, 6))
        R[:3] = face_force.sum(axis=0)
        arm = (self.centroids - origin)[:, :, None]
        R[3:] = np.cross(arm, face_force, axisa=1, axisb=1, axisc=1).sum(axis=0)
        return R

    def velocity_at(self, points, density):
        """Fluid velocity at field points for a solved force density.

        Parameters
        ----------
        points : (p, 3) float
            Field points in the fluid (off the body surface).
        density : (n, 3) float
            Force per area on the fluid (``-result.traction``).

        Returns
        -------
        (p, 3) float
        """
        points = np.ascontiguousarray(np.asarray(points, dtype=float).reshape(-1, 3))
        density = np.ascontiguousarray(np.asarray(density, dtype=float))
        use_image = self.free_surface_z is not None
        u = _kernels._velocity_from_elements(
            points, self.triangles, self.centroids, self.sizes, self.areas, density,
            self.eps, self.near_factor, self.max_level, use_image,
            0.0 if self.free_surface_z is None else self.free_surface_z)
        return u / (8.0 * np.pi * self.eta)


# ---------------------------------------------------------------------- convenience API
def solve_rigid_motion(parts, velocity, angular_velocity=None, *, eta, origin=None,
                       free_surface_z=None, **options):
    """Force and torque on a rigid (composite) body in Stokes flow.

    Parameters
    ----------
    parts : trimesh.Trimesh or sequence of trimesh.Trimesh
    velocity : (3,) float
        Velocity of ``origin``, m/s.
    angular_velocity : (3,) float, optional
    eta : float
        Viscosity, Pa s.
    origin : (3,) float, optional
        Reference point for velocity and torque (default (0, 0, 0)).
    free_surface_z : float or None
        Flat free-slip surface z = h above the fluid; None for unbounded.
    **options
        Passed to :class:`StokesProblem` (eps_rel, eps, near_factor, max_level, ...).

    Returns
    -------
    RigidMotionResult
    """
    problem = StokesProblem(parts, eta, free_surface_z=free_surface_z, **options)
    return problem.solve(velocity, angular_velocity, origin)


def resistance_matrix(parts, *, eta, origin=None, free_surface_z=None, **options):
    """6x6 resistance matrix about ``origin`` ((F, T) = -R @ (V, W)); see StokesProblem."""
    problem = StokesProblem(parts, eta, free_surface_z=free_surface_z, **options)
    return problem.resistance_matrix(origin)


def superposition_test(parts, velocity, angular_velocity=None, *, eta, origin=None,
                       free_surface_z=None, **options):
    """Force on the whole composite body against the sum of its parts moving alone.

    Each part alone keeps exactly the pose it has in the whole and the velocity field of
    the whole (same ``velocity``, ``angular_velocity`` about the same ``origin``).

    Returns
    -------
    SuperpositionResult
    """
    if hasattr(parts, "vertices"):
        parts = [parts]
    parts = list(parts)
    whole_problem = StokesProblem(parts, eta, free_surface_z=free_surface_z, **options)
    whole = whole_problem.solve(velocity, angular_velocity, origin)
    # The parts alone use the whole's regularisation length, so that the comparison
    # differs only in which faces are present.
    options = {**options, "eps": whole_problem.eps}
    alone = np.array([
        solve_rigid_motion(part, velocity, angular_velocity, eta=eta, origin=origin,
                           free_surface_z=free_surface_z, **options).force
        for part in parts])
    force_parts = alone.sum(axis=0)
    error = float(np.linalg.norm(whole.force - force_parts) / np.linalg.norm(whole.force))
    return SuperpositionResult(force_whole=whole.force, part_forces_in_whole=whole.part_forces,
                               part_forces_alone=alone, force_parts=force_parts, error=error)

