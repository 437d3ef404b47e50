"""HDF5 layout of an RFP table: reading, writing, validation.

One file holds alpha(beta, gamma) -- or, for a 3D table, alpha(beta, gamma, psi) -- for one
medium and one solver setting, on the Li 2013 square beta, gamma in [-pi/2, pi/2] (angles and
local frame of ``docs/conventions.md``, as computed by :mod:`rft.angles`). A plane-strain (2D)
table::

    /beta        (nb,)        float64  dimension scale, rad, strictly increasing
    /gamma       (ng,)        float64  dimension scale, rad, strictly increasing
    /component   (2,)         str      dimension scale: "x", "z"
    /alpha       (nb, ng, 2)  float64  N/m^3, (alpha_x, alpha_z); NaN unless the case is done
    /stderr      (nb, ng, 2)  float64  N/m^3, standard error of the steady mean; NaN if unknown
    /status      (nb, ng)     int8     0 pending, 1 done, 2 failed (CF flag_values/meanings)
    /error       (nb, ng)     S512     UTF-8 error message of a failed case, else empty
    /wall_time   (nb, ng)     float64  s, wall time of the last attempt; NaN if none
    /attempts    (nb, ng)     int16    attempts so far

The traction per unit depth on a leading element is ``-alpha_x r_hat + alpha_z z_hat``.

A 3D table has one more angle axis, psi (the out-of-plane angle of the normal), and three
components; every per-case dataset gains the psi axis after gamma::

    /psi         (np,)            float64  dimension scale, rad, strictly increasing, from 0
                                           (or -pi/2) to pi/2
    /component   (3,)             str      "x", "y", "z"
    /alpha       (nb, ng, np, 3)  float64  N/m^3, (alpha_x, alpha_y, alpha_z)
    /stderr      (nb, ng, np, 3)  float64
    /status, /error, /wall_time, /attempts   (nb, ng, np)

with the traction per depth ``-alpha_x r_hat - alpha_y theta_hat + alpha_z z_hat`` (alpha_y is
signed like alpha_x, as :func:`solvers.plasticity.case3d.rfp3d` measures it). Components last
and one chunk per beta row, as in 2D, so that a case is one contiguous record and the 2D code
paths (recording in place, checksums) carry over unchanged. A psi axis from 0 stores half the
range: the mirror through the vertical plane of the motion gives
``alpha(beta, gamma, -psi) = (alpha_x, -alpha_y, alpha_z)(beta, gamma, psi)``
(:mod:`rft.tables.symmetry3d`, which also says which cases a generation job derives by symmetry
instead of computing them: those are done with 0 attempts and NaN wall time). A file without a
psi dataset is a 2D table, exactly as before; the psi axis is an addition to schema version 2,
and code that predates it refuses a 3D file (its component axis is not "x", "z").
Every dataset but ``component`` is stored in chunks of one beta row with HDF5's fletcher32
checksum filter (schema version 2): flipped bytes are refused on reading. Version 1 files (no
checksums) are still read; :func:`upgrade_table` rewrites one with checksums, values unchanged.

Plausibility, checked on reading (:meth:`RFPTable.problems`): every done alpha is finite, at most
:data:`PLAUSIBLE_RHO_G` rho_c g in size, and dissipative: the traction does no positive work,
``t . v_hat = -alpha_x cos(gamma) - alpha_z sin(gamma) <= DISSIPATION_TOL max|alpha|`` (alpha_y
does none: theta_hat is perpendicular to the motion; the
Li 2013 generic fit has at most -0.054 in its units; a table with its sign flipped fails
everywhere).
Root attributes: ``schema`` (= :data:`SCHEMA`), ``schema_version``, ``units``, the medium
(``mu_c``, ``rho_c`` in kg/m^3, ``g`` in m/s^2), ``settings`` (JSON of every solver setting, also
one ``solver.<name>`` attribute each for people browsing the file), ``case_function``,
``rft_version``, ``git_commit``, ``created`` and ``modified`` (ISO 8601, UTC).

Because each angle axis is an HDF5 dimension scale, ``xarray.open_dataset(path,
engine="h5netcdf")`` opens the file with named coordinates.

Crash safety: every dataset is fixed-size and written in full when the file is created, so
recording a finished case (:class:`TableWriter`) only overwrites the raw bytes of its beta row in
place (a checksummed chunk keeps its size, so HDF5 keeps its place) and never touches HDF5
metadata. The case's numbers are flushed and synced first, its status byte after them; readers
read the status first (:func:`read_table`), so a case they see done has its numbers. A new file
is written under a temporary name and renamed when complete. A job killed at any moment
(kill -9) therefore leaves either no file or a readable one in which every case marked done is
complete. Error messages are fixed-length strings for the same reason (a variable-length string
would write to the HDF5 heap, which is metadata). One writer at a time: a job holds
:func:`table_lock` (a lock file beside the table) from before it creates or opens the file until
it ends, so a second job on the same file stops at once instead of replacing the first one's
file. A reader that meets a row while a job rewrites it sees a checksum mismatch and reads again;
a mismatch that persists is corruption.
"""

from __future__ import annotations

import contextlib
import datetime
import json
import math
import os
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["SCHEMA", "SCHEMA_VERSION", "PENDING", "DONE", "FAILED", "STATUS_NAMES",
           "PLAUSIBLE_RHO_G", "DISSIPATION_TOL", "TableError", "TableBusy", "RFPTable",
           "TableWriter", "angle_grid", "psi_grid", "create_table", "read_table", "write_table",
           "save_table", "upgrade_table", "table_lock", "case_problem", "provenance",
           "require_2d"]

SCHEMA = "granular-rft/rfp-table"
SCHEMA_VERSION = 2
READABLE_VERSIONS = (1, 2)  # 1: the same layout without checksums
PENDING, DONE, FAILED = 0, 1, 2
STATUS_NAMES = {PENDING: "pending", DONE: "done", FAILED: "failed"}
ERROR_LENGTH = 512  # bytes kept of an error message
ANGLE_TOL = 1e-9  # rad: how far an axis end may sit from +-pi/2 and still cover the square
CONVENTION = "docs/conventions.md of granular-rft (rft.angles): beta, gamma, local frame"

_DATASETS = ("beta", "gamma", "component", "alpha", "stderr", "status", "error", "wall_time",
             "attempts")
