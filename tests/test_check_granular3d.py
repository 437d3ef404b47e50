"""The checker's 3D granular medium: the 3D plasticity solver driven on trimesh parts
(solvers.check.granular3d), at CI size (one point per cell, 2-4 cells per plate side)."""

import json

import numpy as np
import pytest

pytest.importorskip("trimesh")
pytest.importorskip("numba")

from solvers.check import cases  # noqa: E402
from solvers.check.granular3d import PlasticitySolver3D, shapes_from_meshes  # noqa: E402
from solvers.check.types import Motion  # noqa: E402
from solvers.plasticity import GLASS_BEADS, InputError, rotation_xz, rotation_z  # noqa: E402
from solvers.plasticity.shapes3d import plate_from_mesh  # noqa: E402
from solvers.stokes.meshes import rectangle, square_plate  # noqa: E402

# CI grids are 2-4 cells a side, under rfp's minimum: the driver says so, as it should
pytestmark = pytest.mark.filterwarnings("ignore:.*cells per plate side:UserWarning")


def _placed(mesh, rotation, centre):
    out = mesh.copy()
    out.vertices = np.asarray(centre) + out.vertices @ np.asarray(rotation).T
    return out


def _box_corners(box):
    return {tuple(np.round(c, 12)) for c in box.corners()}


@pytest.mark.parametrize("beta", [0.0, np.radians(30.0), np.radians(-60.0)])
def test_plate_from_mesh_recovers_a_turned_plate(beta):
    """A rectangle turned by rotation_xz(beta) (the frame of rfp3d's plate) comes back as that
    box: same size, centre and rotation; turned out of plane as well, the same corners."""
    rot = rotation_xz(beta)
    box = plate_from_mesh(_placed(rectangle(0.04, 0.03, 3, 2), rot, (0.1, 0.2, -0.3)),
                          part="wing", origin=(0.1, 0.2, -0.25))
    assert box.part == "wing" and box.size == pytest.approx((0.04, 0.03, 0.0), abs=1e-15)
    np.testing.assert_allclose(box.rotation, rot, atol=1e-14)
    np.testing.assert_allclose(box.centre, (0.0, 0.0, -0.05), atol=1e-15)
    turned = rotation_z(np.radians(25.0)) @ rot
    again = plate_from_mesh(_placed(rectangle(0.04, 0.03, 3, 2), turned, (0.0, 0.0, 0.0)))
    expected = [turned @ (sx * 0.02, sy * 0.015, 0.0) for sx in (-1, 1) for sy in (-1, 1)]
    assert _box_corners(again) == {tuple(np.round(c, 12)) for c in expected}


def test_plate_from_mesh_rejects_what_is_not_a_flat_rectangle():
    import trimesh

    bent = trimesh.util.concatenate(cases.v_3d(135.0, 0.0, n=1).parts[0].geometry,
                                    cases.v_3d(135.0, 0.0, n=1).parts[1].geometry)
    with pytest.raises(InputError, match="not a flat plate"):
        plate_from_mesh(bent, part="V")
    triangle = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], process=False)
    with pytest.raises(InputError, match="not a filled rectangle"):
        plate_from_mesh(triangle)
    closed = trimesh.creation.box((0.02, 0.02, 0.02))
    assert type(shapes_from_meshes([closed], (0.0, 0.0, 0.0))[0]).__name__ == "Mesh3D"


def test_driver_input_checks():
    plate = square_plate(0.03, 1)
    solver = PlasticitySolver3D(cells_per_side=2, ppc=1, threads=1)
    with pytest.raises(InputError, match="buried"):
        solver([_placed(plate, np.eye(3), (0, 0, 0.0))], Motion((0, 0, 0.0), (0.2, 0, 0)))
    with pytest.raises(InputError, match="translation only"):
        solver([_placed(plate, np.eye(3), (0, 0, -0.1))],
               Motion((0, 0, -0.1), (0.2, 0, 0), angular_velocity=(0, 1.0, 0)))
    with pytest.raises(InputError, match="zero velocity"):
        solver([_placed(plate, np.eye(3), (0, 0, -0.1))], Motion((0, 0, -0.1), (0, 0, 0)))
    with pytest.raises(InputError, match="cells_per_side"):
        PlasticitySolver3D(cells_per_side=0)


