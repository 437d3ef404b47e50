"""Numba kernels of the engine (private; driven by :mod:`rft.engine`).

Two passes per chunk of poses:

1. :func:`_leading_faces` runs once over (pose, face): rotates the face normal and centroid,
   forms the face velocity, the depths of the three vertices, the leading test, clips the face to
   its submerged part, and writes, for each leading submerged face only, compact rows: pose and
   face index, world normal, face velocity, and the eight weighted depth moments (below).
2. The backend maps the compact normals and velocities to alpha (and sigma0).
3. :func:`_accumulate` sums force and torque per pose from alpha, sigma0 and the moments.

Moments of a face (world frame, relative to the reference point p, times the leading weight):

    0: S1 = int d dA      1: S0 = int dA (submerged area)
    2-4: M1 = int (x - p) d dA      5-7: M0 = int (x - p) dA

so that force = alpha S1 + sigma0 S0 and torque = M1 x alpha + M0 x sigma0. Depth d is linear over
a face, so these are exact: for a triangle with vertices r_k and depths d_k (area A),

    int d dA = A mean(d),   int r d dA = A/12 (sum_k r_k d_k + (sum_k r_k)(sum_k d_k)).

A face crossing the surface is the full triangle minus the triangle cut off at its lone vertex
(the one vertex on the other side of d = 0), evaluated with the same linear d.
"""

from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor

import numba
import numpy as np
from numba import njit

N_MOMENTS = 8

# (pose, face) pairs from which a query is spread over threads: below it the work is a few ms
# or less and one thread does it, so that per-step calls stay at microseconds.
PARALLEL_MIN_FACES = 1 << 20

# |n . v| <= TANGENTIAL_RTOL |v| counts as tangential (n . v = 0 up to rounding)
TANGENTIAL_RTOL = 1e-9


@njit(cache=True, fastmath=False, nogil=True)
def _triangle_moments(ax, ay, az, bx, by, bz, cx, cy, cz, da, db, dc, area):
    """(S1, S0, M1x, M1y, M1z, M0x, M0y, M0z) of a triangle with linear depth."""
    dsum = da + db + dc
    sx = ax + bx + cx
    sy = ay + by + cy
    sz = az + bz + cz
    q = area / 12.0
    return (area * dsum / 3.0, area,
            q * (ax * da + bx * db + cx * dc + sx * dsum),
            q * (ay * da + by * db + cy * dc + sy * dsum),
            q * (az * da + bz * db + cz * dc + sz * dsum),
            area * sx / 3.0, area * sy / 3.0, area * sz / 3.0)


@njit(cache=True, fastmath=False, nogil=True)
def _corner_moments(ax, ay, az, bx, by, bz, cx, cy, cz, da, db, dc, area):
    """Moments of the corner triangle at vertex a cut off by d = 0 (d_a on one side, b, c other).

    The cut points on edges ab, ac have depth 0; the corner's area is A t_b t_c.
    """
    tb = da / (da - db)
    tc = da / (da - dc)
    return _triangle_moments(ax, ay, az,
                             ax + tb * (bx - ax), ay + tb * (by - ay), az + tb * (bz - az),
                             ax + tc * (cx - ax), ay + tc * (cy - ay), az + tc * (cz - az),
                             da, 0.0, 0.0, area * tb * tc)


@njit(cache=True, fastmath=False, nogil=True)
def _submerged_moments(ax, ay, az, bx, by, bz, cx, cy, cz, da, db, dc, area):
    """Moments of the part of a triangle where the (linear) depth is positive.

    Returns the body-frame tuple of :func:`_triangle_moments`; all zero when nothing is submerged.
    """
    wa = da > 0.0
    wb = db > 0.0
    wc = dc > 0.0
    count = int(wa) + int(wb) + int(wc)
    if count == 0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    if count == 3:
        return _triangle_moments(ax, ay, az, bx, by, bz, cx, cy, cz, da, db, dc, area)
    # rotate the vertex labels so that the lone vertex (alone on its side) comes first
    if count == 1:
        if wb:
            ax, ay, az, bx, by, bz, cx, cy, cz = bx, by, bz, cx, cy, cz, ax, ay, az
            da, db, dc = db, dc, da
        elif wc:
            ax, ay, az, bx, by, bz, cx, cy, cz = cx, cy, cz, ax, ay, az, bx, by, bz
            da, db, dc = dc, da, db
        return _corner_moments(ax, ay, az, bx, by, bz, cx, cy, cz, da, db, dc, area)
    # count == 2: the submerged part is the whole face minus the dry corner
    if not wb:
        ax, ay, az, bx, by, bz, cx, cy, cz = bx, by, bz, cx, cy, cz, ax, ay, az
        da, db, dc = db, dc, da
    elif not wc:
        ax, ay, az, bx, by, bz, cx, cy, cz = cx, cy, cz, ax, ay, az, bx, by, bz
        da, db, dc = dc, da, db
    f0, f1, f2, f3, f4, f5, f6, f7 = _triangle_moments(
        ax, ay, az, bx, by, bz, cx, cy, cz, da, db, dc, area)
    g0, g1, g2, g3, g4, g5, g6, g7 = _corner_moments(
        ax, ay, az, bx, by, bz, cx, cy, cz, da, db, dc, area)
    return f0 - g0, f1 - g1, f2 - g2, f3 - g3, f4 - g4, f5 - g5, f6 - g6, f7 - g7