_PER_CASE = ("alpha", "stderr", "status", "error", "wall_time", "attempts")
COMPONENTS_2D, COMPONENTS_3D = ("x", "z"), ("x", "y", "z")
_NUMERIC = ("beta", "gamma", "alpha", "stderr", "status", "wall_time", "attempts")
# The largest plausible |alpha| in units of rho_c g. A plate's bearing pressure in a frictional
# medium grows with mu_c (Terzaghi's N_q is 134 at 45 deg of friction); the 3D-RFT scale xi_n is
# 597 rho_c g at mu = 1. A thousand leaves room for any mu_c <= 1 and refuses garbage (1e300).
PLAUSIBLE_RHO_G = 1000.0
# Power t . v_hat allowed above zero, as a fraction of max |alpha| (solver noise near zero drag).
DISSIPATION_TOL = 0.02
_READ_RETRIES = 20  # a checksum mismatch read again this often (a job rewriting that row)
_REQUIRED_ATTRS = ("schema", "schema_version", "mu_c", "rho_c", "g", "settings")


class TableError(ValueError):
    """A file that is not a valid RFP table (corrupt, wrong schema, bad or incomplete data)."""


class TableBusy(TableError):
    """Another job holds the table's lock (:func:`table_lock`)."""


def _now() -> str:
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")


def provenance() -> dict:
    """Code version of this run: ``rft_version`` and ``git_commit`` ("unknown" outside git)."""
    import rft

    commit = "unknown"
    repo = Path(rft.__file__).resolve().parent.parent
    try:
        out = subprocess.run(["git", "-C", str(repo), "describe", "--always", "--dirty",
                              "--abbrev=40"], capture_output=True, text=True, timeout=5)
        if out.returncode == 0 and out.stdout.strip():
            commit = out.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        pass  # no git on this machine: the version number still identifies a release
    return {"rft_version": rft.__version__, "git_commit": commit}


def angle_grid(beta_step: float, gamma_step: float) -> tuple[np.ndarray, np.ndarray]:
    """Uniform grids over the Li square [-90, 90] deg, in radians.

    Parameters
    ----------
    beta_step, gamma_step : float
        Steps in degrees; each must divide 180.

    Returns
    -------
    beta : (180 / beta_step + 1,) float
    gamma : (180 / gamma_step + 1,) float
    """
    axes = []
    for label, step in (("beta_step", beta_step), ("gamma_step", gamma_step)):
        count = 180.0 / step if step > 0 else math.nan
        if not (math.isfinite(count) and abs(count - round(count)) < 1e-9 and count >= 1):
            raise ValueError(f"{label} must be a positive number of degrees that divides 180, "
                             f"got {step!r}")
        axes.append(np.deg2rad(np.linspace(-90.0, 90.0, int(round(count)) + 1)))
    return axes[0], axes[1]


def psi_grid(psi_step: float) -> np.ndarray:
    """Uniform psi axis over [0, 90] deg for a 3D table, in radians.

    Parameters
    ----------
    psi_step : float
        Step in degrees; must divide 90.

    Returns
    -------
    psi : (90 / psi_step + 1,) float
    """
    count = 90.0 / psi_step if psi_step > 0 else math.nan
    if not (math.isfinite(count) and abs(count - round(count)) < 1e-9 and count >= 1):
        raise ValueError(f"psi_step must be a positive number of degrees that divides 90, got "
                         f"{psi_step!r}")
    return np.deg2rad(np.linspace(0.0, 90.0, int(round(count)) + 1))


def _canonical(settings: dict) -> str:
    """Settings as canonical JSON (sorted keys): what is stored and what is compared."""
    try:
        return json.dumps(settings, sort_keys=True, allow_nan=False)
    except (TypeError, ValueError) as err:
        raise ValueError(f"solver settings must be JSON numbers, strings, booleans or None: "
                         f"{err}") from None


@dataclass
class RFPTable:
    """An RFP table in memory.

    Shapes are those of a 2D table; a 3D table (``psi`` not None) has the psi axis after gamma
    and three components: alpha (nb, ng, np, 3), status (nb, ng, np) and so on (module
    docstring). ``grid`` is (nb, ng) or (nb, ng, np) and indexes every per-case array.

    Attributes
    ----------
    beta : (nb,) float
        Plate angles (rad), strictly increasing.
    gamma : (ng,) float
        Motion angles (rad), strictly increasing.
    alpha : (nb, ng, 2) float
        (alpha_x, alpha_z) in N/m^3; NaN where the case is not done. 3D: (alpha_x, alpha_y,
        alpha_z).
    stderr : (nb, ng, 2) float
        Standard errors (N/m^3); NaN where unknown.
    status : (nb, ng) int8
        :data:`PENDING`, :data:`DONE` or :data:`FAILED`.
    error : (nb, ng) object
        Error message (str) of failed cases, "" elsewhere.
    wall_time : (nb, ng) float
        Wall time (s) of the last attempt; NaN if never run.
    attempts : (nb, ng) int
        Attempts so far.
    medium : dict
        ``mu_c``, ``rho_c`` (kg/m^3), ``g`` (m/s^2).
    settings : dict
        Every solver setting, as recorded.
    attrs : dict
        All root attributes of the file.
    path : str or None
        Where it was read from.
    extra : dict
        Further root datasets of the file by name (a derived table keeps its inputs there, e.g.
        ``raw_alpha`` of :func:`rft.tables.symmetry.symmetrize`); not part of the schema.
    psi : (np,) float or None
        Out-of-plane angles (rad) of a 3D table, strictly increasing from 0 (or -pi/2) to pi/2;
        None for a 2D table.
    """

    beta: np.ndarray
    gamma: np.ndarray
    alpha: np.ndarray
    stderr: np.ndarray
    status: np.ndarray
    error: np.ndarray
    wall_time: np.ndarray
    attempts: np.ndarray
    medium: dict
    settings: dict
    attrs: dict = field(default_factory=dict)
    path: str | None = None
    extra: dict = field(default_factory=dict)
    psi: np.ndarray | None = None

    @property
    def shape(self) -> tuple[int, ...]:
        """The grid: (nb, ng), or (nb, ng, np) for a 3D table."""
        return self.status.shape

    @property
    def is3d(self) -> bool:
        """Whether the table has a psi axis (alpha_x, alpha_y, alpha_z of a 3D law)."""
        return self.psi is not None

    @property
    def axes(self) -> tuple[tuple[str, np.ndarray], ...]:
        """(name, axis) of each angle axis, in the order of the per-case arrays' axes."""
        named = (("beta", self.beta), ("gamma", self.gamma))
        return named + ((("psi", self.psi),) if self.is3d else ())

    @property
    def components(self) -> tuple[str, ...]:
        """Names of alpha's last axis: ("x", "z"), or ("x", "y", "z") for a 3D table."""
        return COMPONENTS_3D if self.is3d else COMPONENTS_2D

    @property
    def counts(self) -> dict:
        """Number of cases by status name: ``{"done": ., "failed": ., "pending": .}``."""
        return {name: int(np.count_nonzero(self.status == code))
                for code, name in STATUS_NAMES.items()}

    @property
    def complete(self) -> bool:
        """Whether every case is done."""
        return bool(np.all(self.status == DONE))

    def problems(self, *, require_complete: bool = False) -> list[str]:
        """Everything wrong with the table, one message each (empty list: valid)."""
        return _problems(self, require_complete)

    def validate(self, *, require_complete: bool = False) -> "RFPTable":
        """Raise :class:`TableError` listing every problem; return self when valid.

        Parameters
        ----------
        require_complete : bool
            Also reject pending and failed cases.
        """
        problems = self.problems(require_complete=require_complete)
        if problems:
            where = f"{self.path}: " if self.path else ""
            raise TableError(where + "invalid RFP table: " + "; ".join(problems))
        return self

    def summary(self) -> str:
        """A few lines for ``rft tables show``."""
        return _summary(self)


