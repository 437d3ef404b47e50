"""Checkpoints of a running simulation (solvers.plasticity.checkpoint): a simulation stopped
right after a save and resumed from the file ends in the same state, to the last bit, as one
that never stopped; a file that belongs to another computation is never resumed."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

from solvers.plasticity import (GLASS_BEADS, Bed, Bed3D, InputError, Intruder, Intruder3D, Plate,
                                Plate3D, Simulation, Simulation3D)
from solvers.plasticity.checkpoint import Checkpoint


class _Stop(Exception):
    """The job killed right after a save."""


def _stop_at(saver, n):
    """``on_step`` that saves at its ``n``-th call and then stops the run."""
    calls = [0]

    def on_step(sim):
        calls[0] += 1
        if calls[0] == n:
            saver.save(sim)
            raise _Stop

    return on_step


def _plate_2d():
    bed = Bed(width=0.1, height=0.06, dx=0.005)
    plate = Intruder(Plate(0.02, 0.0), position=(0.05, 0.035), velocity=(0.05, -0.1),
                     ramp_time=0.002)
    return Simulation(bed, GLASS_BEADS, [plate], threads=1)


def _plate_3d():
    bed = Bed3D(width=0.06, breadth=0.05, height=0.04, dx=0.005, ppc=1)
    plate = Intruder3D(Plate3D(0.02, 0.02), position=(0.03, 0.025, 0.025),
                       velocity=(0.05, 0.0, -0.1), ramp_time=0.002)
    return Simulation3D(bed, GLASS_BEADS, [plate], threads=1)


SETTLE, RUN = 30, 40  # steps


def _finish(sim, on_step=None, resume=False):
    if sim.motion_time is None:
        sim.settle(duration=SETTLE * sim.dt, on_step=on_step, resume=resume)
    sim.run(RUN * sim.dt, record_every=7, on_step=on_step, resume=resume)
    return sim


def _assert_same(a, b):
    arrays = {k for k, v in vars(a).items() if isinstance(v, np.ndarray)}
    assert arrays == {k for k, v in vars(b).items() if isinstance(v, np.ndarray)}
    for name in sorted(arrays):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert (a.time, a.step_count, a.motion_time) == (b.time, b.step_count, b.motion_time)
    ta, fa, pa = a.force_history(subtract=None)
    tb, fb, pb = b.force_history(subtract=None)
    for x, y in ((ta, tb), (fa, fb), (pa, pb)):
        np.testing.assert_array_equal(x, y)
    np.testing.assert_array_equal(a.rest_force, b.rest_force)


@pytest.mark.parametrize("make", [_plate_2d, _plate_3d], ids=["2d", "3d"])
@pytest.mark.parametrize("stop", [12, SETTLE + 17], ids=["settling", "moving"])
def test_a_resumed_simulation_ends_as_one_that_never_stopped(make, stop, tmp_path):
    reference = _finish(make())
    saver = Checkpoint(tmp_path / "case.pickle", key="case")
    with pytest.raises(_Stop):
        _finish(make(), on_step=_stop_at(saver, stop))
    resumed = Checkpoint(tmp_path / "case.pickle", key="case").load()
    assert resumed.step_count == stop
    _assert_same(reference, _finish(resumed, resume=True))
    assert len(reference.force_history()[0]) == math.ceil(RUN / 7)
    assert np.abs(reference.force_history()[1]).max() > 0  # a real force, not zeros


def test_the_3d_grid_mass_stays_a_view_of_the_grid(tmp_path):
    sim = _plate_3d()
    sim.settle(duration=3 * sim.dt)
    saver = Checkpoint(tmp_path / "c.pickle")
    saver.save(sim)
    loaded = saver.load()
    assert np.shares_memory(loaded.grid_m, loaded.grid)


def test_resume_refuses_another_loop(tmp_path):
    sim = _plate_2d()
    saver = Checkpoint(tmp_path / "c.pickle")
    with pytest.raises(_Stop):
        _finish(sim, on_step=_stop_at(saver, 5))
    sim = saver.load()
    with pytest.raises(InputError, match="stopped part-way through a settle"):
        sim.run(RUN * sim.dt, resume=True)
    with pytest.raises(InputError, match="settle with other settings: steps 10 .the stopped "
                                         r"settle.s: \d+."):
        sim.settle(duration=10 * sim.dt, resume=True)
    sim.settle(duration=SETTLE * sim.dt, resume=True)
    with pytest.raises(_Stop):
        sim.run(RUN * sim.dt, record_every=7, on_step=_stop_at(saver, 3))
    with pytest.raises(InputError, match="other settings: steps 20 .the stopped run.s: 40."):
        sim.run(20 * sim.dt, record_every=7, resume=True)
    with pytest.raises(InputError, match="record_every 5 .the stopped run.s: 7."):
        sim.run(RUN * sim.dt, record_every=5, resume=True)


def test_without_resume_a_stopped_loop_starts_afresh():
    sim = _plate_2d()
    with pytest.raises(_Stop):
        sim.settle(duration=SETTLE * sim.dt, on_step=_raise_at(4))
    sim.settle(duration=10 * sim.dt)
    assert sim.step_count == 4 + 10 and sim._loop is None


def _raise_at(n):
    """``on_step`` that stops the run at its ``n``-th call, saving nothing."""
    calls = [0]

    def on_step(sim):
        calls[0] += 1
        if calls[0] == n:
            raise _Stop

    return on_step


# ------------------------------------------------------------------ files that are not resumed

def _saved(tmp_path, key="k"):
    saver = Checkpoint(tmp_path / "c.pickle", every=0.0, key=key)
    saver.save({"state": 1})
    return saver


def test_a_checkpoint_of_another_computation_is_not_resumed(tmp_path):
    _saved(tmp_path, key={"beta": 0.5})
    assert Checkpoint(tmp_path / "c.pickle", key={"beta": 0.5}).load() == {"state": 1}
    with pytest.warns(RuntimeWarning, match="another computation .its key differs"):
        assert Checkpoint(tmp_path / "c.pickle", key={"beta": 0.6}).load() is None


def test_a_checkpoint_of_other_code_is_not_resumed(tmp_path, monkeypatch):
    _saved(tmp_path)
    import solvers.plasticity.checkpoint as checkpoint

    monkeypatch.setattr(checkpoint, "source_stamp", lambda: "edited")
    with pytest.warns(RuntimeWarning, match="source has changed"):
        assert Checkpoint(tmp_path / "c.pickle", key="k").load() is None


@pytest.mark.parametrize("content", [b"", b"not a pickle", pickle.dumps({"format": 1})],
                         ids=["empty", "garbage", "incomplete"])
def test_an_unreadable_checkpoint_is_not_resumed(tmp_path, content):
    (tmp_path / "c.pickle").write_bytes(content)
    with pytest.warns(RuntimeWarning, match="cannot be read"):
        assert Checkpoint(tmp_path / "c.pickle", key="k").load() is None


def test_a_checkpoint_of_this_code_without_its_simulation_is_not_resumed(tmp_path):
    # format, stamp and key all match: only the missing entries can refuse it
    from solvers.plasticity.checkpoint import FORMAT, source_stamp

    header = {"format": FORMAT, "stamp": source_stamp(), "key": "k"}
    (tmp_path / "c.pickle").write_bytes(pickle.dumps(header))
    with pytest.warns(RuntimeWarning, match="cannot be read .KeyError"):
        assert Checkpoint(tmp_path / "c.pickle", key="k").load() is None


def test_an_old_format_is_not_resumed(tmp_path):
    saver = _saved(tmp_path)
    saved = pickle.loads(saver.path.read_bytes())
    saver.path.write_bytes(pickle.dumps(dict(saved, format=0)))
    with pytest.warns(RuntimeWarning, match="format 0"):
        assert Checkpoint(saver.path, key="k").load() is None


def test_no_file_is_nothing_to_resume(tmp_path):
    assert Checkpoint(tmp_path / "none.pickle").load() is None


def test_saves_come_every_so_often_and_replace_the_file_whole(tmp_path):
    saver = Checkpoint(tmp_path / "sub" / "c.pickle", every=3600.0)
    saver({"state": 1})  # not due yet
    assert not saver.path.exists() and saver.saves == 0
    saver.every = 0.0
    saver({"state": 2})
    saver({"state": 3})
    assert saver.saves == 2 and Checkpoint(saver.path).load() == {"state": 3}
    assert [p.name for p in saver.path.parent.iterdir()] == ["c.pickle"]  # no partial left
    saver.remove()
    assert not saver.path.exists()
    saver.remove()  # nothing to remove: fine


def test_a_save_that_fails_stops_the_saves_and_not_the_run(tmp_path):
    (tmp_path / "file").write_text("")
    saver = Checkpoint(tmp_path / "file" / "c.pickle", every=0.0)  # a folder that cannot be
    with pytest.warns(RuntimeWarning, match="could not be saved"):
        saver({"state": 1})
    saver({"state": 2})  # no second warning, no error
    assert saver.every == math.inf


def test_bad_interval_is_refused():
    with pytest.raises(ValueError, match="interval must be >= 0"):
        Checkpoint("x", every=-1.0)
    with pytest.raises(ValueError, match="interval must be >= 0"):
        Checkpoint("x", every=math.nan)


# ------------------------------------------------------------------ a 3D table case

CASE = dict(length=0.0381, depth=0.04, cells_per_length=4, ppc=1, travel=0.3, threads=1,
            n_batches=8)


def test_a_stopped_rfp3d_case_goes_on_and_gives_the_same_alpha(tmp_path, monkeypatch):
    """A 3D table case (rfp3d) stopped in its run and started again with the same checkpoint
    file gives alpha_x, alpha_y, alpha_z equal, to the bit, to those of the case run through;
    the file is gone once the case has finished."""
    import solvers.plasticity.case3d as case3d
    from solvers.plasticity.case3d import rfp3d

    beta, gamma, psi = math.radians(45), math.radians(-30), math.radians(30)
    reference = rfp3d(beta, gamma, width=0.03, psi=psi, **CASE)
    path = tmp_path / "case.pickle"
    steps = reference.metadata["steps"]

    class StopsOnce(Checkpoint):
        def __call__(self, sim):
            if sim.step_count == steps - 25:  # in the measuring window
                self.save(sim)
                raise _Stop

    monkeypatch.setattr(case3d, "Checkpoint", StopsOnce)
    with pytest.raises(_Stop):
        rfp3d(beta, gamma, width=0.03, psi=psi, checkpoint=path, **CASE)
    monkeypatch.setattr(case3d, "Checkpoint", Checkpoint)
    assert path.exists()
    resumed = rfp3d(beta, gamma, width=0.03, psi=psi, checkpoint=path, **CASE)
    assert not path.exists()
    got = (resumed.alpha_x, resumed.metadata["alpha_y"], resumed.alpha_z)
    assert got == (reference.alpha_x, reference.metadata["alpha_y"], reference.alpha_z)
    assert (resumed.stderr_x, resumed.stderr_z) == (reference.stderr_x, reference.stderr_z)
    assert abs(reference.alpha_x) > 1e4 and abs(reference.metadata["alpha_y"]) > 0
    assert resumed.metadata["steps"] == steps
    assert resumed.metadata["resumed_after"] > 0 and reference.metadata["resumed_after"] is None
    assert resumed.metadata["wall_time"] >= resumed.metadata["resumed_after"]


def test_an_rfp3d_checkpoint_of_other_settings_starts_afresh(tmp_path, monkeypatch):
    import solvers.plasticity.case3d as case3d
    from solvers.plasticity.case3d import rfp3d

    path = tmp_path / "case.pickle"

    class StopsAtOnce(Checkpoint):
        def __call__(self, sim):
            self.save(sim)
            raise _Stop

    monkeypatch.setattr(case3d, "Checkpoint", StopsAtOnce)
    with pytest.raises(_Stop):
        rfp3d(0.0, math.pi / 2, checkpoint=path, **CASE)
    with pytest.warns(RuntimeWarning, match="its key differs"), pytest.raises(_Stop):
        rfp3d(0.1, math.pi / 2, checkpoint=path, **CASE)
    saved = pickle.loads(path.read_bytes())  # the new case's, from its first step
    assert saved["key"]["beta"] == 0.1 and saved["simulation"].step_count == 1