@njit(cache=True, fastmath=False, nogil=True)
def _leading_faces(triangles, normals, areas, faces, rotations, positions, velocities,
                   angular_velocities, heights, vertex_heights, use_field, tangential_weight,
                   trailing_weight, out_pose, out_face, out_weight, out_normal, out_velocity,
                   out_moments):
    """Leading, submerged faces of K poses, as compact rows (see the module docstring).

    Parameters
    ----------
    triangles : (F, 3, 3) float
        Body-frame vertices relative to the reference point.
    normals : (F, 3) float
        Body-frame unit normals.
    areas : (F,) float
    faces : (F, 3) int
        Vertex indices into ``vertex_heights`` (used only with ``use_field``).
    rotations : (K, 3, 3) float
    positions, velocities, angular_velocities : (K, 3) float
    heights : (K,) float
        Flat free-surface height per pose (ignored with ``use_field``).
    vertex_heights : (K, V) float
        Surface height above each mesh vertex per pose (used only with ``use_field``).
    use_field : bool
    tangential_weight : float
        Weight of faces with n . v = 0 up to rounding.
    trailing_weight : float
        Weight of faces with n . v < 0: 0 for a plate law (only leading faces carry force), 1
        for a one-face law (``Backend.one_face``: every wetted face has its own traction).
    out_pose, out_face : (M,) int
    out_weight : (M,) float
        Weight of the row (1, ``tangential_weight`` or ``trailing_weight``).
    out_normal, out_velocity : (M, 3) float
    out_moments : (M, 8) float
        Output buffers, M >= K F.

    Returns
    -------
    m : int
        Number of rows written.
    """
    n_poses = rotations.shape[0]
    n_faces = areas.shape[0]
    tol2 = TANGENTIAL_RTOL * TANGENTIAL_RTOL
    third = 1.0 / 3.0
    m = 0
    for k in range(n_poses):
        r00 = rotations[k, 0, 0]
        r01 = rotations[k, 0, 1]
        r02 = rotations[k, 0, 2]
        r10 = rotations[k, 1, 0]
        r11 = rotations[k, 1, 1]
        r12 = rotations[k, 1, 2]
        r20 = rotations[k, 2, 0]
        r21 = rotations[k, 2, 1]
        r22 = rotations[k, 2, 2]
        vx = velocities[k, 0]
        vy = velocities[k, 1]
        vz = velocities[k, 2]
        wx = angular_velocities[k, 0]
        wy = angular_velocities[k, 1]
        wz = angular_velocities[k, 2]
        # depth of a body point a: h - (p_z + R[2] . a)
        top = heights[k] - positions[k, 2]
        for f in range(n_faces):
            ax = triangles[f, 0, 0]
            ay = triangles[f, 0, 1]
            az = triangles[f, 0, 2]
            bx = triangles[f, 1, 0]
            by = triangles[f, 1, 1]
            bz = triangles[f, 1, 2]
            cx = triangles[f, 2, 0]
            cy = triangles[f, 2, 1]
            cz = triangles[f, 2, 2]
            if use_field:
                da = vertex_heights[k, faces[f, 0]] - positions[k, 2] - (r20 * ax + r21 * ay + r22 * az)
                db = vertex_heights[k, faces[f, 1]] - positions[k, 2] - (r20 * bx + r21 * by + r22 * bz)
                dc = vertex_heights[k, faces[f, 2]] - positions[k, 2] - (r20 * cx + r21 * cy + r22 * cz)
            else:
                da = top - (r20 * ax + r21 * ay + r22 * az)
                db = top - (r20 * bx + r21 * by + r22 * bz)
                dc = top - (r20 * cx + r21 * cy + r22 * cz)
            if da <= 0.0 and db <= 0.0 and dc <= 0.0:
                continue  # dry face
            # face velocity v + w x (R c)
            ox = (ax + bx + cx) * third
            oy = (ay + by + cy) * third
            oz = (az + bz + cz) * third
            rx = r00 * ox + r01 * oy + r02 * oz
            ry = r10 * ox + r11 * oy + r12 * oz
            rz = r20 * ox + r21 * oy + r22 * oz
            ux = vx + wy * rz - wz * ry
            uy = vy + wz * rx - wx * rz
            uz = vz + wx * ry - wy * rx
            speed2 = ux * ux + uy * uy + uz * uz
            if speed2 == 0.0:
                continue  # zero velocity: zero traction
            nbx = normals[f, 0]
            nby = normals[f, 1]
            nbz = normals[f, 2]
            nx = r00 * nbx + r01 * nby + r02 * nbz
            ny = r10 * nbx + r11 * nby + r12 * nbz
            nz = r20 * nbx + r21 * nby + r22 * nbz
            s = nx * ux + ny * uy + nz * uz
            if s * s <= tol2 * speed2:
                weight = tangential_weight
                if weight == 0.0:
                    continue
            elif s > 0.0:
                weight = 1.0
            else:
                weight = trailing_weight
                if weight == 0.0:
                    continue  # trailing face
            area = areas[f]
            if da > 0.0 and db > 0.0 and dc > 0.0:
                # fully submerged (the common case): M0 = A R c, and R c is known
                dsum = da + db + dc
                q = area / 12.0
                s1 = area * dsum * third
                s0 = area
                m1x = q * (ax * da + bx * db + cx * dc + 3.0 * ox * dsum)
                m1y = q * (ay * da + by * db + cy * dc + 3.0 * oy * dsum)
                m1z = q * (az * da + bz * db + cz * dc + 3.0 * oz * dsum)
                w0x = area * rx
                w0y = area * ry
                w0z = area * rz
            else:
                s1, s0, m1x, m1y, m1z, m0x, m0y, m0z = _submerged_moments(
                    ax, ay, az, bx, by, bz, cx, cy, cz, da, db, dc, area)
                if s0 <= 0.0:
                    continue  # only a vertex or an edge touches the surface
                w0x = r00 * m0x + r01 * m0y + r02 * m0z
                w0y = r10 * m0x + r11 * m0y + r12 * m0z
                w0z = r20 * m0x + r21 * m0y + r22 * m0z
            out_pose[m] = k
            out_face[m] = f
            out_weight[m] = weight
            out_normal[m, 0] = nx
            out_normal[m, 1] = ny
            out_normal[m, 2] = nz
            out_velocity[m, 0] = ux
            out_velocity[m, 1] = uy
            out_velocity[m, 2] = uz
            out_moments[m, 0] = weight * s1
            out_moments[m, 1] = weight * s0
            out_moments[m, 2] = weight * (r00 * m1x + r01 * m1y + r02 * m1z)
            out_moments[m, 3] = weight * (r10 * m1x + r11 * m1y + r12 * m1z)
            out_moments[m, 4] = weight * (r20 * m1x + r21 * m1y + r22 * m1z)
            out_moments[m, 5] = weight * w0x
            out_moments[m, 6] = weight * w0y
            out_moments[m, 7] = weight * w0z
            m += 1
    return m