def _where(table: RFPTable, mask: np.ndarray, limit: int = 3) -> str:
    """The first cases of ``mask`` as '(beta, gamma[, psi]) deg' text."""
    cells = np.argwhere(mask)[:limit]
    axes = [axis for _, axis in table.axes]
    text = ", ".join("(" + ", ".join(f"{math.degrees(axis[k]):.4g}" for axis, k in
                                     zip(axes, cell)) + ")" for cell in cells)
    more = int(np.count_nonzero(mask)) - len(cells)
    return text + (f" and {more} more" if more > 0 else "")


def _axis_problems(name: str, axis: np.ndarray) -> list[str]:
    if name == "psi":
        return _psi_axis_problems(axis)
    if axis.ndim != 1 or axis.size < 2:
        return [f"{name} must be a 1-d axis of at least 2 angles, got shape {axis.shape}"]
    if not np.all(np.isfinite(axis)):
        return [f"{name} has non-finite angles"]
    problems = []
    if not np.all(np.diff(axis) > 0):
        problems.append(f"{name} is not strictly increasing")
    if axis[0] > -math.pi / 2 + ANGLE_TOL or axis[-1] < math.pi / 2 - ANGLE_TOL:
        problems.append(f"{name} covers [{math.degrees(axis[0]):.6g}, "
                        f"{math.degrees(axis[-1]):.6g}] deg, not the whole [-90, 90] deg "
                        f"(angles are in radians)")
    elif axis[0] < -math.pi / 2 - ANGLE_TOL or axis[-1] > math.pi / 2 + ANGLE_TOL:
        problems.append(f"{name} reaches outside [-90, 90] deg (angles are in radians)")
    return problems


def _psi_axis_problems(axis: np.ndarray) -> list[str]:
    """A psi axis runs from 0 (half the range, the mirror gives the rest) or -pi/2 to pi/2."""
    if axis.ndim != 1 or axis.size < 2:
        return [f"psi must be a 1-d axis of at least 2 angles, got shape {axis.shape}"]
    if not np.all(np.isfinite(axis)):
        return ["psi has non-finite angles"]
    problems = []
    if not np.all(np.diff(axis) > 0):
        problems.append("psi is not strictly increasing")
    starts = min(abs(axis[0]), abs(axis[0] + math.pi / 2)) <= ANGLE_TOL
    if not (starts and abs(axis[-1] - math.pi / 2) <= ANGLE_TOL):
        problems.append(f"psi covers [{math.degrees(axis[0]):.6g}, {math.degrees(axis[-1]):.6g}] "
                        f"deg, expected [0, 90] or [-90, 90] deg (angles are in radians)")
    return problems


def _case_shapes(axes, n_components) -> dict:
    """Expected shape of every per-case dataset, from the angle axes' lengths."""
    grid = tuple(axes)
    return {name: grid + ((n_components,) if name in ("alpha", "stderr") else ())
            for name in _PER_CASE}


def _dims_text(names, shape) -> str:
    return "(" + ", ".join(list(names) + (["component"] if len(shape) > len(names) else [])) + ")"


def _problems(t: RFPTable, require_complete: bool) -> list[str]:
    problems = [p for name, axis in t.axes for p in _axis_problems(name, np.asarray(axis))]
    names = [name for name, _ in t.axes]
    shapes = _case_shapes([np.size(axis) for _, axis in t.axes], len(t.components))
    bad_shapes = [f"{k} has shape {getattr(t, k).shape}, expected {s} {_dims_text(names, s)}"
                  for k, s in shapes.items() if getattr(t, k).shape != s]
    if bad_shapes:
        return problems + bad_shapes  # the checks below index by case
    unknown = ~np.isin(t.status, list(STATUS_NAMES))
    if unknown.any():
        problems.append(f"status has values other than 0 (pending), 1 (done), 2 (failed) "
                        f"at {_where(t, unknown)}")
    done, failed = t.status == DONE, t.status == FAILED
    not_finite = done & ~np.all(np.isfinite(t.alpha), axis=-1)
    if not_finite.any():
        problems.append(f"done cases with NaN or infinite alpha at ({', '.join(names)}) = "
                        f"{_where(t, not_finite)} deg")
    # A pending case may hold numbers: a job stopped between writing a case's alpha and its
    # status byte (written last, see the module docstring) leaves exactly that, and the reader
    # masks them. A failed case is written as NaN in one go, so numbers there mean corruption.
    numbers = failed & np.any(~np.isnan(t.alpha), axis=-1)
    if numbers.any():
        problems.append(f"failed cases hold alpha values (a failed case must be NaN) at "
                        f"{_where(t, numbers)} deg")
    medium_ok = True
    for key, unit in (("mu_c", ""), ("rho_c", " kg/m^3"), ("g", " m/s^2")):
        value = t.medium.get(key)
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            medium_ok = False
            problems.append(f"medium attribute {key} must be a positive number{unit}, "
                            f"got {value!r}")
    if medium_ok:
        problems += _implausible(t, done & ~not_finite)
    return _completeness(t, problems, require_complete, done, failed)


