"""The ``table`` backend: alpha interpolated in an HDF5 RFP table (:mod:`rft.tables.schema`).

Tables hold (alpha_x, alpha_z) on a grid over the Li square beta, gamma in [-pi/2, pi/2]. The
backend is used like ``li2013``: beta and gamma come from the full normal and the velocity
(:mod:`rft.angles`), and the traction per unit depth is ``-alpha_x r_hat + alpha_z z_hat``.

Every leading element maps into the square. :mod:`rft.angles` gives gamma in [-pi/2, pi/2]
(``r_hat`` follows the horizontal motion, so ``v . r_hat >= 0``) and beta in [-pi/2, pi/2] (the
four-case rule gives both faces of a plate the same beta: a face with a downward normal,
``n_z < 0``, gets ``beta = pi - acos(n_z)`` in [0, pi/2) for ``n_r >= 0`` and
``-pi + acos(n_z)`` in (-pi/2, 0] for ``n_r < 0``). For angles given directly to :meth:`rfp`
from other conventions, the symmetries of the law fold any (beta, gamma) into the square:

* beta is a plate orientation, defined modulo pi: ``alpha(beta + pi, gamma) = alpha(beta, gamma)``
  (the Li form has only 2 beta terms);
* mirror symmetry x -> -x (docs/conventions.md):
  ``alpha_z(b, pi - g) = alpha_z(-b, g)``, ``alpha_x(b, pi - g) = -alpha_x(-b, g)``, which
  maps gamma in (pi/2, pi] (motion towards -r_hat) back, and likewise gamma in [-pi, -pi/2).

An element on beta's sign cut (``rft.angles.on_beta_cut``: its normal's horizontal part is
perpendicular to the motion) gets the mean of the table at beta and -beta, as in ``li2013``.
A table obeys the mirror symmetry at gamma = +-pi/2 only if it was made to
(:func:`rft.tables.symmetry.symmetrize`); then a mirror-symmetric body moving almost straight
down gets a force that tends to the straight-down one.

**One-face tables.** A plate's table holds the force of both its faces; a body's surface element
has grains on one side only. A one-face table (root attribute ``face_law = "one face"``) holds
the two faces apart: ``alpha`` is the law of the *upper* face of the plate at (beta, gamma), the
face with outward normal (-sin beta, cos beta) in the (r, z) plane (``n_z >= 0``: the face whose
own beta by the four-case rule is beta), and the extra dataset ``lower_alpha`` that of the
*lower* face, normal (sin beta, -cos beta). Each is continuous in (beta, gamma) (a law split
into "leading" and "trailing" faces would jump where the motion turns tangential). The
backend then sets ``one_face``: the engine calls it on every wetted, moving face, trailing
ones included, with weight 1 (:class:`rft.Backend`), and an element takes the upper law when
``n_z >= 0``, the lower one otherwise. The plate's law is the sum of the two (:meth:`rfp`).

A 3D table (one with a psi axis, :mod:`rft.tables.schema`) holds (alpha_x, alpha_y, alpha_z)
over (beta, gamma, psi), and the backend returns the full 3D traction
``-alpha_x r_hat - alpha_y theta_hat + alpha_z z_hat`` with psi from :mod:`rft.angles`, like
``rft3d``. Its interpolation is trilinear. A table whose psi axis starts at 0 stores half the
range, and elements with psi < 0 are mapped by the mirror in the vertical plane of the motion,
``alpha(beta, gamma, -psi) = (alpha_x, -alpha_y, alpha_z)(beta, gamma, psi)``
(:mod:`rft.tables.symmetry3d`, S1). An element on beta's sign cut (``n_r = 0``, where psi =
+-pi/2 and the other side is (-beta, -psi)) gets the mean of the two, which a table made by
``rft tables generate`` holds equal (S2). Angles given to :meth:`rfp` directly are folded by
:func:`rft.tables.symmetry3d.fold_angles` (beta modulo pi, psi modulo pi with beta -> -beta,
gamma beyond +-pi/2 by the half-turn about z).

Interpolation (``method``): ``"linear"`` is bilinear in each grid cell; ``"cubic"`` is the
tensor-product cubic spline (not-a-knot ends, scipy's default) evaluated as bicubic patches
(de Boor's construction: node derivatives from 1-d splines), so it is C2 and exact at the grid
points. Both return the stored values at the grid points.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from rft.angles import KERNEL_FLAGS, _element_trig, _on_beta_cut
from rft.backends._blocks import (
    BLOCK, N_ROWS, NX, NY, NZ, OX, OY, OZ, VX, VY, VZ, _is_bad, _load_block, _store_block,
    evaluate)
from rft.backends.base import Backend

__all__ = ["TableBackend", "METHODS", "FACE_LAW", "ONE_FACE", "LOWER_ALPHA", "LOWER_STDERR"]

METHODS = ("linear", "cubic")
# A one-face table (``attrs[FACE_LAW] == ONE_FACE``) holds the upper faces' law in ``alpha`` and
# the lower faces' in the extra datasets below (module docstring).
FACE_LAW = "face_law"
ONE_FACE = "one face"
LOWER_ALPHA = "lower_alpha"
LOWER_STDERR = "lower_stderr"
# The engine's kernel flags; nogil so that callers may run lookups from several threads.
_FLAGS = dict(KERNEL_FLAGS, nogil=True)
_HALF_PI = 0.5 * math.pi

# Hermite basis: p(t) = [1 t t^2 t^3] M [f(0) f(1) f'(0) f'(1)]^T on a unit interval.
_HERMITE = np.array([[1.0, 0.0, 0.0, 0.0],
                     [0.0, 0.0, 1.0, 0.0],
                     [-3.0, 3.0, -2.0, -1.0],
                     [2.0, -2.0, 1.0, 1.0]])


# ----------------------------------------------------------------------------- kernels

# atan of Cephes (S. Moshier): rational approximation on |x| <= 0.66, accurate to ~1 ulp.
_P = (-8.750608600031904122785e-1, -1.615753718733365076637e1, -7.500855792314704667340e1,
      -1.228866684490136173410e2, -6.485021904942025371773e1)
_Q = (2.485846490142306297962e1, 1.650270098316988542046e2, 4.328810604912902668951e2,
      4.853903996359136964868e2, 1.945506571482613964425e2)


@njit(**_FLAGS, inline="always")
def _half_atan2(s, c):
    """atan2(s, c) for c >= 0, in [-pi/2, pi/2]; within 1 ulp of math.atan2.

    About 9x faster than libm's atan2 in these loops (it inlines and vectorises), which is most
    of the cost of a lookup: the angles of every element need two of them.
    """
    a = abs(s)
    swap = a > c  # atan(a/c) = pi/2 - atan(c/a): keeps the ratio in [0, 1]
    num = c if swap else a
    den = a if swap else c
    if den == 0.0:
        return 0.0
    x = num / den
    big = x > 0.66
    if big:
        x = (x - 1.0) / (x + 1.0)  # atan(x) = pi/4 + atan((x - 1) / (x + 1))
    z = x * x
    p = (((_P[0] * z + _P[1]) * z + _P[2]) * z + _P[3]) * z + _P[4]
    q = ((((z + _Q[0]) * z + _Q[1]) * z + _Q[2]) * z + _Q[3]) * z + _Q[4]
    y = x + x * z * p / q
    if big:
        y += 0.25 * math.pi
    if swap:
        y = 0.5 * math.pi - y
    return y if s >= 0.0 else -y


@njit(**_FLAGS, inline="always")
def _wrap(x, period):
    """x shifted by a multiple of period into [-period/2, period/2]."""
    return x - period * math.floor(x / period + 0.5)


@njit(**_FLAGS, inline="always")
def _fold(beta, gamma):
    """Any (beta, gamma) into the square; returns (beta, gamma, sign of alpha_x)."""
    sign = 1.0
    if gamma > _HALF_PI or gamma < -_HALF_PI:
        gamma = _wrap(gamma, 2.0 * math.pi)  # direction angle: period 2 pi
        if gamma > _HALF_PI:
            beta, gamma, sign = -beta, math.pi - gamma, -1.0
        elif gamma < -_HALF_PI:
            beta, gamma, sign = -beta, -math.pi - gamma, -1.0
    if beta > _HALF_PI or beta < -_HALF_PI:
        beta = _wrap(beta, math.pi)  # plate orientation: period pi
    return beta, gamma, sign


@njit(**_FLAGS, inline="always")
def _cell(x, axis, inv_step):
    """Cell k with axis[k] <= x < axis[k+1] (clamped to the ends) and the local coordinate."""
    last = axis.shape[0] - 2
    k = int((x - axis[0]) * inv_step)  # exact for uniform axes; the loops fix others
    if k < 0:
        k = 0
    elif k > last:
        k = last
    while k > 0 and x < axis[k]:
        k -= 1
    while k < last and x >= axis[k + 1]:
        k += 1
    return k, (x - axis[k]) / (axis[k + 1] - axis[k])


@njit(**_FLAGS, inline="always")
def _bilinear(beta, gamma, b_axis, g_axis, b_inv, g_inv, values):
    i, t = _cell(beta, b_axis, b_inv)
    j, u = _cell(gamma, g_axis, g_inv)
    w00, w01, w10, w11 = (1.0 - t) * (1.0 - u), (1.0 - t) * u, t * (1.0 - u), t * u
    ax = (w00 * values[i, j, 0] + w01 * values[i, j + 1, 0]
          + w10 * values[i + 1, j, 0] + w11 * values[i + 1, j + 1, 0])
    az = (w00 * values[i, j, 1] + w01 * values[i, j + 1, 1]
          + w10 * values[i + 1, j, 1] + w11 * values[i + 1, j + 1, 1])
    return ax, az


@njit(**_FLAGS, inline="always")
def _patch(a, t, u):
    """sum_pq a[p, q] t^p u^q by Horner's rule; a is (4, 4)."""
    total = 0.0
    for p in range(3, -1, -1):
        row = ((a[p, 3] * u + a[p, 2]) * u + a[p, 1]) * u + a[p, 0]
        total = total * t + row
    return total