@njit(cache=True, fastmath=False, nogil=True)
def _accumulate(pose, moments, alpha, sigma, has_sigma, force, torque):
    """Add each row's force and torque to its pose.

    Parameters
    ----------
    pose : (m,) int
        Row -> pose index into ``force`` and ``torque``.
    moments : (m, 8) float
        Weighted moments (module docstring).
    alpha : (m, 3) float
        Depth-proportional traction (N/m^3).
    sigma : (m, 3) float
        Depth-independent traction (N/m^2); read only with ``has_sigma``.
    has_sigma : bool
    force, torque : (K, 3) float
        Accumulated in place (N, N m).
    """
    for i in range(pose.shape[0]):
        k = pose[i]
        s1 = moments[i, 0]
        m1x = moments[i, 2]
        m1y = moments[i, 3]
        m1z = moments[i, 4]
        ax = alpha[i, 0]
        ay = alpha[i, 1]
        az = alpha[i, 2]
        fx = ax * s1
        fy = ay * s1
        fz = az * s1
        tx = m1y * az - m1z * ay
        ty = m1z * ax - m1x * az
        tz = m1x * ay - m1y * ax
        if has_sigma:
            s0 = moments[i, 1]
            m0x = moments[i, 5]
            m0y = moments[i, 6]
            m0z = moments[i, 7]
            qx = sigma[i, 0]
            qy = sigma[i, 1]
            qz = sigma[i, 2]
            fx += qx * s0
            fy += qy * s0
            fz += qz * s0
            tx += m0y * qz - m0z * qy
            ty += m0z * qx - m0x * qz
            tz += m0x * qy - m0y * qx
        force[k, 0] += fx
        force[k, 1] += fy
        force[k, 2] += fz
        torque[k, 0] += tx
        torque[k, 1] += ty
        torque[k, 2] += tz


