"""The table-generation job: results, failures, retries, refusal to mix settings, resume."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("dask.distributed")
pytest.importorskip("tqdm")

import _sweep_cases  # noqa: E402
from _sweep_cases import logged_case, nan_case  # noqa: E402
from rft.tables.schema import DONE, FAILED, TableError, angle_grid, read_table  # noqa: E402
from solvers.sweep import SettingsMismatch, generate, plan, resolve_settings  # noqa: E402
from solvers.sweep.synthetic import default_zeta, li2013_case  # noqa: E402

TESTS = Path(__file__).resolve().parent
MEDIUM = dict(mu_c=0.38, rho_c=1638.0)
JOB = dict(MEDIUM, beta_step=30.0, gamma_step=30.0, case_function=logged_case, workers=2,
           processes=False, progress=False)


@pytest.fixture(autouse=True)
def _clean_case_state():
    _sweep_cases.FAILING.clear()
    _sweep_cases.CALLS.clear()
    yield
    _sweep_cases.FAILING.clear()


def expected_alpha(step=30.0):
    """(nb, ng, 2): what an uninterrupted run of logged_case gives, evaluated directly."""
    beta, gamma = angle_grid(step, step)
    return np.array([[li2013_case(b, g, **MEDIUM, g=9.81)["alpha"] for g in gamma]
                     for b in beta])


def test_full_run(tmp_path):
    out = tmp_path / "t.h5"
    report = generate(out, **JOB)
    assert (report.ran, report.done, report.failed, report.pending) == (49, 49, 0, 0)
    assert report.complete and len(_sweep_cases.CALLS) == 49
    t = read_table(out, require_complete=True)
    np.testing.assert_array_equal(t.alpha, expected_alpha())
    assert t.settings == {"delay": 0.0}  # the function's defaults are recorded too
    assert t.attrs["case_function"] == "_sweep_cases:logged_case"
    assert t.medium == {"mu_c": 0.38, "rho_c": 1638.0, "g": 9.81}
    assert np.all(t.wall_time >= 0) and np.all(t.attempts == 1)
    # the same job again has nothing to do
    assert generate(out, **JOB).ran == 0 and len(_sweep_cases.CALLS) == 49


def test_failed_cases_stored_as_failed_and_retried_on_request(tmp_path):
    out = tmp_path / "t.h5"
    _sweep_cases.FAILING.update({(0, 0), (30, -60)})
    report = generate(out, **JOB)
    assert (report.done, report.failed) == (47, 2)
    t = read_table(out)
    i, j = list(t.beta).index(0.0), 1  # gamma[1] = -60 deg
    assert t.status[3, 3] == FAILED and t.status[4, j] == FAILED and i == 3
    assert np.isnan(t.alpha[3, 3]).all()
    assert t.error[3, 3].startswith("RuntimeError: solver diverged at (0, 0) (at _sweep_cases.py")
    assert generate(out, **JOB).ran == 0  # not retried unless asked
    _sweep_cases.FAILING.clear()
    _sweep_cases.CALLS.clear()
    report = generate(out, **JOB, retry_failed=True)
    assert report.ran == 2 and report.complete
    assert sorted(_sweep_cases.CALLS) == [(0, 0), (30, -60)]
    t = read_table(out, require_complete=True)
    np.testing.assert_array_equal(t.alpha, expected_alpha())
    assert t.attempts[3, 3] == 2 and t.error[3, 3] == ""


def test_bad_results_become_failures(tmp_path):
    out = tmp_path / "t.h5"
    report = generate(out, **{**JOB, "case_function": nan_case})
    assert report.failed == 2 * 7
    t = read_table(out)
    assert "non-finite alpha" in t.error[3, 0] and "expected alpha_x, alpha_z" in t.error[6, 0]
    assert np.isnan(t.alpha[t.status == FAILED]).all()


def test_other_settings_refuse_to_mix(tmp_path):
    out = tmp_path / "t.h5"
    generate(out, **JOB)
    before = out.read_bytes()
    with pytest.raises(SettingsMismatch) as info:
        generate(out, **{**JOB, "mu_c": 0.4, "beta_step": 15.0, "settings": {"delay": 0.5}})
    message = str(info.value)
    assert "mu_c: file 0.38, job 0.4" in message
    assert "setting delay: file 0.0, job 0.5" in message
    assert "beta grid: file 7 angles (step 30 deg), job 13 (step 15 deg)" in message
    assert "gamma" not in message
    with pytest.raises(SettingsMismatch, match="case function: file '_sweep_cases:logged_case'"):
        generate(out, **{**JOB, "case_function": nan_case})
    assert out.read_bytes() == before  # untouched


def test_unknown_setting_refused_before_anything_runs(tmp_path):
    out = tmp_path / "t.h5"
    with pytest.raises(TypeError, match="does not take the setting.*'cells'.*it takes: delay"):
        generate(out, **{**JOB, "settings": {"cells": 10}})
    assert not out.exists()


def test_corrupt_file_is_never_overwritten(tmp_path):
    out = tmp_path / "t.h5"
    out.write_bytes(b"\x89HDF\r\n\x1a\n" + b"\0" * 100)
    with pytest.raises(TableError, match="not a readable HDF5"):
        generate(out, **JOB)
    assert out.read_bytes().startswith(b"\x89HDF") and out.stat().st_size == 108


def test_coarse_cases_first(tmp_path):
    todo, beta, gamma, *_ = plan(tmp_path / "t.h5", **MEDIUM, beta_step=22.5, gamma_step=22.5,
                                 case_function=logged_case)
    assert len(todo) == 81 and len(set(todo)) == 81
    assert set(todo[:9]) == {(i, j) for i in (0, 4, 8) for j in (0, 4, 8)}


def test_ctrl_c_in_the_client_then_resume(tmp_path):
    out = tmp_path / "t.h5"
    seen = []

    def interrupt_after_five(record):
        seen.append((record["i"], record["j"]))
        if len(seen) == 5:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        generate(out, **JOB, on_case=interrupt_after_five)
    t = read_table(out)
    done = {tuple(ij) for ij in np.argwhere(t.status == DONE)}
    assert set(seen) <= done and 5 <= len(done) < 49
    _sweep_cases.CALLS.clear()
    report = generate(out, **JOB)
    assert report.complete and report.ran == 49 - len(done)
    ran = {(list(np.round(np.degrees(t.beta))).index(b), list(np.round(np.degrees(t.gamma)))
            .index(g)) for b, g in _sweep_cases.CALLS}
    assert len(_sweep_cases.CALLS) == len(ran) and ran == {(i, j) for i in range(7)
                                                            for j in range(7)} - done
    np.testing.assert_array_equal(read_table(out).alpha, expected_alpha())


_KILL_SCRIPT = """
import sys
from _sweep_cases import logged_case
from solvers.sweep import generate
generate(sys.argv[1], mu_c=0.38, rho_c=1638.0, beta_step=30, gamma_step=30,
         settings={"delay": 0.2}, case_function=logged_case, workers=2, processes=True,
         progress=False)
