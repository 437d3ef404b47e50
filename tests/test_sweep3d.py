"""The table-generation job for 3D tables: only the cases the symmetries do not give are
computed, the rest filled from them; resumable and settings-checked like 2D tables."""

from __future__ import annotations

import math

import h5py
import numpy as np
import pytest

pytest.importorskip("dask.distributed")
pytest.importorskip("tqdm")

import _sweep_cases  # noqa: E402
from _sweep_cases import logged_case, logged_case3d  # noqa: E402
from _table_helpers import rft3d_values  # noqa: E402
from rft.tables.schema import FAILED, PENDING, angle_grid, psi_grid, read_table  # noqa: E402
from rft.tables.symmetry3d import grid_plan  # noqa: E402
from solvers.sweep import SettingsMismatch, generate, resolve_settings  # noqa: E402

MEDIUM = dict(mu_c=0.38, rho_c=1638.0)
JOB = dict(MEDIUM, beta_step=30.0, gamma_step=30.0, psi_step=30.0, case_function=logged_case3d,
           workers=1, processes=False, progress=False)
N_COMPUTED = 103  # of 7 x 7 x 4 = 196 (rft.tables.symmetry3d)


@pytest.fixture(autouse=True)
def _clean_case_state():
    _sweep_cases.FAILING3D.clear()
    _sweep_cases.CALLS3D.clear()
    yield
    _sweep_cases.FAILING3D.clear()


def expected():
    beta, gamma = angle_grid(30, 30)
    return rft3d_values(beta, gamma, psi_grid(30), {**MEDIUM, "g": 9.81})


def computed_degrees():
    beta, gamma = angle_grid(30, 30)
    psi = psi_grid(30)
    return {tuple(round(math.degrees(a[k])) for a, k in zip((beta, gamma, psi), c))
            for c in grid_plan(beta, gamma, psi).computed}


def test_full_run_computes_only_the_canonical_cases(tmp_path):
    out = tmp_path / "t3.h5"
    report = generate(out, **JOB)
    assert (report.ran, report.done, report.failed, report.pending) == (N_COMPUTED, 196, 0, 0)
    assert sorted(_sweep_cases.CALLS3D) == sorted(computed_degrees())
    t = read_table(out, require_complete=True)
    assert t.is3d and t.shape == (7, 7, 4)
    np.testing.assert_allclose(t.alpha, expected(), rtol=0, atol=1e-6)
    assert np.count_nonzero(t.attempts == 1) == N_COMPUTED
    assert np.count_nonzero(t.attempts == 0) == 196 - N_COMPUTED
    assert np.all(np.isnan(t.wall_time[t.attempts == 0]))
    assert t.settings == {"delay": 0.0, "y_noise": 0.0}
    assert "symmetry" in t.attrs and "S1-S4" in t.attrs["symmetry"]
    assert generate(out, **JOB).ran == 0 and len(_sweep_cases.CALLS3D) == N_COMPUTED


def test_components_a_symmetry_forbids_are_stored_as_zero(tmp_path):
    """A solver's alpha_y is noise where the mirror forces it to vanish (psi = 0, ...): stored
    as exactly 0, its error covering the measured value; elsewhere it is kept."""
    out = tmp_path / "t3.h5"
    generate(out, **{**JOB, "settings": {"y_noise": 50.0}})
    t = read_table(out)
    exact = expected()
    k0 = 0  # psi = 0
    assert np.all(t.alpha[:, :, k0, 1] == 0.0)
    np.testing.assert_allclose(t.stderr[1:6, 1:6, k0, 1], math.hypot(50.0, 2.0))
    inner = t.alpha[2, 2, 1, 1]  # (beta, gamma, psi) = (-30, -30, 30) deg: computed
    assert inner == pytest.approx(exact[2, 2, 1, 1] + 50.0)
    # its mirror images carry the noise with the mirror's sign, e.g. psi = 90 deg at -beta
    assert t.alpha[2, 2, 3, 1] == pytest.approx(-t.alpha[4, 2, 3, 1])


def test_interrupted_then_resumed(tmp_path):
    out = tmp_path / "t3.h5"
    seen = []

    def stop_after_ten(record):
        seen.append((record["i"], record["j"], record["k"]))
        if len(seen) == 10:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        generate(out, **JOB, on_case=stop_after_ten)
    t = read_table(out)
    recorded = {tuple(round(math.degrees(a[k])) for a, k in zip((t.beta, t.gamma, t.psi), c))
                for c in np.argwhere(t.attempts > 0)}
    assert 10 <= len(recorded) < N_COMPUTED
    _sweep_cases.CALLS3D.clear()
    report = generate(out, **JOB)
    assert report.complete and report.ran == N_COMPUTED - len(recorded)
    second = _sweep_cases.CALLS3D
    assert len(second) == len(set(second)) and not set(second) & recorded  # none twice
    assert set(second) | recorded == computed_degrees()
    np.testing.assert_allclose(read_table(out).alpha, expected(), rtol=0, atol=1e-6)