# --------------------------------------------------------------------------- scenes

# error codes of _check_poses (first bad pose returned alongside)
POSE_OK = 0
POSE_NOT_FINITE = 1
POSE_NOT_ROTATION = 2


@njit(cache=True, fastmath=False, nogil=True)
def _check_poses(rotations, positions, velocities, angular_velocities, tolerance):
    """(code, flat pose index) of the first invalid pose of (N, B) poses, or (POSE_OK, -1).

    A pose is invalid when an entry is not finite, or its rotation is not proper orthonormal:
    ``max |R^T R - I| > tolerance`` or ``det R <= 0``. A few dozen flops per pose, so the
    per-step path of a scene checks every pose for free next to the faces.
    """
    n_envs, n_bodies = positions.shape[0], positions.shape[1]
    for n in range(n_envs):
        for b in range(n_bodies):
            total = 0.0
            for i in range(3):
                total += (abs(positions[n, b, i]) + abs(velocities[n, b, i])
                          + abs(angular_velocities[n, b, i]))
                for j in range(3):
                    total += abs(rotations[n, b, i, j])
            if not total < np.inf:  # NaN or inf in any entry
                return POSE_NOT_FINITE, n * n_bodies + b
            worst = 0.0
            for i in range(3):
                for j in range(3):
                    dot = (rotations[n, b, 0, i] * rotations[n, b, 0, j]
                           + rotations[n, b, 1, i] * rotations[n, b, 1, j]
                           + rotations[n, b, 2, i] * rotations[n, b, 2, j])
                    worst = max(worst, abs(dot - (1.0 if i == j else 0.0)))
            r = rotations[n, b]
            det = (r[0, 0] * (r[1, 1] * r[2, 2] - r[1, 2] * r[2, 1])
                   - r[0, 1] * (r[1, 0] * r[2, 2] - r[1, 2] * r[2, 0])
                   + r[0, 2] * (r[1, 0] * r[2, 1] - r[1, 1] * r[2, 0]))
            if worst > tolerance or det <= 0.0:
                return POSE_NOT_ROTATION, n * n_bodies + b
    return POSE_OK, -1