@njit(**_FLAGS, inline="always")
def _bicubic(beta, gamma, b_axis, g_axis, b_inv, g_inv, coefficients):
    i, t = _cell(beta, b_axis, b_inv)
    j, u = _cell(gamma, g_axis, g_inv)
    return _patch(coefficients[i, j, 0], t, u), _patch(coefficients[i, j, 1], t, u)


@njit(**_FLAGS, inline="always")
def _linear_at(beta, gamma, b_axis, g_axis, b_inv, g_inv, values):
    beta, gamma, sign = _fold(beta, gamma)
    ax, az = _bilinear(beta, gamma, b_axis, g_axis, b_inv, g_inv, values)
    return sign * ax, az


@njit(**_FLAGS, inline="always")
def _cubic_at(beta, gamma, b_axis, g_axis, b_inv, g_inv, coefficients):
    beta, gamma, sign = _fold(beta, gamma)
    ax, az = _bicubic(beta, gamma, b_axis, g_axis, b_inv, g_inv, coefficients)
    return sign * ax, az


# One loop per method (not a flag): numba types both branches of a flag with the same array.
@njit(**_FLAGS)
def _rfp_linear(beta, gamma, b_axis, g_axis, b_inv, g_inv, values, out):
    """(alpha_x, alpha_z) at angles beta[k], gamma[k] into out[k]."""
    for k in range(beta.shape[0]):
        out[k, 0], out[k, 1] = _linear_at(beta[k], gamma[k], b_axis, g_axis, b_inv, g_inv,
                                          values)