def test_images_missing_after_a_stop_are_filled_without_computing(tmp_path):
    """A job stopped between recording a computed case and its images leaves the images
    pending; the next job fills them from the file and computes nothing."""
    out = tmp_path / "t3.h5"
    generate(out, **JOB)
    with h5py.File(out, "r+") as f:
        status = f["status"][()]
        derived = (f["attempts"][()] == 0)
        status[derived] = PENDING
        f["status"][...] = status
    assert read_table(out).counts["pending"] == 196 - N_COMPUTED
    _sweep_cases.CALLS3D.clear()
    report = generate(out, **JOB)
    assert report.complete and report.ran == 0 and _sweep_cases.CALLS3D == []
    np.testing.assert_allclose(read_table(out).alpha, expected(), rtol=0, atol=1e-6)


def test_a_failed_case_fails_its_images_and_is_retried_on_request(tmp_path):
    out = tmp_path / "t3.h5"
    _sweep_cases.FAILING3D.add((30, 30, 90))  # S2 gives (-30, 30, 90)
    report = generate(out, **JOB)
    assert report.failed == 2 and report.done == 194
    t = read_table(out)
    i, j, k = 4, 4, 3
    assert t.status[i, j, k] == FAILED and t.status[2, j, k] == FAILED
    assert t.error[i, j, k].startswith("RuntimeError: solver diverged")
    assert "derived by symmetry from the failed case (4, 4, 3)" in t.error[2, j, k]
    _sweep_cases.FAILING3D.clear()
    _sweep_cases.CALLS3D.clear()
    report = generate(out, **JOB, retry_failed=True)
    assert report.complete and _sweep_cases.CALLS3D == [(30, 30, 90)]
    np.testing.assert_allclose(read_table(out).alpha, expected(), rtol=0, atol=1e-6)


def test_other_settings_refuse_to_mix(tmp_path):
    out = tmp_path / "t3.h5"
    generate(out, **JOB)
    before = out.read_bytes()
    with pytest.raises(SettingsMismatch) as info:
        generate(out, **{**JOB, "psi_step": 15.0, "settings": {"delay": 0.5}})
    assert "psi grid: file 4 angles (step 30 deg), job 7 (step 15 deg)" in str(info.value)
    assert "setting delay: file 0.0, job 0.5" in str(info.value)
    two_d = tmp_path / "t2.h5"
    generate(two_d, **{**JOB, "psi_step": None, "case_function": logged_case})
    with pytest.raises(SettingsMismatch, match=r"psi grid: file none \(a 2D table\), job 4"):
        generate(two_d, **JOB)
    with pytest.raises(SettingsMismatch, match=r"psi grid: file 4 angles .*, job none"):
        generate(out, **{**JOB, "psi_step": None, "case_function": logged_case})
    assert out.read_bytes() == before


def test_case_functions_of_the_wrong_kind_are_refused_before_anything_runs(tmp_path):
    from solvers.sweep.cases import plasticity_case3d

    with pytest.raises(TypeError, match="a 3D table.*needs f\\(beta, gamma, psi"):
        generate(tmp_path / "a.h5", **{**JOB, "case_function": logged_case})
    with pytest.raises(TypeError, match="give psi_step"):
        generate(tmp_path / "b.h5", **{**JOB, "psi_step": None,
                                        "case_function": plasticity_case3d})
    with pytest.raises(ValueError, match="divides 90"):
        generate(tmp_path / "c.h5", **{**JOB, "psi_step": 40.0})
    assert not any((tmp_path / name).exists() for name in ("a.h5", "b.h5", "c.h5"))


class _FakeResult3D:
    def __init__(self, beta, gamma, psi):
        # told apart by their angles, and dissipative as a table must be
        self.alpha_x, self.alpha_z = 10.0 * abs(beta), 20.0 * gamma
        self.stderr_x, self.stderr_z = 0.1, 0.2
        self.metadata = {"alpha_y": 5.0 * math.sin(psi), "stderr_y": 0.3}


def _fake_rfp3d(beta, gamma, material=None, *, length, depth, width=None, psi=0.0,
                cells_per_length=None, ppc=2, speed=None, travel=None, preset="production",
                gravity=9.81, threads=None, return_simulation=False):
    assert material.mu_c == 0.38 and gravity == 9.5 and width == length
    assert threads == 1 and return_simulation is False
    return _FakeResult3D(beta, gamma, psi)


