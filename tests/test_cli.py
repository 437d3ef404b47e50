"""The ``rft`` command line and the example scripts, run in-process."""

import json
import runpy
import sys
from pathlib import Path

import numpy as np
import pytest

import rft
from rft.cli import main

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
LEG = str(EXAMPLES / "c_leg.stl")


def test_force_json_matches_the_library(capsys):
    argv = ["force", LEG, "--backend", "li2013", "-p", "zeta=1e6", "--position", "0", "0", "0",
            "--velocity", "0.01", "0", "-0.01", "--angular-velocity", "0", "2", "0", "--json"]
    assert main(argv) == 0
    printed = json.loads(capsys.readouterr().out)
    expected = rft.wrench(rft.Body(LEG), rft.get_backend("li2013", zeta=1e6), position=(0, 0, 0),
                          rotation=None, velocity=(0.01, 0, -0.01), angular_velocity=(0, 2, 0))
    assert np.allclose(printed["force"], expected.force)
    assert np.allclose(printed["torque"], expected.torque)
    assert printed["backend"]["name"] == "li2013"


def test_force_with_quaternion_equals_matrix(capsys):
    common = ["force", LEG, "--position", "0", "0", "0.01", "--velocity", "0.01", "0", "-0.01",
              "--json"]
    quarter_turn = ["--quaternion", str(np.cos(np.pi / 8)), "0", str(np.sin(np.pi / 8)), "0"]
    c, s = np.cos(np.pi / 4), np.sin(np.pi / 4)
    matrix = ["--rotation", *map(str, [c, 0, s, 0, 1, 0, -s, 0, c])]
    main(common + quarter_turn)
    by_quaternion = json.loads(capsys.readouterr().out)
    main(common + matrix)
    by_matrix = json.loads(capsys.readouterr().out)
    assert np.allclose(by_quaternion["force"], by_matrix["force"])
    assert np.abs(by_matrix["force"]).max() > 0


def test_errors_are_one_clear_line(capsys):
    rc = main(["force", LEG, "--backend", "nope", "--position", "0", "0", "0",
               "--velocity", "0", "0", "-1"])
    err = capsys.readouterr().err
    assert rc == 2 and "unknown backend 'nope'" in err and "li2013" in err
    rc = main(["force", "missing.stl", "--position", "0", "0", "0", "--velocity", "0", "0", "-1"])
    assert rc == 2 and "missing.stl" in capsys.readouterr().err


def test_backends_lists_builtins(capsys):
    assert main(["backends"]) == 0
    out = capsys.readouterr().out
    for name in ("li2013", "rft3d", "dynamic", "table"):
        assert name in out


def test_demo_writes_results(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path)]) == 0
    results = json.loads((tmp_path / "demo.json").read_text())
    force = np.array(results["plate"]["force_N"])
    depth = np.array(results["plate"]["depth_m"])
    # RFT: once the plate is under (from 1 cm on), its force grows linearly with depth.
    slope = np.polyfit(depth[1:], force[1:, 2], 1)
    assert np.allclose(force[1:, 2], np.polyval(slope, depth[1:]), rtol=1e-9)
    assert slope[0] > 0


@pytest.mark.parametrize("script, args", [
    ("gait_cycle.py", ["--steps", "48"]),
    ("shape_force_query.py", ["--out", "OUT"]),
])
def test_examples_run(script, args, tmp_path, monkeypatch, capsys):
    args = [str(tmp_path / "plot.png") if a == "OUT" else a for a in args]
    monkeypatch.setattr(sys, "argv", [script, *args])
    runpy.run_path(str(EXAMPLES / script), run_name="__main__")
    assert "N" in capsys.readouterr().out


def test_tables_subcommand_is_delegated(capsys):
    assert main(["tables", "list"]) == 0
    with pytest.raises(SystemExit) as exit_info:
        main(["tables", "--help"])
    assert exit_info.value.code == 0
    assert "generate" in capsys.readouterr().out