"""


def _lines(path, word):
    if not path.exists():
        return []
    return [tuple(int(x) for x in line.split()[1:]) for line in path.read_text().splitlines()
            if line.startswith(word + " ")]


def test_kill_9_with_worker_processes_then_resume(tmp_path, monkeypatch):
    """A real job (LocalCluster with worker processes) killed with SIGKILL part-way; the same
    job again completes it, running only the cases the file does not hold."""
    out, log = tmp_path / "t.h5", tmp_path / "calls.log"
    env = {**os.environ, "RFT_TEST_CASE_LOG": str(log),
           "PYTHONPATH": os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.Popen([sys.executable, "-c", _KILL_SCRIPT, str(out)], env=env,
                            cwd=TESTS.parent, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 90
        while len(_lines(log, "end")) < 10 and proc.poll() is None:
            assert time.monotonic() < deadline, "the job did not get going"
            time.sleep(0.05)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the job and its worker processes
        proc.wait()
    assert proc.returncode == -signal.SIGKILL, proc.stderr.read().decode()[-2000:]
    t = read_table(out)  # readable after kill -9
    done = {tuple(ij) for ij in np.argwhere(t.status == DONE)}
    assert 0 < len(done) < 49
    expected = expected_alpha()
    for i, j in done:
        np.testing.assert_array_equal(t.alpha[i, j], expected[i, j])
    log.unlink()
    monkeypatch.setenv("RFT_TEST_CASE_LOG", str(log))
    report = generate(out, **{**JOB, "settings": {"delay": 0.2}})
    assert report.complete and report.ran == 49 - len(done)
    degrees = [round(math.degrees(b)) for b in t.beta]
    ran = [(degrees.index(b), degrees.index(g)) for b, g in _lines(log, "start")]
    assert len(ran) == len(set(ran)) and set(ran) == {(i, j) for i in range(7)
                                                      for j in range(7)} - done
    np.testing.assert_array_equal(read_table(out, require_complete=True).alpha, expected)


def test_lost_worker(tmp_path):
    """A case that kills its worker process: Dask replaces the worker and reruns the case; when
    it kills workers every time, the case is stored as failed (KilledWorker), the rest done."""
    import dask

    from _sweep_cases import dying_case

    out = tmp_path / "t.h5"
    with dask.config.set({"distributed.scheduler.allowed-failures": 1}):
        report = generate(out, **{**JOB, "beta_step": 45.0, "gamma_step": 45.0,
                                  "case_function": dying_case, "processes": True})
    assert (report.done, report.failed) == (24, 1)
    t = read_table(out)
    assert t.status[2, 2] == FAILED and t.error[2, 2].startswith("KilledWorker")
    assert "worker running it was lost" in t.error[2, 2]


# ------------------------------------------------------------------ the plasticity adapter

class _FakeResult:
    def __init__(self, beta, gamma):
        # told apart by their angles, and dissipative as a table must be (docs/conventions.md)
        self.alpha_x, self.alpha_z = 10.0 * abs(beta), 20.0 * gamma
        self.stderr_x, self.stderr_z = 0.1, 0.2


def _fake_rfp(beta, gamma, material=None, *, length, depth, thickness=None,
              cells_per_length=None, speed=0.2, travel=None, preset="production", gravity=9.81,
              threads=None, return_simulation=False):
    assert material.mu_c == 0.38 and gravity == 9.5
    assert threads == 1 and return_simulation is False  # how the job runs a case
    return _FakeResult(beta, gamma)


def test_plasticity_adapter(monkeypatch, tmp_path):
    import solvers.sweep.cases as cases

    monkeypatch.setattr(cases, "_rfp", lambda: _fake_rfp)
    monkeypatch.setattr(cases, "_presets", lambda rfp=None: {
        "production": {"cells_per_length": 16, "travel": 0.5},
        "quick": {"cells_per_length": 8, "travel": 0.4}})
    settings = resolve_settings(cases.plasticity_case, {"preset": "quick", "E": 2e6})
    assert settings == {"length": 0.0381, "depth": 0.0762, "thickness": None,
                        "cells_per_length": 8, "speed": 0.2, "travel": 0.4, "preset": "quick",
                        "E": 2e6, "nu": 0.3}
    with pytest.raises(TypeError, match="does not take the setting.*'cells'"):
        resolve_settings(cases.plasticity_case, {"cells": 16})
    with pytest.raises(TypeError, match="threads: not a table setting"):
        resolve_settings(cases.plasticity_case, {"threads": 4})
    out = tmp_path / "p.h5"
    report = generate(out, mu_c=0.38, rho_c=1638.0, g=9.5, beta_step=90, gamma_step=90,
                      settings={"cells_per_length": 12}, workers=1, processes=False,
                      progress=False)
    assert report.complete
    t = read_table(out)
    assert t.attrs["case_function"] == "solvers.sweep.cases:plasticity_case"
    assert t.settings["cells_per_length"] == 12 and t.settings["travel"] == 0.5
    assert t.alpha[2, 0].tolist() == [10.0 * math.pi / 2, -20.0 * math.pi / 2]
    assert t.stderr[2, 0].tolist() == [0.1, 0.2]


def test_synthetic_scale():
    assert default_zeta(0.38, 1638.0, 9.81) == pytest.approx(4.36e5, rel=2e-3)


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_a_ctrl_c_swallowed_by_a_finaliser_is_still_seen():
    """Python drops an exception raised in ``__del__`` (dask futures release themselves there):
    the job's SIGINT watcher must still record the Ctrl-C, so the run loop can stop on it."""
    from solvers.sweep.job import _watch_sigint

    class SignalsWhileFinalised:
        def __del__(self):
            os.kill(os.getpid(), signal.SIGINT)  # the handler runs here; its exception is ignored

    # Ctrl-C as an interactive run has it, whatever this process inherited (a test suite run in
    # the background from a script starts with SIGINT ignored)
    inherited = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        previous = signal.getsignal(signal.SIGINT)
        seen, restore = _watch_sigint()
        try:
            SignalsWhileFinalised()  # created and finalised at once
            time.sleep(0.01)
        finally:
            restore()
        assert seen == [signal.SIGINT]
        assert signal.getsignal(signal.SIGINT) is previous
    finally:
        signal.signal(signal.SIGINT, inherited)


