"""Numba kernels for the regularised-Stokeslet boundary-element matrix.

Private module: the public drivers in :mod:`solvers.stokes.solver` validate input and
call these. Every kernel has a slow, obvious Python reference in ``tests/test_stokes.py``.

Kernel (Cortez, Fauci & Medovikov 2005, "blob" phi = 15 eps^4 / (8 pi (r^2 + eps^2)^(7/2))):

    S_ij(r) = delta_ij (r^2 + 2 eps^2) / (r^2 + eps^2)^(3/2) + r_i r_j / (r^2 + eps^2)^(3/2)

so that u(x) = 1 / (8 pi eta) * integral S(x - y) g(y) dS(y), g the force per area that
the surface exerts on the fluid. eps -> 0 recovers the singular Stokeslet.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange


@njit(cache=True, fastmath=False)
def _stokeslet_into(out, rx, ry, rz, eps2, weight):
    """Add ``weight * S^eps(r)`` to the 3x3 array ``out`` (in place)."""
    r2 = rx * rx + ry * ry + rz * rz
    d2 = r2 + eps2
    inv3 = 1.0 / (d2 * np.sqrt(d2))
    diag = (r2 + 2.0 * eps2) * inv3 * weight
    w3 = inv3 * weight
    out[0, 0] += diag + rx * rx * w3
    out[1, 1] += diag + ry * ry * w3
    out[2, 2] += diag + rz * rz * w3
    xy = rx * ry * w3
    xz = rx * rz * w3
    yz = ry * rz * w3
    out[0, 1] += xy
    out[1, 0] += xy
    out[0, 2] += xz
    out[2, 0] += xz
    out[1, 2] += yz
    out[2, 1] += yz


@njit(cache=True)
def _subdivided_element_integral(out, x, v0, v1, v2, area, m, eps2, zsign):
    """Integrate S^eps(x - y) over a flat triangle with an m x m sub-triangle centroid rule.

    The triangle is split into m^2 congruent sub-triangles (m(m+1)/2 upright,
    m(m-1)/2 inverted); each contributes S at its centroid times area / m^2.
    ``zsign = -1`` mirrors the source strength's z component (image Stokeslet).
    The result is added to ``out`` (3x3, column = source component).
    """
    tmp = np.zeros((3, 3))
    w = area / (m * m)
    e1x = v1[0] - v0[0]
    e1y = v1[1] - v0[1]
    e1z = v1[2] - v0[2]
    e2x = v2[0] - v0[0]
    e2y = v2[1] - v0[1]
    e2z = v2[2] - v0[2]
    inv3m = 1.0 / (3.0 * m)
    for a in range(m):
        for b in range(m - a):
            # upright sub-triangle (a, b), (a+1, b), (a, b+1)
            s = (3 * a + 1) * inv3m
            t = (3 * b + 1) * inv3m
            _stokeslet_into(tmp,
                            x[0] - (v0[0] + s * e1x + t * e2x),
                            x[1] - (v0[1] + s * e1y + t * e2y),
                            x[2] - (v0[2] + s * e1z + t * e2z), eps2, w)
            if a + b <= m - 2:
                # inverted sub-triangle (a+1, b), (a, b+1), (a+1, b+1)
                s = (3 * a + 2) * inv3m
                t = (3 * b + 2) * inv3m
                _stokeslet_into(tmp,
                                x[0] - (v0[0] + s * e1x + t * e2x),
                                x[1] - (v0[1] + s * e1y + t * e2y),
                                x[2] - (v0[2] + s * e1z + t * e2z), eps2, w)
    for r in range(3):
        out[r, 0] += tmp[r, 0]
        out[r, 1] += tmp[r, 1]
        out[r, 2] += zsign * tmp[r, 2]


@njit(cache=True)
def _self_element_integral(out, c, v0, v1, v2, eps, gauss_x, gauss_w):
    """Integrate S^eps(c - y) over a flat triangle containing c (its own collocation point).

    Polar coordinates about c: the radial integrals are exact,

        int_0^R (r^2 + 2 eps^2) / (r^2 + eps^2)^(3/2) r dr = R^2 / sqrt(R^2 + eps^2)
        int_0^R r^3 / (r^2 + eps^2)^(3/2) dr = sqrt(R^2+eps^2) + eps^2/sqrt(R^2+eps^2) - 2 eps

    and the angular integral over each of the three sub-triangles (c, va, vb) is a
    Gauss-Legendre sum (smooth integrand since c is interior), so the weakly singular
    self term is integrated accurately for any eps, eps = 0 included.
    """
    eps2 = eps * eps
    verts = (v0, v1, v2)
    for k in range(3):
        va = verts[k]
        vb = verts[(k + 1) % 3]
        ax = va[0] - c[0]
        ay = va[1] - c[1]
        az = va[2] - c[2]
        bx = vb[0] - c[0]
        by = vb[1] - c[1]
        bz = vb[2] - c[2]
        la = np.sqrt(ax * ax + ay * ay + az * az)
        e1x = ax / la
        e1y = ay / la
        e1z = az / la
        # in-plane unit vector orthogonal to e1, on b's side
        bd = bx * e1x + by * e1y + bz * e1z
        px = bx - bd * e1x
        py = by - bd * e1y
        pz = bz - bd * e1z
        lp = np.sqrt(px * px + py * py + pz * pz)
        e2x = px / lp
        e2y = py / lp
        e2z = pz / lp
        theta_max = np.arctan2(lp, bd)
        # unit normal of the edge line (in plane, pointing away from c) and distance to it
        tx = bx - ax
        ty = by - ay
        tz = bz - az
        lt = np.sqrt(tx * tx + ty * ty + tz * tz)
        tx /= lt
        ty /= lt
        tz /= lt
        at = ax * tx + ay * ty + az * tz
        nx = ax - at * tx
        ny = ay - at * ty
        nz = az - at * tz
        dist = np.sqrt(nx * nx + ny * ny + nz * nz)
        nx /= dist
        ny /= dist
        nz /= dist
        half = 0.5 * theta_max
        for q in range(gauss_x.shape[0]):
            th = half * (gauss_x[q] + 1.0)
            wq = half * gauss_w[q]
            ct = np.cos(th)
            st = np.sin(th)
            ex = ct * e1x + st * e2x
            ey = ct * e1y + st * e2y
            ez = ct * e1z + st * e2z
            R = dist / (ex * nx + ey * ny + ez * nz)
            s = np.sqrt(R * R + eps2)
            i1 = R * R / s * wq
            i2 = (s + eps2 / s - 2.0 * eps) * wq
            out[0, 0] += i1 + i2 * ex * ex
            out[1, 1] += i1 + i2 * ey * ey
            out[2, 2] += i1 + i2 * ez * ez
            out[0, 1] += i2 * ex * ey
            out[1, 0] += i2 * ex * ey
            out[0, 2] += i2 * ex * ez
            out[2, 0] += i2 * ex * ez
            out[1, 2] += i2 * ey * ez
            out[2, 1] += i2 * ey * ez


@njit(cache=True)
def _subdivision_level(dist, size, near_factor, max_level):
    """Sub-triangle rule level m for an element of ``size`` seen from ``dist``.

    One point beyond ``near_factor * size``; closer, m grows like size / dist so the
    sub-triangle spacing stays a fixed fraction of the distance (the 1/r kernel is then
    resolved uniformly), capped at ``max_level``.
    """
    if dist >= near_factor * size:
        return 1
    m = int(np.ceil(near_factor * size / max(dist, 1e-300)))
    if m > max_level:
        m = max_level
    if m < 1:
        m = 1
    return m


@njit(cache=True, parallel=True)
def _assemble_single_layer(colloc, tris, centroids, sizes, areas, eps, near_factor,
                           max_level, gauss_x, gauss_w, use_image, surface_z):
    """Dense 3N x 3N single-layer matrix (without the 1/(8 pi eta) prefactor).

    Parameters
    ----------
    colloc : (n, 3) float
        Collocation points (face centroids).
    tris : (n, 3, 3) float
        Triangle vertices.
    centroids : (n, 3) float
        Face centroids (used for the near/far distance).
    sizes : (n,) float
        Longest edge of each face.
    areas : (n,) float
    eps : float
        Regularisation length.
    use_image : bool
        Add the free-slip image of each element about z = surface_z.

    Returns
    -------
    A : (3n, 3n) float
        ``u(colloc_i) = sum_j A[3i:3i+3, 3j:3j+3] @ g_j / (8 pi eta)``.
    """
    n = colloc.shape[0]
    A = np.empty((3 * n, 3 * n))
    eps2 = eps * eps
    for i in prange(n):
        x = colloc[i]
        block = np.zeros((3, 3))
        image_tri = np.empty((3, 3))
        for j in range(n):
            block[:, :] = 0.0
            if i == j:
                _self_element_integral(block, x, tris[j, 0], tris[j, 1], tris[j, 2],
                                       eps, gauss_x, gauss_w)
            else:
                dx = x[0] - centroids[j, 0]
                dy = x[1] - centroids[j, 1]
                dz = x[2] - centroids[j, 2]
                d = np.sqrt(dx * dx + dy * dy + dz * dz)
                m = _subdivision_level(d, sizes[j], near_factor, max_level)
                _subdivided_element_integral(block, x, tris[j, 0], tris[j, 1], tris[j, 2],
                                             areas[j], m, eps2, 1.0)
            if use_image:
                for k in range(3):
                    image_tri[k, 0] = tris[j, k, 0]
                    image_tri[k, 1] = tris[j, k, 1]
                    image_tri[k, 2] = 2.0 * surface_z - tris[j, k, 2]
                dx = x[0] - centroids[j, 0]
                dy = x[1] - centroids[j, 1]
                dz = x[2] - (2.0 * surface_z - centroids[j, 2])
                d = np.sqrt(dx * dx + dy * dy + dz * dz)
                m = _subdivision_level(d, sizes[j], near_factor, max_level)
                _subdivided_element_integral(block, x, image_tri[0], image_tri[1],
                                             image_tri[2], areas[j], m, eps2, -1.0)
            for r in range(3):
                for s in range(3):
                    A[3 * i + r, 3 * j + s] = block[r, s]
    return A


@njit(cache=True, parallel=True)
def _velocity_from_elements(points, tris, centroids, sizes, areas, density, eps,
                            near_factor, max_level, use_image, surface_z):
    """Velocity (without 1/(8 pi eta)) induced at ``points`` by the discrete layer.

    Parameters
    ----------
    points : (p, 3) float
        Field points (not on an element; the sub-triangle rule is used for all).
    density : (n, 3) float
        Force per area on each element (force the body exerts on the fluid).

    Returns
    -------
    u : (p, 3) float
    """
    npts = points.shape[0]
    n = tris.shape[0]
    u = np.zeros((npts, 3))
    eps2 = eps * eps
    for p in prange(npts):
        x = points[p]
        block = np.zeros((3, 3))
        image_tri = np.empty((3, 3))
        for j in range(n):
            block[:, :] = 0.0
            dx = x[0] - centroids[j, 0]
            dy = x[1] - centroids[j, 1]
            dz = x[2] - centroids[j, 2]
            d = np.sqrt(dx * dx + dy * dy + dz * dz)
            m = _subdivision_level(d, sizes[j], near_factor, max_level)
            _subdivided_element_integral(block, x, tris[j, 0], tris[j, 1], tris[j, 2],
                                         areas[j], m, eps2, 1.0)
            if use_image:
                for k in range(3):
                    image_tri[k, 0] = tris[j, k, 0]
                    image_tri[k, 1] = tris[j, k, 1]
                    image_tri[k, 2] = 2.0 * surface_z - tris[j, k, 2]
                dz = x[2] - (2.0 * surface_z - centroids[j, 2])
                d = np.sqrt(dx * dx + dy * dy + dz * dz)
                m = _subdivision_level(d, sizes[j], near_factor, max_level)
                _subdivided_element_integral(block, x, image_tri[0], image_tri[1],
                                             image_tri[2], areas[j], m, eps2, -1.0)
            for r in range(3):
                u[p, r] += (block[r, 0] * density[j, 0] + block[r, 1] * density[j, 1]
                            + block[r, 2] * density[j, 2])
    return u
