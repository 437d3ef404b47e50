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
* mirror symmetry x -> -x (shared/reference/rft_laws.md section 2):
  ``alpha_z(b, pi - g) = alpha_z(-b, g)``, ``alpha_x(b, pi - g) = -alpha_x(-b, g)``, which
  maps gamma in (pi/2, pi] (motion towards -r_hat) back, and likewise gamma in [-pi, -pi/2).

Interpolation (``method``): ``"linear"`` is bilinear in each grid cell; ``"cubic"`` is the
tensor-product cubic spline (not-a-knot ends, scipy's default) evaluated as bicubic patches
(de Boor's construction: node derivatives from 1-d splines), so it is C2 and exact at the grid
points. Both return the stored values at the grid points.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from rft.angles import _element_trig
from rft.backends._validate import OK, _element_error, as_elements, raise_element_error
from rft.backends.base import Backend

__all__ = ["TableBackend", "METHODS"]

METHODS = ("linear", "cubic")
_HALF_PI = 0.5 * math.pi

# Hermite basis: p(t) = [1 t t^2 t^3] M [f(0) f(1) f'(0) f'(1)]^T on a unit interval.
_HERMITE = np.array([[1.0, 0.0, 0.0, 0.0],
                     [0.0, 0.0, 1.0, 0.0],
                     [-3.0, 3.0, -2.0, -1.0],
                     [2.0, -2.0, 1.0, 1.0]])


# ----------------------------------------------------------------------------- kernels

@njit(cache=True, inline="always")
def _wrap(x, period):
    """x shifted by a multiple of period into [-period/2, period/2]."""
    return x - period * math.floor(x / period + 0.5)


@njit(cache=True, inline="always")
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


@njit(cache=True, inline="always")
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


@njit(cache=True, inline="always")
def _bilinear(beta, gamma, b_axis, g_axis, b_inv, g_inv, values):
    i, t = _cell(beta, b_axis, b_inv)
    j, u = _cell(gamma, g_axis, g_inv)
    w00, w01, w10, w11 = (1.0 - t) * (1.0 - u), (1.0 - t) * u, t * (1.0 - u), t * u
    ax = (w00 * values[i, j, 0] + w01 * values[i, j + 1, 0]
          + w10 * values[i + 1, j, 0] + w11 * values[i + 1, j + 1, 0])
    az = (w00 * values[i, j, 1] + w01 * values[i, j + 1, 1]
          + w10 * values[i + 1, j, 1] + w11 * values[i + 1, j + 1, 1])
    return ax, az


@njit(cache=True, inline="always")
def _patch(a, t, u):
    """sum_pq a[p, q] t^p u^q by Horner's rule; a is (4, 4)."""
    total = 0.0
    for p in range(3, -1, -1):
        row = ((a[p, 3] * u + a[p, 2]) * u + a[p, 1]) * u + a[p, 0]
        total = total * t + row
    return total


@njit(cache=True, inline="always")
def _bicubic(beta, gamma, b_axis, g_axis, b_inv, g_inv, coefficients):
    i, t = _cell(beta, b_axis, b_inv)
    j, u = _cell(gamma, g_axis, g_inv)
    return _patch(coefficients[i, j, 0], t, u), _patch(coefficients[i, j, 1], t, u)


@njit(cache=True, inline="always")
def _linear_at(beta, gamma, b_axis, g_axis, b_inv, g_inv, values):
    beta, gamma, sign = _fold(beta, gamma)
    ax, az = _bilinear(beta, gamma, b_axis, g_axis, b_inv, g_inv, values)
    return sign * ax, az


@njit(cache=True, inline="always")
def _cubic_at(beta, gamma, b_axis, g_axis, b_inv, g_inv, coefficients):
    beta, gamma, sign = _fold(beta, gamma)
    ax, az = _bicubic(beta, gamma, b_axis, g_axis, b_inv, g_inv, coefficients)
    return sign * ax, az


# One loop per method (not a flag): numba types both branches of a flag with the same array.
@njit(cache=True)
def _rfp_linear(beta, gamma, b_axis, g_axis, b_inv, g_inv, values, out):
    """(alpha_x, alpha_z) at angles beta[k], gamma[k] into out[k]."""
    for k in range(beta.shape[0]):
        out[k, 0], out[k, 1] = _linear_at(beta[k], gamma[k], b_axis, g_axis, b_inv, g_inv,
                                          values)


@njit(cache=True)
def _rfp_cubic(beta, gamma, b_axis, g_axis, b_inv, g_inv, coefficients, out):
    """(alpha_x, alpha_z) at angles beta[k], gamma[k] into out[k]."""
    for k in range(beta.shape[0]):
        out[k, 0], out[k, 1] = _cubic_at(beta[k], gamma[k], b_axis, g_axis, b_inv, g_inv,
                                         coefficients)


@njit(cache=True, inline="always")
def _element(normals, velocities, k):
    """Error code, r_hat components and the angles of element k."""
    nx, ny, nz = normals[k, 0], normals[k, 1], normals[k, 2]
    vx, vy, vz = velocities[k, 0], velocities[k, 1], velocities[k, 2]
    code = _element_error(nx, ny, nz, vx, vy, vz)
    if code != OK:
        return code, 0.0, 0.0, 0.0, 0.0
    rx, ry, cb, sb, cg, sg, _, _ = _element_trig(nx, ny, nz, vx, vy, vz)
    # cos >= 0, so atan2 gives the angles in [-pi/2, pi/2] (rft.angles).
    return OK, rx, ry, math.atan2(sb, cb), math.atan2(sg, cg)


@njit(cache=True)
def _alpha_linear(normals, velocities, b_axis, g_axis, b_inv, g_inv, values, out):
    """World-frame alpha of every element into ``out``; returns (error code, first bad index)."""
    for k in range(normals.shape[0]):
        code, rx, ry, beta, gamma = _element(normals, velocities, k)
        if code != OK:
            return code, k
        ax, az = _linear_at(beta, gamma, b_axis, g_axis, b_inv, g_inv, values)
        out[k, 0] = -ax * rx  # Li's convention: -alpha_x r_hat + alpha_z z_hat
        out[k, 1] = -ax * ry
        out[k, 2] = az
    return OK, -1


@njit(cache=True)
def _alpha_cubic(normals, velocities, b_axis, g_axis, b_inv, g_inv, coefficients, out):
    """World-frame alpha of every element into ``out``; returns (error code, first bad index)."""
    for k in range(normals.shape[0]):
        code, rx, ry, beta, gamma = _element(normals, velocities, k)
        if code != OK:
            return code, k
        ax, az = _cubic_at(beta, gamma, b_axis, g_axis, b_inv, g_inv, coefficients)
        out[k, 0] = -ax * rx
        out[k, 1] = -ax * ry
        out[k, 2] = az
    return OK, -1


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
        case return NaN (linear only: a cubic spline would spread them over whole rows).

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
    Quasi-static and depth-proportional, like the solver runs that filled the table; 3D elements
    are treated as in ``li2013`` (beta from the full normal, traction in the r-z plane).
    """

    name = "table"
    description = "alpha interpolated in an HDF5 RFP table from the plasticity solver"

    def __init__(self, path=None, *, name=None, method="linear", allow_incomplete=False):
        from rft.tables.schema import read_table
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
        self.table = table
        self.medium = (f"mu_c = {table.medium['mu_c']:g}, rho_c = {table.medium['rho_c']:g} "
                       f"kg/m^3 (table {table.path})")
        self._beta = np.ascontiguousarray(table.beta)
        self._gamma = np.ascontiguousarray(table.gamma)
        self._inv = (_inverse_step(self._beta), _inverse_step(self._gamma))
        values = np.ascontiguousarray(table.alpha)
        self._data = (bicubic_coefficients(self._beta, self._gamma, values)
                      if method == "cubic" else values)

    def _args(self):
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
            ``-alpha_x r_hat + alpha_z z_hat`` in N/m^3.

        Raises
        ------
        ValueError
            On wrong shapes, non-finite entries, zero velocities or non-unit normals.
        """
        n, v, single = as_elements(normals, velocities)
        out = np.empty_like(n)
        kernel = _alpha_cubic if self._method == "cubic" else _alpha_linear
        code, index = kernel(n, v, *self._args(), out)
        raise_element_error(code, index, n, v)
        return out[0] if single else out

    def rfp(self, beta, gamma):
        """The resistive force plot (alpha_x, alpha_z) at angles beta, gamma (radians).

        Parameters
        ----------
        beta, gamma : array_like float
            Angles, broadcast together; any finite values (folded into the square by the
            symmetries of the module docstring).

        Returns
        -------
        alpha_x, alpha_z : ndarray float
            In N/m^3, shape of the broadcast inputs.
        """
        b, g = np.broadcast_arrays(np.asarray(beta, dtype=float), np.asarray(gamma, dtype=float))
        if not (np.all(np.isfinite(b)) and np.all(np.isfinite(g))):
            raise ValueError("table: beta and gamma must be finite")
        out = np.empty((b.size, 2))
        kernel = _rfp_cubic if self._method == "cubic" else _rfp_linear
        kernel(np.ascontiguousarray(b).ravel(), np.ascontiguousarray(g).ravel(),
                    *self._args(), out)
        return out[:, 0].reshape(b.shape), out[:, 1].reshape(b.shape)

    def params(self):
        where = {"name": self._table_name} if self._table_name else {"path": str(self._path)}
        return {**where, "method": self._method, "allow_incomplete": self._allow_incomplete}

    @property
    def metadata(self):
        meta = super().metadata
        t = self.table
        meta.update(path=str(t.path), table_medium=dict(t.medium), settings=dict(t.settings),
                    counts=t.counts,
                    provenance={k: t.attrs.get(k) for k in
                                ("case_function", "rft_version", "git_commit", "created")},
                    validity="quasi-static, depth-proportional; the solver settings of the "
                             "table (see 'settings')")
        return meta