def _implausible(t: RFPTable, done: np.ndarray) -> list[str]:
    """Done cases too large for the medium or not dissipative (module docstring)."""
    if not done.any():
        return []
    problems = []
    rho_g = t.medium["rho_c"] * t.medium["g"]
    size = np.max(np.abs(t.alpha), axis=-1)
    huge = done & (size > PLAUSIBLE_RHO_G * rho_g)
    if huge.any():
        problems.append(f"implausible alpha (|alpha| above {PLAUSIBLE_RHO_G:g} rho_c g = "
                        f"{PLAUSIBLE_RHO_G * rho_g:.4g} N/m^3; largest {size[huge].max():.4g}) "
                        f"at {_where(t, huge)} deg: corrupt data or wrong units?")
        return problems  # the power test below would only repeat it
    gamma = t.gamma[(None, slice(None)) + (None,) * (t.alpha.ndim - 3)]
    # alpha_y (3D) does no work: theta_hat is perpendicular to the motion
    power = -t.alpha[..., 0] * np.cos(gamma) - t.alpha[..., -1] * np.sin(gamma)
    gains = done & (power > DISSIPATION_TOL * size[done].max())
    if gains.any():
        problems.append(f"not dissipative: the traction does positive work (t . v_hat = "
                        f"-alpha_x cos(gamma) - alpha_z sin(gamma) > 0; largest "
                        f"{power[gains].max():.4g} N/m^3) at {_where(t, gains)} deg: a sign "
                        f"flipped, or angles of another convention (docs/conventions.md)?")
    return problems


def require_2d(table: RFPTable, what: str) -> RFPTable:
    """``table`` if it is a 2D table; a :class:`TableError` naming ``what`` for a 3D one.

    For the tools written for alpha(beta, gamma) (fit to Li's form, maps, the comparison with
    Li, the 2D symmetrisation), which would silently misread a psi axis.
    """
    if table.is3d:
        where = f"{table.path}: " if table.path else ""
        raise TableError(f"{where}{what} works on 2D tables alpha(beta, gamma); this is a 3D "
                         f"table with a psi axis ({table.psi.size} angles)")
    return table


def case_problem(alpha, medium: dict, components: int = 2) -> str | None:
    """Why one case's alpha cannot be recorded as done, or None if it can.

    The per-case part of the plausibility checks: ``components`` finite numbers ((alpha_x,
    alpha_z), or (alpha_x, alpha_y, alpha_z) for a 3D table), at most :data:`PLAUSIBLE_RHO_G`
    rho_c g. (Dissipation is judged over the whole table, against its largest |alpha|.)
    """
    alpha = np.asarray(alpha, dtype=float)
    if alpha.shape != (components,) or not np.all(np.isfinite(alpha)):
        names = ", ".join(f"alpha_{c}" for c in (COMPONENTS_3D if components == 3
                                                 else COMPONENTS_2D))
        return f"alpha {alpha.tolist()}, not a finite ({names})"
    bound = PLAUSIBLE_RHO_G * float(medium["rho_c"]) * float(medium["g"])
    if np.max(np.abs(alpha)) > bound:
        return (f"an implausible alpha {alpha.tolist()} N/m^3 (above {PLAUSIBLE_RHO_G:g} "
                f"rho_c g = {bound:.4g} N/m^3)")
    return None


def _completeness(t, problems, require_complete, done, failed):
    if require_complete and not done.all():
        counts = t.counts
        text = (f"incomplete table: {counts['pending']} pending and {counts['failed']} failed "
                f"of {done.size} cases (pass allow_incomplete=True to use it anyway)")
        if failed.any():
            first = tuple(np.argwhere(failed)[0])
            text += f"; first failure at {_where(t, failed, 1)} deg: {t.error[first]}"
        problems.append(text)
    return problems


def _summary(t: RFPTable) -> str:
    counts = t.counts
    lines = [f"RFP table {t.path or ''}".rstrip(),
             f"  schema      {t.attrs.get('schema')} v{t.attrs.get('schema_version')}, "
             + ("fletcher32 checksums" if t.attrs.get("schema_version", 0) >= 2 else
                "no checksums (upgrade_table adds them)"),
             f"  medium      mu_c = {t.medium.get('mu_c')}, rho_c = {t.medium.get('rho_c')} "
             f"kg/m^3, g = {t.medium.get('g')} m/s^2",
             "  grid        " + " x ".join(f"{name} {axis.size}" for name, axis in t.axes)
             + ": " + ", ".join(f"{name} [{math.degrees(axis[0]):.4g}, "
                                f"{math.degrees(axis[-1]):.4g}] deg" for name, axis in t.axes),
             f"  cases       {counts['done']} done, {counts['failed']} failed, "
             f"{counts['pending']} pending of {t.status.size}"]
    done = t.status == DONE
    if done.any():
        for c, name in enumerate(t.components):
            values = t.alpha[..., c][done]
            lines.append(f"  alpha_{name}     [{values.min():.4g}, {values.max():.4g}] N/m^3")
        rel = t.stderr[done] / np.maximum(np.abs(t.alpha[done]).max(), 1e-300)
        if np.isfinite(rel).any():
            lines.append(f"  stderr      up to {np.nanmax(rel):.3g} of max |alpha|")
        wall = t.wall_time[done]
        if np.isfinite(wall).any():
            lines.append(f"  wall time   {np.nansum(wall):.4g} s in all, "
                         f"{np.nanmean(wall):.4g} s a case")
        derived = done & (t.attempts == 0)
        if t.is3d and derived.any():
            lines.append(f"  symmetry    {int(derived.sum())} done cases derived by symmetry "
                         f"(0 attempts), {int((done & ~derived).sum())} computed")
    lines.append("  settings    " + (", ".join(f"{k}={v}" for k, v in t.settings.items())
                                     or "(none)"))
    for key in ("case_function", "rft_version", "git_commit", "created", "modified",
                "symmetrized", "face_law", "grid_limit", "grid_limit_sources"):
        # face_law: a one-face table (rft.backends.table); grid_limit: rft.tables.grid_limit
        if key in t.attrs:
            lines.append(f"  {key:11s} {t.attrs[key]}")
    if "symmetry_max_asymmetry" in t.attrs:  # rft.tables.symmetry.symmetrize
        lines.append(f"  asymmetry   largest {t.attrs['symmetry_max_asymmetry']:.3g} standard "
                     f"errors before, {t.attrs.get('symmetry_max_asymmetry_at', '')}")
    failed = np.argwhere(t.status == FAILED)
    for cell in failed[:5]:
        one = np.zeros(t.shape, dtype=bool)
        one[tuple(cell)] = True
        lines.append(f"  failed at {_where(t, one)} deg: {t.error[tuple(cell)]}")
    if len(failed) > 5:
        lines.append(f"  ... and {len(failed) - 5} more failed cases")
    problems = t.problems()
    lines.append("  valid       " + ("yes" if not problems else "NO: " + "; ".join(problems)))
    return "\n".join(lines)


