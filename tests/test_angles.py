"""Local frame and angles (rft.angles) against the reference rules and a naive oracle."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import naive_backends as naive
from rft.angles import element_angles, local_frame

PI = math.pi

unit_component = st.floats(-1, 1, allow_nan=False)
vector = st.tuples(unit_component, unit_component, unit_component).filter(
    lambda x: np.linalg.norm(x) > 0.1)


def unit(x):
    x = np.asarray(x, float)
    return x / np.linalg.norm(x)


@pytest.mark.parametrize("n, v, expected", [
    # horizontal plate pushed down (bottom face) / pulled up (top face): beta = 0
    ((0, 0, -1), (0, 0, -1), (0.0, PI / 2, 0.0)),
    ((0, 0, 1), (0, 0, 1), (0.0, -PI / 2, 0.0)),
    # vertical plate moving along its normal: n_r >= 0, n_z >= 0 -> beta = -acos(0)
    ((1, 0, 0), (1, 0, 0), (-PI / 2, 0.0, 0.0)),
    # n_r >= 0, n_z < 0: beta = pi - acos(n_z) = pi/4
    (unit((1, 0, -1)), (1, 0, 0), (PI / 4, 0.0, 0.0)),
    # n_r < 0, n_z >= 0: beta = acos(n_z) = pi/4; moving up at 45 degrees: gamma = -pi/4
    (unit((-1, 0, 1)), (0, 0, 1), (-PI / 4, -PI / 2, 0.0)),   # vertical v: r_hat from n
    (unit((-1, 0, 1)), (1, 0, 1), (PI / 4, -PI / 4, 0.0)),
    # n_r < 0, n_z < 0: beta = -pi + acos(n_z) = -pi/4
    (unit((-1, 0, -1)), (1, 0, -3), (-PI / 4, math.atan2(3, 1), 0.0)),
    # out of plane: psi = atan(n_theta / n_r)
    (unit((1, 1, 0)), (1, 0, 0), (-PI / 2, 0.0, PI / 4)),
    (unit((1, -1, -1)), (1, 0, 0), (PI - math.acos(-1 / math.sqrt(3)), 0.0, -PI / 4)),
    # n_r = 0, n_theta != 0: the limit n_r -> 0+ (documented choice)
    ((0, 1, 0), (1, 0, 0), (-PI / 2, 0.0, PI / 2)),
])
def test_reference_cases(n, v, expected):
    beta, gamma, psi = element_angles(np.array([n], float), np.array([v], float))
    np.testing.assert_allclose([beta[0], gamma[0], psi[0]], expected, atol=1e-14)


def test_frame_special_cases():
    n = np.array([[0, 0, 1], unit((3, 4, 1)), [0, 0, -1], [0, 1, 0]], float)
    v = np.array([[0, 0, -2], [0, 0, 1], [2, 0, -1], [-1, -1, 0]], float)
    r_hat, theta_hat, z_hat = local_frame(n, v)
    np.testing.assert_allclose(r_hat[0], [1, 0, 0])           # both vertical: x_hat
    np.testing.assert_allclose(r_hat[1], [0.6, 0.8, 0])       # vertical v: from n
    np.testing.assert_allclose(r_hat[2], [1, 0, 0])           # from v
    np.testing.assert_allclose(r_hat[3], unit((-1, -1, 0)))
    np.testing.assert_allclose(theta_hat, np.cross(z_hat, r_hat))
    np.testing.assert_array_equal(z_hat, np.tile([0, 0, 1.0], (4, 1)))


def test_matches_naive_on_random_elements():
    n, v = naive.random_leading_elements(500, seed=1)
    beta, gamma, psi = element_angles(n, v)
    expected = np.array([naive.angles(a, b) for a, b in zip(n, v)])
    np.testing.assert_allclose(beta, expected[:, 0], atol=1e-12)
    np.testing.assert_allclose(gamma, expected[:, 1], atol=1e-12)
    np.testing.assert_allclose(psi, expected[:, 2], atol=1e-12)
    r_hat, theta_hat, _ = local_frame(n, v)
    frames = [naive.frame(a, b) for a, b in zip(n, v)]
    np.testing.assert_allclose(r_hat, [f[0] for f in frames], atol=1e-14)
    np.testing.assert_allclose(theta_hat, [f[1] for f in frames], atol=1e-14)


@settings(max_examples=60, deadline=None)
@given(vector, vector)
def test_ranges_and_orthonormal_frame(n, v):
    n = unit(n)
    beta, gamma, psi = element_angles(n, v)
    assert -PI / 2 <= beta <= PI / 2 and -PI / 2 <= gamma <= PI / 2
    assert -PI / 2 <= psi <= PI / 2
    r_hat, theta_hat, z_hat = local_frame(n, v)
    basis = np.array([r_hat, theta_hat, z_hat])
    np.testing.assert_allclose(basis @ basis.T, np.eye(3), atol=1e-14)
    assert np.linalg.det(basis) == pytest.approx(1.0)
    # v lies in the r-z plane with v.r >= 0 (up to the horizontal part a vertical-within-
    # tolerance velocity may have)
    slack = 1e-9 * np.linalg.norm(v)
    assert abs(np.dot(v, theta_hat)) < slack and np.dot(v, r_hat) >= -slack


@settings(max_examples=40, deadline=None)
@given(vector, vector, st.floats(-PI, PI))
def test_angles_invariant_under_rotation_about_z(n, v, angle):
    n = unit(n)
    c, s = math.cos(angle), math.sin(angle)
    rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    before = np.array(element_angles([n], [v]))[:, 0]
    after = np.array(element_angles([rot @ n], [rot @ v]))[:, 0]
    # n_r = 0 or n_z = 0 sit on a branch cut of the reference's rule: skip those
    r_hat, _, _ = local_frame(n, v)
    if abs(np.dot(n, r_hat)) > 1e-9 and abs(n[2]) > 1e-9:
        np.testing.assert_allclose(after, before, atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(vector, vector)
def test_both_faces_of_a_plate_share_beta(n, v):
    # with r_hat from the velocity (not vertical: then r_hat follows the normal and flips)
    n = unit(n)
    r_hat, _, _ = local_frame(n, v)
    horizontal = np.linalg.norm(v[:2]) > 1e-6 * np.linalg.norm(v)
    if horizontal and abs(np.dot(n, r_hat)) > 1e-9 and abs(n[2]) > 1e-9:
        assert element_angles(n, v)[0] == pytest.approx(element_angles(-n, v)[0], abs=1e-14)


def test_downward_motion_has_positive_gamma():
    _, gamma, _ = element_angles(np.array([[0, 0, -1.0]] * 2), np.array([[1, 0, -1], [1, 0, 1.0]]))
    assert gamma[0] == pytest.approx(PI / 4) and gamma[1] == pytest.approx(-PI / 4)


def test_single_vectors_give_scalars():
    beta, gamma, psi = element_angles([0, 0, -1.0], [0, 0, -1.0])
    assert np.ndim(beta) == 0 and gamma == pytest.approx(PI / 2)


@pytest.mark.parametrize("n, v, message", [
    (np.zeros((3, 2)), np.zeros((3, 2)), "shape"),
    (np.zeros((3, 3)), np.zeros((2, 3)), "same number of rows"),
    ([[0, 0, 1.0]], [[np.nan, 0, 1.0]], "not finite"),
    ([[0, 0, np.inf]], [[1, 0, 1.0]], "not finite"),
    ([[0, 0, 1.0]], [[0, 0, 0.0]], "zero velocity"),
    ([[0, 0, 2.0]], [[0, 0, 1.0]], "not a unit vector"),
])
def test_invalid_input_raises(n, v, message):
    with pytest.raises(ValueError, match=message):
        element_angles(n, v)


def test_on_beta_cut_matches_the_naive_rule():
    from rft.angles import on_beta_cut

    n_cut, v_cut = naive.cut_elements()
    n_rand, v_rand = naive.random_leading_elements(400, seed=4)
    n = np.r_[n_cut, naive.off_the_cut(n_cut, v_cut, 1e-6), n_rand,
              [[0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]]
    v = np.r_[v_cut, v_cut, v_rand, [[1.0, 0.0, -1.0], [0.0, 0.0, -1.0]]]
    got = on_beta_cut(n, v)
    expected = np.array([naive.on_beta_cut(a, b) for a, b in zip(n, v)])
    np.testing.assert_array_equal(got, expected)
    assert got[:len(n_cut)].all() and not got[len(n_cut):2 * len(n_cut)].any()
    assert not got[-2] and not got[-1]  # vertical normal; vertical motion (r_hat from n)
    assert on_beta_cut(n_cut[0], v_cut[0]) is True  # one element: a bool
