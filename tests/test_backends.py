"""Backends (li2013, rft3d, dynamic) and the registry, against the reference and naive oracles."""

import importlib.metadata
import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import naive_backends as naive
import rft
import rft.angles
import rft.backends as registry
from rft.backends import get_backend, list_backends, register_backend
from rft.backends.base import Backend
from rft.backends.li2013 import GENERIC, Li2013, rfp
from rft.backends.rft3d import COEFFICIENT_SETS, RFT3D, generic_alpha, material_scale

PI = math.pi

component = st.floats(-1, 1, allow_nan=False)
vector = st.tuples(component, component, component).filter(lambda x: np.linalg.norm(x) > 0.1)
angle = st.floats(-PI / 2, PI / 2)


def unit(x):
    x = np.asarray(x, float)
    return x / np.linalg.norm(x)


def leading(n, v):
    """(unit n, v) with v flipped so that the element leads (n . v > 0); None if tangential."""
    n, v = unit(n), np.asarray(v, float)
    dot = np.dot(n, v)
    if abs(dot) < 1e-6 * np.linalg.norm(v):
        return None
    return n, v if dot > 0 else -v


def in_plane_element(beta, gamma):
    """The leading in-plane element (r_hat = x_hat) with angles beta, gamma."""
    v = np.array([math.cos(gamma), 0.0, -math.sin(gamma)])
    plate = np.array([math.sin(beta), 0.0, -math.cos(beta)])   # n' of the reference
    n = plate if np.dot(plate, v) >= 0 else -plate
    return n, v


