"""3D tables (a psi axis): layout, round trip, validation; 2D tables unchanged beside them."""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import h5py
import numpy as np
import pytest

from _table_helpers import MEDIUM, li_table, rft3d_table
from rft.tables.schema import (
    DONE, FAILED, PENDING, TableError, TableWriter, angle_grid, create_table, psi_grid,
    read_table, save_table, write_table)

SHIPPED = Path(__file__).resolve().parent.parent / "tables" / "glass_beads_lp.h5"


@pytest.fixture
def table3d(tmp_path):
    path = tmp_path / "t3.h5"
    rft3d_table(path, step=45.0, psi_step=45.0)
    return path


def test_psi_grid():
    assert np.allclose(np.degrees(psi_grid(30)), [0, 30, 60, 90])
    for bad in (0, -15, 40, float("nan")):
        with pytest.raises(ValueError, match="divides 90"):
            psi_grid(bad)


def test_round_trip(table3d):
    t = read_table(table3d, require_complete=True)
    assert t.is3d and t.shape == (5, 5, 3) and t.components == ("x", "y", "z")
    assert [name for name, _ in t.axes] == ["beta", "gamma", "psi"]
    assert np.allclose(np.degrees(t.psi), [0, 45, 90])
    assert t.alpha.shape == (5, 5, 3, 3) and t.stderr.shape == (5, 5, 3, 3)
    assert t.complete and t.counts["done"] == 75
    with h5py.File(table3d) as f:
        assert f["psi"].attrs["units"] == "rad" and f["psi"].fletcher32
        assert f["alpha"].chunks == (1, 5, 3, 3) and f["status"].chunks == (1, 5, 3)
        assert [c.decode() if isinstance(c, bytes) else c for c in f["component"][()]] == \
            ["x", "y", "z"]
    text = t.summary()
    assert "beta 5 x gamma 5 x psi 3" in text and "alpha_y" in text and "valid       yes" in text


def test_xarray_names_the_psi_axis(table3d):
    xr = pytest.importorskip("xarray")
    pytest.importorskip("h5netcdf")
    t = read_table(table3d)
    with xr.open_dataset(table3d, engine="h5netcdf") as ds:
        assert ds["alpha"].dims == ("beta", "gamma", "psi", "component")
        assert ds["status"].dims == ("beta", "gamma", "psi")
        value = ds["alpha"].sel(beta=t.beta[3], gamma=t.gamma[1], psi=t.psi[1], component="y")
        assert float(value) == t.alpha[3, 1, 1, 1]


def test_writer_takes_three_indices_and_three_components(tmp_path):
    path = tmp_path / "w.h5"
    beta, gamma = angle_grid(45, 45)
    create_table(path, beta, gamma, psi=psi_grid(45), medium=MEDIUM, settings={})
    with TableWriter(path) as w:
        w.done(1, 2, 1, alpha=(1.0, -0.5, 2.0), stderr=(0.1, 0.2, 0.3), wall_time=4.0)
        w.done(1, 2, 2, alpha=(1.0, 0.5, 2.0), derived=True)
        w.failed(0, 0, 0, error="RuntimeError: diverged")
        with pytest.raises(IndexError, match="needs 3 indices"):
            w.done(1, 2, alpha=(1.0, 0.0, 2.0))
        with pytest.raises(ValueError, match="3 finite alpha components"):
            w.done(1, 2, 0, alpha=(1.0, 2.0))
    t = read_table(path)
    assert t.status[1, 2, 1] == DONE and t.status[0, 0, 0] == FAILED
    assert t.status[1, 2, 0] == PENDING
    assert t.alpha[1, 2, 1].tolist() == [1.0, -0.5, 2.0]
    assert t.attempts[1, 2, 1] == 1 and t.attempts[1, 2, 2] == 0  # derived: no attempt
    assert np.isnan(t.stderr[1, 2, 2]).all() and np.isnan(t.alpha[0, 0, 0]).all()
    assert "1 done cases derived by symmetry" in t.summary()


def test_nan_in_a_done_case_is_named_with_its_psi(table3d):
    with h5py.File(table3d, "r+") as f:
        f["alpha"][1, 2, 2, 1] = np.nan
    with pytest.raises(TableError, match=r"NaN or infinite alpha at \(beta, gamma, psi\) = "
                                         r"\(-45, 0, 90\) deg"):
        read_table(table3d)


@pytest.mark.parametrize("name, shape", [("alpha", (5, 5, 3, 2)), ("alpha", (5, 5, 3)),
                                         ("status", (5, 5)), ("wall_time", (5, 5, 4))])
