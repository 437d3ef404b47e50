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


class Named(Backend):
    def __init__(self, name="x"):
        self.table_name = name

    def alpha(self, normals, velocities):
        return np.zeros_like(normals)


def test_a_backend_may_take_a_parameter_called_name(clean_registry):
    register_backend("named", Named)
    assert get_backend("named", name="shipped").table_name == "shipped"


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
    params = dict(backend)
    backend = get_backend(params.pop("name"), **params)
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
    # Which check catches which (the reference credits dissipation with both, but Cm11 = 0.007
    # is too small to break it: max alpha.v stays -0.0515): the Cm11 bug gives
    # alpha_x(0, 0) = 0.129; the swap is non-dissipative on 29 % of the square.
    if bug == "cm11_sin":
        assert not matches_exact and dissipates
    else:
        assert not dissipates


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


# ------------------------------------------------------------------ rft3d

def test_rft3d_generic_reference_values():
    n = np.array([[0, 0, -1.0], [1, 0, 0]])     # plate pushed down; vertical plate, beta=-pi/2
    v = np.array([[0, 0, -1.0], [1, 0, 0]])
    np.testing.assert_allclose(generic_alpha(n, v, "A"), [[0, 0, 0.87504], [-0.22945, 0, 0.08870]],
                               atol=1e-12)
    # set B: c2[16], c3[15] in 0-based indices (the 1-based reading would give 1.116)
    assert generic_alpha(n, v, "B")[0, 2] == pytest.approx(1.056, abs=5e-4)
    # the friction treatment leaves both unchanged at mu_s = 0.4 (compressive, cap not reached)
    backend = rft3d_backend()
    np.testing.assert_allclose(backend.alpha(n, v) / backend.xi_n, generic_alpha(n, v, "A"),
                               atol=1e-12)


def test_rft3d_follows_the_reference_across_the_n_z_branch_cut():
    # With n_r > 0, beta jumps from -pi/2 (n_z >= 0, -0.0 included) to +pi/2 (n_z < 0) and this
    # fit, unlike Li's, differs there: the vertical plate's value depends on the side.
    v = np.array([[1.0, 0, 0]] * 3)
    n = np.array([[1.0, 0, 0.0], [1.0, 0, -0.0], unit((1.0, 0, -1e-9))])
    alpha = generic_alpha(n, v)
    np.testing.assert_allclose(alpha[:2], [[-0.22945, 0, 0.08870]] * 2, atol=1e-12)
    np.testing.assert_allclose(alpha[2], [-0.19185, 0, 0.07462], atol=1e-8)
    li = li_generic().alpha(n, v)
    np.testing.assert_allclose(li[2], li[0], atol=1e-8)     # Li's fit is continuous there


def test_rft3d_material_scale():
    # the reference's values, to the digits it gives (half a unit in the last place)
    assert material_scale(0.38, 1638.0) == pytest.approx(4.36e5, abs=0.005e5)
    assert material_scale(0.21, 1310.0) == pytest.approx(1.28e5, abs=0.005e5)
    assert isinstance(rft3d_backend(), RFT3D)
    assert rft3d_backend().xi_n == pytest.approx(naive.xi_n(0.38, 1638.0), rel=1e-15)
    assert get_backend("rft3d", mu=0.38, rho_c=1638.0, g=1.62).xi_n == pytest.approx(
        material_scale(0.38, 1638.0) * 1.62 / 9.81, rel=1e-14)


@pytest.mark.parametrize("coefficients", ["A", "B"])
@pytest.mark.parametrize("mu_s", [0.0, 0.4, 10.0])
def test_rft3d_matches_naive_on_random_elements(coefficients, mu_s):
    n, v = naive.random_leading_elements(1000, seed=3)
    backend = get_backend("rft3d", xi_n=1.0, mu_s=mu_s, coefficients=coefficients)
    c = COEFFICIENT_SETS[coefficients]
    np.testing.assert_allclose(backend.alpha(n, v), naive.rft3d(n, v, c, 1.0, mu_s), atol=1e-12)
    np.testing.assert_allclose(backend.alpha_generic(n, v), naive.rft3d_generic(n, v, c),
                               atol=1e-12)


