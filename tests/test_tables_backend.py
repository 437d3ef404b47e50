"""The ``table`` backend: grid values, interpolation, symmetries, 3D use, validation on load."""

from __future__ import annotations

import math

import h5py
import numpy as np
import pytest

from _table_helpers import MEDIUM, ZETA, alpha_reference, leading_elements, li_table
from rft.backends.li2013 import Li2013, rfp as li_rfp
from rft.backends.table import TableBackend, bicubic_coefficients
from rft.tables.schema import TableError, TableWriter, angle_grid, create_table, write_table


@pytest.fixture(scope="module")
def li_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("tables") / "li5.h5"
    li_table(path, step=5.0)
    return path


@pytest.fixture(scope="module")
def random_file(tmp_path_factory):
    """A table of rough random data on an uneven grid: interpolation must not assume smoothness
    or uniform steps."""
    rng = np.random.default_rng(1)
    beta = np.sort(np.r_[-math.pi / 2, rng.uniform(-1.5, 1.5, 9), math.pi / 2])
    gamma = np.sort(np.r_[-math.pi / 2, rng.uniform(-1.5, 1.5, 6), math.pi / 2])
    values = rng.normal(size=(beta.size, gamma.size, 2)) * 1e5
    # made dissipative, as every table must be: where the traction would do positive work
    # (power p = -alpha_x cos g - alpha_z sin g > 0), move it by p + 1e4 against the motion
    g = gamma[None, :]
    power = -values[..., 0] * np.cos(g) - values[..., 1] * np.sin(g)
    push = np.where(power > 0, power + 1e4, 0.0)
    values[..., 0] += push * np.cos(g)
    values[..., 1] += push * np.sin(g)
    path = tmp_path_factory.mktemp("tables") / "random.h5"
    write_table(path, beta, gamma, values, medium=MEDIUM, settings={})
    return path, beta, gamma, values


@pytest.mark.parametrize("method", ["linear", "cubic"])
def test_stored_values_at_grid_points(random_file, method):
    path, beta, gamma, values = random_file
    backend = TableBackend(path, method=method)
    b, g = np.meshgrid(beta, gamma, indexing="ij")
    ax, az = backend.rfp(b, g)
    np.testing.assert_allclose(ax, values[..., 0], rtol=0, atol=1e-9 * 1e5)
    np.testing.assert_allclose(az, values[..., 1], rtol=0, atol=1e-9 * 1e5)


def test_linear_matches_scipy_between_grid_points(random_file):
    from scipy.interpolate import RegularGridInterpolator

    path, beta, gamma, values = random_file
    backend = TableBackend(path, method="linear")
    rng = np.random.default_rng(2)
    b, g = rng.uniform(-math.pi / 2, math.pi / 2, (2, 5000))
    ax, az = backend.rfp(b, g)
    oracle = RegularGridInterpolator((beta, gamma), values, method="linear")(np.c_[b, g])
    np.testing.assert_allclose(np.c_[ax, az], oracle, rtol=1e-12, atol=1e-9)
    # at a cell centre, bilinear is the mean of the four corners
    bm, gm = 0.5 * (beta[3] + beta[4]), 0.5 * (gamma[2] + gamma[3])
    corners = values[3:5, 2:4, 1].mean()
    assert backend.rfp(bm, gm)[1] == pytest.approx(corners, rel=1e-12)


def test_cubic_is_the_not_a_knot_spline(random_file):
    from scipy.interpolate import RectBivariateSpline

    path, beta, gamma, values = random_file
    backend = TableBackend(path, method="cubic")
    rng = np.random.default_rng(3)
    b, g = rng.uniform(-math.pi / 2, math.pi / 2, (2, 5000))
    ax, az = backend.rfp(b, g)
    for component, got in ((0, ax), (1, az)):
        # FITPACK's interpolating spline (s=0) has not-a-knot ends
        oracle = RectBivariateSpline(beta, gamma, values[..., component], s=0).ev(b, g)
        np.testing.assert_allclose(got, oracle, rtol=0, atol=1e-8 * np.abs(values).max())


