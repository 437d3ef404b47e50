"""The table-generation job: every (beta, gamma) case of a table on Dask distributed.

The client process is the only writer of the HDF5 file. Workers compute cases and return numbers;
the client records each one as it arrives and flushes it (:class:`rft.tables.schema.TableWriter`),
so whatever stops the job -- Ctrl-C, kill -9, a lost worker, a crashed node -- the cases already
recorded stay recorded, and running the same command again computes only the rest. A case whose
function raises is recorded as failed with its error message and is run again only on request
(``retry_failed=True``); so is a case that does not finish within ``case_timeout`` seconds (its
worker process is then restarted, so that the hung computation stops) and one whose alpha is not
plausible for the medium (:func:`rft.tables.schema.case_problem`). A file whose recorded medium,
settings, grid or case function differ from the job's is never mixed into: the job stops with an
error naming the differences. One job per file: a job holds the table's lock
(:func:`rft.tables.schema.table_lock`) from before it creates or opens the file until it ends,
and a second job started on the same file stops at once with an error (it never replaces the
first one's file). The medium and settings are checked before the file is created or a cluster
started (a case function may add its own checks as ``case_function.check(medium, settings)``).

A 3D table (``psi_step``: alpha(beta, gamma, psi) of the 3D solver,
:func:`solvers.sweep.cases.plasticity_case3d`) stores psi in [0, 90] deg and computes only the
cases that the symmetries of the 3D law do not give (:func:`rft.tables.symmetry3d.grid_plan`):
each computed case is recorded with the components its symmetries force to zero set to exactly
0 (their error then covers the measured value), and at once its images, done with 0 attempts,
or failed with the computed case's error. A job stopped between the two fills the images in when
it resumes, without computing anything.

A case of the 3D solver runs for half an hour or more, so it saves itself every
``checkpoint_every`` seconds (10 minutes by default) to its own file in ``out`` +
``.checkpoints/``; after a stop the resumed job's cases go on from their last save, and end with
the numbers they would have given without the stop (:mod:`solvers.plasticity.checkpoint`). A
stop then loses at most those minutes of each running case, not the whole case.
"""

from __future__ import annotations

import json
import math
import os
import signal
import socket
import sys
import threading
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

from solvers.sweep.cases import (MEDIUM_KEYS, normalise_result, plasticity_case,
                                 plasticity_case3d, qualified_name, resolve_settings)

__all__ = ["generate", "SweepReport", "SettingsMismatch", "run_case", "plan", "JobPlan",
           "checkpoint_path", "checkpoint_folder"]


class SettingsMismatch(ValueError):
    """The job's settings differ from those recorded in the file it would resume."""


@dataclass
class SweepReport:
    """What a :func:`generate` call did.

    Attributes
    ----------
    path : str
        The table file.
    ran : int
        Cases computed by this call (done or failed).
    done, failed, pending : int
        Cases by status in the file afterwards.
    elapsed : float
        Wall time of the call (s).
    """

    path: str
    ran: int
    done: int
    failed: int
    pending: int
    elapsed: float

    @property
    def complete(self) -> bool:
        return self.failed == 0 and self.pending == 0


DEFAULT_CASE_TIMEOUT = 4 * 3600.0  # s: a production case takes about a minute on one core
DEFAULT_CHECKPOINT_EVERY = 600.0  # s: a stop loses at most this much of each running case


def checkpoint_folder(out) -> Path:
    """The folder of a table's case checkpoints: ``out`` + ``.checkpoints``, absolute (workers
    on other hosts reach it where the file system is shared; elsewhere they cannot, and their
    cases run without resuming)."""
    out = Path(out).resolve()
    return out.with_name(out.name + ".checkpoints")


def checkpoint_path(out, index) -> Path:
    """The checkpoint file of case ``index`` (grid indices) of the table ``out``."""
    return checkpoint_folder(out) / f"case-{'-'.join(map(str, index))}.pickle"


def _remove_empty(folder):
    try:
        folder.rmdir()  # only when empty: the checkpoints of unfinished cases stay
    except OSError:
        pass


