"""Cheap case functions for the sweep tests (importable by Dask worker processes: the tests put
this folder on PYTHONPATH for them)."""

from __future__ import annotations

import math
import os
import time

from solvers.sweep.synthetic import li2013_case

FAILING: set = set()  # (beta, gamma) in whole degrees that raise, for in-process tests
CALLS: list = []  # (beta, gamma) in whole degrees of every call in this process


def key(beta, gamma):
    return round(math.degrees(beta)), round(math.degrees(gamma))


def _log(word, k):
    path = os.environ.get("RFT_TEST_CASE_LOG")
    if path:  # one short O_APPEND write per line: safe from several processes
        with open(path, "a") as f:
            f.write(f"{word} {k[0]} {k[1]}\n")


def logged_case(beta, gamma, *, mu_c, rho_c, g, delay=0.0):
    """The Li generic fit (solvers.sweep.synthetic), logging each call and failing on demand."""
    k = key(beta, gamma)
    CALLS.append(k)
    _log("start", k)
    if k in FAILING:
        raise RuntimeError(f"solver diverged at {k}")
    result = li2013_case(beta, gamma, mu_c=mu_c, rho_c=rho_c, g=g, delay=delay)
    _log("end", k)
    return result


def nan_case(beta, gamma, *, mu_c, rho_c, g):
    """Returns NaN alpha at beta = 0, nonsense at beta = 90 deg, the Li generic fit elsewhere."""
    if abs(beta) < 1e-9:
        return (math.nan, 1.0)
    if abs(beta - math.pi / 2) < 1e-9:
        return "forty-two"
    return li2013_case(beta, gamma, mu_c=mu_c, rho_c=rho_c, g=g)


def dying_case(beta, gamma, *, mu_c, rho_c, g):
    """Kills its worker process at (0, 0); the Li generic fit elsewhere."""
    if abs(beta) < 1e-9 and abs(gamma) < 1e-9:
        os._exit(1)
    return li2013_case(beta, gamma, mu_c=mu_c, rho_c=rho_c, g=g)


HANG_AT = (0, 0)  # (beta, gamma) in whole degrees where hanging_case never returns (for a while)


def hanging_case(beta, gamma, *, mu_c, rho_c, g, hang=600.0):
    """The Li generic fit, except at HANG_AT, where it sleeps ``hang`` seconds (a stuck solver)."""
    if key(beta, gamma) == HANG_AT:
        time.sleep(hang)
    return li2013_case(beta, gamma, mu_c=mu_c, rho_c=rho_c, g=g)


def huge_case(beta, gamma, *, mu_c, rho_c, g):
    """Returns alpha 1e300 at (0, 0) (garbage a table must refuse), the Li generic fit elsewhere."""
    if key(beta, gamma) == (0, 0):
        return (1e300, 1.0)
    return li2013_case(beta, gamma, mu_c=mu_c, rho_c=rho_c, g=g)


FAILING3D: set = set()  # (beta, gamma, psi) in whole degrees that raise
CALLS3D: list = []  # (beta, gamma, psi) in whole degrees of every 3D call in this process


def logged_case3d(beta, gamma, psi, *, mu_c, rho_c, g, delay=0.0, y_noise=0.0):
    """The rft3d plate law (solvers.sweep.synthetic.rft3d_case), logging each call, failing on
    demand, with ``y_noise`` N/m^3 added to alpha_y (a solver's noise where it must vanish)."""
    from solvers.sweep.synthetic import rft3d_case

    k = (*key(beta, gamma), round(math.degrees(psi)))
    CALLS3D.append(k)
    if k in FAILING3D:
        raise RuntimeError(f"solver diverged at {k}")
    result = rft3d_case(beta, gamma, psi, mu_c=mu_c, rho_c=rho_c, g=g, delay=delay)
    ax, ay, az = result["alpha"]
    return {"alpha": (ax, ay + y_noise, az), "stderr": (1.0, 2.0, 3.0)}


SAVES: list = []  # (checkpoint, checkpoint_every) given to checkpointed_case3d in this process


def checkpointed_case3d(beta, gamma, psi, *, mu_c, rho_c, g, checkpoint=None,
                        checkpoint_every=None):
    """logged_case3d that takes the job's checkpoint file, writes it as a long case would,
    and deletes it when it finishes; it fails at FAILING3D, leaving its file behind."""
    from pathlib import Path

    SAVES.append((checkpoint, checkpoint_every))
    if checkpoint is not None:
        Path(checkpoint).parent.mkdir(parents=True, exist_ok=True)
        Path(checkpoint).write_text("saved")
    result = logged_case3d(beta, gamma, psi, mu_c=mu_c, rho_c=rho_c, g=g)
    if checkpoint is None:
        return result
    Path(checkpoint).unlink()
    return _ResumedResult(result["alpha"], result["stderr"], RESUMED_WALL_TIME)


checkpointed_case3d.checkpoints = True
RESUMED_WALL_TIME = 1234.5  # s: the whole case's time that checkpointed_case3d reports


class _ResumedResult:
    """A 3D result as rfp3d gives it, with the whole case's wall time in its metadata."""

    def __init__(self, alpha, stderr, wall_time):
        self.alpha_x, alpha_y, self.alpha_z = alpha
        self.stderr_x, stderr_y, self.stderr_z = stderr
        self.metadata = {"alpha_y": alpha_y, "stderr_y": stderr_y, "wall_time": wall_time}