def test_driver_gives_rfp3d_s_force_for_one_plate_in_its_bed():
    """One plate at beta = 30 deg dragged along x: the driver, given rfp3d's bed (a slab
    between smooth walls the plate spans), its start and its material, returns the force that
    rfp3d's alpha stands for, F_x = -alpha_x L B d and F_z = alpha_z L B d (depth constant).
    The driver's plate is posed from a mesh, rfp3d's built directly: the same to round-off
    (measured: -3.8079 N and 2.0656 N, relative differences 2e-16 and 0)."""
    from solvers.plasticity.case3d import rfp3d

    L, depth, beta, speed = 0.0381, 0.0762, np.radians(30.0), 0.2
    res, sim = rfp3d(beta, 0.0, length=L, depth=depth, cells_per_length=4, ppc=1, travel=0.3,
                     speed=speed, threads=1, return_simulation=True)
    bed, start = sim.bed, np.asarray(sim.intruders[0].position)
    plate_w = bed.breadth + 3.0 * bed.dx  # rfp3d's plate reaches past both walls
    world = np.array([0.0, 0.0, -depth])
    mesh = _placed(rectangle(L, plate_w, 2, 2), rotation_xz(beta), world)
    frame = {"bed": bed, "shift": start - world, "travel": 0.3 * L}
    solver = PlasticitySolver3D(material=GLASS_BEADS, ppc=1, window_start=0.4, threads=1)
    forces, errors, position, meta = solver([mesh], Motion(world, (speed, 0.0, 0.0)),
                                            frame=frame)
    area_depth = L * bed.breadth * depth
    assert meta["steps"] == res.metadata["steps"] and meta["n_points"] == res.metadata["n_points"]
    np.testing.assert_allclose(forces[0, [0, 2]], [-res.alpha_x * area_depth,
                                                   res.alpha_z * area_depth], rtol=1e-9)
    np.testing.assert_allclose(errors[0, [0, 2]], [res.stderr_x * area_depth,
                                                   res.stderr_z * area_depth], rtol=1e-9)
    assert abs(forces[0, 0]) > 10 * errors[0, 0]  # a real force
    assert position[2] == pytest.approx(-depth, abs=1e-12)
    assert position[0] == pytest.approx(np.mean(res.window) + 0.0, rel=0.05)


def _plate_down(solver, meshes, depth=0.08, frame=None):
    return solver(meshes, Motion((0.0, 0.0, -depth), (0.0, 0.0, -0.2)), frame=frame)


def test_flat_plate_pushed_down_feels_no_sideways_force_and_halves_add_up():
    """A horizontal square plate pushed down in the driver's own bed (centred in x and y): no
    sideways force by the mirror symmetries; the same plate as two halves moved as one body, in
    the same bed, gives the parts' forces that add up to the plate's force (the union's surface
    is the plate's), and the halves' own forces mirror each other in x. Measured (3 cells a
    side): F_z = 21.51 N (stderr 0.96), |F_x|, |F_y| < 1e-13 N; the halves' sum off by 3e-7 N."""
    L, depth = 0.03, 0.08
    solver = PlasticitySolver3D(material=GLASS_BEADS, cells_per_side=3, ppc=1, travel=0.3,
                                threads=1)
    whole = _placed(square_plate(L, 2), np.eye(3), (0.0, 0.0, -depth))
    f, se, _, meta = _plate_down(solver, [whole], depth)
    fz = f[0, 2]
    assert fz > 10 * se[0, 2]
    assert abs(f[0, 0]) < 1e-6 * fz and abs(f[0, 1]) < 1e-6 * fz
    halves = [_placed(rectangle(L / 2, L, 1, 2), np.eye(3), (sign * L / 4, 0.0, -depth))
              for sign in (-1, 1)]
    fh, seh, _, _ = _plate_down(solver, halves, depth, frame=meta["frame"])
    np.testing.assert_allclose(fh.sum(axis=0), f[0], rtol=0, atol=1e-6 * fz)
    np.testing.assert_allclose(fh[1], fh[0] * [-1, 1, 1], rtol=0, atol=1e-6 * fz)


