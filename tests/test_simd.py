"""The four-lane vector intrinsics of the 3D kernels against numpy, and their guards."""

import numpy as np
import pytest
from numba import njit

from solvers.plasticity import kernels3d as K3
from solvers.plasticity.simd import vec4, vec4_add_to, vec4_fma, vec4_get, vec4_load, vec4_scale


@njit
def _ops(flat, out, s):
    a = vec4_load(flat, 2)              # flat[2:6]
    b = vec4(1.0, -2.0, 3.0, -4.0)
    c = vec4_fma(a, s, b)               # a s + b
    vec4_add_to(out, 1, vec4_scale(c, 0.5))
    return vec4_get(c, 0), vec4_get(c, 3)


def test_vector_operations_match_numpy_lane_by_lane():
    rng = np.random.default_rng(3)
    flat, out = rng.normal(size=9), rng.normal(size=7)
    before = out.copy()
    s = 1.7
    first, last = _ops(flat, out, s)
    c = flat[2:6] * s + np.array([1.0, -2.0, 3.0, -4.0])
    assert first == pytest.approx(c[0], rel=1e-15) and last == pytest.approx(c[3], rel=1e-15)
    np.testing.assert_allclose(out[1:5], before[1:5] + 0.5 * c, rtol=1e-15)
    np.testing.assert_array_equal(out[[0, 5, 6]], before[[0, 5, 6]])  # nothing else touched


def test_loads_refuse_arrays_that_are_not_flat_float64():
    @njit
    def load2d(a):
        return vec4_get(vec4_load(a, 0), 0)

    with pytest.raises(Exception, match="C-contiguous 1D float64"):
        load2d(np.zeros((2, 4)))


def test_p2g_refuses_a_buffer_of_the_wrong_width():
    """The vector stores are not bounds-checked, so the kernel checks its buffer's width."""
    shape, n = (6, 6, 6), 4
    x = np.full((n, 3), 0.025)
    with pytest.raises(ValueError, match="BUF_CHANNELS"):
        K3._p2g(x, np.zeros((n, 3)), np.zeros((n, 3, 3)), np.ones(n), np.ones(n), np.ones(n),
                np.zeros((n, 6)), np.zeros(3), 0.01, 1e-4, 1, np.zeros(shape + (4,)),
                np.zeros(shape + (4,)), np.zeros((1,) + shape + (7,)), np.zeros((1, 2), np.int64),
                _no_bodies(), np.zeros(0), (0,) * 6, np.zeros(n, np.int64),
                np.zeros(shape + (K3.F1_SIZE,)), np.zeros((1,) + shape + (K3.F1_SIZE,)))



def test_g2p_refuses_a_velocity_grid_of_the_old_width():
    """G2P reads v* four lanes a node; the old three-channel array is refused, not misread."""
    shape, n = (6, 6, 6), 4
    x = np.full((n, 3), 0.025)
    with pytest.raises(ValueError, match="4 channels"):
        K3._g2p(x, np.zeros((n, 3)), np.zeros((n, 3, 3)), np.zeros(n), np.zeros(shape + (4,)),
                np.zeros(shape + (3,)), 0.99, np.zeros(3), 0.01, 1e-4, 1, np.full(3, 0.01),
                np.full(3, 0.04), np.zeros((1, 4)), np.zeros(n, np.int64),
                np.zeros(shape + (K3.F1_SIZE,)), _no_bodies(), np.zeros((0, 3)),
                np.zeros((0, 3)), np.zeros(0))

def _no_bodies():
    """The bodies tuple of no intruder (the layout in ``kernels3d``'s docstring)."""
    return (np.zeros((0, 3)), np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros((0, 3)),
            np.zeros((0, 3, 3)), np.zeros((0, 3)), np.zeros(0, np.int64), np.zeros(0, np.int64),
            np.zeros((0, 8)), np.zeros(0))