# ------------------------------------------------------------------------------- writing

def _attach(dataset, scales):
    for axis, scale in enumerate(scales):
        dataset.dims[axis].attach_scale(scale)


def _checked(f, name, data):
    """A dataset with fletcher32 checksums, one chunk per beta row (a row for 1-d axes)."""
    data = np.asarray(data)
    chunks = (data.shape[0],) if data.ndim == 1 else (1, *data.shape[1:])
    return f.create_dataset(name, data=data, chunks=chunks, fletcher32=True)


@contextlib.contextmanager
def table_lock(path):
    """Hold the writer's lock of table ``path`` (the file ``.NAME.lock`` beside it).

    Every job that creates or writes a table holds it from before it looks at the file until it
    ends, so two jobs started at once on one file cannot both create it (one would replace the
    other's file and lose its cases): the second stops at once. The operating system releases
    the lock when its holder dies (even by kill -9); the lock file itself may stay.

    Raises
    ------
    TableBusy
        Another process holds the lock.
    """
    from filelock import FileLock, Timeout

    path = Path(path)
    lock = FileLock(str(path.with_name(f".{path.name}.lock")), timeout=0)
    try:
        lock.acquire()
    except Timeout:
        raise TableBusy(f"{path}: another job is writing this table (its lock "
                        f"{lock.lock_file} is held); wait for it to end, or write another "
                        f"file") from None
    try:
        yield
    finally:
        lock.release()


def create_table(path, beta, gamma, *, medium: dict, settings: dict, case_function: str = "",
                 attrs: dict | None = None, overwrite: bool = False, psi=None) -> None:
    """Create a table file with every case pending.

    Parameters
    ----------
    path : str or path-like
        New HDF5 file.
    beta : (nb,) float
        Plate angles (rad), strictly increasing, covering [-pi/2, pi/2].
    gamma : (ng,) float
        Motion angles (rad), likewise.
    psi : (np,) float, optional
        Out-of-plane angles (rad) of a 3D table, strictly increasing from 0 (or -pi/2) to
        pi/2; None (default) makes a 2D table.
    medium : dict
        ``mu_c``, ``rho_c`` (kg/m^3), ``g`` (m/s^2).
    settings : dict
        Every solver setting (JSON scalars), recorded as given.
    case_function : str
        Qualified name of the function that computes a case (provenance).
    attrs : dict, optional
        Extra root attributes.
    overwrite : bool
        Replace an existing file; otherwise an existing file is an error.
    """
    beta, gamma = np.asarray(beta, dtype=float), np.asarray(gamma, dtype=float)
    psi = None if psi is None else np.asarray(psi, dtype=float)
    problems = _axis_problems("beta", beta) + _axis_problems("gamma", gamma)
    if psi is not None:
        problems += _axis_problems("psi", psi)
    if problems:
        raise ValueError("; ".join(problems))
    settings_json = _canonical(settings)
    path = Path(path)
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path} exists (pass overwrite=True to replace it)")
    with _replaced_when_done(path) as partial:
        _write_new(partial, beta, gamma, medium, settings_json, settings, case_function, attrs,
                   psi)


@contextlib.contextmanager
def _replaced_when_done(path: Path):
    """A temporary name beside ``path``, renamed to it when the block ends without an error:
    a job killed while writing the file leaves no half-made table behind."""
    partial = path.with_name(f".{path.name}.{os.getpid()}.partial")
    try:
        yield partial
        os.replace(partial, path)
    finally:
        partial.unlink(missing_ok=True)


def _write_new(path, beta, gamma, medium, settings_json, settings, case_function, attrs,
               psi=None):
    import h5py

    grid = (beta.size, gamma.size) + (() if psi is None else (psi.size,))
    components = COMPONENTS_2D if psi is None else COMPONENTS_3D
    with h5py.File(path, "w") as f:
        scales = []
        for name, axis, text in (("beta", beta, "plate angle (attack angle)"),
                                 ("gamma", gamma, "motion angle (intrusion angle)"),
                                 ("psi", psi, "out-of-plane angle of the normal")):
            if axis is None:
                continue
            d = _checked(f, name, axis)
            d.make_scale(name)
            d.attrs.update(units="rad", long_name=text, convention=CONVENTION)
            scales.append(d)
        comp = f.create_dataset("component", data=np.array(components,
                                                           dtype=h5py.string_dtype()))
        comp.make_scale("component")
        comp.attrs["long_name"] = ("traction per depth = -alpha_x r_hat + alpha_z z_hat"
                                   if psi is None else "traction per depth = -alpha_x r_hat "
                                   "- alpha_y theta_hat + alpha_z z_hat")
        scales.append(comp)
        # Every dataset written in full now, so that recording a case later never allocates.
        shape = grid + (len(components),)
        for name, data, unit, text in (
                ("alpha", np.full(shape, np.nan), "N/m^3", "resistive force plot"),
                ("stderr", np.full(shape, np.nan), "N/m^3",
                 "standard error of the steady mean")):
            d = _checked(f, name, data)
            d.attrs.update(units=unit, long_name=text)
            _attach(d, scales)
        status = _checked(f, "status", np.zeros(grid, dtype="i1"))
        status.attrs.update(flag_values=np.array([PENDING, DONE, FAILED], dtype="i1"),
                            flag_meanings="pending done failed", long_name="case status")
        error = _checked(f, "error", np.zeros(grid, dtype=f"S{ERROR_LENGTH}"))
        error.attrs.update(long_name="error message of a failed case (UTF-8)")
        wall = _checked(f, "wall_time", np.full(grid, np.nan))
        wall.attrs.update(units="s", long_name="wall time of the last attempt")
        attempts = _checked(f, "attempts", np.zeros(grid, dtype="i2"))
        attempts.attrs.update(long_name="attempts so far")
        for d in (status, error, wall, attempts):
            _attach(d, scales[:len(grid)])
        stamp = _now()
        f.attrs.update(schema=SCHEMA, schema_version=SCHEMA_VERSION, units="N/m^3",
                       title="granular RFT resistive force plot table",
                       mu_c=float(medium["mu_c"]), rho_c=float(medium["rho_c"]),
                       g=float(medium["g"]), settings=settings_json,
                       case_function=case_function, created=stamp, modified=stamp,
                       **provenance())
        for key, value in settings.items():
            if value is not None:  # HDF5 attributes cannot hold None; the JSON keeps it
                f.attrs[f"solver.{key}"] = value
        for key, value in (attrs or {}).items():
            f.attrs[key] = value


