"""Many bodies per time step: the per-step API of a locomotion model.

A :class:`Scene` holds the bodies of a model (legs, wheels, body segments), each with its force
law, and returns every body's force and torque for one step in one call::

    scene = rft.Scene({"left": leg, "right": leg}, sand)
    force, torque = scene.wrench(position, rotation, velocity, angular_velocity)  # (B, 3) each

Everything that does not change between steps is checked and laid out once, at construction:
the bodies' face arrays are concatenated and the bodies grouped by backend; row buffers are
allocated on the first step and kept.
A step then converts its four pose arrays, runs one kernel over every (environment, body, face)
(the engine's own :func:`rft._kernels._leading_faces`, body by body), calls each backend once on
the leading rows of its bodies, and sums force and torque per body. The same pass checks every
pose (finite, proper rotation), so bad input still gets a clear error.

The result equals ``rft.wrench`` per body to rounding (same kernels, same sums); tests check it.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Mapping, Sequence

import numpy as np
import trimesh

from rft import _kernels, surface as _surface
from rft.backends import get_backend
from rft.backends.base import Backend
from rft.body import Body
from rft.engine import (
    CHUNK_FACES, ORTHONORMAL_TOL, Wrench, _Buffers, _call_backend, _check_weight, face_weights)

__all__ = ["Scene"]

_NO_FIELD = np.zeros((1, 1))


class Scene:
    """Bodies moving through one granular bed, queried together each time step.

    Parameters
    ----------
    bodies : mapping of str to Body, or sequence of Body
        The bodies, by name (a sequence is named ``"0", "1", ...``). A ``trimesh.Trimesh`` or a
        mesh file path is turned into an ``rft.Body`` (reference point at the mesh origin).
        The same Body may appear more than once (six identical legs).
    backend : Backend or str, or a mapping / sequence of them per body
        The force law of every body, or one per body (a mapping needs every body's name).
        Bodies that share a backend instance share one backend call per step.
    surface : float or callable, default 0.0
        Free-surface height (m), or a vectorised height field ``h(x, y)``. A height field is
        evaluated per step at every vertex: that path calls :func:`rft.wrench` body by body
        and is as fast as that, not the fused flat-surface path.
    tangential_weight : float in [0, 1], default 0.5
        As in :func:`rft.wrench`.

    Attributes
    ----------
    names : tuple of str
        Body names, in the order of the body axis of every array.
    bodies : tuple of Body
    backends : tuple of Backend
        Per body.

    Raises
    ------
    TypeError, ValueError
        No bodies, a body without geometry, a backend mapping that misses or adds bodies, a bad
        surface or tangential weight.

    Notes
    -----
    Per step the cost is the faces (a few ns for a face above the surface, tens of ns for a
    leading one; a body whose bounding box is above the surface is skipped whole) plus about
    10 us of fixed cost (numba dispatch, the backend call, the result arrays): see
    ``benchmarks/bench_scene.py``. A batch of N environments spreads over numba's threads
    when it is large. Scratch buffers are kept per thread, so one scene may be stepped from
    several threads.

    Examples
    --------
    >>> leg = rft.Body(rft.shapes.c_leg())                                  # doctest: +SKIP
    >>> scene = rft.Scene([leg] * 6, rft.get_backend("rft3d", mu=0.38, rho_c=1638.0))
    >>> w = scene.wrench(position, rotation, velocity, angular_velocity)  # (6, 3) or (N, 6, 3)
    """

    def __init__(self, bodies, backend, *, surface=0.0, tangential_weight=0.5):
        self.names, self.bodies = _named_bodies(bodies)
        self.backends = _per_body_backends(backend, self.names)
        self.tangential_weight = _check_weight(tangential_weight)
        weights = np.array([face_weights(law, self.tangential_weight) for law in self.backends])
        self._tangential_weights = np.ascontiguousarray(weights[:, 0])
        self._trailing_weights = np.ascontiguousarray(weights[:, 1])
        if _surface.is_height_field(surface):
            self.surface, self._height = surface, None
        else:
            height = _surface.flat_heights(surface)
            if height.ndim:
                raise ValueError("Scene surface must be one height (float) or a height field "
                                 f"h(x, y); got an array of shape {height.shape} (per-"
                                 "environment heights go to wrench(surface=...))")
            self.surface = self._height = float(height)
        self.n_bodies = len(self.bodies)

        # concatenated face arrays, writable C arrays (numba compiles read-only ones separately)
        counts = [body.n_faces for body in self.bodies]
        self._face_offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        self._triangles = np.concatenate([b.triangles for b in self.bodies])
        self._normals = np.concatenate([b.normals for b in self.bodies])
        self._areas = np.concatenate([b.areas for b in self.bodies])
        self._faces = np.concatenate([b.faces for b in self.bodies])
        self.n_faces = int(self._face_offsets[-1])
        self._envs_per_chunk = max(1, CHUNK_FACES // self.n_faces)
        self._corners = np.array([trimesh.bounds.corners(
            [b.vertices.min(axis=0), b.vertices.max(axis=0)]) for b in self.bodies])

        # bodies grouped by backend: rows of a group are contiguous, one backend call each
        groups = {}
        for index, law in enumerate(self.backends):
            groups.setdefault(id(law), (law, []))[1].append(index)
        self._groups = [(law, len(members)) for law, members in groups.values()]
        self._order = np.array([i for _, members in groups.values() for i in members],
                               dtype=np.int64)
        self._local = threading.local()  # per-thread scratch: see _scratch
        self._heights = {}  # environments -> (N,) flat heights
        self._zeros = {}  # shape -> zero angular velocities

    def __getstate__(self):
        state = self.__dict__.copy()
        del state["_local"]  # scratch space is per process and per thread
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._local = threading.local()

    def __repr__(self) -> str:
        laws = ", ".join(sorted({type(b).__name__ for b in self.backends}))
        return (f"Scene({self.n_bodies} bodies {list(self.names)}, {self.n_faces} faces, "
                f"backends {laws})")

    def index(self, name: str) -> int:
        """Position of body ``name`` on the body axis.

        Raises
        ------
        KeyError
            Unknown name (the message lists the scene's bodies).
        """
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"no body named {name!r} in this scene; bodies: "
                           f"{', '.join(self.names)}") from None

    # ------------------------------------------------------------------ the per-step path

    def wrench(self, position, rotation, velocity, angular_velocity=None, *,
               surface=None) -> Wrench:
        """Force and torque on every body for one step (or N environments).

        Poses follow :func:`rft.wrench` body by body: ``position`` is the world position of a
        body's reference point, ``velocity`` its velocity, ``angular_velocity`` world frame,
        torque about the reference point.

        Parameters
        ----------
        position : (B, 3) or (N, B, 3) float
            One row per body in the order of ``names``; a leading axis of N environments.
        rotation : (B, 3, 3) or (N, B, 3, 3) float
            Body-to-world rotation matrices.
        velocity : (B, 3) or (N, B, 3) float
        angular_velocity : (B, 3) or (N, B, 3) float, optional
            Default zero.
        surface : float or (N,) float, optional
            Flat free-surface height per call (per environment); default the scene's.

        Returns
        -------
        wrench : rft.Wrench
            ``force`` (N) and ``torque`` (N m), each (B, 3) or (N, B, 3), world frame.

        Raises
        ------
        ValueError
            Shapes that do not match the scene's B bodies or each other, a non-finite entry or a
            rotation that is not proper orthonormal (the message names the environment and the
            body), or a backend returning bad values.
        """
        position = np.asarray(position, dtype=np.float64)
        batched = position.ndim == 3
        rotation, position, velocity, angular_velocity = self._pose_arrays(
            rotation, position, velocity, angular_velocity, batched)
        if self._height is None:
            return self._wrench_height_field(rotation, position, velocity, angular_velocity,
                                             batched)
        n_envs = position.shape[0]
        heights = self._env_heights(n_envs, surface)
        n_bodies = self.n_bodies
        force = np.zeros((n_envs * n_bodies, 3))
        torque = np.zeros((n_envs * n_bodies, 3))
        if n_envs <= self._envs_per_chunk:  # the per-step case: one pass, no slicing
            self._chunk(rotation, position, velocity, angular_velocity, heights, force,
                        torque, 0, *self._scratch(n_envs))
        else:
            per_chunk = self._envs_per_chunk

            def envs_range(first, last):
                # chunks of environments first:last (run in threads)
                scratch = self._scratch(min(per_chunk, last - first))
                for start in range(first, last, per_chunk):
                    stop = min(last, start + per_chunk)
                    self._chunk(rotation[start:stop], position[start:stop],
                                velocity[start:stop], angular_velocity[start:stop],
                                heights[start:stop], force[start * n_bodies:stop * n_bodies],
                                torque[start * n_bodies:stop * n_bodies], start, *scratch)

            threads = _kernels.worker_count(n_envs * self.n_faces)
            _kernels.run_ranges(envs_range, n_envs, threads, align=per_chunk)
        if batched:
            return Wrench(force.reshape(n_envs, n_bodies, 3),
                          torque.reshape(n_envs, n_bodies, 3))
        return Wrench(force, torque)

    def _chunk(self, rotation, position, velocity, angular_velocity, heights, force, torque,
               first_env, b, body_rows):
        """Environments of one chunk: kernel, backends, sums into ``force``, ``torque``.

        ``b`` (engine row buffers) and ``body_rows`` are the caller's scratch space.
        """
        _, code, bad = _kernels._scene_leading_faces(
            self._triangles, self._normals, self._areas, self._faces, self._face_offsets,
            self._corners, self._order, rotation, position, velocity, angular_velocity,
            heights, _NO_FIELD, self._tangential_weights, self._trailing_weights,
            ORTHONORMAL_TOL, b.pose, b.face,
            b.weight, b.normal, b.velocity, b.moments, body_rows)
        if code != _kernels.POSE_OK:
            self._raise_bad_pose(code, bad, first_env, rotation, position, velocity,
                                 angular_velocity)
        rows, first = body_rows, 0
        for law, size in self._groups:
            lo, hi = rows[first], rows[first + size]
            first += size
            if hi == lo:
                continue
            alpha, sigma = _call_backend(law, b.normal[lo:hi], b.velocity[lo:hi])
            if not _kernels._accumulate_finite(lo, hi, b.pose, b.moments, alpha, sigma,
                                               sigma.shape[0] > 0, force, torque):
                raise ValueError(f"non-finite force or torque from backend {law!r}")

    def _scratch(self, n_envs):
        """This thread's (row buffers, body rows) for ``n_envs`` environments, kept between
        steps (fresh pages for every call would cost more than the faces) and grown as needed."""
        local = self._local
        buffers = getattr(local, "buffers", None)
        if buffers is None or len(buffers.pose) < n_envs * self.n_faces:
            buffers = local.buffers = _Buffers(n_envs * self.n_faces)
            local.body_rows = np.zeros(self.n_bodies + 1, dtype=np.int64)
        return buffers, local.body_rows

    def _pose_arrays(self, rotation, position, velocity, angular_velocity, batched):
        """The four pose arrays as float64 arrays of shape (N, B, ...), shapes checked.

        Any memory layout is accepted as it is (numba compiles a variant for a strided or
        read-only array the first time it sees one), so the common case copies nothing.
        """
        vectors = position.shape[:1] + (self.n_bodies, 3) if batched else (self.n_bodies, 3)
        if angular_velocity is None:
            angular_velocity = self._zero_rates(vectors)
        out = []
        for name, value, shape in (("rotation", rotation, vectors + (3,)),
                                   ("position", position, vectors),
                                   ("velocity", velocity, vectors),
                                   ("angular_velocity", angular_velocity, vectors)):
            array = np.asarray(value, dtype=np.float64)
            if array.shape != shape:
                raise ValueError(self._shape_message(name, array.shape, shape, batched))
            out.append(array if batched else array[None])
        return out

    def _zero_rates(self, shape):
        zeros = self._zeros.get(shape)
        if zeros is None:
            zeros = self._zeros[shape] = np.zeros(shape)
        return zeros

    def _shape_message(self, name, got, want, batched) -> str:
        form = "(N, B, ...)" if batched else "(B, ...)"
        return (f"Scene.wrench: {name} must have shape {want} for this scene's "
                f"{self.n_bodies} bodies {list(self.names)} (position has the form {form}), "
                f"got {got}")

    def _env_heights(self, n_envs, surface) -> np.ndarray:
        if surface is None:
            heights = self._heights.get(n_envs)
            if heights is None:
                heights = self._heights[n_envs] = np.full(n_envs, self._height)
            return heights
        heights = _surface.flat_heights(surface)
        if heights.ndim == 1 and heights.shape != (n_envs,):
            raise ValueError(f"Scene.wrench: surface must be a float or ({n_envs},) heights, "
                             f"one per environment; got shape {heights.shape}")
        return np.array(np.broadcast_to(heights, (n_envs,)), dtype=np.float64)

    def _raise_bad_pose(self, code, flat, first_env, rotation, position, velocity,
                        angular_velocity):
        env, body = divmod(int(flat), self.n_bodies)
        where = f"body {self.names[body]!r}" + (
            f", environment {first_env + env}" if position.shape[0] > 1 or first_env else "")
        if code == _kernels.POSE_NOT_FINITE:
            raise ValueError(f"Scene.wrench: pose of {where} is not finite (NaN or inf): "
                             f"position {position[env, body]}, velocity {velocity[env, body]}, "
                             f"angular_velocity {angular_velocity[env, body]}, rotation "
                             f"{rotation[env, body].tolist()}")
        matrix = rotation[env, body]
        error = np.abs(matrix.T @ matrix - np.eye(3)).max()
        raise ValueError(f"Scene.wrench: rotation of {where} is not a proper rotation: "
                         f"|R^T R - I| = {error:.3g} (tolerance {ORTHONORMAL_TOL:g}), "
                         f"det = {np.linalg.det(matrix):.6g} (must be +1)")

    def _wrench_height_field(self, rotation, position, velocity, angular_velocity, batched):
        """Uneven terrain: :func:`rft.wrench` body by body (it evaluates the field per vertex)."""
        from rft.engine import wrench

        parts = [wrench(body, law, position=position[:, b], rotation=rotation[:, b],
                        velocity=velocity[:, b], angular_velocity=angular_velocity[:, b],
                        surface=self.surface, tangential_weight=self.tangential_weight)
                 for b, (body, law) in enumerate(zip(self.bodies, self.backends))]
        force = np.stack([p.force for p in parts], axis=1)
        torque = np.stack([p.torque for p in parts], axis=1)
        if not batched:
            force, torque = force[0], torque[0]
        return Wrench(force, torque)


# --------------------------------------------------------------------------- construction

def _named_bodies(bodies):
    """(names, bodies) from a mapping or a sequence; each entry made an rft.Body."""
    if isinstance(bodies, Mapping):
        items = list(bodies.items())
    elif isinstance(bodies, (Body, trimesh.Trimesh, str, os.PathLike)):
        raise TypeError("Scene bodies must be a mapping name -> Body or a sequence of bodies; "
                        "for one body pass [body]")
    elif isinstance(bodies, Sequence):
        items = [(str(i), body) for i, body in enumerate(bodies)]
    else:
        raise TypeError("Scene bodies must be a mapping name -> Body or a sequence of bodies, "
                        f"got {type(bodies).__name__}")
    if not items:
        raise ValueError("Scene needs at least one body")
    names, out = [], []
    for name, body in items:
        if not isinstance(name, str) or not name:
            raise TypeError(f"Scene body names must be non-empty strings, got {name!r}")
        out.append(_as_body(name, body))
        names.append(name)
    return tuple(names), tuple(out)


def _as_body(name, body) -> Body:
    if isinstance(body, Body):
        return body
    if isinstance(body, (trimesh.Trimesh, str, os.PathLike)):
        return Body(body)
    raise TypeError(f"Scene body {name!r} has no geometry: expected an rft.Body, a "
                    f"trimesh.Trimesh or a mesh file path, got {type(body).__name__}")


def _per_body_backends(backend, names):
    """One Backend instance per body (names resolved through the registry once)."""
    if isinstance(backend, Mapping):
        missing = [n for n in names if n not in backend]
        extra = [n for n in backend if n not in names]
        if missing or extra:
            raise ValueError(f"Scene backend mapping must name every body exactly: missing "
                             f"{missing}, unknown {extra}; bodies: {list(names)}")
        laws = [backend[n] for n in names]
    elif isinstance(backend, (Backend, str)):
        laws = [backend] * len(names)
    elif isinstance(backend, Sequence):
        if len(backend) != len(names):
            raise ValueError(f"Scene got {len(backend)} backends for {len(names)} bodies")
        laws = list(backend)
    else:
        raise TypeError("Scene backend must be an rft.Backend, a registry name, or a mapping "
                        f"/ sequence of them per body; got {type(backend).__name__}")
    resolved = {}
    out = []
    for name, law in zip(names, laws):
        if isinstance(law, str):
            law = resolved.setdefault(law, get_backend(law))
        if not isinstance(law, Backend):
            raise TypeError(f"backend of Scene body {name!r} must be an rft.Backend instance "
                            f"(rft.get_backend(name, ...)), got {type(law).__name__}")
        out.append(law)
    return tuple(out)