def test_cubic_reproduces_bicubic_polynomials():
    beta, gamma = angle_grid(30, 45)
    b, g = np.meshgrid(beta, gamma, indexing="ij")
    f = 1 + b ** 3 * g ** 2 - 2 * b * g ** 3 + g
    coefficients = bicubic_coefficients(beta, gamma, f[..., None])
    assert coefficients.shape == (6, 4, 1, 4, 4)
    i, j, t, u = 2, 1, 0.3, 0.7
    bb, gg = beta[i] + t * (beta[i + 1] - beta[i]), gamma[j] + u * (gamma[j + 1] - gamma[j])
    value = sum(coefficients[i, j, 0, p, q] * t ** p * u ** q for p in range(4) for q in range(4))
    assert value == pytest.approx(1 + bb ** 3 * gg ** 2 - 2 * bb * gg ** 3 + gg, rel=1e-12)


@pytest.mark.parametrize("method, tol", [("linear", 4e-3), ("cubic", 3e-5)])
def test_li_table_reproduces_li_fit_anywhere(li_file, method, tol):
    """Beyond the square too: the symmetries fold any angle back (the Li formula, evaluated
    outside the square, has them built in)."""
    backend = TableBackend(li_file, method=method)
    rng = np.random.default_rng(4)
    b, g = rng.uniform(-2 * math.pi, 2 * math.pi, (2, 20000))
    ax, az = backend.rfp(b, g)
    rx, rz = li_rfp(b, g)
    assert np.abs(ax / ZETA - rx).max() < tol and np.abs(az / ZETA - rz).max() < tol


@pytest.mark.parametrize("method", ["linear", "cubic"])
def test_symmetries(random_file, method):
    backend = TableBackend(random_file[0], method=method)
    rng = np.random.default_rng(5)
    b, g = rng.uniform(-math.pi / 2, math.pi / 2, (2, 2000))
    ax, az = backend.rfp(b, g)
    px, pz = backend.rfp(b + math.pi, g)  # plate orientation: period pi
    np.testing.assert_allclose(np.c_[px, pz], np.c_[ax, az], atol=1e-6)
    mx, mz = backend.rfp(-b, math.pi - g)  # mirror x -> -x
    np.testing.assert_allclose(np.c_[mx, mz], np.c_[-ax, az], atol=1e-6)


@pytest.mark.parametrize("method, tol", [("linear", 4e-3), ("cubic", 3e-5)])
def test_li_table_reproduces_li2013_backend(li_file, method, tol):
    """Random leading elements in 3D, with downward normals, vertical plates and vertical
    motion among them."""
    backend = TableBackend(li_file, method=method)
    n, v = leading_elements(20000, np.random.default_rng(6))
    got = backend.alpha(n, v)
    expected = Li2013(zeta=ZETA).alpha(n, v)
    assert np.abs(got - expected).max() / ZETA < tol
    # and the kernel equals the slow numpy oracle on the same law
    oracle = alpha_reference(n, v, backend.rfp)
    np.testing.assert_allclose(got, oracle, rtol=0, atol=1e-9 * ZETA)


def test_downward_face_and_side_face(li_file):
    backend = TableBackend(li_file)
    # horizontal plate pushed down: the bottom face leads, beta = 0, gamma = pi/2
    a = backend.alpha([0.0, 0.0, -1.0], [0.0, 0.0, -0.01])
    np.testing.assert_allclose(a, [0.0, 0.0, ZETA], atol=1e-9 * ZETA)
    # a tilted bottom face moving sideways and down (both angles on the 5 deg grid)
    tilt = math.radians(20.0)
    n = np.array([math.sin(tilt), 0.0, -math.cos(tilt)])
    a = backend.alpha(n, [1.0, 0.0, -1.0])
    ax, az = li_rfp(tilt, math.pi / 4)  # beta = pi - acos(n_z) = tilt
    np.testing.assert_allclose(a, ZETA * np.array([-ax, 0.0, az]), atol=1e-9 * ZETA)
    # vertical plate moving horizontally along y
    a = backend.alpha([0.0, 1.0, 0.0], [0.0, 2.0, 0.0])
    ax, az = li_rfp(-math.pi / 2, 0.0)
    np.testing.assert_allclose(a, ZETA * np.array([0.0, -ax, az]), atol=1e-9 * ZETA)