def test_wrong_shapes_are_named(table3d, name, shape):
    with h5py.File(table3d, "r+") as f:
        del f[name]
        f[name] = np.zeros(shape, dtype="i1" if name == "status" else float)
    for validate in (True, False):
        with pytest.raises(TableError, match=rf"{name} has shape \({', '.join(map(str, shape))}"
                                             rf".*expected .* \(beta, gamma, psi"):
            read_table(table3d, validate=validate)


def test_a_2d_component_axis_in_a_3d_table_is_refused(table3d):
    with h5py.File(table3d, "r+") as f:
        del f["component"]
        f["component"] = np.array(["x", "z"], dtype=h5py.string_dtype())
    with pytest.raises(TableError, match=r"component axis is \['x', 'z'\], expected "
                                         r"\['x', 'y', 'z'\] for a 3D table"):
        read_table(table3d)


@pytest.mark.parametrize("axis, match", [
    (np.linspace(0, 90, 3), "radians"),                         # degrees
    (np.radians([10, 45, 90]), r"expected \[0, 90\] or \[-90, 90\]"),
    (np.radians([0, 60, 45]), "strictly increasing")])
def test_bad_psi_axes_are_refused(table3d, axis, match):
    with h5py.File(table3d, "r+") as f:
        f["psi"][...] = axis
    with pytest.raises(TableError, match=match):
        read_table(table3d)


def test_create_refuses_a_bad_psi_axis(tmp_path):
    beta, gamma = angle_grid(45, 45)
    with pytest.raises(ValueError, match="psi covers"):
        create_table(tmp_path / "x.h5", beta, gamma, psi=np.radians([0, 45]), medium=MEDIUM,
                     settings={})
    with pytest.raises(ValueError, match=r"shape \(5, 5, 3, 3\) \(beta, gamma, psi, component\)"):
        write_table(tmp_path / "y.h5", beta, gamma, np.zeros((5, 5, 3, 2)), psi=psi_grid(45),
                    medium=MEDIUM, settings={})


def test_flipped_bytes_of_a_3d_table_are_refused(table3d):
    with h5py.File(table3d, "r") as f:
        offset = f["alpha"].id.get_chunk_info(2).byte_offset
    data = bytearray(table3d.read_bytes())
    data[offset + 40] ^= 0x01
    table3d.write_bytes(bytes(data))
    with pytest.raises(TableError, match="checksum"):
        read_table(table3d)


def test_a_flipped_sign_is_refused_in_3d(table3d):
    with h5py.File(table3d, "r+") as f:
        f["alpha"][..., 2] = -f["alpha"][..., 2]
    with pytest.raises(TableError, match="not dissipative"):
        read_table(table3d)


def test_save_table_keeps_the_psi_axis_and_extras(table3d, tmp_path):
    t = read_table(table3d)
    t.extra["raw_alpha"] = t.alpha * 1.01
    save_table(t, tmp_path / "copy.h5")
    back = read_table(tmp_path / "copy.h5")
    assert back.is3d and np.array_equal(back.psi, t.psi) and np.array_equal(back.alpha, t.alpha)
    assert np.array_equal(back.extra["raw_alpha"], t.extra["raw_alpha"])


@pytest.mark.parametrize("tool", ["fit", "plot", "compare", "symmetrize"])
def test_2d_tools_refuse_a_3d_table(table3d, tool):
    from rft.tables import compare, fit, plot, symmetry

    call = {"fit": fit.fit_fourier, "plot": plot.plot_table, "compare": compare.compare_with_li,
            "symmetrize": symmetry.symmetrize}[tool]
    with pytest.raises(TableError, match="works on 2D tables.*3D table with a psi axis"):
        call(read_table(table3d))


def test_2d_tables_read_as_before(tmp_path):
    """A 2D table has no psi axis; reading it (and making a backend of it) changes no byte."""
    from rft.backends.table import TableBackend

    path = tmp_path / "li.h5"
    li_table(path, step=30.0)
    for file in (path, SHIPPED):
        before = hashlib.sha256(file.read_bytes()).hexdigest()
        t = read_table(file)
        assert not t.is3d and t.psi is None and t.components == ("x", "z")
        assert t.alpha.shape == t.shape + (2,) and len(t.shape) == 2
        backend = TableBackend(file)
        assert len(backend.rfp(0.0, math.pi / 2)) == 2
        with pytest.raises(ValueError, match="2D table"):
            backend.rfp(0.0, 0.5, psi=0.1)
        assert hashlib.sha256(file.read_bytes()).hexdigest() == before