def test_rft3d_user_coefficients():
    c = np.zeros((3, 20))
    c[2, 0] = 1.0                            # f3 = 1: alpha_gen = -g_hat... = -z_hat
    n, v = naive.random_leading_elements(20)
    np.testing.assert_allclose(generic_alpha(n, v, c), np.tile([0, 0, -1.0], (len(n), 1)),
                               atol=1e-15)
    backend = get_backend("rft3d", xi_n=2.0, coefficients=c)
    assert backend.coefficient_set == "user" and backend.params()["coefficients"][2][0] == 1.0


@settings(max_examples=60, deadline=None)
@given(vector, vector, st.sampled_from(["A", "B"]))
def test_rft3d_dissipates_on_every_leading_element(n, v, coefficients):
    element = leading(n, v)
    if element is None:
        return
    n, v = element
    alpha = get_backend("rft3d", xi_n=1.0, coefficients=coefficients).alpha(n, v)
    assert np.dot(alpha, v) <= 0.0


def test_rft3d_raw_fit_dissipation_fraction():
    # Without the tension flip and the alpha_t flip the fit itself is not always dissipative;
    # set B less often than set A (reference, section 3). Measured on 200k random leading
    # elements: A 0.9995, B 0.9880 dissipative.
    n, v = naive.random_leading_elements(20000, seed=4)
    fraction = {s: np.mean(np.einsum("ij,ij->i", generic_alpha(n, v, s), v) < 0) for s in "AB"}
    assert fraction["A"] > 0.998 and 0.98 < fraction["B"] < fraction["A"]


@settings(max_examples=40, deadline=None)
@given(vector, vector, st.floats(0.0, 2.0))
def test_rft3d_friction_cap_and_compressive_normal(n, v, mu_s):
    element = leading(n, v)
    if element is None:
        return
    n, v = element
    alpha = get_backend("rft3d", xi_n=1.0, mu_s=mu_s).alpha(n, v)
    normal = np.dot(alpha, n)
    tangential = alpha - normal * n
    assert normal <= 0.0
    assert np.linalg.norm(tangential) <= mu_s * abs(normal) + 1e-12


@pytest.mark.parametrize("params, message", [
    (dict(), "needs 'mu' and 'rho_c'"),
    (dict(mu=0.38), "needs 'mu' and 'rho_c'"),
    (dict(mu=-0.1, rho_c=1600.0), "'mu' must be > 0"),
    (dict(mu=0.38, rho_c=float("nan")), "'rho_c' must be finite"),
    (dict(mu=0.38, rho_c=1600.0, g=0.0), "'g' must be > 0"),
    (dict(xi_n=-1.0), "'xi_n' must be > 0"),
    (dict(xi_n=1.0, mu=0.3), "either 'xi_n' or"),
    (dict(xi_n=1.0, g=9.81), "not both"),
    (dict(xi_n=1.0, mu_s=-0.1), "'mu_s' must be >= 0"),
    (dict(xi_n=1.0, coefficients="C"), "unknown coefficient set 'C'; known sets: A, B"),
    (dict(xi_n=1.0, coefficients=np.zeros((3, 19))), r"\(3, 20\)"),
])
def test_rft3d_invalid_parameters(params, message):
    with pytest.raises(ValueError, match=message):
        get_backend("rft3d", **params)


def test_rft3d_metadata_says_which_set():
    meta = get_backend("rft3d", xi_n=1.0, coefficients="B").metadata
    assert meta["coefficient_set"].startswith("set B") and meta["confirmed"] is False
    assert meta["params"]["mu_s"] == 0.4


# ------------------------------------------------------------------ dynamic