@njit(cache=True, fastmath=False, nogil=True)
def _scene_leading_faces(triangles, normals, areas, faces, face_offsets, corners, order,
                         rotations, positions, velocities, angular_velocities, heights,
                         no_field, tangential_weights, trailing_weights, rotation_tolerance,
                         out_pose, out_face, out_weight, out_normal, out_velocity, out_moments,
                         body_rows):
    """Leading, submerged faces of N environments of B bodies, in one call.

    Runs :func:`_leading_faces` on each body (its slice of the concatenated face arrays and its
    column of the poses), in the order ``order``, so that the rows of the bodies that share a
    backend are contiguous; pose indices of the rows are flat ``n * B + b``.

    Parameters
    ----------
    triangles : (F, 3, 3) float
    normals : (F, 3) float
    areas : (F,) float
    faces : (F, 3) int
        Every body's face arrays, concatenated: body ``b`` owns rows
        ``face_offsets[b]:face_offsets[b + 1]``.
    face_offsets : (B + 1,) int
    corners : (B, 8, 3) float
        Corners of each body's bounding box, relative to its reference point: a body whose
        lowest corner is above the surface in every environment is dry and skipped (in a gait,
        half the legs are in the air).
    order : (B,) int
        Body indices in the order their rows are written.
    rotations : (N, B, 3, 3) float
    positions, velocities, angular_velocities : (N, B, 3) float
    heights : (N,) float
        Flat free-surface height per environment.
    no_field : (1, 1) float
        Placeholder for the unused vertex heights of :func:`_leading_faces`.
    tangential_weights, trailing_weights : (B,) float
        Each body's weights of tangential and trailing faces (:func:`_leading_faces`).
    rotation_tolerance : float
        Of :func:`_check_poses`, which runs first.
    out_pose, out_face, out_weight, out_normal, out_velocity, out_moments
        As in :func:`_leading_faces`, M >= N F.
    body_rows : (B + 1,) int
        Output: the rows of body ``order[i]`` are ``body_rows[i]:body_rows[i + 1]``.

    Returns
    -------
    m : int
        Number of rows written, or -1 when a pose is invalid (then nothing is written).
    code, pose : int
        The :func:`_check_poses` verdict (``POSE_OK, -1`` for valid poses).
    """
    code, bad = _check_poses(rotations, positions, velocities, angular_velocities,
                             rotation_tolerance)
    if code != POSE_OK:
        return -1, code, bad
    n_bodies = order.shape[0]
    m = 0
    body_rows[0] = 0
    for i in range(n_bodies):
        b = order[i]
        body_rows[i + 1] = m
        wet = False
        for n in range(heights.shape[0]):
            top = heights[n] - positions[n, b, 2]
            for c in range(8):
                wet |= (rotations[n, b, 2, 0] * corners[b, c, 0]
                        + rotations[n, b, 2, 1] * corners[b, c, 1]
                        + rotations[n, b, 2, 2] * corners[b, c, 2]) < top
        if not wet:
            continue
        f0 = face_offsets[b]
        f1 = face_offsets[b + 1]
        count = _leading_faces(
            triangles[f0:f1], normals[f0:f1], areas[f0:f1], faces[f0:f1], rotations[:, b],
            positions[:, b], velocities[:, b], angular_velocities[:, b], heights, no_field,
            False, tangential_weights[b], trailing_weights[b], out_pose[m:], out_face[m:],
            out_weight[m:],
            out_normal[m:], out_velocity[m:], out_moments[m:])
        for j in range(m, m + count):
            out_pose[j] = out_pose[j] * n_bodies + b
        m += count
        body_rows[i + 1] = m
    return m, POSE_OK, -1


@njit(cache=True, fastmath=False, nogil=True)
def _accumulate_finite(lo, hi, pose, moments, alpha, sigma, has_sigma, force, torque):
    """:func:`_accumulate` of rows ``lo:hi`` (``alpha``, ``sigma`` hold only those rows), then
    whether every force and torque entry is finite."""
    _accumulate(pose[lo:hi], moments[lo:hi], alpha, sigma, has_sigma, force, torque)
    total = 0.0
    for k in range(force.shape[0]):
        for j in range(3):
            total += abs(force[k, j]) + abs(torque[k, j])
    return total < np.inf


# --------------------------------------------------------------------------- threads

_pool = None
_pool_lock = threading.Lock()


def worker_count(work: int) -> int:
    """Threads for ``work`` (pose, face) pairs: 1 below ``PARALLEL_MIN_FACES``, else numba's
    current thread count (``NUMBA_NUM_THREADS``, ``numba.set_num_threads``)."""
    return 1 if work < PARALLEL_MIN_FACES else max(1, numba.get_num_threads())


def run_ranges(function, n: int, threads: int, align: int = 1) -> None:
    """Call ``function(first, last)`` over ``range(n)`` split into ranges, on ``threads`` threads.

    The engine's kernels are ``nogil``, so plain Python threads run them on every core, the
    backend's kernels included (a numba ``prange`` would cover one kernel only). Ranges are
    multiples of ``align`` (the chunk size) and about four per thread, so that a core slowed by
    other load takes fewer of them. The first exception of any range is raised here.
    """
    if threads <= 1 or n <= align:
        function(0, n)
        return
    pieces = min(4 * threads, -(-n // align))
    step = -(-n // pieces)
    step = -(-step // align) * align
    bounds = iter([(first, min(first + step, n)) for first in range(0, n, step)])
    take = threading.Lock()

    def worker():
        # each of the `threads` workers takes the next range until none is left
        while True:
            with take:
                piece = next(bounds, None)
            if piece is None:
                return
            function(*piece)

    futures = [_executor().submit(worker) for _ in range(threads)]
    for future in futures:
        future.result()


def _executor() -> ThreadPoolExecutor:
    """The shared worker pool, sized to numba's thread limit, created on first use."""
    global _pool
    with _pool_lock:
        if _pool is None:
            _pool = ThreadPoolExecutor(max_workers=max(1, numba.config.NUMBA_NUM_THREADS),
                                       thread_name_prefix="rft")
        return _pool
