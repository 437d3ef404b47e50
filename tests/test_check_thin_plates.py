"""Checker bodies follow the table's plates: zero-thickness wings with the field contact.

A table records its plates' thickness and the solver's contact model in its settings; thickness
None is the solver's default for that contact model (0 with the field contact, 2.5 cells with the
node contact), and a table without a contact model predates the field contact (node).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from _table_helpers import li_table
from solvers.check.cli import build_cases, build_parser, table_resolution

TABLE_LENGTH, TABLE_CELLS = 0.06, 12  # dx = 5 mm, the tests' small grid


def _table(tmp_path, name, **settings):
    path = tmp_path / f"{name}.h5"
    li_table(path, step=15.0, settings={"length": TABLE_LENGTH,
                                        "cells_per_length": TABLE_CELLS, **settings})
    return str(path)


def _resolved(*argv):
    args = build_parser().parse_args(["run", "--medium", "granular", *argv])
    table_resolution(args)
    return args


@pytest.mark.parametrize("settings, thickness_cells, contact", [
    ({"thickness": None, "contact_model": "field"}, 0.0, "field"),   # the remade table
    ({"thickness": None, "contact_model": "node"}, 2.5, "node"),
    ({"thickness": None}, 2.5, "node"),                               # before the field contact
    ({"thickness": 0.0075, "contact_model": "field"}, 1.5, "field"),  # recorded: as recorded
])
def test_wings_follow_the_table(tmp_path, settings, thickness_cells, contact):
    args = _resolved("--table", _table(tmp_path, "t", **settings))
    dx = TABLE_LENGTH / TABLE_CELLS
    assert args.dx == pytest.approx(dx)
    assert args.thickness == pytest.approx(thickness_cells * dx, abs=1e-15)
    assert args.contact_model == contact


def test_explicit_thickness_and_contact_model_win(tmp_path):
    path = _table(tmp_path, "t", thickness=None, contact_model="field")
    args = _resolved("--table", path, "--thickness", "0.004", "--contact-model", "node")
    assert args.thickness == 0.004 and args.contact_model == "node"
    args = _resolved("--table", path, "--thickness", "0")
    assert args.thickness == 0.0
    args = _resolved()  # no table: the solver's defaults
    assert (args.dx, args.thickness, args.contact_model) == (0.005, 0.0, "field")


def test_zero_thickness_wings_are_segments(tmp_path):
    from solvers.plasticity.shapes import Segment

    args = _resolved("--table", _table(tmp_path, "t", thickness=None, contact_model="field"),
                     "--phi-step", "90")
    for shape in ("v135", "flat"):
        built = build_cases(shape, "granular", args)
        assert len(built) == 4
        for case in built:
            assert all(isinstance(p.geometry, Segment) for p in case.parts)
            assert case.parameters["thickness_m"] == 0.0
            ends = [np.array([p.geometry.start, p.geometry.end]) for p in case.parts]
            lengths = [np.linalg.norm(e[1] - e[0]) for e in ends]
            assert lengths == pytest.approx([args.length] * 2)
            # the two wings meet at the crease
            gaps = [np.linalg.norm(a - b) for a in ends[0] for b in ends[1]]
            assert min(gaps) < 1e-12


def test_node_contact_refuses_zero_thickness_wings():
    from solvers.check import cases
    from solvers.check.media import GranularMedium
    from solvers.plasticity import InputError

    medium = GranularMedium(dx=0.005, travel=0.005, margin=0.6, threads=1, contact_model="node")
    case = cases.plane_v(135.0, 0.0, length=0.02, thickness=0.0, depth=0.03)
    with pytest.raises(InputError, match="under 2 cells"):
        medium.simulate(case.parts, case.motion)


# The MPM runs in a child process with one numba thread (see tests/test_check.py: the solver's
# parallel kernels spend most of a tiny case waiting for their thread pool).
RUN_SCRIPT = """
import json, sys
from solvers.check.checker import check_case
from solvers.check.cli import build_cases, build_parser, granular_medium, table_resolution