def test_dynamic_delegates_alpha_and_adds_inertia():
    base = get_backend("rft3d", mu=0.38, rho_c=1638.0)
    by_name = get_backend("dynamic", base="rft3d", lam=1.1, rho=1500.0, mu=0.38, rho_c=1638.0)
    by_instance = get_backend("dynamic", base=base, rho=1500.0)
    n, v = naive.random_leading_elements(300, seed=5)
    for backend in (by_name, by_instance):
        assert backend.has_surface_traction and backend.lam == 1.1
        np.testing.assert_array_equal(backend.alpha(n, v), base.alpha(n, v))
        np.testing.assert_allclose(backend.surface_traction(n, v),
                                   naive.dynamic_surface_traction(n, v, 1.1, 1500.0),
                                   rtol=1e-14, atol=1e-12)
    assert by_instance.base is base and by_name.medium == base.medium
    assert by_name.metadata["base"]["name"] == "rft3d"


def test_dynamic_surface_traction_values():
    backend = get_backend("dynamic", zeta=1e6, rho=1500.0, lam=1.1)
    n = np.array([[0, 0, -1.0], [1, 0, 0], [0, 0, 1]])
    v = np.array([[0, 0, -2.0], [3, 4, 0], [1, 0, 0]])       # v_n = 2, 3, 0 (tangential)
    expected = [[0, 0, 1.1 * 1500 * 4], [-1.1 * 1500 * 9, 0, 0], [0, 0, 0]]
    np.testing.assert_allclose(backend.surface_traction(n, v), expected)
    np.testing.assert_array_equal(backend.surface_traction(n[:1], -v[:1]), 0.0)   # trailing
    assert Backend().surface_traction(n, v).shape == (3, 3)


@pytest.mark.parametrize("params, error, message", [
    (dict(zeta=1.0), ValueError, "needs 'rho'"),
    (dict(zeta=1.0, rho=-1.0), ValueError, "'rho' must be > 0"),
    (dict(zeta=1.0, rho=1.0, lam=float("nan")), ValueError, "'lam' must be finite"),
    (dict(zeta=1.0, rho=1.0, lam=-1.0), ValueError, "'lam' must be >= 0"),
    (dict(base="dynamic", rho=1.0), ValueError, "cannot be 'dynamic'"),
    (dict(base="nope", rho=1.0), ValueError, "unknown backend 'nope'"),
    (dict(base=Li2013(zeta=1.0), rho=1.0, zeta=2.0), TypeError, "instance"),
    (dict(rho=1.0), ValueError, "li2013 needs one of"),
])
def test_dynamic_invalid_parameters(params, error, message):
    with pytest.raises(error, match=message):
        get_backend("dynamic", **params)


def test_li2013_takes_the_mean_of_both_sides_on_beta_s_sign_cut():
    n, v = naive.cut_elements()
    assert np.all(rft.angles.on_beta_cut(n, v))
    assert np.all(np.einsum("ij,ij->i", n, v) > 0)  # leading
    law = li_generic()
    got = law.alpha(n, v)
    np.testing.assert_allclose(got, naive.li2013(n, v), atol=1e-12)
    # the mean of the limits from either side of the cut (n_r = +-1e-7)
    sides = [law.alpha(naive.off_the_cut(n, v, s * 1e-7), v) for s in (1.0, -1.0)]
    assert not rft.angles.on_beta_cut(naive.off_the_cut(n, v, 1e-7), v).any()
    assert np.abs(sides[0] - sides[1]).max() > 0.05  # a genuine jump of the law there
    np.testing.assert_allclose(got, 0.5 * (sides[0] + sides[1]), atol=1e-6)
    # rounding in a symmetric mesh does not pick a side
    for shift in (1e-17, -1e-17):
        np.testing.assert_allclose(law.alpha(naive.off_the_cut(n, v, shift), v), got, atol=1e-12)