@njit(**_FLAGS)
def _rfp_cubic(beta, gamma, b_axis, g_axis, b_inv, g_inv, coefficients, out):
    """(alpha_x, alpha_z) at angles beta[k], gamma[k] into out[k]."""
    for k in range(beta.shape[0]):
        out[k, 0], out[k, 1] = _cubic_at(beta[k], gamma[k], b_axis, g_axis, b_inv, g_inv,
                                         coefficients)


@njit(**_FLAGS, inline="always")
def _face(nz, n_laws):
    """Which law of a stack of ``n_laws`` an element with normal z-component ``nz`` takes: 0
    for a plate law (one law) or an upper face (``nz >= 0``) of a one-face table, 1 for a lower
    face."""
    return 1 if n_laws > 1 and nz < 0.0 else 0


@njit(**_FLAGS, inline="always")
def _angles_block(buf):
    """Pass 1 over a block (branch-free, SIMD): r_hat into rows OX, OY, beta and gamma over the
    normal's rows NX, NY (each read before it is overwritten), and 1.0 in row VX for an element
    on beta's sign cut (the velocity is not needed after this pass); returns whether any is
    bad."""
    bad = False
    for j in range(buf.shape[1]):
        nx, ny, nz, vx, vy, vz = buf[NX, j], buf[NY, j], buf[NZ, j], buf[VX, j], buf[VY, j], \
            buf[VZ, j]
        bad |= _is_bad(nx, ny, nz, vx, vy, vz)
        rx, ry, cb, sb, cg, sg, _, _ = _element_trig(nx, ny, nz, vx, vy, vz)
        buf[OX, j] = rx
        buf[OY, j] = ry
        # cos >= 0, so the angles lie in [-pi/2, pi/2] (rft.angles).
        buf[NX, j] = _half_atan2(sb, cb)
        buf[NY, j] = _half_atan2(sg, cg)
        buf[VX, j] = 1.0 if _on_beta_cut(nx, ny, rx, ry) else 0.0
    return bad


