"""Checker (solvers.check): API, plane-strain RFT through the 3D engine, viscous path, reports.

Small, fast cases; the MPM ones use a tiny grid.
"""

import json

import numpy as np
import pytest

import rft
from solvers.check import cases
from solvers.check.checker import Case, check_case, summarise
from solvers.check.media import GranularMedium, ViscousMedium
from solvers.check.strip import outline_segments, plane_strain_rft, strip_mesh
from solvers.check.types import Motion, Part

ZETA = 4.36e5  # N/m^3, the li2013 scale of solvers.sweep.synthetic.default_zeta for glass beads


@pytest.fixture(scope="module")
def li2013():
    return rft.get_backend("li2013", zeta=ZETA)


@pytest.fixture(scope="module")
def li2013_table(tmp_path_factory):
    """A 15-degree table from the li2013 stand-in case function (no MPM), and its zeta."""
    pytest.importorskip("dask.distributed")
    from solvers.sweep import generate
    from solvers.sweep.synthetic import li2013_case

    path = tmp_path_factory.mktemp("tables") / "li2013.h5"
    generate(path, mu_c=0.38, rho_c=1638.0, g=9.81, beta_step=15, gamma_step=15,
             settings={"zeta": ZETA}, case_function=li2013_case, workers=1, processes=False,
             progress=False)
    return rft.get_backend("table", path=str(path))


# --------------------------------------------------------------------------- plane-strain RFT

def test_strip_normals_are_in_plane_and_outward():
    from solvers.plasticity import Circle

    start, end, _ = outline_segments([Circle(0.02)])
    mesh = strip_mesh(start, end)
    normals = mesh.face_normals
    assert np.allclose(normals[:, 1], 0.0)
    centres = mesh.triangles_center[:, [0, 2]]
    assert np.all(np.einsum("ij,ij->i", normals[:, [0, 2]], centres) > 0)


def test_plate_force_per_width_matches_the_law(li2013):
    """A thin horizontal plate sinking: F_z = alpha_z(0, 90) L d (plus its thin ends)."""
    from solvers.plasticity import Plate
    from rft.backends.li2013 import rfp

    length, thickness, depth = 0.04, 1e-4, 0.1
    p = plane_strain_rft([Plate(length, thickness)], Motion((0.0, -depth), (0.0, -0.1)), li2013)
    alpha_z = ZETA * rfp(0.0, np.pi / 2)[1]
    assert p.force[1] == pytest.approx(alpha_z * length * (depth + thickness / 2), rel=1e-3)
    assert abs(p.force[0]) < 1e-6 * p.force[1]


def test_width_does_not_matter(li2013):
    from solvers.plasticity import Polygon

    shape = [Polygon([(0.02, 0), (0, 0.02), (-0.02, 0), (0, -0.02)])]
    motion = Motion((0.0, -0.08), (0.1, -0.05))
    a = plane_strain_rft(shape, motion, li2013, width=1.0).force
    b = plane_strain_rft(shape, motion, li2013, width=0.01).force
    assert np.allclose(a, b, rtol=1e-9)


def test_table_from_li2013_case_reproduces_li2013(li2013, li2013_table):
    """The RFT path through a solver-format table equals li2013 directly (grid-point angles)."""
    for case in (cases.diamond(direction_deg=-90.0), cases.diamond(direction_deg=0.0),
                 cases.plane_v(135.0, 22.5), cases.plane_v(180.0, 90.0)):  # wings on the grid
        a = plane_strain_rft([p.geometry for p in case.parts], case.motion, li2013_table)
        b = plane_strain_rft([p.geometry for p in case.parts], case.motion, li2013)
        assert np.allclose(a.force, b.force, rtol=1e-6, atol=1e-9 * np.abs(b.force).max())


def test_circle_rft_close_to_li2013_with_table(li2013, li2013_table):
    """Off-grid angles (a circle): linear table interpolation within a few percent."""
    case = cases.circle(direction_deg=-45.0)
    a = plane_strain_rft([case.parts[0].geometry], case.motion, li2013_table).force
    b = plane_strain_rft([case.parts[0].geometry], case.motion, li2013).force
    assert np.linalg.norm(a - b) / np.linalg.norm(b) < 0.03