class JobPlan(NamedTuple):
    """What :func:`plan` found: the cases to run and everything needed to run them."""

    todo: list  # grid indices (i, j) or (i, j, k), coarse cases first
    beta: np.ndarray
    gamma: np.ndarray
    medium: dict
    settings: dict
    case_function: object
    psi: np.ndarray | None = None  # 3D tables only
    symmetry: object = None  # rft.tables.symmetry3d.GridPlan of a 3D table
    refill: tuple = ()  # computed 3D cases recorded before a stop whose images are missing


# ------------------------------------------------------------------------- worker side

def run_case(case_function, i, j, beta, gamma, medium, settings, timeout=None, *, k=None,
             psi=None, checkpoint=None, checkpoint_every=None):
    """Run one case on a worker and package the outcome (never raises for a failed case).

    Parameters
    ----------
    timeout : float, optional
        Seconds the case may take; past them it is recorded as failed (``hung`` set) and this
        returns while the computation goes on in a daemon thread until its worker is restarted.
    k, psi : int and float, optional
        The psi index and angle of a 3D table's case (the case function then gets psi as its
        third argument and returns three components).
    checkpoint, checkpoint_every : str and float, optional
        The case's checkpoint file and the seconds between saves, passed on to a case function
        that takes them (``case_function.checkpoints``, :mod:`solvers.sweep.cases`).

    Returns
    -------
    dict
        ``i, j, ok, alpha, stderr, error, wall_time, worker, hung`` (and ``k`` in 3D);
        ``wall_time`` is this call's, or for a case given a checkpoint the whole case's as its
        result's ``metadata["wall_time"]`` gives it (the runs before a resume included).
    """
    start = time.perf_counter()
    record = {"i": i, "j": j, "worker": f"{socket.gethostname()}:{os.getpid()}", "hung": False}
    angles = (beta, gamma)
    if psi is not None:
        record["k"], angles = k, (beta, gamma, psi)
    outcome = {}
    if checkpoint is not None:
        settings = dict(settings, checkpoint=checkpoint, checkpoint_every=checkpoint_every)
    if timeout is None:
        _compute(outcome, case_function, angles, medium, settings)
    else:
        runner = threading.Thread(target=_compute, daemon=True, name=f"rfp-case-{i}-{j}",
                                  args=(outcome, case_function, angles, medium, settings))
        runner.start()
        runner.join(timeout)
    if "error" in outcome:
        record.update(ok=False, error=outcome["error"])
    elif "alpha" in outcome:
        record.update(ok=True, alpha=outcome["alpha"], stderr=outcome["stderr"], error="")
    else:
        record.update(ok=False, hung=True,
                      error=f"TimeoutError: the case did not finish within {timeout:g} s "
                            f"(--case-timeout); --retry-failed runs it again")
    # a case resumed from its checkpoint reports the whole case's time, the runs before included
    record["wall_time"] = outcome.get("wall_time", time.perf_counter() - start)
    return record


def _compute(outcome, case_function, angles, medium, settings):
    try:
        result = case_function(*angles, **medium, **settings)
        outcome["alpha"], outcome["stderr"] = normalise_result(result, len(angles))
        meta = getattr(result, "metadata", None)
        if settings.get("checkpoint") and isinstance(meta, dict) and "wall_time" in meta:
            outcome["wall_time"] = float(meta["wall_time"])
    except Exception as err:  # the failure is data: stored with its message, retried on request
        frame = traceback.extract_tb(err.__traceback__)[-1:] or None
        where = f" (at {Path(frame[0].filename).name}:{frame[0].lineno} in {frame[0].name})" \
            if frame else ""
        outcome["error"] = f"{type(err).__name__}: {err}{where}"


# ------------------------------------------------------------------------- client side