@njit(**_FLAGS)
def _alpha_linear(normals, velocities, b_axis, g_axis, b_inv, g_inv, values, out):
    """World-frame alpha of every element into ``out``; returns whether any element is bad."""
    buf = np.empty((N_ROWS, BLOCK))
    bad = False
    for start in range(0, normals.shape[0], BLOCK):
        count = min(BLOCK, normals.shape[0] - start)
        _load_block(normals, velocities, start, count, buf)
        bad |= _angles_block(buf)
        for j in range(count):  # pass 2: table gathers
            law = values[_face(buf[NZ, j], values.shape[0])]
            ax, az = _linear_at(buf[NX, j], buf[NY, j], b_axis, g_axis, b_inv, g_inv, law)
            if buf[VX, j] != 0.0:  # on beta's sign cut: the mean of b and -b
                mx, mz = _linear_at(-buf[NX, j], buf[NY, j], b_axis, g_axis, b_inv, g_inv, law)
                ax, az = 0.5 * (ax + mx), 0.5 * (az + mz)
            buf[OX, j] *= -ax  # Li's convention: -alpha_x r_hat + alpha_z z_hat
            buf[OY, j] *= -ax
            buf[OZ, j] = az
        _store_block(buf, out, start, count)
    return bad


@njit(**_FLAGS)
def _alpha_cubic(normals, velocities, b_axis, g_axis, b_inv, g_inv, coefficients, out):
    """World-frame alpha of every element into ``out``; returns whether any element is bad."""
    buf = np.empty((N_ROWS, BLOCK))
    bad = False
    for start in range(0, normals.shape[0], BLOCK):
        count = min(BLOCK, normals.shape[0] - start)
        _load_block(normals, velocities, start, count, buf)
        bad |= _angles_block(buf)
        for j in range(count):
            law = coefficients[_face(buf[NZ, j], coefficients.shape[0])]
            ax, az = _cubic_at(buf[NX, j], buf[NY, j], b_axis, g_axis, b_inv, g_inv, law)
            if buf[VX, j] != 0.0:  # on beta's sign cut: the mean of b and -b
                mx, mz = _cubic_at(-buf[NX, j], buf[NY, j], b_axis, g_axis, b_inv, g_inv, law)
                ax, az = 0.5 * (ax + mx), 0.5 * (az + mz)
            buf[OX, j] *= -ax
            buf[OY, j] *= -ax
            buf[OZ, j] = az
        _store_block(buf, out, start, count)
    return bad


# ------------------------------------------------------------------- 3D tables (psi axis)

@njit(**_FLAGS, inline="always")
def _fold3d(beta, gamma, psi):
    """Any angles into the table's cube (rft.tables.symmetry3d.fold_angles); returns (beta,
    gamma, psi, sign of alpha_x and alpha_y)."""
    sign = 1.0
    if gamma > _HALF_PI or gamma < -_HALF_PI:
        gamma = _wrap(gamma, 2.0 * math.pi)
        if gamma > _HALF_PI:  # the half-turn about z: (-beta, pi - gamma), x and y flip
            beta, gamma, sign = -beta, math.pi - gamma, -1.0
        elif gamma < -_HALF_PI:
            beta, gamma, sign = -beta, -math.pi - gamma, -1.0
    if psi > _HALF_PI or psi < -_HALF_PI:
        psi = _wrap(psi, 2.0 * math.pi)
        if psi > _HALF_PI:  # psi + pi is the plate -beta at psi
            beta, psi = -beta, psi - math.pi
        elif psi < -_HALF_PI:
            beta, psi = -beta, psi + math.pi
    if beta > _HALF_PI or beta < -_HALF_PI:
        beta = _wrap(beta, math.pi)
    return beta, gamma, psi, sign


@njit(**_FLAGS, inline="always")
def _trilinear(beta, gamma, psi, b_axis, g_axis, p_axis, b_inv, g_inv, p_inv, half, values):
    """(alpha_x, alpha_y, alpha_z) at angles in the cube; ``half``: the psi axis starts at 0
    and psi < 0 is its mirror image (alpha_y flips)."""
    flip = 1.0
    if half and psi < 0.0:
        psi, flip = -psi, -1.0
    i, t = _cell(beta, b_axis, b_inv)
    j, u = _cell(gamma, g_axis, g_inv)
    k, w = _cell(psi, p_axis, p_inv)
    out0 = 0.0
    out1 = 0.0
    out2 = 0.0
    for di in range(2):
        wi = t if di else 1.0 - t
        for dj in range(2):
            wij = wi * (u if dj else 1.0 - u)
            for dk in range(2):
                weight = wij * (w if dk else 1.0 - w)
                out0 += weight * values[i + di, j + dj, k + dk, 0]
                out1 += weight * values[i + di, j + dj, k + dk, 1]
                out2 += weight * values[i + di, j + dj, k + dk, 2]
    return out0, flip * out1, out2


