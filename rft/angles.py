"""The local frame and the angles (beta, gamma, psi) of a surface element.

Defined once here and explained in docs/conventions.md; every backend and
every table uses these definitions.

Local frame of one element with outward unit normal ``n`` and velocity ``v``:

* ``z_hat`` = world up (0, 0, 1).
* ``r_hat`` = unit horizontal projection of ``v``; if ``v`` is vertical, the unit horizontal
  projection of ``n``; if both are vertical, ``x_hat`` = (1, 0, 0).
* ``theta_hat = z_hat x r_hat``.

Angles, with ``n = (n_r, n_theta, n_z)`` in that frame:

* ``gamma = atan2(-v.z_hat, v.r_hat)`` in [-pi/2, pi/2] (``v.r_hat >= 0`` by construction);
  gamma > 0 is downward motion.
* ``beta`` from the outward normal by the four-case rule::

      n_r >= 0, n_z >= 0:  beta = -acos(n_z)
      n_r >= 0, n_z <  0:  beta =  pi - acos(n_z)
      n_r <  0, n_z >= 0:  beta =  acos(n_z)
      n_r <  0, n_z <  0:  beta = -pi + acos(n_z)

  so beta is in [-pi/2, pi/2] and both faces of a plate have the same beta.
* ``psi = atan(n_theta / n_r)`` in [-pi/2, pi/2]; 0 when ``n`` is vertical.

The kernels never call trigonometric functions: the four cases give

    cos(beta) = |n_z|,   sin(beta) = +|n_h| if (n_r >= 0) != (n_z >= 0) else -|n_h|
    cos(gamma) = |v_h| / |v|,   sin(gamma) = -v_z / |v|
    cos(psi) = |n_r| / |n_h|,   sin(psi) = sign(n_r) n_theta / |n_h|   (sign(0) = +1)

with ``|n_h| = sqrt(n_x^2 + n_y^2)`` and ``|v_h|`` likewise. The backends use these directly.

Beta's sign cut: where ``n_r = 0`` and ``n_h != 0`` (the normal's horizontal part perpendicular
to the horizontal motion) the four-case rule takes the ``n_r >= 0`` side, and a law of beta
(Li's form) jumps from alpha(b) to alpha(-b). :func:`on_beta_cut` finds such elements (within
``VERTICAL_RTOL |n_h|``); the Li-form backends give them the mean of the two sides.

Two choices the reference leaves open, made here once:

* "Vertical" means ``|v_h| <= VERTICAL_RTOL |v|`` (and ``|n_h| <= VERTICAL_RTOL`` for the
  normal): rounding in rigid-body velocities ``v + w x r`` must not pick a random ``r_hat``.
  A vertical velocity has ``v.r_hat = 0`` exactly, so gamma = +-pi/2.
* ``n_r = 0`` with ``n_theta != 0``: psi = sign(n_theta) pi/2, the limit ``n_r -> 0+`` (which is
  the side the beta rule puts ``n_r = 0`` on, and what ``atan(n_theta / 0)`` gives in IEEE
  arithmetic). With psi = 0 there the 3D-RFT plate normal ``(sin b cos psi, sin b sin psi,
  -cos b)`` would not be +-n and the force would jump; psi is 0 only when ``n`` is vertical,
  where it does not enter any formula.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# rft.backends' package __init__ imports only the light base module: no import cycle.
from rft.backends._validate import OK, _element_error, as_elements, raise_element_error

__all__ = ["element_angles", "local_frame", "on_beta_cut", "VERTICAL_RTOL"]

VERTICAL_RTOL = 1e-10


# Kernel flags: "contract" lets LLVM fuse multiply-adds (no change to NaN/inf semantics, unlike
# full fastmath); error_model="numpy" drops the per-division ZeroDivisionError branch so that
# the loops vectorize; nogil lets callers evaluate backends from several threads.
KERNEL_FLAGS = dict(cache=True, nogil=True, fastmath={"contract"}, error_model="numpy")


@njit(**KERNEL_FLAGS)
def _element_trig(nx, ny, nz, vx, vy, vz):
    """Frame and trigonometry of one element, without trig calls.

    Written with conditional expressions only (no early exits) so that loops calling it
    vectorize.

    Returns
    -------
    rx, ry : float
        ``r_hat = (rx, ry, 0)``; ``theta_hat = (-ry, rx, 0)``.
    cos_b, sin_b, cos_g, sin_g, cos_psi, sin_psi : float
        Cosines and sines of beta, gamma, psi.
    """
    vh = math.sqrt(vx * vx + vy * vy)
    speed = math.sqrt(vh * vh + vz * vz)
    nh = math.sqrt(nx * nx + ny * ny)
    # r_hat from the horizontal velocity; else from the horizontal normal; else x_hat.
    use_v = vh > VERTICAL_RTOL * speed
    use_n = nh > VERTICAL_RTOL
    hx = vx if use_v else (nx if use_n else 1.0)
    hy = vy if use_v else (ny if use_n else 0.0)
    h = vh if use_v else (nh if use_n else 1.0)
    rx = hx / h
    ry = hy / h
    v_r = vh if use_v else 0.0  # vertical motion: gamma = +-pi/2 exactly
    cos_g = v_r / speed
    sin_g = -vz / speed
    n_r = nx * rx + ny * ry
    n_theta = ny * rx - nx * ry
    cos_b = abs(nz)
    # The four beta cases in one sign: sin(beta) > 0 when n_r and n_z lie on opposite sides.
    sin_b = nh if (n_r >= 0.0) != (nz >= 0.0) else -nh
    # psi = atan(n_theta / n_r); n vertical (nh = 0): psi = 0.
    inv_nh = 1.0 / nh if nh > 0.0 else 0.0
    cos_psi = abs(n_r) * inv_nh if nh > 0.0 else 1.0
    sin_psi = (n_theta if n_r >= 0.0 else -n_theta) * inv_nh
    return rx, ry, cos_b, sin_b, cos_g, sin_g, cos_psi, sin_psi


@njit(**KERNEL_FLAGS, inline="always")
def _on_beta_cut(nx, ny, rx, ry):
    """Whether the normal lies on beta's sign cut: horizontal part perpendicular to r_hat.

    ``n_r = 0`` with ``n_h != 0`` (within ``VERTICAL_RTOL |n_h|``, so that rounding in a mesh
    built symmetric does not pick the side). The four-case rule gives such an element the beta
    of the ``n_r >= 0`` side; the Li-form laws, whose value jumps there from alpha(b) to
    alpha(-b), take the mean of the two sides (docs/conventions.md). Branch-free.
    """
    nh2 = nx * nx + ny * ny
    n_r = nx * rx + ny * ry
    return (nh2 > 0.0) & (n_r * n_r <= VERTICAL_RTOL * VERTICAL_RTOL * nh2)


@njit(**KERNEL_FLAGS)
def _cut_kernel(normals, velocities, out):
    """_on_beta_cut of every element into out; returns (error code, index of first bad)."""
    for i in range(normals.shape[0]):
        nx, ny, nz = normals[i, 0], normals[i, 1], normals[i, 2]
        vx, vy, vz = velocities[i, 0], velocities[i, 1], velocities[i, 2]
        code = _element_error(nx, ny, nz, vx, vy, vz)
        if code != OK:
            return code, i
        rx, ry, _, _, _, _, _, _ = _element_trig(nx, ny, nz, vx, vy, vz)
        out[i] = _on_beta_cut(nx, ny, rx, ry)
    return OK, -1


@njit(**KERNEL_FLAGS)
def _angles_kernel(normals, velocities, beta, gamma, psi):
    """Angles of every element; returns (error code, index of the first bad element)."""
    for i in range(normals.shape[0]):
        nx, ny, nz = normals[i, 0], normals[i, 1], normals[i, 2]
        vx, vy, vz = velocities[i, 0], velocities[i, 1], velocities[i, 2]
        code = _element_error(nx, ny, nz, vx, vy, vz)
        if code != OK:
            return code, i
        _, _, cb, sb, cg, sg, cp, sp = _element_trig(nx, ny, nz, vx, vy, vz)
        # cos >= 0 for all three, so atan2 returns the angle in [-pi/2, pi/2].
        beta[i] = math.atan2(sb, cb)
        gamma[i] = math.atan2(sg, cg)
        psi[i] = math.atan2(sp, cp)
    return OK, -1


@njit(**KERNEL_FLAGS)
def _frame_kernel(normals, velocities, r_hat, theta_hat):
    """r_hat, theta_hat of every element; returns (error code, index of first bad element)."""
    for i in range(normals.shape[0]):
        nx, ny, nz = normals[i, 0], normals[i, 1], normals[i, 2]
        vx, vy, vz = velocities[i, 0], velocities[i, 1], velocities[i, 2]
        code = _element_error(nx, ny, nz, vx, vy, vz)
        if code != OK:
            return code, i
        rx, ry, _, _, _, _, _, _ = _element_trig(nx, ny, nz, vx, vy, vz)
        r_hat[i, 0] = rx
        r_hat[i, 1] = ry
        r_hat[i, 2] = 0.0
        theta_hat[i, 0] = -ry
        theta_hat[i, 1] = rx
        theta_hat[i, 2] = 0.0
    return OK, -1


def element_angles(normals, velocities):
    """Angles beta, gamma, psi of surface elements (radians).

    Parameters
    ----------
    normals : (m, 3) float
        Outward unit normals, world frame (z up).
    velocities : (m, 3) float
        Element velocities, world frame, non-zero.

    Returns
    -------
    beta : (m,) float
        Plate angle in [-pi/2, pi/2] by the four-case rule of the module docstring.
    gamma : (m,) float
        Motion angle ``atan2(-v.z, v.r)`` in [-pi/2, pi/2]; positive downward.
    psi : (m,) float
        Out-of-plane angle ``atan(n_theta / n_r)`` in [-pi/2, pi/2]; 0 for vertical normals.

    Raises
    ------
    ValueError
        On wrong shapes, non-finite entries, zero velocities or non-unit normals.
    """
    n, v, single = as_elements(normals, velocities)
    m = n.shape[0]
    beta, gamma, psi = np.empty(m), np.empty(m), np.empty(m)
    code, index = _angles_kernel(n, v, beta, gamma, psi)
    raise_element_error(code, index, n, v)
    if single:
        return beta[0], gamma[0], psi[0]
    return beta, gamma, psi


def on_beta_cut(normals, velocities):
    """Whether elements lie on beta's sign cut (normal's horizontal part perpendicular to r_hat).

    Parameters
    ----------
    normals : (m, 3) float
        Outward unit normals, world frame (z up).
    velocities : (m, 3) float
        Element velocities, world frame, non-zero.

    Returns
    -------
    cut : (m,) bool
        ``|n_r| <= VERTICAL_RTOL |n_h|`` with ``n_h != 0``. There the four-case rule gives the
        beta of the ``n_r >= 0`` side, and the Li-form backends (``li2013``, ``table``) use the
        mean of their law's values at beta and -beta (docs/conventions.md).
    """
    n, v, single = as_elements(normals, velocities)
    out = np.empty(n.shape[0], dtype=np.bool_)
    code, index = _cut_kernel(n, v, out)
    raise_element_error(code, index, n, v)
    return bool(out[0]) if single else out


def local_frame(normals, velocities):
    """Local frame (r_hat, theta_hat, z_hat) of surface elements.

    Parameters
    ----------
    normals : (m, 3) float
        Outward unit normals, world frame (z up).
    velocities : (m, 3) float
        Element velocities, world frame, non-zero.

    Returns
    -------
    r_hat, theta_hat, z_hat : (m, 3) float
        Orthonormal, right-handed, horizontal ``r_hat`` along the horizontal motion.
    """
    n, v, single = as_elements(normals, velocities)
    m = n.shape[0]
    r_hat, theta_hat = np.empty((m, 3)), np.empty((m, 3))
    code, index = _frame_kernel(n, v, r_hat, theta_hat)
    raise_element_error(code, index, n, v)
    z_hat = np.zeros((m, 3))
    z_hat[:, 2] = 1.0
    if single:
        return r_hat[0], theta_hat[0], z_hat[0]
    return r_hat, theta_hat, z_hat