def _differences(table, medium, settings, case_name, beta, gamma, psi=None) -> list[str]:
    """What differs between a file's record and this job (one line each)."""
    out = []
    for key in MEDIUM_KEYS:
        if not math.isclose(table.medium[key], medium[key], rel_tol=1e-12, abs_tol=0.0):
            out.append(f"{key}: file {table.medium[key]!r}, job {medium[key]!r}")
    job_settings = json.loads(json.dumps(settings, sort_keys=True))
    for key in sorted(set(table.settings) | set(job_settings)):
        mine, theirs = job_settings.get(key, "(unset)"), table.settings.get(key, "(unset)")
        if mine != theirs:
            out.append(f"setting {key}: file {theirs!r}, job {mine!r}")
    for name, axis, step in (("beta", table.beta, beta), ("gamma", table.gamma, gamma)):
        if axis.shape != step.shape or not np.allclose(axis, step, rtol=0, atol=1e-12):
            out.append(f"{name} grid: file {axis.size} angles ({_step(axis)}), job "
                       f"{step.size} ({_step(step)})")
    if (table.psi is None) != (psi is None):
        def kind(axis):
            return "none (a 2D table)" if axis is None else f"{axis.size} angles ({_step(axis)})"
        out.append(f"psi grid: file {kind(table.psi)}, job {kind(psi)}")
    elif psi is not None and (table.psi.shape != psi.shape or
                              not np.allclose(table.psi, psi, rtol=0, atol=1e-12)):
        out.append(f"psi grid: file {table.psi.size} angles ({_step(table.psi)}), job "
                   f"{psi.size} ({_step(psi)})")
    recorded = table.attrs.get("case_function", "")
    if recorded != case_name:
        out.append(f"case function: file {recorded!r}, job {case_name!r}")
    return out


def _step(axis):
    steps = np.degrees(np.diff(axis))
    if steps.size and np.allclose(steps, steps[0]):
        return f"step {steps[0]:.6g} deg"
    return "uneven steps"


def plan(out, *, mu_c, rho_c, g=9.81, beta_step=15.0, gamma_step=15.0, settings=None,
         case_function=None, retry_failed=False, overwrite=False, psi_step=None) -> JobPlan:
    """Open or create the table file for a job and list the cases it has to run.

    Same parameters as :func:`generate`. Returns a :class:`JobPlan` (it unpacks as ``todo,
    beta, gamma, medium, settings, case_function, psi, symmetry, refill``) with ``todo`` a list
    of grid indices, coarse cases first: (i, j), or for a 3D table (i, j, k) of the cases that
    :func:`rft.tables.symmetry3d.grid_plan` says to compute. It takes no lock:
    :func:`generate` calls it holding :func:`rft.tables.schema.table_lock`.

    Raises
    ------
    SettingsMismatch
        The existing file was made with other settings.
    rft.tables.TableError
        The existing file is not a valid table (it is left alone).
    """
    from rft.tables.schema import DONE, FAILED, PENDING, angle_grid, create_table, psi_grid, \
        read_table

    three_d = psi_step is not None
    if case_function is None:
        case_function = plasticity_case3d if three_d else plasticity_case
    _check_angles(case_function, three_d)
    case_name = qualified_name(case_function)
    medium = _medium(mu_c, rho_c, g)
    settings = resolve_settings(case_function, settings)
    check = getattr(case_function, "check", None)
    if check is not None:  # refuse settings the cases cannot run with, before any file exists
        check(medium, settings)
    beta, gamma = angle_grid(beta_step, gamma_step)
    psi = psi_grid(psi_step) if three_d else None
    symmetry = None
    if three_d:
        from rft.tables.symmetry3d import grid_plan

        symmetry = grid_plan(beta, gamma, psi)
    path = Path(out)
    if path.exists() and not overwrite:
        table = read_table(path)  # a corrupt file raises here and is never overwritten
        diff = _differences(table, medium, settings, case_name, beta, gamma, psi)
        if diff:
            raise SettingsMismatch(
                f"{path} was made with other settings and is not mixed into:\n  "
                + "\n  ".join(diff)
                + "\n(rerun with the file's settings to resume it, or write a new file)")
        status = table.status
    else:
        attrs = {"symmetry": SYMMETRY_NOTE} if three_d else None
        create_table(path, beta, gamma, medium=medium, settings=settings,
                     case_function=case_name, overwrite=overwrite, psi=psi, attrs=attrs)
        status = np.zeros((beta.size, gamma.size) + (() if psi is None else (psi.size,)),
                          dtype=np.int8)
    wanted = (status == PENDING) | ((status == FAILED) & bool(retry_failed))
    refill = []
    if three_d:
        computed = np.zeros(status.shape, dtype=bool)
        computed[tuple(np.array(symmetry.computed).T)] = True
        wanted &= computed
        # a computed case recorded, but one of its images not (a job stopped in between)
        refill = [c for c in symmetry.computed if status[c] in (DONE, FAILED) and not wanted[c]
                  and any(status[cell] != status[c] for cell, _ in symmetry.images(c))]
    todo = sorted(map(tuple, np.argwhere(wanted).tolist()), key=_coarse_first)
    return JobPlan(todo, beta, gamma, medium, settings, case_function, psi, symmetry, refill)