def write_table(path, beta, gamma, alpha, *, medium: dict, settings: dict,
                stderr=None, wall_time=None, case_function: str = "",
                overwrite: bool = False, psi=None) -> None:
    """Write a complete table from arrays (every case done).

    Parameters
    ----------
    path : str or path-like
        New HDF5 file.
    beta : (nb,) float
    gamma : (ng,) float
        Axes (rad), as in :func:`create_table`.
    alpha : (nb, ng, 2) float
        (alpha_x, alpha_z) in N/m^3, finite; (nb, ng, np, 3) (alpha_x, alpha_y, alpha_z) with
        ``psi``.
    medium, settings, case_function, overwrite
        As in :func:`create_table`.
    stderr : (nb, ng, 2) float, optional
    wall_time : (nb, ng) float, optional
        Shaped like alpha and the grid.
    psi : (np,) float, optional
        The psi axis of a 3D table (:func:`create_table`).
    """
    import h5py

    alpha = np.asarray(alpha, dtype=float)
    names = ("beta", "gamma") + (() if psi is None else ("psi",))
    shape = tuple(np.size(a) for a in (beta, gamma, psi) if a is not None) \
        + (2 if psi is None else 3,)
    if alpha.shape != shape:
        raise ValueError(f"alpha must have shape {shape} {_dims_text(names, shape)}, "
                         f"got {alpha.shape}")
    if not np.all(np.isfinite(alpha)):
        raise ValueError("alpha must be finite: a table written complete has every case done")
    create_table(path, beta, gamma, medium=medium, settings=settings,
                 case_function=case_function, overwrite=overwrite, psi=psi)
    with h5py.File(path, "r+") as f:
        f["alpha"][...] = alpha
        if stderr is not None:
            f["stderr"][...] = stderr
        if wall_time is not None:
            f["wall_time"][...] = wall_time
        f["attempts"][...] = 1
        f["status"][...] = DONE


def upgrade_table(path, out=None) -> bool:
    """Rewrite a schema-1 table with the checksums of schema 2; every value stays bit-identical.

    Parameters
    ----------
    path : str or path-like
        A table file of schema version 1 (a version-2 file is left alone).
    out : str or path-like, optional
        Where to write the upgraded table (default: replace ``path``).

    Returns
    -------
    bool
        Whether a file was written. The root attributes are kept (``created``, ``git_commit``
        and the rest) and an ``upgraded`` attribute says when; the axes' ``convention``
        attribute is the current one.
    """
    import h5py

    path = Path(path)
    out = path if out is None else Path(out)
    with table_lock(out):
        read_table(path, validate=False)  # refuses anything that is not a readable table
        with h5py.File(path, "r") as f:
            attrs = dict(f.attrs)
            if _attr(attrs["schema_version"]) == SCHEMA_VERSION:
                return False
            raw = {name: f[name][()] for name in _DATASETS if name != "component"}
        settings = json.loads(_attr(attrs["settings"]))
        with _replaced_when_done(out) as partial:
            _write_new(partial, raw["beta"], raw["gamma"],
                       {k: _attr(attrs[k]) for k in ("mu_c", "rho_c", "g")},
                       _attr(attrs["settings"]), settings, _attr(attrs.get("case_function", "")),
                       None)
            with h5py.File(partial, "r+") as f:
                for name, values in raw.items():
                    f[name][...] = values
                f.attrs.update(attrs)
                f.attrs["schema_version"] = SCHEMA_VERSION
                f.attrs["upgraded"] = (f"{_now()}: schema 1 -> {SCHEMA_VERSION} (fletcher32 "
                                       f"checksums added; values unchanged)")
    return True


