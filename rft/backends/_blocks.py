"""Blocked structure-of-arrays evaluation for the element kernels.

Inputs arrive as (m, 3) rows (x, y, z of one element together). A loop over such rows does not
vectorize (stride-3 loads), so the kernels copy a block of ``BLOCK`` elements into a
(9, BLOCK) scratch array with one row per component (rows 0-2 normal, 3-5 velocity, 6-8 the
result), run a branch-free loop over the block that LLVM turns into SIMD code, and copy the
result back. This is about 2.5x faster than the row-wise loop for 3D-RFT.

The block loops only flag that some element is invalid (a vectorizable OR); the driver then
finds the first bad element with :func:`_first_bad_element`, a scalar pass that runs only on
the error path.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from rft.angles import KERNEL_FLAGS
from rft.backends._validate import (
    OK, UNIT_NORMAL_TOL, _element_error, as_elements, raise_element_error)

BLOCK = 256
N_ROWS = 9
NX, NY, NZ, VX, VY, VZ, OX, OY, OZ = range(N_ROWS)


@njit(**KERNEL_FLAGS)
def _load_block(normals, velocities, start, count, buf):
    """Copy elements ``start:start+count`` into ``buf``; pad the rest with a valid element."""
    for j in range(count):
        for k in range(3):
            buf[NX + k, j] = normals[start + j, k]
            buf[VX + k, j] = velocities[start + j, k]
    for j in range(count, buf.shape[1]):
        # A plate pushed up: valid (so it raises no error flag), result discarded.
        buf[NX, j] = 0.0
        buf[NY, j] = 0.0
        buf[NZ, j] = 1.0
        buf[VX, j] = 0.0
        buf[VY, j] = 0.0
        buf[VZ, j] = 1.0


@njit(**KERNEL_FLAGS)
def _store_block(buf, out, start, count):
    """Copy the result rows of ``buf`` into ``out[start:start+count]``."""
    for j in range(count):
        for k in range(3):
            out[start + j, k] = buf[OX + k, j]


@njit(**KERNEL_FLAGS)
def _is_bad(nx, ny, nz, vx, vy, vz):
    """Branch-free form of ``_element_error(...) != OK`` for the vectorized loops."""
    total = abs(nx) + abs(ny) + abs(nz) + abs(vx) + abs(vy) + abs(vz)
    not_finite = not total < math.inf
    zero_velocity = (vx == 0.0) & (vy == 0.0) & (vz == 0.0)
    not_unit = abs(nx * nx + ny * ny + nz * nz - 1.0) > UNIT_NORMAL_TOL
    return not_finite | zero_velocity | not_unit


@njit(**KERNEL_FLAGS)
def _first_bad_element(normals, velocities):
    """(error code, index) of the first invalid element, or (OK, -1)."""
    for i in range(normals.shape[0]):
        code = _element_error(normals[i, 0], normals[i, 1], normals[i, 2],
                              velocities[i, 0], velocities[i, 1], velocities[i, 2])
        if code != OK:
            return code, i
    return OK, -1


def new_block():
    """A scratch block for the kernels (allocated by the caller so it can be reused)."""
    return np.empty((N_ROWS, BLOCK))


def evaluate(kernel, normals, velocities, *args):
    """Validate inputs, run a blocked ``kernel(normals, velocities, *args, out) -> bad``.

    Parameters
    ----------
    kernel : numba dispatcher
        Fills ``out`` (m, 3) and returns whether any element was invalid.
    normals, velocities : (m, 3) or (3,) float
        Elements (see :func:`rft.backends._validate.as_elements`).
    *args
        Kernel parameters (coefficients, scales).

    Returns
    -------
    out : (m, 3) float, or (3,) for single vectors

    Raises
    ------
    ValueError
        Naming the first invalid element.
    """
    n, v, single = as_elements(normals, velocities)
    out = np.empty_like(n)
    if kernel(n, v, *args, out):
        code, index = _first_bad_element(n, v)
        raise_element_error(code, index, n, v)
    return out[0] if single else out
