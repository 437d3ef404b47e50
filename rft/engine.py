"""Force and torque on a rigid body: the RFT integral over its leading surface.

:func:`wrench` validates its input and drives the numba kernels of :mod:`rft._kernels`:

1. one pass over (pose, face): rotate normal and centroid, face velocity ``v + w x (c - p)``,
   vertex depths, leading test, clipping at the free surface, exact depth moments; compact rows
   for the leading submerged faces only;
2. optional occlusion rays (:mod:`rft.occlusion`) on those rows;
3. one backend call on the rows (``alpha``, and ``surface_traction`` if the backend has one);
4. force and torque sums per pose.

Poses are processed in chunks of about ``CHUNK_FACES`` (pose, face) pairs, so that memory stays
bounded for many poses of a large mesh; the backend is called once per chunk.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from rft import _kernels, surface as _surface
from rft.angles import element_angles
from rft.backends.base import Backend
from rft.body import Body
from rft.pose import quaternion_matrix

__all__ = ["wrench", "Wrench"]

# (pose, face) pairs per chunk: the compact buffers then take ~20 MB and stay in cache.
CHUNK_FACES = 1 << 18

# rotations are accepted when |R^T R - I| <= this (max abs entry) and det R > 0
ORTHONORMAL_TOL = 1e-6


@dataclass(eq=False)  # element-wise array comparison has no single truth value
class Wrench:
    """Result of :func:`wrench`: world-frame force and torque, optionally per-face details.

    Unpacks as ``force, torque = rft.wrench(...)``. Shapes below use ``(K, ...)`` for batched
    queries; an unbatched query drops the K axis.

    Attributes
    ----------
    force : (K, 3) float
        Force on the body (N), world frame.
    torque : (K, 3) float
        Torque about the reference point (N m), world frame.
    face_force : (K, F, 3) float or None
        Force on each face (N), including its leading weight; sums to ``force``.
    traction : (K, F, 3) float or None
        Mean traction over each face, ``face_force / (weight * area)`` (N/m^2): for a fully
        submerged face ``alpha * depth + sigma0`` at its centroid; zero on faces that do not lead.
    alpha : (K, F, 3) float or None
        The backend's alpha (N/m^3) per face; zero on faces that do not lead.
    depth : (K, F) float or None
        Depth of each face centroid below the (linearised) surface (m); negative above it.
    weight : (K, F) float or None
        Leading weight: 1 leading, ``tangential_weight`` tangential, 0 trailing, dry, still or
        occluded (a one-face backend: 1 on every wetted, moving face that is not occluded).
    leading : (K, F) bool or None
        ``weight > 0``: the faces that carry force.
    occluded : (K, F) bool or None
        Faces removed by occlusion (all False without occlusion).
    beta, gamma, psi : (K, F) float or None
        Element angles (``rft.angles.element_angles``) of leading faces (rad); NaN elsewhere.
    """

    force: np.ndarray
    torque: np.ndarray
    face_force: np.ndarray | None = None
    traction: np.ndarray | None = None
    alpha: np.ndarray | None = None
    depth: np.ndarray | None = None
    weight: np.ndarray | None = None
    leading: np.ndarray | None = None
    occluded: np.ndarray | None = None
    beta: np.ndarray | None = None
    gamma: np.ndarray | None = None
    psi: np.ndarray | None = None

    def __iter__(self):
        yield self.force
        yield self.torque

    def as_array(self) -> np.ndarray:
        """``(K, 6)`` (or ``(6,)``) array ``[force, torque]``."""
        return np.concatenate([self.force, self.torque], axis=-1)

    def __repr__(self) -> str:
        return f"Wrench(force={self.force!r}, torque={self.torque!r})"


def wrench(body: Body, backend: Backend, *, position, rotation=None, velocity,
           angular_velocity=(0.0, 0.0, 0.0), surface=0.0, occlusion=False, details=False,
           tangential_weight=0.5, quaternion=None) -> Wrench:
    """Resistive force and torque of a granular bed on a rigid body.

    The pose maps body points as ``x_world = position + R (x_body - body.origin)``; a face
    centroid ``c`` moves at ``v + w x (c - position)``. A face leads where ``n . v_face > 0`` and
    it is below the free surface; its traction is ``alpha(n, v_face) * depth + sigma0(n, v_face)``
    with alpha and sigma0 from ``backend`` at the face centroid's velocity and depth varying
    linearly over the face. Force and torque are integrated exactly per face, over its submerged
    part only (faces crossing the surface are clipped), so subdividing a mesh changes nothing in
    translation; under rotation the per-face velocity (and so alpha) is sampled at each centroid,
    and a finer mesh samples it more finely.

    Every argument may carry a leading batch axis of K poses (broadcast as numpy does).

    Parameters
    ----------
    body : rft.Body
    backend : rft.Backend
        The local force law (``rft.get_backend(name, ...)``).
    position : (3,) or (K, 3) float
        World position of the body's reference point ``body.origin`` (m).
    rotation : (3, 3) or (K, 3, 3) float, scipy.spatial.transform.Rotation or None
        Body-to-world rotation; None (the default) is the identity, or give ``quaternion``.
        Helpers: :mod:`rft.pose`.
    velocity : (3,) or (K, 3) float
        World velocity of the reference point (m/s).
    angular_velocity : (3,) or (K, 3) float
        World angular velocity (rad/s).
    surface : float, (K,) float or callable
        Free-surface height (m), or a vectorised height field ``h(x, y)`` (``x, y (n,) float ->
        (n,) float``). A height field is evaluated at the faces' world vertices and taken as
        linear over each face: exact for a planar field, otherwise an O(face size^2 x curvature)
        approximation (see :mod:`rft.surface`).
    occlusion : bool or {"embree", "numpy"}
        Also drop leading faces whose ray along their velocity hits the body again (shadowed by
        another part of it). True picks the ray engine automatically.
    details : bool
        Also return per-face data (see :class:`Wrench`).
    tangential_weight : float in [0, 1]
        Weight of faces moving along their own plane (``|n . v| <= 1e-9 |v|``). 0.5 keeps the
        force continuous as a body turns through the tangential orientation (the two faces of a
        thin plate dragged edgewise make one plate); 1.0 reproduces ``n . v >= 0``; 0.0 is strict.
        Not used with a one-face backend (``backend.one_face``): then every wetted, moving face,
        trailing ones included, counts with weight 1 (:class:`rft.Backend`).
    quaternion : (4,) or (K, 4) float, optional
        The rotation as quaternions in **(w, x, y, z)** order, scalar first (trimesh, MuJoCo,
        ``rft force --quaternion``; scipy's ``as_quat()`` is (x, y, z, w): pass the Rotation as
        ``rotation``), normalised; instead of ``rotation``.

    Returns
    -------
    wrench : Wrench
        ``.force`` (N) and ``.torque`` (N m, about the reference point), world frame, shape (3,)
        or (K, 3).

    Raises
    ------
    TypeError
        ``body`` is not a Body or ``backend`` not a Backend.
    ValueError
        Wrong shapes, non-finite values, a rotation that is not proper orthonormal, a
        ``tangential_weight`` outside [0, 1], or a backend returning the wrong shape or
        non-finite values.
    """
    _check_types(body, backend)
    weights = face_weights(backend, _check_weight(tangential_weight))
    ray_engine = _ray_engine(occlusion)
    rotation = _rotation_or_quaternion(rotation, quaternion)
    poses = _Poses(position, rotation, velocity, angular_velocity, surface)
    n_faces = body.n_faces
    force = np.zeros((poses.k, 3))
    torque = np.zeros((poses.k, 3))
    collected = _Collected() if details else None

    per_chunk = max(1, CHUNK_FACES // n_faces)

    def poses_range(first, last):
        # chunks of poses first:last; the kernels release the GIL, so ranges run in threads
        buffers = _Buffers(min(per_chunk, last - first) * n_faces)
        for start in range(first, last, per_chunk):
            stop = min(start + per_chunk, last)
            chunk = _leading_rows(body, poses, start, stop, weights, buffers)
            if ray_engine is not None:
                chunk = _drop_occluded(body, poses, start, chunk, ray_engine, collected)
            if chunk.size == 0:
                continue
            alpha, sigma = _call_backend(backend, chunk.normal, chunk.velocity)
            _kernels._accumulate(chunk.pose, chunk.moments, alpha, sigma,
                                 sigma.shape[0] > 0, force[start:stop], torque[start:stop])
            if collected is not None:
                collected.leading.append(chunk.detached(start, alpha, sigma))

    # occlusion rays (trimesh / embree) stay on the calling thread
    threads = 1 if ray_engine is not None else _kernels.worker_count(poses.k * n_faces)
    _kernels.run_ranges(poses_range, poses.k, threads, align=per_chunk)

    if not (np.all(np.isfinite(force)) and np.all(np.isfinite(torque))):
        raise ValueError(f"non-finite force or torque from backend {backend!r}")
    result = Wrench(force, torque)
    if details:
        _fill_details(result, body, poses, collected)
    if not poses.batched:
        for item in fields(result):
            value = getattr(result, item.name)
            if value is not None:
                setattr(result, item.name, value[0])
    return result


# --------------------------------------------------------------------------- input checks

def _check_types(body, backend):
    if not isinstance(body, Body):
        raise TypeError(f"body must be an rft.Body (rft.Body(mesh)), got {type(body).__name__}")
    if not isinstance(backend, Backend):
        raise TypeError("backend must be an rft.Backend instance (rft.get_backend(name, ...)), "
                        f"got {type(backend).__name__}")


def _check_weight(tangential_weight) -> float:
    try:
        weight = float(tangential_weight)
    except (TypeError, ValueError):
        raise TypeError(f"tangential_weight must be a float, got {tangential_weight!r}") from None
    if not 0.0 <= weight <= 1.0:  # also rejects NaN
        raise ValueError(f"tangential_weight must be in [0, 1], got {tangential_weight!r}")
    return weight


def face_weights(backend, tangential_weight) -> tuple[float, float]:
    """(tangential, trailing) face weights for ``backend``: a plate law leads (``(w, 0)``), a
    one-face law (``backend.one_face``) acts on every wetted face (``(1, 1)``)."""
    return (1.0, 1.0) if getattr(backend, "one_face", False) else (tangential_weight, 0.0)


def _ray_engine(occlusion):
    if occlusion is None or isinstance(occlusion, (bool, np.bool_)):
        return "auto" if occlusion else None
    if occlusion in ("auto", "embree", "numpy"):
        return occlusion
    raise ValueError(f"occlusion must be a bool or 'embree' / 'numpy', got {occlusion!r}")


def _vectors(value, name: str) -> np.ndarray:
    """(3,) or (K, 3) finite float array."""
    array = np.asarray(value, dtype=np.float64)
    if array.ndim not in (1, 2) or array.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (3,) or (K, 3), got {array.shape}")
    if not np.isfinite(array).all():
        raise ValueError(f"{name} must be finite (no NaN or inf)")
    return array


def _rotation_or_quaternion(rotation, quaternion):
    if quaternion is None:
        return rotation
    if rotation is not None:
        raise ValueError("give either rotation or quaternion, not both")
    return quaternion_matrix(quaternion)


def _rotations(rotation) -> np.ndarray:
    """(3, 3) or (K, 3, 3) proper orthonormal float array."""
    if rotation is None:
        return np.eye(3)
    if hasattr(rotation, "as_matrix") and type(rotation).__module__.startswith("scipy."):
        rotation = rotation.as_matrix()
    matrix = np.asarray(rotation, dtype=np.float64)
    if matrix.ndim not in (2, 3) or matrix.shape[-2:] != (3, 3):
        hint = " (a quaternion goes to quaternion=, in (w, x, y, z) order)" \
            if matrix.shape[-1:] == (4,) else ""
        raise ValueError(f"rotation must have shape (3, 3) or (K, 3, 3), got {matrix.shape}{hint}")
    if not np.isfinite(matrix).all():
        raise ValueError("rotation must be finite (no NaN or inf)")
    stack = matrix.reshape(-1, 3, 3)
    error = np.abs(np.matmul(stack.transpose(0, 2, 1), stack) - np.eye(3)).max(axis=(1, 2))
    # det R = r0 . (r1 x r2), rows r_i
    det = np.einsum("ki,ki->k", stack[:, 0], np.cross(stack[:, 1], stack[:, 2]))
    bad = np.flatnonzero((error > ORTHONORMAL_TOL) | (det <= 0.0))
    if bad.size:
        where = f" (pose {bad[0]})" if matrix.ndim == 3 else ""
        raise ValueError(f"rotation{where} is not a proper rotation: |R^T R - I| = "
                         f"{error[bad[0]]:.3g} (tolerance {ORTHONORMAL_TOL:g}), "
                         f"det = {det[bad[0]]:.6g} (must be +1)")
    return matrix


class _Poses:
    """Validated, broadcast (K, ...) pose arrays, C-contiguous for the kernels."""

    def __init__(self, position, rotation, velocity, angular_velocity, surface):
        position = _vectors(position, "position")
        velocity = _vectors(velocity, "velocity")
        angular_velocity = _vectors(angular_velocity, "angular_velocity")
        rotation = _rotations(rotation)
        self.height_field = surface if _surface.is_height_field(surface) else None
        heights = np.zeros(()) if self.height_field else _surface.flat_heights(surface)

        batch = {"position": position.shape[:-1], "rotation": rotation.shape[:-2],
                 "velocity": velocity.shape[:-1], "angular_velocity": angular_velocity.shape[:-1],
                 "surface": heights.shape}
        try:
            shape = np.broadcast_shapes(*batch.values())
        except ValueError:
            given = ", ".join(f"{name} {s}" for name, s in batch.items() if s)
            raise ValueError(f"batch axes do not broadcast: {given}") from None
        self.batched = len(shape) == 1
        self.k = shape[0] if shape else 1
        k = self.k

        def broadcast(array, tail):
            # always a fresh writable C array: numba compiles read-only arrays separately
            return np.array(np.broadcast_to(array, (k,) + tail), dtype=np.float64, order="C")

        self.position = broadcast(position, (3,))
        self.rotation = broadcast(rotation, (3, 3))
        self.velocity = broadcast(velocity, (3,))
        self.angular_velocity = broadcast(angular_velocity, (3,))
        self.heights = broadcast(heights, ())

    def vertex_heights(self, body, start, stop) -> np.ndarray:
        """(stop - start, V) height-field values above the vertices of poses start:stop."""
        return _surface.vertex_heights(self.height_field, body.vertices,
                                       self.rotation[start:stop], self.position[start:stop])


# --------------------------------------------------------------------------- kernel drivers

class _Buffers:
    """Output buffers of the leading-face kernel, reused across chunks."""

    def __init__(self, size: int):
        self.pose = np.empty(size, dtype=np.int64)
        self.face = np.empty(size, dtype=np.int64)
        self.weight = np.empty(size)
        self.normal = np.empty((size, 3))
        self.velocity = np.empty((size, 3))
        self.moments = np.empty((size, _kernels.N_MOMENTS))


@dataclass
class _Rows:
    """Compact rows of leading submerged faces of one chunk (pose index local to the chunk)."""

    pose: np.ndarray
    face: np.ndarray
    weight: np.ndarray
    normal: np.ndarray
    velocity: np.ndarray
    moments: np.ndarray

    @property
    def size(self) -> int:
        return len(self.pose)

    def select(self, keep) -> "_Rows":
        return _Rows(*(np.ascontiguousarray(getattr(self, f.name)[keep]) for f in fields(self)))

    def detached(self, start, alpha, sigma) -> dict:
        """Copies (the buffers are reused) with global pose indices, for details."""
        out = {f.name: getattr(self, f.name).copy() for f in fields(self)}
        out["pose"] += start
        out["alpha"] = alpha.copy()
        out["sigma"] = sigma.copy()
        return out


_EMPTY_FIELD = np.zeros((1, 1))


def _leading_rows(body, poses, start, stop, weights, buffers) -> _Rows:
    """Run the leading-face kernel on poses start:stop (``weights``: :func:`face_weights`)."""
    if poses.height_field is not None:
        field, use_field = poses.vertex_heights(body, start, stop), True
    else:
        field, use_field = _EMPTY_FIELD, False
    b = buffers
    m = _kernels._leading_faces(
        body.triangles, body.normals, body.areas, body.faces,
        poses.rotation[start:stop], poses.position[start:stop], poses.velocity[start:stop],
        poses.angular_velocity[start:stop], poses.heights[start:stop], field, use_field,
        weights[0], weights[1], b.pose, b.face, b.weight, b.normal, b.velocity, b.moments)
    return _Rows(b.pose[:m], b.face[:m], b.weight[:m], b.normal[:m], b.velocity[:m],
                 b.moments[:m])


def _drop_occluded(body, poses, start, chunk, ray_engine, collected) -> _Rows:
    """Remove rows whose ray along the velocity hits the body; remember them for details.

    Only faces that lead (or move along themselves) are tested: a trailing face (a one-face
    law's) looks into its own body along the velocity, and its grains are behind it.
    """
    from rft.occlusion import shadowed

    # leading or tangential (the kernel's test): every row of a plate law
    facing = np.einsum("ij,ij->i", chunk.normal, chunk.velocity) >= (
        -_kernels.TANGENTIAL_RTOL * np.linalg.norm(chunk.velocity, axis=1))
    hidden = np.zeros(chunk.size, dtype=bool)
    if facing.any():
        rows = np.flatnonzero(facing)
        hidden[rows] = shadowed(body, chunk.face[rows], poses.rotation[start + chunk.pose[rows]],
                                chunk.velocity[rows], engine=ray_engine)
    if collected is not None and hidden.any():
        collected.occluded.append((chunk.pose[hidden] + start, chunk.face[hidden].copy()))
    return chunk.select(~hidden)


_NO_SIGMA = np.zeros((0, 3))


def _call_backend(backend, normals, velocities):
    """alpha (m, 3) and sigma0 ((m, 3), or (0, 3) when the backend has none)."""
    alpha = _backend_output(backend.alpha(normals, velocities), normals.shape, backend, "alpha")
    if not backend.has_surface_traction:
        return alpha, _NO_SIGMA
    sigma = _backend_output(backend.surface_traction(normals, velocities), normals.shape,
                            backend, "surface_traction")
    return alpha, sigma


def _backend_output(value, shape, backend, method) -> np.ndarray:
    array = np.ascontiguousarray(value, dtype=np.float64)
    if array.shape != shape:
        raise ValueError(f"{type(backend).__name__}.{method} returned shape {array.shape}, "
                         f"expected {shape}")
    return array


# --------------------------------------------------------------------------- details

class _Collected:
    """Rows kept across chunks for details: leading rows (dicts) and occluded (pose, face)."""

    def __init__(self):
        self.leading = []
        self.occluded = []


def _fill_details(result, body, poses, collected):
    """Scatter the compact rows of all chunks into (K, F) per-face arrays of ``result``."""
    k, f = poses.k, body.n_faces
    result.face_force = np.zeros((k, f, 3))
    result.traction = np.zeros((k, f, 3))
    result.alpha = np.zeros((k, f, 3))
    result.weight = np.zeros((k, f))
    result.occluded = np.zeros((k, f), dtype=bool)
    result.depth = _centroid_depths(body, poses)
    for angle in ("beta", "gamma", "psi"):
        setattr(result, angle, np.full((k, f), np.nan))

    for pose, face in collected.occluded:
        result.occluded[pose, face] = True
    leading = collected.leading
    if not leading:
        result.leading = result.weight > 0
        return
    row = {name: np.concatenate([r[name] for r in leading]) for name in leading[0]}
    pose, face = row["pose"], row["face"]
    face_force = row["alpha"] * row["moments"][:, :1]
    if row["sigma"].shape[0]:
        face_force += row["sigma"] * row["moments"][:, 1:2]
    result.face_force[pose, face] = face_force
    result.traction[pose, face] = face_force / (row["weight"] * body.areas[face])[:, None]
    result.alpha[pose, face] = row["alpha"]
    result.weight[pose, face] = row["weight"]
    result.leading = result.weight > 0
    angles = element_angles(np.ascontiguousarray(row["normal"]),
                            np.ascontiguousarray(row["velocity"]))
    for name, values in zip(("beta", "gamma", "psi"), angles):
        getattr(result, name)[pose, face] = values


def _centroid_depths(body, poses) -> np.ndarray:
    """(K, F) depth of each face centroid below the (linearised) surface."""
    if poses.height_field is None:
        z = poses.position[:, 2:3] + np.einsum("kj,fj->kf", poses.rotation[:, 2, :],
                                               body.centroids)
        return poses.heights[:, None] - z
    vertex_depth = poses.vertex_heights(body, 0, poses.k) - (
        poses.position[:, 2:3] + np.einsum("kj,vj->kv", poses.rotation[:, 2, :], body.vertices))
    return vertex_depth[:, body.faces].mean(axis=2)