def test_shadowed_wing_is_flagged(li2013):
    """V leading with its apex: both wings lead; turned side-on, one wing shadows the other."""
    open_v = cases.plane_v(135.0, 0.0)
    assert open_v.all_leading
    p = plane_strain_rft([q.geometry for q in open_v.parts], open_v.motion, li2013)
    assert np.all(p.shadowed_fraction < 0.05)
    side_on = cases.plane_v(135.0, 90.0)
    assert not side_on.all_leading
    p = plane_strain_rft([q.geometry for q in side_on.parts], side_on.motion, li2013)
    assert p.shadowed_fraction.max() > 0.5


def test_v_convention_matches_stokes_meshes():
    from solvers.stokes.meshes import v_intruder

    for phi in (0.0, 30.0, 200.0):
        wings = v_intruder(0.2, 135.0, phi, "vertical", n=2)
        d = cases.wing_directions(135.0, phi)
        for wing, direction in zip(wings, d):
            xz = wing.vertices[:, [0, 2]]
            span = xz[np.argmax(xz @ direction)] - xz[np.argmin(xz @ direction)]
            assert np.allclose(span / np.linalg.norm(span), direction, atol=1e-9)


# --------------------------------------------------------------------------- viscous

@pytest.fixture(scope="module")
def viscous():
    return ViscousMedium(eta=15.0)


def test_viscous_one_part_has_zero_superposition_error(viscous):
    case = cases.viscous_v(135.0, 0.0, n=3)
    single = Case("one wing", case.parts[:1], case.motion)
    result = check_case(single, viscous, rerun_single=True)  # a real second solve, alone
    assert result.superposition_error <= 1e-12


def test_viscous_far_apart_parts_add(viscous):
    """Two plates 40 sides apart: interaction ~ a/d (the Stokes engineer's decay bound)."""
    from solvers.stokes.meshes import square_plate

    side, gap = 0.05, 2.0
    a, b = square_plate(side, 3), square_plate(side, 3)
    a.apply_translation((-gap / 2, 0, 0))
    b.apply_translation((gap / 2, 0, 0))
    case = Case("far apart", [Part("a", a), Part("b", b)], Motion((0, 0, 0), (0, 0, 1.0)))
    result = check_case(case, viscous)
    # regularised-Stokeslet interaction of two plates ~ (3/4) (effective radius / d)
    assert result.superposition_error < 0.03


def test_viscous_v_superposition_as_stokes_study(viscous):
    """The checker reproduces solvers.stokes.superposition_test for the seed's V."""
    from solvers.stokes import superposition_test

    case = cases.viscous_v(135.0, 45.0, n=3, depth=0.0)
    mine = check_case(case, viscous)
    ref = superposition_test([p.geometry for p in case.parts], case.motion.velocity, eta=15.0,
                             origin=case.motion.position)
    assert mine.superposition_error == pytest.approx(ref.error, rel=1e-9)
    assert mine.all_leading


def test_viscous_rft_is_exact_for_its_own_patch():
    """A lambda-patch alone: viscous RFT with that patch's coefficients is exact (broadside)."""
    from solvers.stokes.meshes import square_plate
    from solvers.stokes.studies.plate_scaling import LAMBDA

    plate = square_plate(LAMBDA, 4)
    case = Case("patch", [Part("p", plate)], Motion((0, 0, 0), (0, 0, 1.0)))
    result = check_case(case, ViscousMedium(eta=15.0))
    assert result.rft_error < 0.01  # the study's patch has the same mesh (4 x 4 cells)


# --------------------------------------------------------------------------- granular (MPM)

