"""Input and parameter checks shared by the built-in backends.

The hot kernels check their own elements in the same pass that computes alpha (one compare per
element, no extra sweep over memory) and report the first bad element by an error code; the
functions here turn those codes into messages and check the cheap things (shapes, dtypes,
parameters) in numpy.
"""

from __future__ import annotations

import math
import numbers

import numpy as np
from numba import njit

# Error codes returned by the element kernels (index of the first bad element alongside).
OK = 0
NOT_FINITE = 1
ZERO_VELOCITY = 2
NOT_UNIT_NORMAL = 3

# |n|^2 may differ from 1 by this much: normals from trimesh are unit to ~1e-15, and a looser
# bound still catches a caller who passes area-weighted or unnormalised normals.
UNIT_NORMAL_TOL = 1e-6


@njit(cache=True)
def _element_error(nx, ny, nz, vx, vy, vz):
    """Error code of one element (``OK`` when it is valid)."""
    # The sum is inf or NaN exactly when one of its terms is: one compare instead of six.
    total = abs(nx) + abs(ny) + abs(nz) + abs(vx) + abs(vy) + abs(vz)
    if not total < math.inf:
        return NOT_FINITE
    if vx == 0.0 and vy == 0.0 and vz == 0.0:
        return ZERO_VELOCITY
    if abs(nx * nx + ny * ny + nz * nz - 1.0) > UNIT_NORMAL_TOL:
        return NOT_UNIT_NORMAL
    return OK


def as_elements(normals, velocities):
    """Float64, C-contiguous (m, 3) copies-if-needed of ``normals`` and ``velocities``.

    Parameters
    ----------
    normals : (m, 3) or (3,) float
        Outward unit normals.
    velocities : (m, 3) or (3,) float
        Element velocities.

    Returns
    -------
    normals, velocities : (m, 3) float
        Arrays the kernels can read.
    single : bool
        Whether the inputs were single vectors of shape (3,); drivers then return shape (3,).

    Raises
    ------
    ValueError
        If the shapes are not (m, 3) (or (3,)) or differ.
    """
    n = np.ascontiguousarray(normals, dtype=np.float64)
    v = np.ascontiguousarray(velocities, dtype=np.float64)
    single = n.ndim == 1 and v.ndim == 1
    if single:
        n, v = n.reshape(1, -1), v.reshape(1, -1)
    if n.ndim != 2 or n.shape[1] != 3:
        raise ValueError(f"normals must have shape (m, 3), got {np.shape(normals)}")
    if v.ndim != 2 or v.shape[1] != 3:
        raise ValueError(f"velocities must have shape (m, 3), got {np.shape(velocities)}")
    if n.shape[0] != v.shape[0]:
        raise ValueError(f"normals and velocities must have the same number of rows, "
                         f"got {n.shape[0]} and {v.shape[0]}")
    return n, v, single


def raise_element_error(code, index, normals, velocities):
    """Raise the ValueError that kernel error ``code`` for element ``index`` stands for."""
    if code == OK:
        return
    n, v = normals[index], velocities[index]
    if code == NOT_FINITE:
        raise ValueError(f"element {index} is not finite: normal {n}, velocity {v}")
    if code == ZERO_VELOCITY:
        raise ValueError(f"element {index} has zero velocity; backends need a direction "
                         f"of motion (the engine passes leading elements only)")
    if code == NOT_UNIT_NORMAL:
        raise ValueError(f"normal of element {index} is not a unit vector: {n} "
                         f"(|n| = {np.linalg.norm(n):.6g})")
    raise ValueError(f"element {index}: unknown error code {code}")


def check_elements_numpy(normals, velocities):
    """Validate elements with numpy (for code without a kernel of its own).

    Same checks as the kernels: finite, non-zero velocity, unit normal. Returns the arrays of
    :func:`as_elements`.
    """
    n, v, single = as_elements(normals, velocities)
    bad = ~(np.isfinite(n).all(axis=1) & np.isfinite(v).all(axis=1))
    codes = np.where(bad, NOT_FINITE, OK)
    codes = np.where((codes == OK) & ~v.any(axis=1), ZERO_VELOCITY, codes)
    not_unit = np.abs(np.einsum("ij,ij->i", n, n) - 1.0) > UNIT_NORMAL_TOL
    codes = np.where((codes == OK) & not_unit, NOT_UNIT_NORMAL, codes)
    first = np.flatnonzero(codes)
    if first.size:
        raise_element_error(int(codes[first[0]]), int(first[0]), n, v)
    return n, v, single


# ---------------------------------------------------------------- parameters

def check_real(name, value, *, minimum=None, strict=False, backend=""):
    """``value`` as a float, checked finite and (optionally) ``>= minimum`` / ``> minimum``.

    Raises ValueError naming the backend and the parameter.
    """
    where = f"{backend}: " if backend else ""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{where}parameter {name!r} must be a real number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{where}parameter {name!r} must be finite, got {value!r}")
    if minimum is not None:
        if strict and not value > minimum:
            raise ValueError(f"{where}parameter {name!r} must be > {minimum}, got {value!r}")
        if not strict and not value >= minimum:
            raise ValueError(f"{where}parameter {name!r} must be >= {minimum}, got {value!r}")
    return value