SYMMETRY_NOTE = ("3D table: psi stored in [0, 90] deg; cases related by the symmetries S1-S4 of "
                 "rft.tables.symmetry3d and by its assumption A (beta = 0: no psi dependence) "
                 "are derived from one computed case (done with 0 attempts)")


def _check_angles(case_function, three_d):
    """Refuse a 2D case function for a 3D table and the other way round."""
    import inspect

    declared = getattr(case_function, "angles", None)
    try:
        params = inspect.signature(case_function).parameters.values()
    except (TypeError, ValueError):
        return  # no signature to read: the first case will tell
    positional = [p for p in params if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    takes_psi = declared == 3 or (declared is None and len(positional) >= 3)
    name = qualified_name(case_function)
    if three_d and not takes_psi:
        raise TypeError(f"{name} computes 2D cases f(beta, gamma, ...): a 3D table "
                        f"(psi_step) needs f(beta, gamma, psi, ...), e.g. "
                        f"solvers.sweep.cases:plasticity_case3d")
    if not three_d and declared == 3:
        raise TypeError(f"{name} computes 3D cases f(beta, gamma, psi, ...): give psi_step "
                        f"(--psi-step) for a 3D table")


def _medium(mu_c, rho_c, g) -> dict:
    """The medium as floats, each finite and positive (ValueError naming the bad one)."""
    medium = {}
    for key, value, unit in (("mu_c", mu_c, ""), ("rho_c", rho_c, " kg/m^3"),
                             ("g", g, " m/s^2")):
        try:
            medium[key] = float(value)
        except (TypeError, ValueError):
            medium[key] = math.nan
        if not (math.isfinite(medium[key]) and medium[key] > 0):
            raise ValueError(f"{key} must be a finite positive number{unit}, got {value!r}")
    return medium


def _coarse_first(index):
    """Sort key: cases on coarser sub-grids first, so a part-done table already spans the
    square (every 8th angle, then every 4th, ...)."""
    def level(k):
        return min((k & -k).bit_length(), 6) if k else 6  # trailing zeros, capped
    return (-min(level(k) for k in index), *index)


def _require_extra():
    """Raise an ImportError naming the ``cluster`` extra if dask or tqdm is missing."""
    try:
        import dask.distributed  # noqa: F401
        import tqdm  # noqa: F401
    except ImportError as err:
        raise ImportError(f"table generation needs dask[distributed] and tqdm ({err}): "
                          f"pip install 'granular-rft[cluster]'") from None


def _start_client(client, scheduler, workers, processes):
    """(client, things to close): the given client, one on a scheduler, or a LocalCluster."""
    import dask
    from dask.distributed import Client, LocalCluster

    if client is not None:
        return client, []
    if scheduler is not None:
        client = Client(scheduler)
        return client, [client]
    n = workers or os.cpu_count() or 1
    # One thread a worker: a case is one single-threaded solver run.
    # Any free port for the dashboard: 8787 may be taken by another user's cluster.
    # Worker saturation 1: a worker holds only the case it runs, the rest wait on the
    # scheduler, so a worker that dies takes no queued (innocent) cases with it.
    with dask.config.set({"distributed.scheduler.worker-saturation": 1.0}):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=processes,
                               dashboard_address=":0")
    client = Client(cluster)
    return client, [client, cluster]


def _say(message, quiet):
    if not quiet:
        print(message, file=sys.stderr, flush=True)