def save_table(table: RFPTable, path, *, overwrite: bool = False) -> None:
    """Write an in-memory table (a derived one, e.g. symmetrised) as a new file of this schema.

    Every case keeps its status; the root attributes are ``table.attrs`` (so a derived table
    keeps the provenance of the job that computed it) with ``schema_version`` the current one
    and ``modified`` now; each dataset of ``table.extra`` is written beside the schema's own,
    checksummed, with the angle axes attached when its shape starts with the grid's. The file is
    written under a temporary name and renamed when complete, holding :func:`table_lock`.

    Parameters
    ----------
    table : RFPTable
        A valid table (:meth:`RFPTable.validate`).
    path : str or path-like
        New HDF5 file.
    overwrite : bool
        Replace an existing file; otherwise an existing file is an error.

    Raises
    ------
    TableError
        The table is not valid.
    FileExistsError
        ``path`` exists and ``overwrite`` is false.
    """
    import h5py

    table.validate()
    path = Path(path)
    reserved = [name for name in table.extra if name in _DATASETS + ("psi",)]
    if reserved:
        raise ValueError(f"extra datasets may not take the schema's names: {reserved}")
    with table_lock(path):
        if path.exists() and not overwrite:
            raise FileExistsError(f"{path} exists (pass overwrite=True to replace it)")
        attrs = {key: value for key, value in table.attrs.items() if value is not None}
        with _replaced_when_done(path) as partial:
            _write_new(partial, table.beta, table.gamma, table.medium,
                       _canonical(table.settings), table.settings,
                       str(table.attrs.get("case_function", "")), None, table.psi)
            with h5py.File(partial, "r+") as f:
                for name in ("alpha", "stderr", "status", "wall_time", "attempts"):
                    f[name][...] = getattr(table, name)
                f["error"][...] = np.array([str(e).encode("utf-8", "replace")[:ERROR_LENGTH]
                                            for e in table.error.ravel()],
                                           dtype=f"S{ERROR_LENGTH}").reshape(table.shape)
                scales = [f[name] for name, _ in table.axes] + [f["component"]]
                for name, values in table.extra.items():
                    values = np.asarray(values)
                    d = _checked(f, name, values)
                    if values.shape[:len(table.shape)] == table.shape:
                        _attach(d, scales[:values.ndim])
                f.attrs.update(attrs)
                f.attrs.update(schema_version=SCHEMA_VERSION, modified=_now())


class TableWriter:
    """Records cases into an existing table file, one at a time, each flushed to disk.

    The only writer of a file while a job runs (HDF5 files must have one writer). Use as a
    context manager::

        with TableWriter(path) as w:
            w.done(i, j, alpha=(ax, az), stderr=(sx, sz), wall_time=12.3)
            w.failed(k, l, error="ValueError: ...", wall_time=0.5)

    A case of a 3D table has three indices (beta, gamma, psi) and three components:
    ``w.done(i, j, k, alpha=(ax, ay, az), ...)``.

    Parameters
    ----------
    path : str or path-like
        A file made by :func:`create_table`.
    """

    def __init__(self, path):
        import h5py

        self.path = Path(path)
        try:
            self._file = h5py.File(self.path, "r+")  # locked: one writer at a time
        except OSError as err:
            hint = "; is another job writing it?" if "lock" in str(err) else ""
            raise TableError(f"{self.path}: cannot open for writing ({err}){hint}") from None
        self._alpha, self._stderr = self._file["alpha"], self._file["stderr"]
        self._status, self._error = self._file["status"], self._file["error"]
        self._wall, self._attempts = self._file["wall_time"], self._file["attempts"]
        self.grid = self._status.shape  # (nb, ng) or (nb, ng, np)
        self.components = self._alpha.shape[-1]

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def touch(self, **attrs) -> None:
        """Set ``modified`` (and any given root attributes) now, before cases are written."""
        self._file.attrs["modified"] = _now()
        for key, value in attrs.items():
            self._file.attrs[key] = value
        self._sync()

    def _index(self, index):
        if len(index) != len(self.grid) or not all(0 <= k < n for k, n in zip(index, self.grid)):
            raise IndexError(f"{self.path}: a case index needs {len(self.grid)} indices within "
                             f"the grid {self.grid}, got {tuple(index)}")
        return tuple(int(k) for k in index)

    def _record(self, index, alpha, stderr, status, error, wall_time, attempt=True):
        # Numbers synced first, the status after them: a kill between the two leaves the case
        # pending, never half done (HDF5 flushes its chunks in no promised order).
        index = self._index(index)
        self._alpha[index] = alpha
        self._stderr[index] = stderr
        self._error[index] = error.encode("utf-8", "replace")[:ERROR_LENGTH]
        self._wall[index] = wall_time
        if attempt:  # a case derived by symmetry keeps 0 attempts
            self._attempts[index] = int(self._attempts[index]) + 1
        self._sync()
        self._status[index] = status
        self._sync()

    def _sync(self):
        """Flush HDF5's buffers to the OS (enough for kill -9), then to the disk (power loss)."""
        self._file.flush()
        try:
            os.fsync(self._file.id.get_vfd_handle())
        except (OSError, TypeError, ValueError):
            pass  # a driver without a plain file descriptor: the flush still happened

    def done(self, *index: int, alpha, stderr=None, wall_time: float = math.nan,
             derived: bool = False) -> None:
        """Record case ``index`` -- (i, j) of (beta[i], gamma[j]), or (i, j, k) with psi[k] in a
        3D table -- as done.

        Parameters
        ----------
        alpha : (2,) float
            (alpha_x, alpha_z) in N/m^3, or (alpha_x, alpha_y, alpha_z) in a 3D table; finite.
        stderr : (2,) float
            Standard errors, N/m^3 (NaN if unknown, the default).
        wall_time : float
            Seconds.
        derived : bool
            The case was not computed but derived from another by a symmetry of the law: its
            attempts stay 0.
        """
        alpha = np.asarray(alpha, dtype=float)
        if alpha.shape != (self.components,) or not np.all(np.isfinite(alpha)):
            names = COMPONENTS_3D if self.components == 3 else COMPONENTS_2D
            raise ValueError(f"a done case needs {self.components} finite alpha components "
                             f"({', '.join(names)}), got {alpha}")
        stderr = np.full(self.components, np.nan) if stderr is None else \
            np.asarray(stderr, dtype=float)
        if stderr.shape != alpha.shape:
            raise ValueError(f"stderr must have shape {alpha.shape}, got {stderr.shape}")
        self._record(index, alpha, stderr, DONE, "", wall_time, attempt=not derived)

    def failed(self, *index: int, error: str, wall_time: float = math.nan,
               derived: bool = False) -> None:
        """Record case ``index`` as failed with its error message (alpha stays NaN)."""
        nan = np.full(self.components, np.nan)
        self._record(index, nan, nan, FAILED, error or "failed (no message)", wall_time,
                     attempt=not derived)

    def close(self) -> None:
        if self._file.id.valid:
            self._file.close()


# ------------------------------------------------------------------------------- reading

def _decode(value):
    return value.decode("utf-8", "replace") if isinstance(value, bytes) else value


def _attr(value):
    """HDF5 attribute to a plain Python value."""
    value = _decode(value)
    if isinstance(value, np.generic):
        return value.item()
    return value


