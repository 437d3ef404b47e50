"""A 3D case that is a finished case's mirror image in y is derived from it, not simulated."""

import json
from pathlib import Path

import numpy as np
import pytest

from solvers.check import cases
from solvers.check.checker import MIRROR_Y, check_case, check_sweep, y_mirror_image
from solvers.check.media import GranularMedium3D
from solvers.check.types import Motion, case_result_from_dict

SWEEP = Path(__file__).parent.parent / "solvers/check/studies/results/v3d_4cells_glass_table3d"


class _Equivariant:
    """A stand-in solver whose forces reflect with the body: each part's force is its mean
    vertex (from the body origin) plus 10 times the velocity, plus its length along x in z (so
    that the parts of one body differ); the forces hold 1 mm ahead of and 2 mm above the
    origin. Counts its calls."""

    def __init__(self):
        self.calls = 0

    def __call__(self, meshes, motion, frame=None):
        self.calls += 1
        forces = np.array([m.vertices.mean(axis=0) - motion.position + 10.0 * motion.velocity
                           + [0.0, 0.0, np.ptp(m.vertices[:, 0])] for m in meshes])
        return (forces, 0.01 * np.abs(forces), motion.position + [1e-3, 0.0, 2e-3],
                {"frame": {"bed": 1}})


def _horizontal_v(phi, angle=135.0):
    return cases.v_3d(angle, phi_deg=phi, alignment="horizontal", n=2, side=0.04, depth=0.12)


def test_a_mirror_image_is_derived_not_simulated_and_equals_the_simulation():
    solver = _Equivariant()
    medium = GranularMedium3D(solver=solver, backend=None, name="granular3d", y_mirror=True)
    first, image = check_sweep([_horizontal_v(45.0), _horizontal_v(315.0)], medium, rft=False)
    assert solver.calls == 3  # the V at 45 deg (whole, two wings); none for its image
    assert image.whole.meta["mirror_image_of"] == "V135 horizontal phi=45"
    direct = check_case(_horizontal_v(315.0), GranularMedium3D(solver=_Equivariant()), rft=False)
    np.testing.assert_allclose(image.whole.part_forces, direct.whole.part_forces, atol=1e-12)
    np.testing.assert_allclose(image.whole.stderr, direct.whole.stderr, atol=1e-12)
    np.testing.assert_allclose(image.whole.position, direct.whole.position, atol=1e-12)
    for a, b in zip(image.alone, direct.alone):
        np.testing.assert_allclose(a.part_forces, b.part_forces, atol=1e-12)
    # the wings swap places under the reflection: part 0 of the image is part 1 of the first
    np.testing.assert_allclose(image.whole.part_forces[0], first.whole.part_forces[1] @ MIRROR_Y)
    assert image.superposition_error == pytest.approx(first.superposition_error, rel=1e-12)


def test_the_report_marks_the_derived_cases(tmp_path):
    from solvers.check.report import write_report

    medium = GranularMedium3D(solver=_Equivariant(), name="granular3d", y_mirror=True)
    results = check_sweep([_horizontal_v(45.0), _horizontal_v(315.0)], medium, rft=False)
    paths = write_report({"V 135": {"granular3d": results}}, tmp_path)
    text = Path(paths["markdown"]).read_text()
    assert "| V135 horizontal phi=45 |" in text and "| V135 horizontal phi=315 * |" in text
    assert "* (1): the direct runs are the mirror image in y" in text


def test_without_the_flag_or_a_true_image_every_case_is_simulated():
    solver = _Equivariant()
    check_sweep([_horizontal_v(45.0), _horizontal_v(315.0)], GranularMedium3D(solver=solver),
                rft=False)
    assert solver.calls == 6
    first = _horizontal_v(45.0)
    done = [(first, check_case(first, GranularMedium3D(solver=_Equivariant()), rft=False))]
    assert y_mirror_image(_horizontal_v(45.0), done) is None  # its own image is itself
    assert y_mirror_image(_horizontal_v(300.0), done) is None  # another orientation
    faster = _horizontal_v(315.0)
    faster.motion = Motion(faster.motion.position, 2.0 * faster.motion.velocity)
    assert y_mirror_image(faster, done) is None  # another speed
    deeper = _horizontal_v(315.0)
    deeper.motion = Motion(deeper.motion.position - [0.0, 0.0, 0.01], deeper.motion.velocity)
    assert y_mirror_image(deeper, done) is None  # another depth


def test_the_3d_solver_s_mirror_images_agree_with_its_simulations():
    """In the session-15 sweep (4 cells a side, 1 point per cell) every horizontal case was
    simulated, images included: the forces derived from each case's image equal its own
    simulation's to 1e-5 of the largest part force (they agree to 8e-7), far inside the
    batch-means errors (about 3 %)."""
    stored = {}
    for line in (SWEEP / "cases.jsonl").read_text().splitlines():
        result = case_result_from_dict(json.loads(line)["result"])
        stored[result.name] = result
    derived = 0
    for angle, phis in ((135.0, np.arange(0.0, 360.0, 45.0)), (180.0, np.arange(0.0, 180.0, 45.0))):
        finished = []
        for case in cases.v_3d_sweep(angle, phis, alignment="horizontal", n=6, side=0.04,
                                     depth=0.12, speed=0.2):
            own = stored[case.name]
            image = y_mirror_image(case, finished)
            if image is not None:
                derived += 1
                scale = np.abs(own.whole.part_forces).max()
                whole, alone = image
                np.testing.assert_allclose(whole.part_forces, own.whole.part_forces, rtol=0,
                                           atol=1e-5 * scale)
                for a, b in zip(alone, own.alone):
                    np.testing.assert_allclose(a.part_forces, b.part_forces, rtol=0,
                                               atol=1e-5 * scale)
            finished.append((case, own))
    assert derived == 4  # the V at 225, 270 and 315 deg, the flat pair at 135