@njit(**_FLAGS)
def _rfp_linear3d(beta, gamma, psi, b_axis, g_axis, p_axis, b_inv, g_inv, p_inv, half, values,
                  out):
    """(alpha_x, alpha_y, alpha_z) at angles beta[m], gamma[m], psi[m] into out[m]."""
    for m in range(beta.shape[0]):
        b, g, p, sign = _fold3d(beta[m], gamma[m], psi[m])
        ax, ay, az = _trilinear(b, g, p, b_axis, g_axis, p_axis, b_inv, g_inv, p_inv, half,
                                values)
        out[m, 0] = sign * ax
        out[m, 1] = sign * ay
        out[m, 2] = az


@njit(**_FLAGS, inline="always")
def _angles_block3d(buf):
    """Pass 1 of the 3D lookup: r_hat into rows OX, OY; beta, gamma, psi into rows NX, NY, NZ;
    1.0 in row VX for an element on beta's sign cut. Returns whether any element is bad."""
    bad = False
    for j in range(buf.shape[1]):
        nx, ny, nz, vx, vy, vz = buf[NX, j], buf[NY, j], buf[NZ, j], buf[VX, j], buf[VY, j], \
            buf[VZ, j]
        bad |= _is_bad(nx, ny, nz, vx, vy, vz)
        rx, ry, cb, sb, cg, sg, cp, sp = _element_trig(nx, ny, nz, vx, vy, vz)
        buf[OX, j] = rx
        buf[OY, j] = ry
        buf[NX, j] = _half_atan2(sb, cb)  # every cosine >= 0: angles in [-pi/2, pi/2]
        buf[NY, j] = _half_atan2(sg, cg)
        buf[NZ, j] = _half_atan2(sp, cp)
        buf[VX, j] = 1.0 if _on_beta_cut(nx, ny, rx, ry) else 0.0
    return bad


@njit(**_FLAGS)
def _alpha_linear3d(normals, velocities, b_axis, g_axis, p_axis, b_inv, g_inv, p_inv, half,
                    values, out):
    """World-frame alpha of every element from a 3D table; returns whether any is bad."""
    buf = np.empty((N_ROWS, BLOCK))
    bad = False
    for start in range(0, normals.shape[0], BLOCK):
        count = min(BLOCK, normals.shape[0] - start)
        _load_block(normals, velocities, start, count, buf)
        bad |= _angles_block3d(buf)
        for j in range(count):
            b, g, p = buf[NX, j], buf[NY, j], buf[NZ, j]
            ax, ay, az = _trilinear(b, g, p, b_axis, g_axis, p_axis, b_inv, g_inv, p_inv, half,
                                    values)
            if buf[VX, j] != 0.0:  # on beta's sign cut: the other side is (-beta, -psi)
                mx, my, mz = _trilinear(-b, g, -p, b_axis, g_axis, p_axis, b_inv, g_inv, p_inv,
                                        half, values)
                ax, ay, az = 0.5 * (ax + mx), 0.5 * (ay + my), 0.5 * (az + mz)
            rx, ry = buf[OX, j], buf[OY, j]
            # -alpha_x r_hat - alpha_y theta_hat + alpha_z z_hat, theta_hat = (-ry, rx, 0)
            buf[OX, j] = -ax * rx + ay * ry
            buf[OY, j] = -ax * ry - ay * rx
            buf[OZ, j] = az
        _store_block(buf, out, start, count)
    return bad


# ------------------------------------------------------------------------ set-up (numpy)

def bicubic_coefficients(beta, gamma, values):
    """Bicubic patch coefficients of the not-a-knot tensor-product spline through a grid.

    Parameters
    ----------
    beta : (nb,) float
    gamma : (ng,) float
        Strictly increasing axes, at least 2 points each.
    values : (nb, ng, c) float
        Finite data.

    Returns
    -------
    coefficients : (nb - 1, ng - 1, c, 4, 4) float
        ``a`` with ``f(t, u) = sum_pq a[p, q] t^p u^q`` on cell (i, j), ``t = (b - b_i) / h_i``
        and ``u = (g - g_j) / k_j`` in [0, 1].
    """
    from scipy.interpolate import CubicSpline

    def derivative(data, x, axis):
        # Two points: the spline is the straight line; CubicSpline needs 'natural' there.
        bc = "not-a-knot" if x.size > 2 else "natural"
        return CubicSpline(x, data, axis=axis, bc_type=bc)(x, 1)

    f = np.asarray(values, dtype=float)
    fb = derivative(f, beta, 0)
    fg = derivative(f, gamma, 1)
    fbg = derivative(fb, gamma, 1)
    hb, hg = np.diff(beta)[:, None, None], np.diff(gamma)[None, :, None]
    c = f.shape[2]
    g = np.empty((beta.size - 1, gamma.size - 1, c, 4, 4))
    for p, (ib, db) in enumerate(((0, 0), (1, 0), (0, 1), (1, 1))):
        for q, (ig, dg) in enumerate(((0, 0), (1, 0), (0, 1), (1, 1))):
            source = (f, fg, fb, fbg)[2 * db + dg]
            block = source[ib:beta.size - 1 + ib, ig:gamma.size - 1 + ig]
            g[..., p, q] = block * hb ** db * hg ** dg  # derivatives in cell coordinates
    return np.einsum("pr,...rs,qs->...pq", _HERMITE, g, _HERMITE)