def rotation_z(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def li_generic():
    return get_backend("li2013", zeta=1.0)


def rft3d_backend(**kw):
    return get_backend("rft3d", mu=0.38, rho_c=1638.0, **kw)


# ------------------------------------------------------------------ registry

def test_list_backends_has_the_builtins_with_descriptions():
    found = list_backends()
    assert {"li2013", "rft3d", "dynamic", "table"} <= set(found)
    assert all(isinstance(d, str) and d for d in found.values())


def test_lazy_public_names():
    assert rft.get_backend is get_backend and rft.Backend is Backend


def test_unknown_backend_lists_installed():
    with pytest.raises(ValueError, match=r"unknown backend 'nope'.*li2013.*rft3d.*dynamic.*table"):
        get_backend("nope")


def test_unknown_parameter_names_it_and_the_accepted_ones():
    with pytest.raises(TypeError, match=r"'zta'.*accepted parameters: zeta, medium, coefficients"):
        get_backend("li2013", zta=1.0)
    with pytest.raises(TypeError, match=r"'foo'.*accepted.*\(dynamic itself accepts"):
        get_backend("dynamic", rho=1500.0, zeta=1.0, foo=1)


def test_get_backend_passes_instances_through():
    backend = li_generic()
    assert get_backend(backend) is backend
    with pytest.raises(TypeError):
        get_backend(backend, zeta=2.0)


class Constant(Backend):
    """A constant law, for registry tests."""

    name = "constant"

    def __init__(self, value=1.0):
        self.value = value

    def alpha(self, normals, velocities):
        n, _ = self.check_elements(normals, velocities)
        return np.full_like(n, self.value)


@pytest.fixture
def clean_registry(monkeypatch):
    monkeypatch.setattr(registry, "_runtime", {})
    registry._clear_cache()
    yield
    registry._clear_cache()


def test_register_backend_at_run_time(clean_registry, monkeypatch):
    register_backend("constant", Constant)
    assert list_backends()["constant"] == "A constant law, for registry tests."
    assert get_backend("constant", value=2.0).alpha([[0, 0, 1.0]], [[0, 0, 1.0]])[0, 0] == 2.0
    with pytest.raises(ValueError, match="already registered"):
        register_backend("constant", Constant)
    register_backend("constant", Constant, replace=True)
    monkeypatch.setattr(registry, "_RESERVED", frozenset({"future"}))
    with pytest.raises(ValueError, match="reserved"):
        register_backend("future", Constant)
    with pytest.raises(TypeError, match="not a backend class"):
        register_backend("broken", object())


def test_broken_builtin_is_listed_as_unavailable(clean_registry, monkeypatch):
    monkeypatch.setattr(registry, "_BUILTINS", {**registry._BUILTINS,
                                                "ghost": "rft.backends.no_such_module:Ghost"})
    with pytest.warns(RuntimeWarning, match="'ghost' is unavailable"):
        found = list_backends()
    assert found["ghost"].startswith("unavailable") and "li2013" in found
    with pytest.raises(ModuleNotFoundError):
        get_backend("ghost")


class FakeEntryPoint:
    def __init__(self, name, value, load):
        self.name, self.value, self._load = name, value, load

    def load(self):
        return self._load()


def broken_import():
    raise ImportError("No module named 'missing_dependency'")


def test_entry_point_plugins_good_broken_and_conflicting(clean_registry, monkeypatch):
    points = [FakeEntryPoint("constant", "goodpkg.laws:Constant", lambda: Constant),
              FakeEntryPoint("badlaw", "badpkg.laws:Bad", broken_import),
              FakeEntryPoint("li2013", "otherpkg:Li", lambda: Constant),
              FakeEntryPoint("notaclass", "pkg:thing", lambda: 42)]

    def entry_points(group=None):
        assert group == "rft.backends"
        return points

    monkeypatch.setattr(importlib.metadata, "entry_points", entry_points)
    with pytest.warns(RuntimeWarning) as record:
        found = list_backends()
    messages = " | ".join(str(w.message) for w in record)
    assert "'badlaw'" in messages and "missing_dependency" in messages
    assert "'li2013'" in messages and "already taken" in messages
    assert "'notaclass'" in messages
    assert "constant" in found and "badlaw" not in found and "notaclass" not in found
    assert isinstance(get_backend("li2013", zeta=1.0), Li2013)     # built-in wins
    assert get_backend("constant").alpha([[0, 0, 1.0]], [[0, 0, 1.0]])[0, 2] == 1.0
    with warnings.catch_warnings():
        warnings.simplefilter("error")       # cached: a second lookup warns no more
        list_backends()


@pytest.mark.parametrize("backend", [
    dict(name="li2013", zeta=2e6), dict(name="li2013", medium="poppy_seeds_close"),
    dict(name="li2013", coefficients=GENERIC, zeta=3.0),
    dict(name="rft3d", mu=0.21, rho_c=1310.0, coefficients="B"), dict(name="rft3d", xi_n=5e5),
    dict(name="dynamic", base="rft3d", lam=1.0, rho=1500.0, xi_n=1e5)])
def test_params_rebuild_an_equal_backend_and_metadata(backend):
    backend = get_backend(**backend)
    again = get_backend(backend.name, **backend.params())
    n, v = naive.random_leading_elements(50)
    np.testing.assert_array_equal(again.alpha(n, v), backend.alpha(n, v))
    meta = backend.metadata
    assert {"name", "medium", "units", "params", "reference", "validity"} <= set(meta)
    assert meta["units"] == "N/m^3" and repr(backend).startswith(type(backend).__name__)


# ------------------------------------------------------------------ li2013

@pytest.mark.parametrize("n, v, expected", [
    # alpha_z(0, pi/2) = 1: horizontal plate pushed straight down
    ((0, 0, -1), (0, 0, -1), (0, 0, 1.0)),
    # alpha_z(0, -pi/2) = -0.25: pulled straight up (the top face leads)
    ((0, 0, 1), (0, 0, 1), (0, 0, -0.25)),
    # alpha(pi/2, 0) = (0.370, 0.037): vertical plate pushed along its normal
    ((1, 0, 0), (1, 0, 0), (-0.370, 0, 0.037)),
    # alpha(0, 0) = (0.136, 0.375): horizontal plate dragged sideways (either face)
    ((0, 0, -1), (1, 0, 0), (-0.136, 0, 0.375)),
    ((0, 0, 1), (0, 2, 0), (0, -0.136, 0.375)),
])
def test_li2013_reference_values(n, v, expected):
    alpha = li_generic().alpha(np.array([n], float), np.array([v], float))[0]
    np.testing.assert_allclose(alpha, expected, atol=1e-12)


def test_li2013_zeta_and_media_scale():
    n, v = naive.random_leading_elements(100)
    np.testing.assert_allclose(get_backend("li2013", zeta=2.5e6).alpha(n, v),
                               2.5e6 * li_generic().alpha(n, v), rtol=1e-13)
    # poppy seeds, loosely packed: alpha_z(0, pi/2) = sum of A, B = 0.254 N/cm^3
    loose = get_backend("li2013", medium="poppy_seeds_loose")
    assert loose.alpha([0, 0, -1.0], [0, 0, -1.0])[2] == pytest.approx(0.254e6)
    assert loose.coefficients["A00"] == pytest.approx(0.051e6)
    assert loose.metadata["confirmed"] is False and "unconfirmed" in loose.medium
    user = get_backend("li2013", coefficients=[1, 0, 0, 0, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(user.alpha(n, v), np.tile([0, 0, 1.0], (len(n), 1)))


@pytest.mark.parametrize("params, message", [
    (dict(), "needs one of"),
    (dict(zeta=-1.0), "'zeta' must be > 0"),
    (dict(zeta=float("nan")), "'zeta' must be finite"),
    (dict(zeta="big"), "'zeta' must be a real number"),
    (dict(medium="sand"), "unknown medium 'sand'; known media: poppy_seeds_loose"),
    (dict(medium="poppy_seeds_loose", zeta=1.0), "alone"),
    (dict(coefficients=[1, 2, 3]), "9 values"),
    (dict(coefficients={"A00": 1.0}), "missing"),
    (dict(coefficients=[float("nan")] * 9), "finite"),
])
def test_li2013_invalid_parameters(params, message):
    with pytest.raises(ValueError, match=message):
        get_backend("li2013", **params)


def test_li2013_matches_naive_on_random_elements():
    n, v = naive.random_leading_elements(2000, seed=2)
    np.testing.assert_allclose(li_generic().alpha(n, v), naive.li2013(n, v), rtol=0, atol=1e-12)
    medium = get_backend("li2013", medium="poppy_seeds_close")
    expected = naive.li2013(n, v, {k: c * 1e6 for k, c in
                                   dict(A00=.094, A10=.092, B11=.092, B01=.151, Bm11=.035,
                                        C11=-.039, C01=.086, Cm11=.018, D10=.046).items()})
    np.testing.assert_allclose(medium.alpha(n, v), expected, rtol=0, atol=1e-12 * 1e6)


def test_li2013_in_plane_elements_follow_the_rfp():
    beta, gamma = np.meshgrid(np.linspace(-PI / 2, PI / 2, 13), np.linspace(-PI / 2, PI / 2, 13))
    elements = [in_plane_element(b, g) for b, g in zip(beta.ravel(), gamma.ravel())]
    n, v = np.array([e[0] for e in elements]), np.array([e[1] for e in elements])
    alpha = li_generic().alpha(n, v)
    alpha_x, alpha_z = rfp(beta.ravel(), gamma.ravel())
    np.testing.assert_allclose(alpha[:, 0], -alpha_x, atol=1e-12)
    np.testing.assert_allclose(alpha[:, 2], alpha_z, atol=1e-12)


def li_dissipation_over_square(components, points=61):
    """max of alpha . v_hat over a grid of the (beta, gamma) square."""
    worst = -np.inf
    for b in np.linspace(-PI / 2, PI / 2, points):
        for g in np.linspace(-PI / 2, PI / 2, points):
            alpha_x, alpha_z = components(b, g)
            worst = max(worst, -alpha_x * math.cos(g) - alpha_z * math.sin(g))
    return worst


def test_li2013_dissipates_over_the_whole_square():
    # reference: max of alpha . v is -0.054 in generic units
    assert li_dissipation_over_square(rfp) == pytest.approx(-0.054, abs=0.002)


@pytest.mark.parametrize("bug", ["cm11_sin", "cd_swap"])
def test_known_public_bugs_fail_these_checks(bug):
    def buggy(b, g):
        return naive.li2013_components(b, g, bug=bug)

    exact = {(0.0, PI / 2): (0.0, 1.0), (PI / 2, 0.0): (0.370, 0.037), (0.0, 0.0): (0.136, 0.375)}
    matches_exact = all(np.allclose(buggy(*bg), ax_az, atol=5e-4) for bg, ax_az in exact.items())
    dissipates = li_dissipation_over_square(buggy) < 0
    assert not (matches_exact and dissipates)
    if bug == "cd_swap":
        assert not dissipates     # the swap breaks dissipation itself


@settings(max_examples=60, deadline=None)
@given(vector, vector)
def test_li2013_dissipates_on_random_leading_elements(n, v):
    element = leading(n, v)
    if element is None:
        return
    n, v = element
    alpha = li_generic().alpha(n, v)
    assert np.dot(alpha, v) / np.linalg.norm(v) < -0.05


def off_branch_cuts(n, v):
    """Leading element away from the reference's branch cuts n_r = 0 and n_z = 0, or None.

    beta's sign comes from the signs of n_r and n_z, so an element on a cut can flip branch
    under a rounding-level change (a genuine jump of the law there, see the backends' notes).
    """
    element = leading(n, v)
    if element is None:
        return None
    n, v = element
    r_hat = rft.angles.local_frame(n, v)[0]
    if abs(np.dot(n, r_hat)) < 1e-9 or abs(n[2]) < 1e-9:
        return None
    return n, v


@settings(max_examples=40, deadline=None)
@given(vector, vector, st.floats(-PI, PI))
def test_rotation_about_z_rotates_alpha(n, v, angle):
    element = off_branch_cuts(n, v)
    if element is None:
        return
    n, v = element
    rot = rotation_z(angle)
    for backend in (li_generic(), get_backend("rft3d", xi_n=1.0)):
        np.testing.assert_allclose(backend.alpha(rot @ n, rot @ v), rot @ backend.alpha(n, v),
                                   atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(angle, angle)
def test_li2013_mirror_symmetry_of_the_fit(b, g):
    # alpha_z(b, pi - g) = alpha_z(-b, g), alpha_x(b, pi - g) = -alpha_x(-b, g)
    ax1, az1 = rfp(b, PI - g)
    ax2, az2 = rfp(-b, g)
    assert az1 == pytest.approx(az2, abs=1e-12) and ax1 == pytest.approx(-ax2, abs=1e-12)


MIRROR_X = np.diag([-1.0, 1.0, 1.0])


@settings(max_examples=40, deadline=None)
@given(vector, vector)
def test_mirrored_element_gets_mirrored_alpha(n, v):
    element = off_branch_cuts(n, v)
    if element is None:
        return
    n, v = element
    for backend in (li_generic(), get_backend("rft3d", xi_n=1.0)):
        np.testing.assert_allclose(backend.alpha(MIRROR_X @ n, MIRROR_X @ v),
                                   MIRROR_X @ backend.alpha(n, v), atol=1e-12)


@pytest.mark.parametrize("name", ["li2013", "rft3d", "dynamic"])
@pytest.mark.parametrize("n, v, message", [
    (np.zeros((4, 2)), np.zeros((4, 2)), "shape"),
    (np.zeros((4, 3)), np.zeros((3, 3)), "same number of rows"),
    ([[0, 0, 1.0], [0, 0, 1.0]], [[0, 0, 1.0], [np.nan, 0, 1]], "element 1 is not finite"),
    ([[0, 0, 1.0]], [[0, 0, 0.0]], "zero velocity"),
    ([[0, 0, 1.1]], [[0, 0, 1.0]], "not a unit vector"),
])
def test_alpha_rejects_invalid_input(name, n, v, message):
    backend = get_backend(name, **{"li2013": dict(zeta=1.0), "rft3d": dict(xi_n=1.0),
                                   "dynamic": dict(rho=1.0, zeta=1.0)}[name])
    with pytest.raises(ValueError, match=message):
        backend.alpha(n, v)
    if name == "dynamic":
        with pytest.raises(ValueError, match=message):
            backend.surface_traction(n, v)


def test_invalid_element_found_in_any_block():
    n, v = naive.random_leading_elements(1000)
    v[777] = np.inf
    with pytest.raises(ValueError, match="element 777 is not finite"):
        li_generic().alpha(n, v)


def test_single_vectors_and_empty_input():
    assert li_generic().alpha([0, 0, -1.0], [0, 0, -1.0]).shape == (3,)
    assert rft3d_backend().alpha(np.empty((0, 3)), np.empty((0, 3))).shape == (0, 3)