def test_cli_granular3d_runs_and_resumes_from_its_journal(tmp_path, capsys, monkeypatch):
    """`rft check run --medium granular3d`: the seed's V (scaled to 3 cm plates 9 cm deep, 2
    cells a side) end to end into a report and journal; the rerun takes it from the journal."""
    from solvers.check import granular3d
    from solvers.check.cli import main

    argv = ["run", "--medium", "granular3d", "--shapes", "v135", "--phi-step", "360",
            "--alignments", "horizontal", "--plate-side", "0.03", "--centroid-depth", "0.09",
            "--cells-per-side", "2", "--ppc", "1", "--travel-sides", "0.3", "--n", "2",
            "--threads", "1", "--report", str(tmp_path)]
    assert main(argv) == 0
    first = capsys.readouterr().out
    assert "V135 horizontal phi=0" in first and "granular3d" in first
    report = (tmp_path / "report.md").read_text()
    assert "granular3d superposition" in report and "7.3 %" in report and "granular_rft 7.0 %" in report
    lines = (tmp_path / "cases.jsonl").read_text().splitlines()
    assert len(lines) == 1 and json.loads(lines[0])["settings"]["medium"] == "granular3d"
    # the V through the checker: whole body and each wing alone in the whole's bed, 3D-RFT
    case = json.loads(lines[0])["result"]
    assert case["medium"] == "granular3d" and len(case["part_forces_alone"]) == 2
    assert case["force"][0] < 0 and np.all(np.isfinite(case["force_parts"]))  # drag along -x
    assert np.isfinite(case["superposition_error"]) and np.isfinite(case["rft_error"])
    assert case["rft_meta"]["backend"]["name"] == "rft3d"
    bed = case["simulation_meta"]["frame"]["bed"]
    assert case["simulation_meta"]["bed"] == [bed["width"], bed["breadth"], bed["height"]]

    def no_runs(*args, **kwargs):
        raise AssertionError("a journalled case ran again")

    monkeypatch.setattr(granular3d.PlasticitySolver3D, "__call__", no_runs)
    assert main(argv) == 0
    again = capsys.readouterr().out
    assert again.splitlines()[0] == first.splitlines()[0]
    with pytest.raises(SystemExit, match="run the two media separately"):
        main(["run", "--medium", "granular,granular3d", "--table", "x.h5"])


def test_a_3d_table_serves_the_rft_prediction(tmp_path):
    """``--table`` with a 3D table (psi axis): a table of the rft3d plate law at 10 deg steps
    predicts the V's force as rft3d does, within its interpolation error (measured: 0.95, 3.8
    and 1.5 % of |F| for these three; 0.8-3.8 % over phi = 0, 30, 45, 135 in both alignments),
    and the CLI's medium takes it."""
    from _table_helpers import MEDIUM, rft3d_table

    from solvers.check.cli import build_parser, granular3d_medium
    from solvers.check.granular3d import plasticity_medium_3d
    from solvers.plasticity import Material

    path = tmp_path / "rft3d_10deg.h5"
    rft3d_table(path, step=10.0, psi_step=10.0)
    material = Material(mu_c=MEDIUM["mu_c"], rho_c=MEDIUM["rho_c"])
    by_table = plasticity_medium_3d(table=path, material=material)
    by_rft3d = plasticity_medium_3d(material=material)
    for alignment, phi in (("vertical", 0.0), ("vertical", 30.0), ("horizontal", 30.0)):
        case = cases.v_3d(135.0, phi, alignment=alignment, n=3, side=0.04, depth=0.12)
        table = by_table.rft_prediction(case.parts, case.motion)
        exact = by_rft3d.rft_prediction(case.parts, case.motion)
        assert table.meta["backend"]["name"] == "table" and exact.meta["backend"]["name"] == "rft3d"
        assert np.linalg.norm(table.force - exact.force) < 0.05 * np.linalg.norm(exact.force)
    args = build_parser().parse_args(["run", "--medium", "granular3d", "--table", str(path)])
    medium = granular3d_medium(args)
    assert type(medium.backend).__name__ == "TableBackend"
    assert medium.solver.material == material  # the runs take the table's medium