def generate(out, *, mu_c, rho_c, g=9.81, beta_step=15.0, gamma_step=15.0, settings=None,
             case_function=None, workers=None, scheduler=None, client=None, processes=True,
             retry_failed=False, overwrite=False, progress=True, on_case=None,
             case_timeout=DEFAULT_CASE_TIMEOUT, psi_step=None,
             checkpoint_every=DEFAULT_CHECKPOINT_EVERY) -> SweepReport:
    """Compute an RFP table: every (beta, gamma) case of the grid, on Dask distributed.

    Resumable: call it again with the same arguments after any interruption and it runs only
    the cases not yet recorded.

    Parameters
    ----------
    out : str or path-like
        Table file (HDF5); created if missing, resumed if present.
    mu_c, rho_c, g : float
        Medium: friction, critical density (kg/m^3), gravity (m/s^2).
    beta_step, gamma_step : float
        Grid steps in degrees over [-90, 90] (each must divide 180).
    psi_step : float, optional
        Make a 3D table alpha(beta, gamma, psi) with psi over [0, 90] deg in steps of this many
        degrees (dividing 90), computing only the cases the symmetries of
        :mod:`rft.tables.symmetry3d` do not give; the default case function is then
        :func:`solvers.sweep.cases.plasticity_case3d`. None (default): a 2D table.
    settings : dict, optional
        Solver settings (JSON scalars) passed to the case function; its defaults fill the rest
        and all are recorded in the file.
    case_function : callable, optional
        ``f(beta, gamma, *, mu_c, rho_c, g, **settings)`` (:mod:`solvers.sweep.cases`), or
        ``f(beta, gamma, psi, ...)`` with ``psi_step``; default
        :func:`solvers.sweep.cases.plasticity_case` (3D: ``plasticity_case3d``). Must be
        importable on the workers.
    workers : int, optional
        Worker processes of the LocalCluster started by default (default: CPU count).
    scheduler : str, optional
        Address of a running Dask scheduler (e.g. ``"tcp://10.0.0.1:8786"``) instead.
    client : dask.distributed.Client, optional
        A client to use instead (not closed here).
    processes : bool
        LocalCluster with worker processes (default) or threads (for cheap case functions).
    retry_failed : bool
        Run failed cases again.
    overwrite : bool
        Start the file afresh instead of resuming it.
    progress : bool
        Show a tqdm progress bar (cases done, failed, time left) and status lines on stderr.
    on_case : callable, optional
        Called as ``on_case(record)`` after each case is recorded (``record`` as returned by
        :func:`run_case`).
    case_timeout : float or None
        Seconds a case may run (default 4 hours); a case that takes longer is recorded as failed
        and its worker restarted (worker processes only: a thread cannot be stopped). None: no
        limit.
    checkpoint_every : float or None
        Seconds of wall time between the checkpoints of a running case, for a case function
        that takes them (``checkpoints = True``, as the 3D solver's): each case saves itself to
        its own file in the folder ``out`` + ``.checkpoints`` (:func:`checkpoint_path`), a
        stopped job's running cases go on from their last save when it resumes, and a file is
        deleted when its case finishes (the folder when it is empty). None: no checkpoints.

    Returns
    -------
    SweepReport

    Raises
    ------
    SettingsMismatch
        ``out`` holds a table made with other settings.
    rft.tables.TableError
        ``out`` exists and is not a valid table, or another job is writing it
        (:class:`rft.tables.schema.TableBusy`).
    ValueError
        A medium or setting the cases cannot run with (before any file is written).
    KeyboardInterrupt
        Re-raised after a clean stop; every recorded case is on disk.
    """
    from rft.tables.schema import TableWriter, read_table, table_lock

    start = time.perf_counter()
    if scheduler is not None and (workers is not None or client is not None):
        raise ValueError("give at most one of scheduler, workers and client")
    if checkpoint_every is not None and not (checkpoint_every > 0):
        raise ValueError(f"checkpoint_every must be a positive number of seconds or None, got "
                         f"{checkpoint_every!r}")
    if case_timeout is not None and not (case_timeout > 0):
        raise ValueError(f"case_timeout must be a positive number of seconds or None, got "
                         f"{case_timeout!r}")
    with table_lock(out):  # held until the end: one job per file
        job = plan(
            out, mu_c=mu_c, rho_c=rho_c, g=g, beta_step=beta_step, gamma_step=gamma_step,
            settings=settings, case_function=case_function, retry_failed=retry_failed,
            overwrite=overwrite, psi_step=psi_step)
        quiet = not progress
        table = read_table(out)
        before = table.counts
        computed = "" if job.symmetry is None else \
            f" ({len(job.symmetry.computed)} computed, the others by symmetry)"
        _say(f"{out}: {table.status.size} cases{computed}: {before['done']} done, "
             f"{before['failed']} failed{'' if retry_failed else ' (not retried)'}, "
             f"{len(job.todo)} to run", quiet)
        ran = 0
        if job.todo or job.refill:
            with TableWriter(out) as writer:
                writer.touch()
                for index in job.refill:  # images a stopped job did not write
                    _write_images(writer, job.symmetry, index, table)
                if job.todo:
                    saves = None if checkpoint_every is None else (out, checkpoint_every)
                    ran = _run(writer, job, _start_client,
                               (client, scheduler, workers, processes), quiet, on_case,
                               case_timeout, saves)
                _remove_empty(checkpoint_folder(out))
        after = read_table(out).counts
    if after["failed"]:
        _say(f"{out}: {after['failed']} cases failed; `rft tables show {out}` lists them, "
             f"--retry-failed (retry_failed=True) runs them again", quiet)
    return SweepReport(path=str(out), ran=ran, done=after["done"], failed=after["failed"],
                       pending=after["pending"], elapsed=time.perf_counter() - start)