FACES = ("upper", "lower")


def _is_one_face(table) -> bool:
    """Whether ``table`` is a one-face table, checked: its lower law must match ``alpha``."""
    from rft.tables.schema import DONE, TableError

    if table.attrs.get(FACE_LAW) != ONE_FACE:
        return False
    lower = table.extra.get(LOWER_ALPHA)
    if lower is None or np.shape(lower) != table.alpha.shape:
        raise TableError(f"{table.path}: a one-face table needs a {LOWER_ALPHA!r} dataset of "
                         f"shape {table.alpha.shape}, got "
                         f"{'none' if lower is None else np.shape(lower)}")
    if not np.isfinite(np.asarray(lower)[table.status == DONE]).all():
        raise TableError(f"{table.path}: {LOWER_ALPHA!r} has NaN or inf at done cases")
    return True


def _inverse_step(axis):
    return (axis.size - 1) / (axis[-1] - axis[0])


class TableBackend(Backend):
    """RFP interpolated in an HDF5 table computed by the plasticity solver.

    Give exactly one of ``path`` and ``name``.

    Parameters
    ----------
    path : str or path-like, optional
        Table file (:mod:`rft.tables.schema`).
    name : str, optional
        A shipped table, e.g. ``"glass_beads_lp"``: the file ``NAME.h5`` in the folders of
        ``RFT_TABLES_PATH`` or the repository's top-level ``tables/`` folder
        (:mod:`rft.tables.shipped`). An unknown name lists the shipped tables.
    method : {"linear", "cubic"}
        Interpolation between grid points; both reproduce the stored values at them.
    allow_incomplete : bool
        Accept a table with pending or failed cases. Lookups whose grid cell touches such a
        case raise ValueError naming the angles (linear only: a cubic spline would spread missing
        cases over whole rows).

    Raises
    ------
    FileNotFoundError
        Missing file or unknown name.
    rft.tables.TableError
        Not a valid table: corrupt or truncated file, wrong schema, NaN in done cases, or
        pending/failed cases without ``allow_incomplete``.

    Notes
    -----
    Leading elements map into the table's square by the symmetries of the module docstring.
    Quasi-static and depth-proportional, like the solver runs that filled the table. With a 2D
    table, 3D elements are treated as in ``li2013`` (beta from the full normal, traction in the
    r-z plane); a 3D table (psi axis) gives the traction of its (beta, gamma, psi), alpha_theta
    included, and takes ``method="linear"`` only (trilinear).
    """

    name = "table"
    guidance = (
        "What: alpha(beta, gamma) computed by this project's plane-strain plasticity solver "
        "(solvers.plasticity, the seed paper's constant-friction model; rft tables generate) "
        "for a plate in a medium given by mu_c and rho_c, interpolated in an HDF5 table; "
        "shipped: glass_beads_lp (mu_c 0.38, rho_c 1638 kg/m^3, 16 cells per plate length, 15 deg "
        "steps) and glass_beads_lp_grid_limit "
        "(the same law extrapolated to zero grid spacing; it predicts the "
        "solver's own bodies better) and glass_beads_lp_grid_limit_faces (its one-face law: "
        "each face of a body gets the law of one face of the plate; best on the solver's "
        "bodies). When: plane problems, media "
        "without measured RFPs, and results consistent with the project's own solver and "
        "checker. It is not rft3d: for the same glass beads, on a thin 5 cm square plate 5 cm "
        "deep, it gives 0.49 of rft3d's force pushed down flat (alpha_z(0, 90) 0.19 against "
        "0.38 N/cm^3), 0.68 pushed sideways standing and 1.2 times dragged flat (the grid "
        "limit, plate or one-face law: 0.45, 0.63 and 0.98); the cause is "
        "not settled (plane strain against 3D, the table's grid and time-step errors, rft3d's "
        "unchecked coefficients). 3D elements as in li2013. A 3D table (psi axis, made by "
        "rft tables generate --psi-step with the 3D solver) gives the full 3D traction "
        "alpha(beta, gamma, psi), like rft3d; shipped: glass_beads_lp_3d_6cells (the 3D "
        "solver's square plate, 45 deg steps, 6 cells per side, values likely 20-30 % high; "
        "the square plate pushed down gets 1.49 times the plane-strain alpha at that "
        "resolution): on the same 5 cm plate 0.85, 1.36 and 2.7 times rft3d's force; and "
        "glass_beads_lp_3d_4cells (4 cells, the old FLIP fraction, likely 30-45 % high): "
        "1.05, 1.60 and 4.4 times.")
    description = "alpha interpolated in an HDF5 RFP table from the plasticity solver"

    def __init__(self, path=None, *, name=None, method="linear", allow_incomplete=False):
        from rft.tables.schema import TableError, read_table
        from rft.tables.shipped import find_table

        if (path is None) == (name is None):
            raise ValueError("table: give exactly one of 'path' (a table file) and 'name' "
                             "(a shipped table)")
        if method not in METHODS:
            raise ValueError(f"table: method must be one of {', '.join(METHODS)}, "
                             f"got {method!r}")
        self._path = find_table(name) if name is not None else path
        self._table_name, self._method = name, method
        self._allow_incomplete = bool(allow_incomplete)
        table = read_table(self._path, require_complete=not allow_incomplete)
        if method == "cubic" and not table.complete:
            raise ValueError(f"table: cubic interpolation needs a complete table and "
                             f"{self._path} has {table.counts['pending']} pending and "
                             f"{table.counts['failed']} failed cases; use method='linear'")
        if table.is3d and method != "linear":
            raise ValueError(f"table: {self._path} is a 3D table (psi axis); its interpolation "
                             f"is trilinear: use method='linear'")
        self.table = table
        self.one_face = _is_one_face(table)
        self._complete = table.complete  # checked once: alpha() is a hot path
        self.medium = (f"mu_c = {table.medium['mu_c']:g}, rho_c = {table.medium['rho_c']:g} "
                       f"kg/m^3 (table {table.path})")
        self._beta = np.ascontiguousarray(table.beta)
        self._gamma = np.ascontiguousarray(table.gamma)
        self._inv = (_inverse_step(self._beta), _inverse_step(self._gamma))
        if table.is3d:
            if self.one_face:
                raise TableError(f"{self._path}: a one-face 3D table is not supported (a 3D "
                                 f"table holds the plate's law)")
            self._data = np.ascontiguousarray(table.alpha)  # (nb, ng, np, 3)
            self._psi = np.ascontiguousarray(table.psi)
            self._half = bool(abs(self._psi[0]) < 1e-9)  # psi from 0: the mirror gives psi < 0
        else:
            laws = [table.alpha] + ([table.extra[LOWER_ALPHA]] if self.one_face else [])
            self._data = np.ascontiguousarray(np.stack(
                [bicubic_coefficients(self._beta, self._gamma, np.ascontiguousarray(law))
                 if method == "cubic" else law for law in laws]))

    @property
    def is3d(self) -> bool:
        """Whether the table has a psi axis (alpha_x, alpha_y, alpha_z)."""
        return self.table.is3d

    def _args(self):
        if self.table.is3d:
            return (self._beta, self._gamma, self._psi, self._inv[0], self._inv[1],
                    _inverse_step(self._psi), self._half, self._data)
        return self._beta, self._gamma, self._inv[0], self._inv[1], self._data

    def alpha(self, normals, velocities):
        """Depth-proportional traction of leading elements (N/m^3).

        Parameters
        ----------
        normals : (m, 3) float
            Outward unit normals, world frame (z up).
        velocities : (m, 3) float
            Element velocities, non-zero; only the direction is used.

        Returns
        -------
        alpha : (m, 3) float
            ``-alpha_x r_hat + alpha_z z_hat`` in N/m^3; from a 3D table
            ``-alpha_x r_hat - alpha_y theta_hat + alpha_z z_hat``.

        Raises
        ------
        ValueError
            On wrong shapes, non-finite entries, zero velocities or non-unit normals.
        """
        if self.table.is3d:
            kernel = _alpha_linear3d
        else:
            kernel = _alpha_cubic if self._method == "cubic" else _alpha_linear
        alpha = evaluate(kernel, normals, velocities, *self._args())
        if not self._complete:  # (3,) single elements too
            self._refuse_missing(np.isnan(alpha).reshape(-1, 3).any(axis=1),
                                 np.reshape(normals, (-1, 3)), np.reshape(velocities, (-1, 3)))
        return alpha

    def _refuse_missing(self, missing, normals, velocities):
        """An incomplete table may be loaded, but a lookup that needs a missing case is an error,
        never a silent NaN force."""
        if missing.any():
            from rft.angles import element_angles

            first = int(np.flatnonzero(missing)[0])
            beta, gamma, psi = element_angles(normals[first:first + 1],
                                              velocities[first:first + 1])
            at_psi = f", psi = {np.degrees(psi[0]):.1f} deg" if self.table.is3d else ""
            raise ValueError(
                f"table: {int(missing.sum())} element(s) need cases that are missing from "
                f"{self._path} (first: beta = {np.degrees(beta[0]):.1f} deg, gamma = "
                f"{np.degrees(gamma[0]):.1f} deg{at_psi}); complete the table (rft tables "
                f"generate ... --retry-failed) or keep those elements out of its pending cells")

    def rfp(self, beta, gamma, face=None, *, psi=None):
        """The resistive force plot (alpha_x, alpha_z) at angles beta, gamma (radians).

        Parameters
        ----------
        beta, gamma : array_like float
            Angles, broadcast together; any finite values (folded into the square by the
            symmetries of the module docstring).
        face : {None, "upper", "lower"}
            None: the plate's law (for a one-face table, the sum of its two faces). A face of a
            one-face table: that face's law (beta then within [-pi/2, pi/2], where the faces
            are named).
        psi : array_like float, optional
            Out-of-plane angle (keyword), for a 3D table only (default 0: the normal in the plane of
            the motion).

        Returns
        -------
        alpha_x, alpha_z : ndarray float
            In N/m^3, shape of the broadcast inputs. A 3D table returns
            ``alpha_x, alpha_y, alpha_z``.
        """
        if self.table.is3d:
            if face is not None:
                raise ValueError(f"table: {self._path} is a 3D table of the plate's law; face "
                                 f"is for one-face 2D tables")
            return self._rfp3d(beta, gamma, 0.0 if psi is None else psi)
        if psi is not None:
            raise ValueError(f"table: {self._path} is a 2D table (no psi axis); psi is for 3D "
                             f"tables")
        b, g = np.broadcast_arrays(np.asarray(beta, dtype=float), np.asarray(gamma, dtype=float))
        if not (np.all(np.isfinite(b)) and np.all(np.isfinite(g))):
            raise ValueError("table: beta and gamma must be finite")
        if face is None:
            laws = range(self._data.shape[0])
        elif face in FACES and self.one_face:
            if np.abs(b).max(initial=0.0) > _HALF_PI + 1e-12:
                raise ValueError("table: a face's law needs beta in [-pi/2, pi/2] (beta + pi "
                                 "swaps the faces)")
            laws = [FACES.index(face)]
        else:
            raise ValueError(f"table: face must be None or, for a one-face table, one of "
                             f"{FACES}; got {face!r} ({'one-face' if self.one_face else 'plate'}"
                             f" table {self._path})")
        out = np.zeros((b.size, 2))
        part = np.empty((b.size, 2))
        kernel = _rfp_cubic if self._method == "cubic" else _rfp_linear
        for law in laws:
            kernel(np.ascontiguousarray(b).ravel(), np.ascontiguousarray(g).ravel(),
                   *self._args()[:4], self._data[law], part)
            out += part
        # [()] turns 0-d results into scalars, like numpy ufuncs do
        return out[:, 0].reshape(b.shape)[()], out[:, 1].reshape(b.shape)[()]

    def _rfp3d(self, beta, gamma, psi):
        b, g, p = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (beta, gamma, psi)))
        if not all(np.all(np.isfinite(x)) for x in (b, g, p)):
            raise ValueError("table: beta, gamma and psi must be finite")
        out = np.empty((b.size, 3))
        _rfp_linear3d(*(np.ascontiguousarray(x).ravel() for x in (b, g, p)), *self._args(), out)
        return tuple(out[:, c].reshape(b.shape)[()] for c in range(3))

    def params(self):
        where = {"name": self._table_name} if self._table_name else {"path": str(self._path)}
        return {**where, "method": self._method, "allow_incomplete": self._allow_incomplete}

    @property
    def metadata(self):
        meta = super().metadata
        t = self.table
        meta.update(path=str(t.path), table_medium=dict(t.medium), settings=dict(t.settings),
                    counts=t.counts, dimensions="3D (beta, gamma, psi)" if t.is3d else
                    "2D (beta, gamma): plane strain",
                    provenance={k: t.attrs.get(k) for k in
                                ("case_function", "rft_version", "git_commit", "created")},
                    validity="quasi-static, depth-proportional; the solver settings of the "
                             "table (see 'settings')")
        return meta