def test_an_ignored_ctrl_c_stays_ignored():
    """A job started with SIGINT ignored (in the background) installs no handler of its own."""
    from solvers.sweep.job import _watch_sigint

    inherited = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        seen, restore = _watch_sigint()
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
        os.kill(os.getpid(), signal.SIGINT)  # ignored: nothing happens
        time.sleep(0.01)
        restore()
        assert seen == [] and signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, inherited)


# ------------------------------------------------------------------ hardening: one job per file

_SYNC_START = (
    "import sys, time\n"
    "from rft.cli import main\n"
    "import solvers.sweep, dask.distributed  # imported before the start\n"
    "print('ready', flush=True)\n"
    "sys.stdin.readline()  # both start when the test says go\n"
    "sys.exit(main(sys.argv[1:]))\n")


def _job_argv(out, mu):
    return ["tables", "generate", "--out", str(out), "--mu", str(mu), "--rho-c", "1638",
            "--beta-step", "45", "--gamma-step", "45", "--threads", "--workers", "1",
            "--no-progress", "--case-function", "solvers.sweep.synthetic:li2013_case"]


def _li_values(mu):
    beta, gamma = angle_grid(45.0, 45.0)
    return np.array([[li2013_case(b, g, mu_c=mu, rho_c=1638.0, g=9.81)["alpha"] for g in gamma]
                     for b in beta])