# The MPM cases run in a child process with one numba thread: on a shared 2-core machine the
# solver's parallel kernels spend most of a tiny case waiting for their thread pool (measured
# 2.2 s against 0.17 s for the same case).
GRANULAR_SCRIPT = """
import json, numpy as np, rft
from solvers.check.checker import Case, check_case
from solvers.check.media import GranularMedium
from solvers.check.types import Motion, Part
from solvers.plasticity import Circle

medium = GranularMedium(dx=0.005, travel=0.005, margin=0.6, threads=1, perimeter_bins=16,
                        backend=rft.get_backend("li2013", zeta=%(zeta)r))
one = check_case(Case("disc", [Part("disc", Circle(0.006))],
                      Motion((0.0, -0.025), (0.2, 0.0))), medium, rerun_single=True)
medium.perimeter_bins = 0
parts = [Part("left", Circle(0.006, centre=(-0.05, 0.0))),
         Part("right", Circle(0.006, centre=(0.05, 0.0)))]
two = check_case(Case("two discs", parts, Motion((0.0, -0.025), (0.0, -0.2))), medium, rft=False)
print(json.dumps({"one": one.as_dict(), "two": two.as_dict(),
                  "two_noise": float(np.linalg.norm(two.whole.stderr.sum(axis=0)) + sum(
                      np.linalg.norm(a.stderr) for a in two.alone))}))
"""