def test_parts_alone_get_the_whole_body_s_frame():
    """GranularMedium3D hands the whole body's frame (bed, shift, travel) back to the solver for
    each part alone; a solver without one (three return values) is called as before."""
    from solvers.check import check_case
    from solvers.check.media import GranularMedium3D

    calls = []

    def stand_in(meshes, motion, frame=None):
        calls.append((len(meshes), frame))
        forces = np.ones((len(meshes), 3))
        return forces, 0 * forces, motion.position, {"frame": frame or {"bed": "whole's"}}

    check_case(cases.v_3d(135.0, 0.0, n=1, depth=0.5), GranularMedium3D(solver=stand_in),
               rft=False)
    assert calls == [(2, None), (1, {"bed": "whole's"}), (1, {"bed": "whole's"})]


def test_out_of_regime_runs_are_flagged():
    """A 20 cm V at the viscous cases' 1 m/s (V/sqrt(gL) = 0.71) and a grid of 3 cells a side
    get RegimeWarnings; the 4 cm plates at 0.2 m/s and 4 cells a side none."""
    from solvers.plasticity import RegimeWarning
    from solvers.check.granular3d import _warn_out_of_regime

    with pytest.warns(RegimeWarning, match="V/sqrt"):
        _warn_out_of_regime(1.0, 0.2, 4)
    with pytest.warns(RegimeWarning, match="3 cells per plate side"):
        _warn_out_of_regime(0.2, 0.04, 3)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _warn_out_of_regime(0.2, 0.04, 4)  # the reduced sweep's plates at 4 cells: in regime


def test_a_stopped_simulation_goes_on_from_its_checkpoint(tmp_path, monkeypatch):
    """The driver with ``checkpoints``: a simulation stopped in its run after a save, called
    again, goes on from the file and returns the forces of the run that never stopped, to the
    bit; its file is gone afterwards. Another body (a different key) does not take it."""
    import solvers.plasticity.checkpoint as checkpoint

    L, depth = 0.03, 0.08
    plate = [_placed(square_plate(L, 2), np.eye(3), (0.0, 0.0, -depth))]
    plain = PlasticitySolver3D(material=GLASS_BEADS, cells_per_side=3, ppc=1, travel=0.3,
                               threads=1)
    f, se, pos, meta = _plate_down(plain, plate, depth)
    saving = PlasticitySolver3D(material=GLASS_BEADS, cells_per_side=3, ppc=1, travel=0.3,
                                threads=1, checkpoints=str(tmp_path / "saves"))

    class Stop(Exception):
        pass

    class StopsOnce(checkpoint.Checkpoint):
        def __call__(self, sim):
            if sim.step_count == meta["steps"] - 30:
                self.save(sim)
                raise Stop

    monkeypatch.setattr(checkpoint, "Checkpoint", StopsOnce)
    with pytest.raises(Stop):
        _plate_down(saving, plate, depth, frame=meta["frame"])
    monkeypatch.undo()
    (saved,) = (tmp_path / "saves").iterdir()
    other = [_placed(square_plate(L, 2), np.eye(3), (0.001, 0.0, -depth))]
    assert saving._checkpoint(other, Motion((0.0, 0.0, -depth), (0.0, 0.0, -0.2)),
                              meta["frame"]).path != saved
    f2, se2, pos2, meta2 = _plate_down(saving, plate, depth, frame=meta["frame"])
    assert not saved.exists()
    np.testing.assert_array_equal(f2, f)
    np.testing.assert_array_equal(se2, se)
    np.testing.assert_array_equal(pos2, pos)
    assert meta2["steps"] == meta["steps"] and f[0, 2] > 10 * se[0, 2]


def test_the_cli_keeps_3d_checkpoints_beside_its_journal(tmp_path):
    from solvers.check.cli import build_parser, granular3d_medium

    args = build_parser().parse_args(["run", "--medium", "granular3d", "--report",
                                      str(tmp_path)])
    assert granular3d_medium(args).solver.checkpoints == f"{tmp_path}/cases.jsonl.checkpoints"
    args = build_parser().parse_args(["run", "--medium", "granular3d"])
    assert granular3d_medium(args).solver.checkpoints is None