def test_dissipates_on_li_table(li_file):
    backend = TableBackend(li_file, method="cubic")
    n, v = leading_elements(5000, np.random.default_rng(7))
    in_plane = np.abs(np.einsum("ij,ij->i", np.cross(v, [0.0, 0.0, 1.0]), n)) < 1e-9
    power = np.einsum("ij,ij->i", backend.alpha(n[in_plane], v[in_plane]), v[in_plane])
    assert in_plane.sum() > 100 and np.all(power < 0)


def test_bad_elements_raise(li_file):
    backend = TableBackend(li_file)
    with pytest.raises(ValueError, match="zero velocity"):
        backend.alpha([[0.0, 0.0, -1.0]], [[0.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match="not a unit vector"):
        backend.alpha([[0.0, 0.0, -2.0]], [[0.0, 0.0, -1.0]])
    with pytest.raises(ValueError, match="shape"):
        backend.alpha(np.zeros((3, 2)), np.zeros((3, 2)))
    with pytest.raises(ValueError, match="finite"):
        backend.rfp(math.nan, 0.0)


def test_parameters_and_metadata(li_file):
    with pytest.raises(ValueError, match="exactly one of"):
        TableBackend()
    with pytest.raises(ValueError, match="method must be one of"):
        TableBackend(li_file, method="quintic")
    backend = TableBackend(li_file, method="cubic")
    assert backend.params() == {"path": str(li_file), "method": "cubic",
                                "allow_incomplete": False}
    meta = backend.metadata
    assert meta["name"] == "table" and meta["units"] == "N/m^3"
    assert meta["table_medium"] == MEDIUM and meta["counts"]["done"] == 37 * 37
    assert "mu_c = 0.38" in backend.medium and "TableBackend(path=" in repr(backend)


# ------------------------------------------------------------------------ validation on load

def test_missing_and_corrupt_files(tmp_path, li_file):
    with pytest.raises(FileNotFoundError):
        TableBackend(tmp_path / "missing.h5")
    bad = tmp_path / "bad.h5"
    bad.write_bytes(li_file.read_bytes()[:3000])
    with pytest.raises(TableError, match="truncated or corrupt"):
        TableBackend(bad)


def test_nan_entry_rejected(tmp_path):
    path = tmp_path / "nan.h5"
    li_table(path, step=30.0)
    with h5py.File(path, "r+") as f:
        f["alpha"][2, 3, 0] = np.inf
    with pytest.raises(TableError, match="NaN or infinite"):
        TableBackend(path)


@pytest.fixture
def incomplete_file(tmp_path):
    path = tmp_path / "incomplete.h5"
    beta, gamma, values = li_table(tmp_path / "full.h5", step=30.0)
    create_table(path, beta, gamma, medium=MEDIUM, settings={})
    with TableWriter(path) as w:
        for i in range(beta.size):
            for j in range(gamma.size):
                if (i, j) == (3, 3):
                    w.failed(i, j, error="RuntimeError: solver diverged")
                elif (i, j) != (6, 6):
                    w.done(i, j, alpha=values[i, j])
    return path, beta, gamma, values


def test_incomplete_table_rejected_unless_allowed(incomplete_file):
    path, beta, gamma, values = incomplete_file
    with pytest.raises(TableError, match="1 pending and 1 failed.*solver diverged"):
        TableBackend(path)
    with pytest.raises(ValueError, match="cubic interpolation needs a complete table"):
        TableBackend(path, method="cubic", allow_incomplete=True)
    backend = TableBackend(path, allow_incomplete=True)
    # cells touching a missing case give NaN, the others the stored values
    ax, az = backend.rfp([beta[3], 0.5 * (beta[3] + beta[4]), beta[1]],
                         [gamma[3], gamma[3], gamma[1]])
    assert np.isnan(ax[0]) and np.isnan(az[1])
    assert az[2] == values[1, 1, 1]
    # ... but a force law never hands out NaN: alpha() names the missing case instead.
    down = np.array([[0.0, 0.0, -1.0]])
    pushed = backend.alpha(down, down)  # (beta, gamma) = (0, 90 deg): a complete cell
    assert pushed[0, 2] == pytest.approx(values[3, 6, 1])
    with pytest.raises(ValueError, match=r"missing .*beta = 0.0 deg, gamma = -?0.0 deg"):
        backend.alpha(down, np.array([[1.0, 0.0, 0.0]]))  # dragged: the failed case (0, 0)


def test_shipped_table_by_name(tmp_path, monkeypatch, li_file):
    folder = tmp_path / "mytables"
    folder.mkdir()
    (folder / "li_generic.h5").write_bytes(li_file.read_bytes())
    monkeypatch.setenv("RFT_TABLES_PATH", str(folder))
    backend = TableBackend(name="li_generic")
    assert backend.params()["name"] == "li_generic"
    assert backend.rfp(0.0, math.pi / 2)[1] == pytest.approx(ZETA)
    with pytest.raises(FileNotFoundError, match="shipped tables: .*li_generic"):
        TableBackend(name="no_such_table")


def test_registry_knows_the_table_backend(li_file):
    import rft

    assert "table" in rft.list_backends()
    backend = rft.get_backend("table", path=li_file, method="cubic")
    assert isinstance(backend, TableBackend)


def test_fast_atan2_matches_libm():
    from numba import njit

    from rft.backends.table import _half_atan2

    @njit
    def run(s, c, out):
        for k in range(s.size):
            out[k] = _half_atan2(s[k], c[k])

    rng = np.random.default_rng(8)
    angles = np.r_[rng.uniform(-math.pi / 2, math.pi / 2, 100000), 0.0, -0.0, 1e-300,
                   math.pi / 4, -math.pi / 4, math.atan(0.66), math.pi / 2, -math.pi / 2]
    s, c = np.sin(angles), np.abs(np.cos(angles))
    c[-2:] = 0.0
    s = np.r_[s, 0.0, 3.0]
    c = np.r_[c, 0.0, 4.0]  # atan2(0, 0) = 0 as in libm; unnormalised inputs
    out = np.empty_like(s)
    run(s, c, out)
    np.testing.assert_allclose(out, np.arctan2(s, c), rtol=0, atol=4.5e-16)


@pytest.mark.parametrize("method", ["linear", "cubic"])
def test_beta_sign_cut_takes_the_mean_of_both_sides(random_file, method):
    """Normals perpendicular to the horizontal motion (n_r = 0): the mean of the table at beta
    and -beta, as li2013 does, whatever the rounding of n_r."""
    import naive_backends as naive
    from rft.angles import on_beta_cut

    backend = TableBackend(random_file[0], method=method)
    n, v = naive.cut_elements()
    assert np.all(on_beta_cut(n, v))
    got = backend.alpha(n, v)
    np.testing.assert_allclose(got, alpha_reference(n, v, backend.rfp), rtol=0, atol=1e-9 * 1e5)
    sides = [backend.alpha(naive.off_the_cut(n, v, s * 1e-9), v) for s in (1.0, -1.0)]
    assert np.abs(sides[0] - sides[1]).max() > 1e3  # rough data: a jump across the cut
    np.testing.assert_allclose(got, 0.5 * (sides[0] + sides[1]), rtol=0, atol=1e-3)
    for shift in (1e-17, -1e-17):
        np.testing.assert_allclose(backend.alpha(naive.off_the_cut(n, v, shift), v), got,
                                   rtol=0, atol=1e-9)
