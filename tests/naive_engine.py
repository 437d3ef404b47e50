"""Slow, obvious reference implementations of the engine, used as test oracles.

Deliberately different methods from the kernels: a per-face Python loop, the mesh transformed
to the world explicitly, faces clipped at d = 0 by Sutherland-Hodgman polygon clipping (the
polygon carries the interpolated depth), fan-triangulated, and integrated with the edge-midpoint
quadrature rule (exact for quadratic integrands such as ``(x - p) x alpha d(x)``). Occlusion by
brute-force Moller-Trumbore against every face.
"""

from __future__ import annotations

import numpy as np

TANGENTIAL_RTOL = 1e-9


def clip_polygon(points, depths):
    """Part of a convex polygon where the linear depth is positive (Sutherland-Hodgman).

    Parameters
    ----------
    points : (n, 3) float
    depths : (n,) float

    Returns
    -------
    points : (q, 3) float
    depths : (q,) float
    """
    out_p, out_d = [], []
    n = len(points)
    for i in range(n):
        p, d = points[i], depths[i]
        q, e = points[(i + 1) % n], depths[(i + 1) % n]
        if d > 0:
            out_p.append(p)
            out_d.append(d)
        if (d > 0) != (e > 0):
            t = d / (d - e)
            out_p.append(p + t * (q - p))
            out_d.append(0.0)
    return np.array(out_p).reshape(-1, 3), np.array(out_d)


def integrate_polygon(points, depths, function):
    """Integral of ``function(x, d)`` over a planar polygon, fan triangulated, midpoint rule.

    ``function`` takes a point (3,) and its depth and returns an array; exact for quadratics.
    """
    total = 0.0
    for i in range(1, len(points) - 1):
        tri = [(points[0], depths[0]), (points[i], depths[i]), (points[i + 1], depths[i + 1])]
        area = 0.5 * np.linalg.norm(np.cross(tri[1][0] - tri[0][0], tri[2][0] - tri[0][0]))
        for a, b in ((0, 1), (1, 2), (2, 0)):
            x = 0.5 * (tri[a][0] + tri[b][0])
            d = 0.5 * (tri[a][1] + tri[b][1])
            total = total + area / 3.0 * function(x, d)
    return total


def ray_hits(triangles, origin, direction, eps=1e-12):
    """Whether the half-line origin + t direction (t > 0) hits any triangle (Moller-Trumbore)."""
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    e1, e2 = b - a, c - a
    pvec = np.cross(direction, e2)
    det = np.einsum("ij,ij->i", e1, pvec)
    ok = np.abs(det) > eps
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    tvec = origin - a
    u = np.einsum("ij,ij->i", tvec, pvec) * inv
    qvec = np.cross(tvec, e1)
    v = (qvec @ direction) * inv
    t = np.einsum("ij,ij->i", e2, qvec) * inv
    return bool(np.any(ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)))


def naive_wrench(body, backend, position, rotation=None, velocity=(0, 0, 0),
                 angular_velocity=(0, 0, 0), surface=0.0, tangential_weight=0.5,
                 occlusion=False, ray_offset=1e-5):
    """Force and torque of one pose, face by face.

    Same meaning of every argument as ``rft.wrench`` (one pose only; ``surface`` a float or a
    height field, linearised over each face). A one-face backend (``backend.one_face``) acts
    on every wetted, moving face with weight 1.

    Returns
    -------
    force, torque : (3,) float
    per_face_force : (F, 3) float
    """
    p = np.asarray(position, float)
    R = np.eye(3) if rotation is None else np.asarray(rotation, float)
    v = np.asarray(velocity, float)
    w = np.asarray(angular_velocity, float)
    force = np.zeros(3)
    torque = np.zeros(3)
    per_face = np.zeros((body.n_faces, 3))
    body_triangles = np.asarray(body.mesh.vertices)[np.asarray(body.mesh.faces)]
    for f in range(body.n_faces):
        rel = body.triangles[f] @ R.T          # vertices relative to p, world frame
        world = p + rel
        normal = R @ body.normals[f]
        centroid = rel.mean(axis=0)
        face_velocity = v + np.cross(w, centroid)
        speed = np.linalg.norm(face_velocity)
        if speed == 0:
            continue
        s = normal @ face_velocity
        if getattr(backend, "one_face", False):
            weight = 1.0
        elif abs(s) <= TANGENTIAL_RTOL * speed:
            weight = tangential_weight
        elif s > 0:
            weight = 1.0
        else:
            weight = 0.0
        if weight == 0:
            continue
        if callable(surface):
            heights = np.asarray(surface(world[:, 0], world[:, 1]), float)
        else:
            heights = np.full(3, float(surface))
        depths = heights - world[:, 2]
        points, point_depths = clip_polygon(rel, depths)
        if len(points) < 3:
            continue
        if occlusion and s >= -TANGENTIAL_RTOL * speed:  # trailing faces are never shadowed
            direction = R.T @ face_velocity
            direction /= np.linalg.norm(direction)
            origin = body.centroids[f] + body.origin + ray_offset * body.scale * body.normals[f]
            if ray_hits(body_triangles, origin, direction):
                continue
        alpha = np.asarray(backend.alpha(normal[None], face_velocity[None]), float)[0]
        sigma = np.zeros(3)
        if backend.has_surface_traction:
            sigma = np.asarray(backend.surface_traction(normal[None], face_velocity[None]),
                               float)[0]

        def force_density(x, d):
            t = alpha * d + sigma
            return np.concatenate([t, np.cross(x, t)])

        integral = weight * integrate_polygon(points, point_depths, force_density)
        force += integral[:3]
        torque += integral[3:]
        per_face[f] = integral[:3]
    return force, torque, per_face