def test_two_jobs_started_together_on_one_file_lose_nothing(tmp_path):
    """Two `rft tables generate` started at the same instant on one new file, with the same and
    with different media, 4 times: every job that exits 0 finds its own 25 cases in the file,
    the other one stops with an error naming the cause (never both 0 with different media,
    never a job that reports cases the file does not hold), and the 25 cases are computed once
    between them (no job's work thrown away)."""
    import re

    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(TESTS),
                                                        os.environ.get("PYTHONPATH", "")])}
    for attempt in range(4):
        out = tmp_path / f"t{attempt}.h5"
        media = (0.38, 0.38) if attempt % 2 else (0.38, 0.5)
        procs = [subprocess.Popen([sys.executable, "-c", _SYNC_START, *_job_argv(out, mu)],
                                  env=env, cwd=tmp_path, stdin=subprocess.PIPE,
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
                 for mu in media]
        assert [p.stdout.readline().strip() for p in procs] == ["ready", "ready"]
        for p in procs:
            p.stdin.write("go\n")
            p.stdin.flush()
        results = [(p.wait(timeout=120), *p.communicate()) for p in procs]
        table = read_table(out, require_complete=True)
        winners = [mu for mu, (code, _, _) in zip(media, results) if code == 0]
        assert winners, results
        ran = [int(m.group(1)) for _, stdout, _ in results
               for m in [re.search(r"; (\d+) cases run in", stdout)] if m]
        assert sum(ran) == 25, results
        for mu, (code, stdout, stderr) in zip(media, results):
            if code == 0:
                assert table.medium["mu_c"] == mu and "25 done, 0 failed" in stdout
                np.testing.assert_array_equal(table.alpha, _li_values(mu))
            else:
                assert code == 2, stderr
                assert "another job" in stderr or "made with other settings" in stderr, stderr
                assert len(stderr.strip().splitlines()) <= 6 and "Traceback" not in stderr


def test_a_job_on_a_file_another_job_holds_stops_at_once(tmp_path):
    from rft.tables.schema import TableBusy, table_lock

    out = tmp_path / "t.h5"
    with table_lock(out):
        with pytest.raises(TableBusy, match="another job is writing this table"):
            generate(out, **JOB)
    assert not out.exists() and _sweep_cases.CALLS == []
    generate(out, **JOB)  # the lock is free again
    assert read_table(out).complete


_RECORDER = (
    "import sys, time\n"
    "from rft.tables.schema import TableWriter\n"
    "from solvers.sweep.synthetic import li2013_case\n"
    "from rft.tables.schema import read_table\n"
    "t = read_table(sys.argv[1])\n"
    "end = time.monotonic() + float(sys.argv[2])\n"
    "with TableWriter(sys.argv[1]) as w:\n"
    "    print('writing', flush=True)\n"
    "    while time.monotonic() < end:\n"
    "        for i, b in enumerate(t.beta):\n"
    "            for j, g in enumerate(t.gamma):\n"
    "                w.done(i, j, **li2013_case(b, g, mu_c=0.38, rho_c=1638.0, g=9.81))\n")


def test_reading_while_a_job_records_cases_never_calls_the_file_invalid(tmp_path):
    """`rft tables show` (read_table) in a loop while another process records cases as fast as
    it can: every read is a valid table (a case read as done has its numbers, no checksum
    error stays), the number of done cases never goes down."""
    from rft.tables.schema import create_table

    out = tmp_path / "t.h5"
    beta, gamma = angle_grid(15.0, 15.0)
    create_table(out, beta, gamma, medium=dict(MEDIUM, g=9.81), settings={})
    proc = subprocess.Popen([sys.executable, "-c", _RECORDER, str(out), "3"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "writing"
        reads, done = 0, 0
        while proc.poll() is None and reads < 400:
            table = read_table(out)  # validates: raises on a done case with NaN numbers
            assert table.counts["done"] >= done
            done = table.counts["done"]
            reads += 1
    finally:
        proc.kill()
        proc.wait()
    assert reads >= 30 and done > 0


# ------------------------------------------------------------ hardening: bad cases, bad input

def test_a_case_that_never_returns_is_recorded_failed_and_the_job_goes_on(tmp_path):
    from _sweep_cases import hanging_case

    out = tmp_path / "t.h5"
    report = generate(out, **{**JOB, "case_function": hanging_case, "settings": {"hang": 30.0},
                              "case_timeout": 1.0})
    t = read_table(out)
    i, j = 3, 3  # (0, 0) deg on the 30 deg grid
    assert (report.done, report.failed) == (48, 1) and t.status[i, j] == FAILED
    assert t.error[i, j].startswith("TimeoutError: the case did not finish within 1 s")


def test_a_hung_case_in_a_worker_process_restarts_the_worker(tmp_path):
    """With worker processes the stuck one is restarted, so the remaining cases still run on
    the one worker there is."""
    from _sweep_cases import hanging_case

    out = tmp_path / "t.h5"
    report = generate(out, **{**JOB, "beta_step": 90.0, "gamma_step": 90.0, "workers": 1,
                              "processes": True, "case_function": hanging_case,
                              "case_timeout": 2.0})
    t = read_table(out)
    assert (report.done, report.failed) == (8, 1) and t.status[1, 1] == FAILED
    assert "TimeoutError" in t.error[1, 1]


def test_an_implausible_result_is_recorded_failed_and_the_file_stays_valid(tmp_path):
    from _sweep_cases import huge_case

    out = tmp_path / "t.h5"
    report = generate(out, **{**JOB, "case_function": huge_case})
    t = read_table(out)  # valid: the 1e300 never reached the file as data
    assert report.failed == 1 and t.status[3, 3] == FAILED
    assert "implausible alpha" in t.error[3, 3] and np.isnan(t.alpha[3, 3]).all()


@pytest.mark.parametrize("medium, match", [
    (dict(mu_c=-1.0, rho_c=1638.0), "mu_c must be a finite positive number"),
    (dict(mu_c=0.38, rho_c=math.nan), "rho_c must be a finite positive number"),
    (dict(mu_c=0.38, rho_c=1638.0, g=0.0), "g must be a finite positive number")])
def test_a_bad_medium_is_refused_before_the_file_is_written(tmp_path, medium, match):
    out = tmp_path / "t.h5"
    with pytest.raises(ValueError, match=match):
        generate(out, **{**JOB, **medium})
    assert not out.exists()


@pytest.mark.parametrize("medium, settings, match", [
    (dict(mu_c=5.0), {}, "mu_c must lie in"),
    (dict(mu_c=0.38), {"speed": 0.0}, "speed must be a finite positive number"),
    (dict(mu_c=0.38), {"cells_per_length": -3}, "cells_per_length must be a finite positive")])
def test_plasticity_settings_are_refused_before_a_cluster_starts(tmp_path, monkeypatch, medium,
                                                                 settings, match):
    import solvers.sweep.job as job

    def no_cluster(*args):
        raise AssertionError("a cluster was started for a job that cannot run")

    monkeypatch.setattr(job, "_start_client", no_cluster)
    out = tmp_path / "t.h5"
    with pytest.raises(ValueError, match=match):
        generate(out, **{**medium, "rho_c": 1638.0, "settings": settings, "progress": False})
    assert not out.exists()