def _open_for_reading(path):
    import h5py

    try:
        return h5py.File(path, "r")
    except OSError as err:
        if "lock" not in str(err):
            raise
    # A job holds the write lock. Reading (show, plot, the backend) must still work while it
    # runs, and is safe: a job only overwrites raw bytes in place (module docstring).
    return h5py.File(path, "r", locking=False)


def read_table(path, *, validate: bool = True, require_complete: bool = False) -> RFPTable:
    """Read and (by default) validate an RFP table file.

    Parameters
    ----------
    path : str or path-like
        HDF5 file.
    validate : bool
        Check the contents (shapes, axes, NaN in done cases, medium); a file that is not a
        table at all (not HDF5, truncated, missing datasets, another schema) is always rejected.
    require_complete : bool
        Also reject pending and failed cases.

    Returns
    -------
    RFPTable

    Raises
    ------
    FileNotFoundError
        No such file.
    TableError
        Anything else wrong, with every problem named.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"RFP table {path} does not exist")
    for attempt in range(_READ_RETRIES + 1):
        try:
            f = _open_for_reading(path)
        except OSError as err:
            raise TableError(f"{path}: not a readable HDF5 file (truncated or corrupt?): "
                             f"{err}") from None
        try:
            with f:
                table = _read_open(f, path)
            break
        except OSError as err:  # raw data past the end of a truncated file, broken metadata
            if _checksum_error(err) and attempt < _READ_RETRIES:
                time.sleep(0.05)  # a job may be rewriting that row right now: read it again
                continue
            what = ("data fail their checksum (flipped bytes: the file is corrupt)"
                    if _checksum_error(err) else "unreadable HDF5 data (truncated or corrupt?)")
            raise TableError(f"{path}: {what}: {err}") from None
    if validate:
        table.validate(require_complete=require_complete)
    return table


def _checksum_error(err: OSError) -> bool:
    text = str(err).lower()
    return "checksum" in text or "filter returned failure" in text


def _structure_problems(f) -> list[str]:
    """Datasets of the wrong kind or shape: nothing can be read from such a file."""
    out = []
    for name in _NUMERIC:
        if f[name].dtype.kind not in "fiu":
            out.append(f"dataset {name} holds {f[name].dtype} values, expected numbers")
    if f["error"].dtype.kind not in "SOU":
        out.append(f"dataset error holds {f['error'].dtype} values, expected strings")
    import h5py

    has_psi = isinstance(f.get("psi"), h5py.Dataset)
    names = ("beta", "gamma") + (("psi",) if has_psi else ())
    if has_psi and f["psi"].dtype.kind not in "fiu":
        out.append(f"dataset psi holds {f['psi'].dtype} values, expected numbers")
    for name in names:
        if f[name].ndim != 1:
            out.append(f"dataset {name} has shape {f[name].shape}, expected a 1-d axis")
    grid = [f[name].shape[0] if f[name].ndim else 0 for name in names]
    expected = _case_shapes(grid, 3 if has_psi else 2)
    for name, shape in expected.items():
        if f[name].shape != shape:
            out.append(f"dataset {name} has shape {f[name].shape}, expected {shape} "
                       f"{_dims_text(names, shape)}")
    return out


def _read_open(f, path) -> RFPTable:
    attrs = {key: _attr(value) for key, value in f.attrs.items()}
    if attrs.get("schema") != SCHEMA:
        raise TableError(f"{path}: not an RFP table (root attribute schema is "
                         f"{attrs.get('schema')!r}, expected {SCHEMA!r})")
    if attrs.get("schema_version") not in READABLE_VERSIONS:
        raise TableError(f"{path}: RFP table schema version {attrs.get('schema_version')!r} "
                         f"is not supported (this code reads versions "
                         f"{', '.join(map(str, READABLE_VERSIONS))})")
    import h5py

    missing = [name for name in _DATASETS if not isinstance(f.get(name), h5py.Dataset)]
    missing_attrs = [key for key in _REQUIRED_ATTRS if key not in attrs]
    if missing or missing_attrs:
        raise TableError(f"{path}: wrong schema: missing datasets {missing}, missing root "
                         f"attributes {missing_attrs}")
    try:
        settings = json.loads(attrs["settings"])
    except (TypeError, ValueError) as err:
        raise TableError(f"{path}: root attribute 'settings' is not JSON: {err}") from None
    if not isinstance(settings, dict):
        raise TableError(f"{path}: root attribute 'settings' must be a JSON object")
    structure = _structure_problems(f)
    if structure:
        raise TableError(f"{path}: not a valid RFP table: " + "; ".join(structure))
    # The status first: a job writes a case's numbers before its status, so a case read as done
    # here already has its numbers (read the other way, a case finishing in between reads done
    # with NaN alpha).
    data = {"status": f["status"][()]}
    data.update({name: f[name][()] for name in _DATASETS if name not in ("status", "component")})
    psi = np.asarray(f["psi"][()], float) if isinstance(f.get("psi"), h5py.Dataset) else None
    component = [_decode(c) for c in f["component"][()]]
    expected = list(COMPONENTS_2D if psi is None else COMPONENTS_3D)
    if component != expected:
        kind = "a 2D table (no psi axis)" if psi is None else "a 3D table (with a psi axis)"
        raise TableError(f"{path}: component axis is {component}, expected {expected} for "
                         f"{kind}")
    error = np.vectorize(_decode, otypes=[object])(data["error"]) if data["error"].size else \
        np.empty(data["error"].shape, dtype=object)
    status = np.asarray(data["status"])
    alpha, stderr = np.asarray(data["alpha"], float), np.asarray(data["stderr"], float)
    # An interrupted recording leaves numbers in a pending case: not confirmed, so not data.
    alpha[status == PENDING], stderr[status == PENDING] = np.nan, np.nan
    extra = {name: f[name][()] for name in f
             if name not in _DATASETS + ("psi",) and isinstance(f[name], h5py.Dataset)}
    return RFPTable(beta=np.asarray(data["beta"], float), gamma=np.asarray(data["gamma"], float),
                    alpha=alpha, stderr=stderr, status=status, error=error,
                    wall_time=np.asarray(data["wall_time"], float),
                    attempts=np.asarray(data["attempts"]),
                    medium={k: attrs[k] for k in ("mu_c", "rho_c", "g")},
                    settings=settings, attrs=attrs, path=str(path), extra=extra, psi=psi)