def test_the_3d_solver_adapter(monkeypatch, tmp_path):
    import solvers.sweep.cases as cases

    monkeypatch.setattr(cases, "_rfp3d", lambda: _fake_rfp3d)
    monkeypatch.setattr(cases, "_presets", lambda rfp=None: {"production": {
        "cells_per_length": 12, "speed": 0.2, "travel": 0.5, "extrapolate_speed": False}})
    settings = resolve_settings(cases.plasticity_case3d, {"cells_per_length": 4, "ppc": 1})
    assert settings == {"length": 0.0381, "depth": 0.0762, "width": 0.0381,
                        "cells_per_length": 4, "ppc": 1, "speed": 0.2, "travel": 0.5,
                        "preset": "production", "E": None, "nu": 0.3}
    # (no extrapolate_speed: rfp3d does not take it)
    with pytest.raises(ValueError, match="width=None.*cannot turn by psi"):
        resolve_settings(cases.plasticity_case3d, {"width": None})
    with pytest.raises(TypeError, match="does not take the setting.*'thickness'"):
        resolve_settings(cases.plasticity_case3d, {"thickness": 0.002})
    with pytest.raises(ValueError, match="setting width must be a finite positive"):
        generate(tmp_path / "bad.h5", **MEDIUM, psi_step=90, settings={"width": -1.0},
                 workers=1, processes=False, progress=False)
    out = tmp_path / "p3.h5"
    report = generate(out, **MEDIUM, g=9.5, beta_step=90, gamma_step=90, psi_step=90,
                      settings={"cells_per_length": 4}, workers=1, processes=False,
                      progress=False)
    assert report.complete
    t = read_table(out)
    assert t.attrs["case_function"] == "solvers.sweep.cases:plasticity_case3d"
    assert t.settings["width"] == 0.0381 and t.settings["cells_per_length"] == 4
    # (beta, gamma, psi) = (90, 0, 90) deg is computed; alpha_y read from the metadata but
    # forced to 0 there (S1 with S2 and S3), its error covering the value
    assert t.attempts[2, 1, 1] == 1
    assert t.alpha[2, 1, 1].tolist() == [10.0 * math.pi / 2, 0.0, 0.0]
    assert t.stderr[2, 1, 1, 1] == pytest.approx(math.hypot(5.0, 0.3))
    assert t.attempts[1, 1, 1] == 0 and t.attempts[1, 1, 0] == 1  # beta = 0: psi 90 from 0 (A)
    assert t.alpha[1, 2, 1].tolist() == [0.0, 0.0, 10.0 * math.pi]  # straight down, by S4


def test_the_command_line_makes_a_3d_table(tmp_path):
    from rft.cli import main

    out = tmp_path / "cli3.h5"
    argv = ["tables", "generate", "--out", str(out), "--mu", "0.38", "--rho-c", "1638",
            "--beta-step", "45", "--gamma-step", "45", "--psi-step", "45", "--threads",
            "--workers", "1", "--no-progress",
            "--case-function", "solvers.sweep.synthetic:rft3d_case"]
    assert main(argv) == 0
    t = read_table(out, require_complete=True)
    assert t.shape == (5, 5, 3) and t.attrs["case_function"] == \
        "solvers.sweep.synthetic:rft3d_case"
    assert main(argv) == 0  # resumes: nothing to do


def test_the_job_gives_each_case_its_own_checkpoint_file(tmp_path):
    """A case function that takes checkpoints (``checkpoints = True``) gets a file of its own
    case in ``out.checkpoints/`` and the job's interval, which are not table settings; the
    folder goes when its cases have deleted their files, and stays with a failed case's."""
    from _sweep_cases import SAVES, checkpointed_case3d
    from solvers.sweep.job import checkpoint_folder, checkpoint_path

    SAVES.clear()
    out = tmp_path / "t.h5"
    job = {**JOB, "beta_step": 90.0, "gamma_step": 90.0, "psi_step": 90.0,
           "case_function": checkpointed_case3d}
    _sweep_cases.FAILING3D.add((90, 0, 0))
    report = generate(out, **job, checkpoint_every=120.0)
    assert report.failed > 0
    t = read_table(out)
    computed = grid_plan(t.beta, t.gamma, t.psi).computed
    assert sorted(SAVES) == sorted((str(checkpoint_path(out, c)), 120.0) for c in computed)
    assert checkpoint_folder(out) == tmp_path / "t.h5.checkpoints"
    left = [p.name for p in checkpoint_folder(out).iterdir()]
    assert left == ["case-2-1-0.pickle"]  # beta = 90, gamma = 0, psi = 0 deg failed
    assert read_table(out).settings == {}
    done = [c for c in computed if t.status[c] == 1]
    assert done and all(t.wall_time[c] == _sweep_cases.RESUMED_WALL_TIME for c in done)
    _sweep_cases.FAILING3D.clear()
    (checkpoint_folder(out) / left[0]).unlink()
    assert generate(out, **job, retry_failed=True).complete
    assert not checkpoint_folder(out).exists()
    SAVES.clear()
    assert generate(tmp_path / "u.h5", **job, checkpoint_every=None).complete
    assert SAVES and set(SAVES) == {(None, None)}
    u = read_table(tmp_path / "u.h5")
    assert np.nanmax(u.wall_time) < 60.0  # this call's own time when there is no checkpoint
    for bad in (-1.0, 0.0, math.nan):
        with pytest.raises(ValueError, match="checkpoint_every must be a positive number"):
            generate(tmp_path / "v.h5", **job, checkpoint_every=bad)


def test_checkpoint_keys_are_not_table_settings():
    from solvers.sweep.cases import plasticity_case3d

    with pytest.raises(TypeError, match="checkpoint: not a table setting"):
        resolve_settings(plasticity_case3d, {"checkpoint": "x.pickle"})
    settings = resolve_settings(plasticity_case3d, {})
    assert "checkpoint" not in settings and "checkpoint_every" not in settings