@pytest.fixture(scope="module")
def granular_runs():
    import os
    import subprocess
    import sys

    env = {**os.environ, "NUMBA_NUM_THREADS": "1"}
    done = subprocess.run([sys.executable, "-c", GRANULAR_SCRIPT % {"zeta": ZETA}], env=env,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_granular_one_part_has_zero_superposition_error(granular_runs):
    one = granular_runs["one"]
    assert one["superposition_error"] <= 1e-12  # the disc simulated alone, again, in its bed
    assert one["force"][0] < 0  # drag opposes the motion
    assert one["rft_error"] is not None


def test_granular_perimeter_traction_sums_to_the_force(granular_runs):
    one = granular_runs["one"]
    per = one["perimeter"]
    total = np.sum(np.asarray(per["traction"]) * np.asarray(per["bin_length"])[:, None], axis=0)
    # the bins hold every step of the window, the part force its 10-step records: ~1 % apart
    assert np.allclose(total, one["force"], rtol=0.03, atol=0.03 * np.linalg.norm(one["force"]))


def test_granular_far_apart_parts_add(granular_runs):
    """Two discs far apart in one bed: the parts alone add up to the whole within the noise."""
    two = granular_runs["two"]
    diff = np.linalg.norm(np.subtract(two["force"], two["force_parts"]))
    assert diff <= max(3 * granular_runs["two_noise"], 0.02 * np.linalg.norm(two["force"]))


# --------------------------------------------------------------------------- reports

def test_report_files_parse(tmp_path, viscous, li2013):
    from solvers.check.report import write_report

    results = [check_case(c, viscous) for c in cases.viscous_v_sweep(135.0, [0.0, 90.0], n=2)]
    circle = cases.circle(direction_deg=-90.0)
    fake = _rft_only_result(circle, li2013)
    paths = write_report({"V 135 deg": {"viscous": results}, "circle": {"granular": [fake]}},
                         tmp_path / "report")
    data = json.loads((tmp_path / "report" / "results.json").read_text())
    assert data["sections"]["V 135 deg"]["viscous"][1]["all_leading"] is False
    assert data["summaries"]["V 135 deg"]["viscous"]["cases"] == 2
    text = (tmp_path / "report" / "report.md").read_text()
    assert "| V 135 deg |" in text
    assert len(paths["plots"]) == 2
    for p in paths["plots"]:
        assert open(p, "rb").read(8) == b"\x89PNG\r\n\x1a\n"


def _rft_only_result(case, backend):
    """A CaseResult whose 'simulation' is RFT itself (for report plumbing without MPM)."""
    from solvers.check.types import CaseResult, SimulatedForces

    p = plane_strain_rft([q.geometry for q in case.parts], case.motion, backend)
    sim = SimulatedForces(p.part_forces, np.zeros_like(p.part_forces), case.motion.position)
    alone = [SimulatedForces(f[None], np.zeros((1, 2)), case.motion.position)
             for f in p.part_forces]
    return CaseResult(case.name, "granular", case.motion, [q.name for q in case.parts], sim,
                      alone, p, True, case.parameters)


def test_summary_with_and_without_grey_cases(viscous):
    results = [check_case(c, viscous) for c in cases.viscous_v_sweep(135.0, [0.0, 90.0], n=2)]
    s = summarise(results)
    assert s["cases"] == 2 and s["cases_all_leading"] == 1
    assert s["superposition_error_all_leading"] == pytest.approx(results[0].superposition_error)


def test_results_json_round_trip(tmp_path, viscous):
    from solvers.check.report import write_report
    from solvers.check.types import case_result_from_dict

    results = [check_case(c, viscous) for c in cases.viscous_v_sweep(180.0, [30.0], n=2)]
    write_report({"flat 180 deg": {"viscous": results}}, tmp_path, plots=False)
    data = json.loads((tmp_path / "results.json").read_text())
    back = case_result_from_dict(data["sections"]["flat 180 deg"]["viscous"][0])
    assert back.superposition_error == pytest.approx(results[0].superposition_error)
    assert back.rft_error == pytest.approx(results[0].rft_error)


def test_cli_run_and_merge(tmp_path, capsys):
    from solvers.check.cli import main

    assert main(["run", "--medium", "viscous", "--shapes", "v135", "--phi-step", "180",
                 "--n", "2", "--report", str(tmp_path / "a")]) == 0
    assert "superposition" in capsys.readouterr().out
    assert main(["merge", str(tmp_path / "a" / "results.json"),
                 "--report", str(tmp_path / "b")]) == 0
    merged = json.loads((tmp_path / "b" / "results.json").read_text())
    assert merged["summaries"]["V 135 deg"]["viscous"]["cases"] == 2
    # a second run of the same shape and medium (another alignment) joins the first's cases
    assert main(["run", "--medium", "viscous", "--shapes", "v135", "--phi-step", "180",
                 "--n", "2", "--alignment", "horizontal", "--report", str(tmp_path / "c")]) == 0
    assert main(["merge", str(tmp_path / "a" / "results.json"), str(tmp_path / "c" / "results.json"),
                 "--report", str(tmp_path / "d")]) == 0
    merged = json.loads((tmp_path / "d" / "results.json").read_text())
    assert merged["summaries"]["V 135 deg"]["viscous"]["cases"] == 4
    with pytest.raises(SystemExit, match="V135 vertical phi=0.*more than one"):
        main(["merge", str(tmp_path / "a" / "results.json"), str(tmp_path / "b" / "results.json"),
              "--report", str(tmp_path / "e")])


def test_viscous_hoe_scaling_from_the_stokes_study():
    from solvers.check.scaling import viscous_hoe_scaling

    s = viscous_hoe_scaling()
    direct, rft_ = s["viscous (3D Stokes, square hoe)"], s["viscous RFT (patch 0.01 m)"]
    assert direct["exponent"] == pytest.approx(1.0, abs=0.02)
    assert rft_["exponent"] == pytest.approx(2.0, abs=1e-6)


def test_granular_3d_medium_interface_with_a_stand_in_solver(li2013):
    """The 3D granular medium: any solver function plugs in; here 3D RFT stands in for it,
    so superposition fails only through shadowing and RFT is exact."""
    from solvers.check.media import GranularMedium3D
    from solvers.check.viscous import mesh_rft

    def stand_in(meshes, motion):
        # the meshes are already in the world frame: identity pose, the body's velocity
        forces = mesh_rft(meshes, Motion(np.zeros(3), motion.velocity), li2013).part_forces
        return forces, np.zeros_like(forces), motion.position

    medium = GranularMedium3D(solver=stand_in, backend=li2013)
    lead = check_case(cases.v_3d(135.0, 0.0, n=2, depth=0.5), medium)
    assert lead.all_leading and lead.superposition_error < 1e-9 and lead.rft_error < 1e-9
    grey = check_case(cases.v_3d(135.0, 90.0, n=2, depth=0.5), medium)
    assert not grey.all_leading and grey.superposition_error > 0.05


def test_rescore_rft_keeps_simulations_and_changes_rft(tmp_path, li2013):
    from solvers.check.report import write_report
    from solvers.check.studies.rescore_rft import rescore

    case = cases.plane_v(135.0, 30.0)
    result = _rft_only_result(case, li2013)
    write_report({"V 135 deg": {"granular": [result]}}, tmp_path, plots=False)
    double = rft.get_backend("li2013", zeta=2 * ZETA)
    sections, _ = rescore(tmp_path / "results.json", double)
    again = sections["V 135 deg"]["granular"][0]
    assert np.allclose(again.force, result.force)
    assert np.allclose(again.rft.force, 2 * result.rft.force)
    assert again.rft_error == pytest.approx(1.0)


def test_rft_against_the_parts_alone(tmp_path, li2013):
    """|F_parts - F_RFT| / |F_parts|: zero where the parts alone are RFT's own parts, one where
    RFT doubles (zeta doubled); the summary and the report carry it."""
    from solvers.check.report import write_report
    from solvers.check.studies.rescore_rft import rescore

    result = _rft_only_result(cases.plane_v(135.0, 30.0), li2013)
    assert result.rft_parts_error < 1e-12
    write_report({"V 135 deg": {"granular": [result]}}, tmp_path, plots=False)
    sections, _ = rescore(tmp_path / "results.json", rft.get_backend("li2013", zeta=2 * ZETA))
    again = sections["V 135 deg"]["granular"][0]
    assert again.rft_parts_error == pytest.approx(1.0)
    assert summarise([again])["rft_parts_error_all_leading"] == pytest.approx(1.0)
    write_report(sections, tmp_path / "again", plots=False)
    assert "| V 135 deg | granular | 100.0 % / 100.0 % |" in (tmp_path / "again" /
                                                             "report.md").read_text()


def test_rescore_rft_of_a_3d_run(tmp_path, li2013):
    """A 3D V run (3D RFT standing in for the solver) rescored with zeta doubled: the direct
    forces are kept, the rebuilt V's RFT force doubles."""
    from solvers.check.media import GranularMedium3D
    from solvers.check.report import write_report
    from solvers.check.studies.rescore_rft import rescore
    from solvers.check.viscous import mesh_rft

    def stand_in(meshes, motion):
        forces = mesh_rft(meshes, Motion(np.zeros(3), motion.velocity), li2013).part_forces
        return forces, np.zeros_like(forces), motion.position

    medium = GranularMedium3D(solver=stand_in, backend=li2013, name="granular3d")
    result = check_case(cases.v_3d(135.0, 45.0, n=2, depth=0.5, speed=0.2), medium)
    write_report({"V 135 deg": {"granular3d": [result]}}, tmp_path, plots=False)
    sections, _ = rescore(tmp_path / "results.json", rft.get_backend("li2013", zeta=2 * ZETA))
    again = sections["V 135 deg"]["granular3d"][0]
    np.testing.assert_allclose(again.force, result.force)
    np.testing.assert_allclose(again.rft.force, 2 * result.rft.force, rtol=1e-12)
    assert result.rft_parts_error < 1e-9 and again.rft_parts_error == pytest.approx(1.0)


def test_speed_extrapolation_combines_two_runs():
    """F0 = 2 F(V/2) - F(V), with a stand-in for the MPM run."""
    from solvers.check.types import SimulatedForces

    class Linear(GranularMedium):
        def _simulate_at(self, parts, motion, reference):
            speed = float(np.linalg.norm(motion.velocity))
            f = np.array([[1.0 + speed, 2.0 - speed]])
            return SimulatedForces(f, 0.1 * np.ones((1, 2)), motion.position,
                                   meta={"speed": speed})

    out = Linear(extrapolate_speed=True).simulate([], Motion((0.0, -0.1), (0.2, 0.0)))
    assert np.allclose(out.part_forces, [[1.0, 2.0]])
    assert np.allclose(out.stderr, np.hypot(0.2, 0.1))
    assert out.meta["speed"] == 0.0


def test_cli_split_makes_circle_and_diamond_two_halves():
    from solvers.check.cli import build_cases, build_parser

    args = build_parser().parse_args(["run", "--shapes", "circle,diamond", "--split",
                                      "--directions=-90,0"])
    args.thickness = None
    for shape, names in (("circle", ["upper", "lower"]), ("diamond", ["left", "right"])):
        built = build_cases(shape, "granular", args)
        assert [c.name for c in built] == [f"{shape} -90 deg", f"{shape} 0 deg"]
        assert all([p.name for p in c.parts] == names for c in built)
    args.split = False
    assert [len(c.parts) for c in build_cases("circle", "granular", args)] == [1, 1]


# ------------------------------------------------------------ leading test, viscous default

class _ShadowMedium:
    """A stand-in medium whose RFT prediction has the given shadowed fractions per part."""

    name, dimension = "stand-in", 2

    def __init__(self, fractions):
        self.fractions = np.asarray(fractions, dtype=float)

    def simulate(self, parts, motion, reference=None):
        from solvers.check.types import SimulatedForces

        p = len(parts)
        return SimulatedForces(part_forces=np.ones((p, 2)), stderr=np.zeros((p, 2)),
                               position=np.asarray(motion.position, dtype=float))

    def rft_prediction(self, parts, motion):
        from solvers.check.types import RFTPrediction

        p = len(parts)
        return RFTPrediction(force=np.full(2, float(p)), part_forces=np.ones((p, 2)),
                             elements={}, shadowed_fraction=self.fractions[:p])


@pytest.mark.parametrize("fractions, leading", [
    ([0.0, 0.0], True), ([0.0, 0.04], True),   # within SHADOW_TOLERANCE (5 %)
    ([0.0, 0.5], False), ([0.3, 0.0], False),  # one part shadowed: the body is not all leading
    ([0.5, 0.5], False)])
def test_all_leading_is_decided_from_every_part_s_shadowed_fraction(fractions, leading):
    """A case without an explicit ``all_leading`` counts as leading only when no part is
    shadowed beyond the tolerance (mixed fractions included)."""
    parts = [Part("a", None), Part("b", None)]
    case = Case("two parts", parts, Motion((0.0, -0.1), (0.1, 0.0)))
    assert case.all_leading is None
    assert check_case(case, _ShadowMedium(fractions)).all_leading is leading


def test_viscous_default_patch_is_the_v_s_own_plate_side():
    """`rft check run --medium viscous` with no --patch-side uses the plates' own side (the
    studies' 0.2 m), not the garden-hoe study's 1 cm that gives errors near 2800 %."""
    from solvers.check.cli import build_parser, viscous_medium

    args = build_parser().parse_args(["run", "--medium", "viscous"])
    side = cases.viscous_v().parameters["side_m"]
    assert side == 0.2 and viscous_medium(args).patch_side == side


def test_reports_carry_no_absolute_paths(tmp_path, monkeypatch):
    """Paths in a report's notes and data are relative: to the repository when inside it, else
    to the report folder (a temporary run folder stays findable, the machine's layout is not
    recorded)."""
    from pathlib import Path

    import rft
    from solvers.check.report import write_report

    root = Path(__file__).resolve().parent.parent
    monkeypatch.chdir(root)
    table = root / "tables" / "glass_beads_lp.h5"
    backend = rft.get_backend("table", path=str(table))
    fake = _rft_only_result(cases.circle(direction_deg=-90.0), backend)
    fake.rft.meta["table"] = str(table)
    runs = tmp_path / "runs"
    notes = (f"Merged from `{runs / 'v' / 'results.json'}` (table {table}); units N/m^3, "
             f"speed 0.2 m/s.")
    write_report({"circle": {"granular": [fake]}}, runs / "merged", notes=notes, plots=False)
    for name in ("report.md", "results.json"):
        text = (runs / "merged" / name).read_text()
        assert str(tmp_path) not in text and str(root) not in text, name
        assert "../v/results.json" in text and "tables/glass_beads_lp.h5" in text, name
        assert "N/m^3" in text and "0.2 m/s" in text  # units are not paths


def test_perimeter_geostatic_traction_sums_to_the_buoyancy():
    """The traction the sensor takes off each bin, sigma . n of the K0 bed, sums over a closed
    outline to rho_c g A (the solver's static force, computed independently by sampling the
    area), and to zero over the two faces of a zero-thickness plate."""
    from solvers.plasticity import GLASS_BEADS, Bed, Circle, Intruder, Plate, Simulation
    from solvers.check.traction import PerimeterSensor

    bed = Bed(width=0.2, height=0.1, dx=0.005)
    for shape in (Circle(0.02), Plate(0.04, 0.0, angle=0.3)):
        sim = Simulation(bed, GLASS_BEADS, [Intruder(shape, position=(0.1, 0.05), angle=0.2)])
        sensor = PerimeterSensor(sim, [shape], bins=256, window_start=0.0, settle_duration=0.0)
        points, _, normals = sensor._bin_points()
        c, s = np.cos(0.2), np.sin(0.2)
        rot = np.array([[c, -s], [s, c]])
        total = sensor._geostatic_bins(sim.int_pos[0] + points @ rot.T, normals @ rot.T).sum(axis=0)
        # bins of a 256th of the outline: midpoint-rule error, under 1e-3 of the overburden on
        # one face (rho_c g d L = 32 N/m here)
        np.testing.assert_allclose(total, sim.static_force()[0], rtol=2e-3,
                                   atol=1e-3 * GLASS_BEADS.rho_c * 9.81 * 0.05 * 0.04)


def test_the_default_bed_gives_a_body_the_room_a_table_plate_gets():
    """Without a margin the bed follows the table plate's rule (case.failure_room): the room to
    the side walls grows with depth, as a passive wedge does, and equals what plate_bed_layout
    leaves beside a vertical plate as tall as the body at the same depth."""
    from solvers.plasticity import Circle
    from solvers.plasticity.case import plate_bed_layout

    medium, r, dx = GranularMedium(dx=0.005, travel=0.01), 0.02, 0.005
    rooms = []
    for depth in (0.1, 0.3):
        motion = Motion((0.0, -depth), (0.0, -0.2))
        bed, shift = medium._bed_and_origin([Circle(r)], motion)
        rooms.append(shift[0] - r - 3 * dx)  # the body's centre sits side + r from the left
        _, _, _, _, _, plate_side = plate_bed_layout((0.0, 1.0), (0.0, -1.0), 2 * r, depth,
                                                     0.0, 0.01, dx)
        assert rooms[-1] == pytest.approx(plate_side)
        assert bed.height >= depth + r + 2 * (2 * r) + 0.5 * depth
    assert rooms[1] > 2.5 * rooms[0]  # 1.6 (depth + r): 0.192 and 0.512 m
    fixed = GranularMedium(dx=0.005, travel=0.01, margin=1.0)
    _, shift = fixed._bed_and_origin([Circle(r)], Motion((0.0, -0.3), (0.0, -0.2)))
    assert shift[0] - r - 3 * dx == pytest.approx(2 * r)


def test_cli_run_writes_a_partial_report_while_the_sweep_runs(tmp_path, monkeypatch):
    import solvers.check.cli as cli

    monkeypatch.setattr(cli, "PARTIAL_REPORT_EVERY", 0.0)
    report = tmp_path / "r"
    seen = []  # cases in the report on disk when each case is printed
    printed = cli._print_result

    def spy(result):
        path = report / "results.json"
        data = json.loads(path.read_text()) if path.exists() else None
        seen.append(None if data is None else data["summaries"]["V 135 deg"]["viscous"]["cases"])
        printed(result)

    monkeypatch.setattr(cli, "_print_result", spy)
    assert cli.main(["run", "--medium", "viscous", "--shapes", "v135", "--phi-step", "120",
                     "--n", "2", "--report", str(report)]) == 0
    assert seen == [None, 1, 2]  # the report grew case by case
    final = json.loads((report / "results.json").read_text())
    assert final["summaries"]["V 135 deg"]["viscous"]["cases"] == 3
    assert "Partial" not in (report / "report.md").read_text()
    assert "Partial" not in final["notes"]


def test_flat_pair_is_the_same_body_as_one_plate_of_twice_the_length():
    """Two collinear zero-thickness wings (the checker's flat pair) and one segment spanning
    both are one geometry: the union's contact must give the same forces, to round-off."""
    from solvers.check.studies.split_plate import run

    result = run(0.01, length=0.03, depth=0.06, travel=0.004)
    assert result["union_vs_single"] < 1e-9
    assert abs(result["union"][0]) > 10.0  # a real drag (N/m), not two zeros agreeing