args = build_parser().parse_args(["run", "--medium", "granular", "--table", sys.argv[1],
                                  "--phi-step", "360", "--travel", "0.005", "--margin", "0.6",
                                  "--length", "0.02", "--depth", "0.03", "--threads", "1"])
table_resolution(args)
medium = granular_medium(args)
out = {}
for shape in ("v135", "flat"):
    (case,) = build_cases(shape, "granular", args)
    out[shape] = check_case(case, medium).as_dict()
print(json.dumps(out))
"""


@pytest.fixture(scope="module")
def thin_runs(tmp_path_factory):
    path = _table(tmp_path_factory.mktemp("thin"), "field", thickness=None,
                  contact_model="field")
    env = {**os.environ, "NUMBA_NUM_THREADS": "1"}
    done = subprocess.run([sys.executable, "-c", RUN_SCRIPT, path], env=env,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("shape", ["v135", "flat"])
def test_zero_thickness_v_and_flat_pair_run_with_the_field_contact(thin_runs, shape):
    r = thin_runs[shape]
    assert r["simulation_meta"]["contact_model"] == "field"
    assert r["parameters"]["thickness_m"] == 0.0
    assert r["simulation_meta"]["dx"] == pytest.approx(TABLE_LENGTH / TABLE_CELLS)
    force = np.asarray(r["force"])
    assert np.all(np.isfinite(force)) and force[0] < 0  # drag opposes the motion along +x
    alone = np.asarray(r["part_forces_alone"])
    inside = np.asarray(r["part_forces_in_whole"])
    # each zero-thickness wing carries force, alone and in the body
    assert np.all(np.abs(alone[:, 0]) > 0.1 * abs(force[0]))
    assert np.all(np.abs(inside[:, 0]) > 0.1 * abs(force[0]))
    assert np.allclose(inside.sum(axis=0), force)  # the parts make up the whole
    assert np.isfinite(r["superposition_error"]) and r["rft_error"] is not None


def test_a_grid_limit_table_gives_the_direct_runs_its_finest_grid(tmp_path):
    from rft.tables.grid_limit import grid_limit_file

    paths = [_table(tmp_path, f"t{c}", cells_per_length=c, contact_model="field")
             for c in (6, TABLE_CELLS)]
    limit = tmp_path / "limit.h5"
    grid_limit_file(paths, limit)
    args = _resolved("--table", str(limit))
    assert args.dx == pytest.approx(TABLE_LENGTH / TABLE_CELLS)


def test_table_method_reaches_the_backend_and_the_journal_only_when_cubic(tmp_path):
    """``--table-method cubic`` interpolates the table bicubically and is a journal setting
    (its RFT forces differ); the default, linear, is not recorded, so the journals made before
    the option existed still resume."""
    from solvers.check.cli import _granular_backend, _journal

    path = _table(tmp_path, "t", thickness=None, contact_model="field")
    linear = _resolved("--table", path, "--report", str(tmp_path / "a"))
    cubic = _resolved("--table", path, "--table-method", "cubic", "--report", str(tmp_path / "b"))
    assert _granular_backend(linear)._method == "linear"
    assert _granular_backend(cubic)._method == "cubic"
    assert "table_method" not in _journal(linear, "granular").settings
    assert _journal(cubic, "granular").settings["table_method"] == "cubic"


def test_ppc_reaches_the_plane_strain_medium_and_the_journal_only_when_not_2(tmp_path):
    """``--ppc`` sets the plane-strain runs' points per cell too; the tables' 2 is not recorded
    in the journal, so the journals made before 2D took the option still resume."""
    from solvers.check.cli import _journal, granular_medium

    path = _table(tmp_path, "t", thickness=None, contact_model="field")
    two = _resolved("--table", path, "--report", str(tmp_path / "a"))
    three = _resolved("--table", path, "--ppc", "3", "--report", str(tmp_path / "b"))
    assert granular_medium(two).ppc == 2 and granular_medium(three).ppc == 3
    assert "ppc" not in _journal(two, "granular").settings
    assert _journal(three, "granular").settings["ppc"] == 3
    assert _journal(three, "granular3d").settings["ppc"] == 3  # a 3D key all along