def _record(writer, rec, medium, symmetry=None):
    """Record one case's outcome; in a 3D table with its images (:func:`_write_images`)."""
    from rft.tables.schema import case_problem

    index = (rec["i"], rec["j"]) + ((rec["k"],) if "k" in rec else ())
    problem = case_problem(rec["alpha"], medium, len(index)) if rec["ok"] else None
    if problem:  # a number the table would refuse: recorded as a failure, never as data
        rec.update(ok=False, error=f"ValueError: the case function returned {problem}")
    if rec["ok"]:
        alpha, stderr = rec["alpha"], rec["stderr"]
        if symmetry is not None:
            alpha, stderr = _symmetric_part(symmetry.projector[index], alpha, stderr)
        writer.done(*index, alpha=alpha, stderr=stderr, wall_time=rec["wall_time"])
    else:
        writer.failed(*index, error=rec["error"], wall_time=rec["wall_time"])
    if symmetry is not None:
        _write_images(writer, symmetry, index, rec)


def _symmetric_part(projector, alpha, stderr):
    """The measured alpha with the components its symmetries force to zero set to 0.

    Such a component's error becomes ``hypot(measured value, its error)``, so that it covers
    the value measured (as :func:`rft.tables.symmetry.symmetrize` does); with an unknown
    (NaN) error, the measured value alone.
    """
    alpha, stderr = np.asarray(alpha, float), np.asarray(stderr, float)
    kept = projector @ alpha
    zeroed = np.all(projector == 0.0, axis=1)
    errors = np.where(zeroed, np.hypot(alpha, np.nan_to_num(stderr)), stderr)
    return kept + 0.0, errors  # + 0.0: a zero is +0.0


def _write_images(writer, symmetry, index, source):
    """Record the cases that the symmetries fill from computed case ``index``.

    ``source``: the case's record (a dict from :func:`run_case`, after :func:`_record`) or the
    table read from the file (resuming). Done images get ``T @ alpha`` with errors
    ``sqrt(T^2 @ stderr^2)``; the images of a failed case fail with its error.
    """
    if isinstance(source, dict):
        ok = source["ok"]
        error = source.get("error", "")
        if ok:
            alpha, stderr = _symmetric_part(symmetry.projector[index], source["alpha"],
                                            source["stderr"])
    else:
        from rft.tables.schema import DONE

        ok = source.status[index] == DONE
        alpha, stderr, error = source.alpha[index], source.stderr[index], source.error[index]
    for cell, T in symmetry.images(index):
        if ok:
            writer.done(*cell, alpha=T @ alpha + 0.0, stderr=np.sqrt((T ** 2) @ stderr ** 2),
                        derived=True)
        else:
            writer.failed(*cell, error=f"derived by symmetry from the failed case {index}: "
                                       f"{error}", derived=True)


