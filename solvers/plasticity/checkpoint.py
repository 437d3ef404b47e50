"""Save a running simulation now and then, and go on from the last save after a stop.

A 3D table case runs for half an hour or more; a job stopped in the middle of one (Ctrl-C, the
end of a cluster allocation, a crash) used to lose all of it. A :class:`Checkpoint` passed as
``on_step`` to :meth:`Simulation.settle` and :meth:`Simulation.run` pickles the whole simulation,
the progress of the loop it is in included, every ``every`` seconds of wall time; :meth:`load`
gives it back, and ``settle(resume=True)`` / ``run(resume=True)`` go on from the step after the
save. The simulation is deterministic, so a resumed case ends with the same numbers, to the
last bit, as one that never stopped (tests/test_checkpoint.py).

A checkpoint is used only for the computation that wrote it: it records a ``key`` (the case's
arguments, given by the caller) and a stamp of this solver's source files, and :meth:`load`
ignores, with a warning, a file whose key or stamp differ (other settings, or code changed
since) or that cannot be read; the next save replaces it. Files are replaced atomically (written
beside, then renamed), so a stop during a save leaves the previous one whole.

A checkpoint is a pickle: load only files this solver wrote.
"""

from __future__ import annotations

import hashlib
import os
import pickle
import time
import warnings
from pathlib import Path

__all__ = ["Checkpoint", "source_stamp"]

FORMAT = 1

_SOURCE_DIR = Path(__file__).resolve().parent


def source_stamp() -> str:
    """SHA-256 of this solver's source files (``solvers/plasticity/*.py``): a checkpoint is
    resumed only by the code that wrote it."""
    digest = hashlib.sha256()
    for path in sorted(_SOURCE_DIR.glob("*.py")):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


class Checkpoint:
    """A simulation's checkpoint file.

    Parameters
    ----------
    path : str or path-like
        The file (its folder is created on the first save).
    every : float
        Seconds of wall time between saves (0: after every step).
    key : object
        What the simulation computes (picklable, compared with ``==``), e.g. a dict of the
        case's arguments; a file with another key is not resumed.

    Attributes
    ----------
    elapsed : float
        Wall time (s) the computation had taken when the loaded file was saved (0 if nothing
        was loaded); :meth:`wall_time` adds this run's.
    saves : int
        Files written by this object.
    """

    def __init__(self, path, *, every=600.0, key=None):
        if not every >= 0:
            raise ValueError(f"checkpoint interval must be >= 0 s, got {every!r}")
        self.path = Path(path)
        self.every = float(every)
        self.key = key
        self.elapsed = 0.0
        self.saves = 0
        self._stamp = source_stamp()
        self._start = self._last = time.perf_counter()

    def load(self):
        """The simulation saved at :attr:`path` for this key and code, or None (no file, or
        one this computation cannot use: a warning says why)."""
        if not self.path.exists():
            return None
        try:
            with open(self.path, "rb") as f:
                saved = pickle.load(f)
            found = (saved["format"], saved["stamp"], saved["key"])
            elapsed, simulation = float(saved["elapsed"]), saved["simulation"]
        except Exception as err:  # truncated, not a pickle, an old layout: start afresh
            return self._ignore(f"it cannot be read ({type(err).__name__}: {err})")
        if found[0] != FORMAT:
            return self._ignore(f"it has format {found[0]!r}, not {FORMAT}")
        if found[1] != self._stamp:
            return self._ignore("the solver's source has changed since it was saved")
        if found[2] != self.key:
            return self._ignore("it was saved for another computation (its key differs)")
        self.elapsed = elapsed
        self._start = self._last = time.perf_counter()
        return simulation

    def _ignore(self, why):
        warnings.warn(f"checkpoint {self.path} not resumed: {why}; starting afresh (the next "
                      f"save replaces it)", RuntimeWarning, stacklevel=3)
        return None

    def wall_time(self) -> float:
        """Wall time (s) of the computation so far, the runs before the loaded save included."""
        return self.elapsed + time.perf_counter() - self._start

    def __call__(self, sim):
        """``on_step``: save ``sim`` if ``every`` seconds have passed since the last save."""
        if time.perf_counter() - self._last >= self.every:
            try:
                self.save(sim)
            except OSError as err:  # a full disk or a folder this host cannot write
                warnings.warn(f"checkpoint {self.path} could not be saved ({err}); the "
                              f"computation goes on without checkpoints", RuntimeWarning,
                              stacklevel=2)
                self.every = float("inf")

    def save(self, sim):
        """Write ``sim`` to :attr:`path` now (atomically)."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        partial = self.path.with_name(f"{self.path.name}.{os.getpid()}.partial")
        payload = {"format": FORMAT, "stamp": self._stamp, "key": self.key,
                   "elapsed": self.wall_time(), "simulation": sim}
        with open(partial, "wb") as f:
            pickle.dump(payload, f, protocol=pickle.HIGHEST_PROTOCOL)
            f.flush()
            os.fsync(f.fileno())
        os.replace(partial, self.path)
        self.saves += 1
        self._last = time.perf_counter()

    def remove(self):
        """Delete the file (the computation has finished)."""
        self.path.unlink(missing_ok=True)


def run_to_end(saver, build, duration, *, record_every):
    """Settle and run a simulation to the end of its motion, going on from ``saver``'s file.

    Parameters
    ----------
    saver : Checkpoint or None
        Where the running simulation saves itself (None: no saves). A save of this
        computation is loaded and goes on from its step; the file is deleted at the end.
    build : callable
        ``build()``: the new simulation, when there is nothing to resume.
    duration : callable
        ``duration(sim)``: seconds of motion to run (``sim`` the resumed or new simulation,
        whose intruders carry their ramp times).
    record_every : int
        Steps between force records (``Simulation.run``).

    Returns
    -------
    sim : Simulation or Simulation3D
        The simulation at the end of its motion.
    wall_time : float
        Seconds of wall time of the whole computation, the runs before a resumed save included.
    """
    started = time.perf_counter()
    sim = None if saver is None else saver.load()
    if sim is None:
        sim = build()
    if sim.motion_time is None:  # not moving yet: the save (if any) came while settling
        sim.settle(on_step=saver, resume=True)
    sim.run(duration(sim), record_every=record_every, on_step=saver, resume=True)
    if saver is None:
        return sim, time.perf_counter() - started
    saver.remove()
    return sim, saver.wall_time()