def _run(writer, job, starter, how, quiet, on_case, case_timeout=None, saves=None):
    """Submit the cases of ``job`` (:class:`JobPlan`), record each as it finishes; returns the
    number recorded. ``saves``: (table path, seconds between checkpoints) or None."""
    _require_extra()
    from dask.distributed import as_completed
    from tqdm.auto import tqdm

    todo, beta, gamma, psi = job.todo, job.beta, job.gamma, job.psi
    client, owned = starter(*how)
    _say(f"dask: {len(client.scheduler_info().get('workers', {}))} workers, dashboard "
         f"{client.dashboard_link}", quiet)
    futures, ran, failed = {}, 0, 0  # future -> (i, j)
    bar = tqdm(total=len(todo), desc="cases", unit="case", disable=quiet, file=sys.stderr,
               dynamic_ncols=True)
    interrupted, restore = _watch_sigint()
    try:
        for rank, index in enumerate(todo):
            i, j = index[:2]
            three_d = {} if psi is None else {"k": index[2], "psi": float(psi[index[2]])}
            name = "-".join(map(str, index))
            if saves is not None and getattr(job.case_function, "checkpoints", False):
                three_d.update(checkpoint=str(checkpoint_path(saves[0], index)),
                               checkpoint_every=float(saves[1]))
            future = client.submit(run_case, job.case_function, i, j, float(beta[i]),
                                   float(gamma[j]), job.medium, job.settings, case_timeout,
                                   **three_d, pure=False, priority=-rank,
                                   key=f"rfp-case-{name}-{os.urandom(4).hex()}")
            futures[future] = index
        for future in as_completed(list(futures)):
            index = futures.pop(future)
            try:
                rec = future.result()
            except Exception as err:  # a lost worker (KilledWorker) or a serialisation error
                rec = {"i": index[0], "j": index[1], "ok": False, "wall_time": math.nan,
                       "error": f"{type(err).__name__}: {err} (the worker running it was "
                                f"lost; --retry-failed runs it again)"}
                if len(index) == 3:
                    rec["k"] = index[2]
            _record(writer, rec, job.medium, job.symmetry)
            if rec.get("hung"):
                _restart_worker(client, future, quiet)
            ran += 1
            failed += not rec["ok"]
            bar.set_postfix(done=ran - failed, failed=failed, refresh=False)
            bar.update(1)
            if on_case is not None:
                on_case(rec)
            if interrupted:  # the KeyboardInterrupt was swallowed (raised inside a __del__)
                raise KeyboardInterrupt
    except KeyboardInterrupt:
        bar.close()
        _say(f"\ninterrupted: {ran} cases recorded this run; run the same command again to "
             f"resume", quiet=False)
        raise
    finally:
        restore()
        bar.close()
        for thing in owned:
            _close(thing)
    return ran


def _restart_worker(client, future, quiet):
    """Restart the worker process left running a hung case (it would hold a core forever)."""
    try:
        who = list(client.who_has([future]).get(future.key) or ())
        failed = client.restart_workers(who, raise_for_error=False) if who else {}
    except Exception as err:  # a scheduler without the call: say so, go on
        failed = {"worker": f"{type(err).__name__}: {err}"}
    if failed and any(v != "OK" for v in dict(failed).values()):
        _say(f"could not restart the worker of a hung case ({failed}; a thread worker cannot "
             f"be stopped): its computation runs on in the background", quiet)


def _watch_sigint():
    """Remember a Ctrl-C as well as raising KeyboardInterrupt.

    Python ignores an exception raised inside a finaliser, and dask's ``Future.__del__`` runs
    often in the main thread: a SIGINT landing there would be lost and the job would run on.
    Returns (a list that is non-empty once SIGINT arrived, a function restoring the old handler).
    """
    seen = []
    if threading.current_thread() is not threading.main_thread():
        return seen, lambda: None
    previous = signal.getsignal(signal.SIGINT)
    if not callable(previous):  # SIG_IGN (Ctrl-C ignored) or SIG_DFL: leave it alone
        return seen, lambda: None

    def handler(signum, frame):
        seen.append(signum)
        previous(signum, frame)

    signal.signal(signal.SIGINT, handler)
    return seen, lambda: signal.signal(signal.SIGINT, previous)


def _close(thing):
    try:
        thing.close()
    except Exception:  # closing a cluster during shutdown may complain; the data are on disk
        pass
