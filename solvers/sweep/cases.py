"""Case functions of the sweep: one (beta, gamma) pair of the table, computed on a worker.

A case function is called as ``case_function(beta, gamma, *, mu_c, rho_c, g, **settings)``
(angles in radians, the medium, then the solver settings) and returns alpha of that case in
N/m^3, as any of

* a mapping ``{"alpha": (alpha_x, alpha_z), "stderr": (s_x, s_z)}`` (``stderr`` optional);
* an object with attributes ``alpha_x``, ``alpha_z`` and optionally ``stderr_x``, ``stderr_z``
  (or ``alpha_x_stderr``, ``alpha_z_stderr``);
* a pair ``(alpha_x, alpha_z)``.

A case function of a 3D table (``--psi-step``) is called as
``case_function(beta, gamma, psi, *, mu_c, rho_c, g, **settings)`` and returns three
components (alpha_x, alpha_y, alpha_z) in the same forms (an object may carry alpha_y and
stderr_y as attributes or in its ``metadata`` mapping, as
:func:`solvers.plasticity.case3d.rfp3d`'s result does); :func:`plasticity_case3d` is the 3D
solver's.

It reports failure by raising; the job records the error message and never a number.

A case function with the attribute ``checkpoints = True`` is also given ``checkpoint`` (a file
of its own case) and ``checkpoint_every`` (seconds) by the job, and is expected to save itself
there now and then and to go on from that file when it finds one (:func:`plasticity_case3d`
does, through :func:`solvers.plasticity.case3d.rfp3d`); these are not table settings.

The settings a table records are the case function's settings with its defaults filled in
(:func:`resolve_settings`), so a later change of a default is caught when a job resumes.
"""

from __future__ import annotations

import inspect
import math
import sys
from collections.abc import Mapping

__all__ = ["plasticity_case", "plasticity_case3d", "resolve_settings", "normalise_result",
           "qualified_name", "MEDIUM_KEYS", "CHECKPOINT_KEYS"]

MEDIUM_KEYS = ("mu_c", "rho_c", "g")
_ANGLE_KEYS = ("beta", "gamma", "psi")

# Settings of the plasticity adapter that go to Material rather than to rfp().
_MATERIAL_KEYS = ("E", "nu")
# rfp() keywords that are not table settings: how a case runs, not what it computes. A case
# runs on one thread (a Dask worker thread each) and only its numbers are wanted.
_EXECUTION = {"threads": 1, "return_simulation": False}
# rfp() keywords the job gives each case of its own (a case function with ``checkpoints =
# True`` takes them): where the running case saves itself, and how often (solvers.sweep.job).
CHECKPOINT_KEYS = ("checkpoint", "checkpoint_every")

# Defaults of the required rfp() settings: Li 2013's small plate (3.81 cm long, 2.54 cm wide)
# at 7.62 cm depth (figures as recalled from Li 2013, not checked against the paper).
PLASTICITY_DEFAULTS = {"length": 0.0381, "depth": 0.0762}


def qualified_name(function) -> str:
    """``module:qualname`` of a function, recorded in the table as its provenance."""
    module = getattr(function, "__module__", None) or "?"
    name = getattr(function, "__qualname__", None) or repr(function)
    return f"{module}:{name}"


def _keyword_parameters(function, skip):
    """{name: default or inspect.Parameter.empty} of ``function``, and whether it takes **kw."""
    params, var_keyword = {}, False
    for p in inspect.signature(function).parameters.values():
        if p.kind is p.VAR_KEYWORD:
            var_keyword = True
        elif p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY) and p.name not in skip:
            params[p.name] = p.default
    return params, var_keyword


def _jsonable(value):
    """A default as a JSON scalar (tuples become lists; other objects are refused)."""
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, (tuple, list)):
        return [_jsonable(v) for v in value]
    raise TypeError(f"setting default {value!r} is not a JSON value")


def _fill(params, var_keyword, settings, who):
    unknown = [k for k in settings if k not in params]
    if unknown and not var_keyword:
        raise TypeError(f"{who} does not take the setting(s) {', '.join(map(repr, unknown))}; "
                        f"it takes: {', '.join(params) or '(none)'}")
    out = dict(settings)
    missing = []
    for name, default in params.items():
        if name in out:
            continue
        if default is inspect.Parameter.empty:
            missing.append(name)
        else:
            out[name] = _jsonable(default)
    if missing:
        raise TypeError(f"{who} needs the setting(s) {', '.join(missing)}")
    return out


def resolve_settings(case_function, settings: dict | None) -> dict:
    """Every setting of a case: the given ones plus the function's defaults.

    A case function may define ``case_function.resolve_settings(settings) -> dict`` (as
    :func:`plasticity_case` does); otherwise its own keyword defaults are used.

    Raises
    ------
    TypeError
        A setting the function does not take, or a required one missing.
    """
    settings = dict(settings or {})
    custom = getattr(case_function, "resolve_settings", None)
    if custom is not None:
        return dict(custom(settings))
    params, var_keyword = _keyword_parameters(case_function,
                                              _ANGLE_KEYS + MEDIUM_KEYS + CHECKPOINT_KEYS)
    return _fill(params, var_keyword, settings, qualified_name(case_function))


def normalise_result(result, components: int = 2) -> tuple[tuple, tuple]:
    """((alpha_x, alpha_z), (stderr_x, stderr_z)) from any accepted result form (module doc).

    With ``components=3`` (a 3D table): ((alpha_x, alpha_y, alpha_z), (their errors)).

    Raises
    ------
    ValueError
        A form that is not understood, or a non-finite alpha.
    """
    if components == 3:
        return _normalise3d(result)
    nan = (math.nan, math.nan)
    if isinstance(result, Mapping):
        alpha, stderr = result.get("alpha"), result.get("stderr", nan)
        if alpha is None and "alpha_x" in result:
            alpha = (result["alpha_x"], result["alpha_z"])
            stderr = (result.get("stderr_x", math.nan), result.get("stderr_z", math.nan))
    elif hasattr(result, "alpha_x"):
        alpha = (result.alpha_x, result.alpha_z)
        stderr = (getattr(result, "stderr_x", getattr(result, "alpha_x_stderr", math.nan)),
                  getattr(result, "stderr_z", getattr(result, "alpha_z_stderr", math.nan)))
    else:
        alpha, stderr = result, nan
    try:
        ax, az = (float(a) for a in alpha)
        sx, sz = (math.nan if s is None else float(s) for s in stderr)
    except (TypeError, ValueError):
        raise ValueError(f"case function returned {result!r}; expected alpha_x, alpha_z "
                         f"(see solvers.sweep.cases)") from None
    if not (math.isfinite(ax) and math.isfinite(az)):
        raise ValueError(f"case function returned a non-finite alpha ({ax}, {az})")
    return (ax, az), (sx, sz)


def _normalise3d(result):
    nan = (math.nan,) * 3
    if isinstance(result, Mapping):
        alpha, stderr = result.get("alpha"), result.get("stderr", nan)
        if alpha is None and "alpha_x" in result:
            alpha = tuple(result.get(f"alpha_{c}") for c in "xyz")
            stderr = tuple(result.get(f"stderr_{c}", math.nan) for c in "xyz")
    elif hasattr(result, "alpha_x"):
        meta = getattr(result, "metadata", None)
        meta = meta if isinstance(meta, Mapping) else {}
        ay = getattr(result, "alpha_y", meta.get("alpha_y"))
        sy = getattr(result, "stderr_y", meta.get("stderr_y", math.nan))
        alpha = (result.alpha_x, ay, result.alpha_z)
        stderr = (getattr(result, "stderr_x", math.nan), sy, getattr(result, "stderr_z", math.nan))
    else:
        alpha, stderr = result, nan
    try:
        alpha = tuple(float(a) for a in alpha)
        stderr = tuple(math.nan if s is None else float(s) for s in stderr)
        if len(alpha) != 3 or len(stderr) != 3:
            raise ValueError
    except (TypeError, ValueError):
        raise ValueError(f"case function returned {result!r}; a 3D table's case needs alpha_x, "
                         f"alpha_y, alpha_z (see solvers.sweep.cases)") from None
    if not all(math.isfinite(a) for a in alpha):
        raise ValueError(f"case function returned a non-finite alpha {alpha}")
    return alpha, stderr


# ------------------------------------------------------------------ the plasticity adapter

def _rfp():
    # Imported on the worker, when a case runs: the engine must not import the solver.
    try:
        from solvers.plasticity import rfp
    except ImportError as err:
        raise ImportError(f"the plasticity solver is not available (solvers.plasticity.rfp: "
                          f"{err}); pass another case function") from None
    return rfp


def _rfp3d():
    try:
        from solvers.plasticity.case3d import rfp3d
    except ImportError as err:
        raise ImportError(f"the 3D plasticity solver is not available "
                          f"(solvers.plasticity.case3d.rfp3d: {err}); pass another case "
                          f"function") from None
    return rfp3d


def _presets(rfp=None):
    """rfp()'s presets (name -> defaults of settings left None), {} if it has none."""
    module = sys.modules.get(getattr(rfp or _rfp(), "__module__", ""), None)
    presets = getattr(module, "PRESETS", None)
    return presets if isinstance(presets, Mapping) else {}


def plasticity_case(beta, gamma, *, mu_c, rho_c, g, **settings):
    """One case by the plasticity solver, :func:`solvers.plasticity.rfp`.

    Parameters
    ----------
    beta, gamma : float
        Angles (rad).
    mu_c, rho_c, g : float
        Medium: friction, critical density (kg/m^3), gravity (m/s^2).
    **settings
        ``E`` and ``nu`` go to :class:`solvers.plasticity.Material`; the others (``length``,
        ``depth``, ``thickness``, ``cells_per_length``, ``speed``, ``travel``, ...) to ``rfp``.

    Returns
    -------
    The result of ``rfp``: alpha_x, alpha_z (N/m^3) and their standard errors.
    """
    return _solve(_rfp(), (beta, gamma), mu_c, rho_c, g, settings)


def _solve(rfp, angles, mu_c, rho_c, g, settings):
    """``rfp(*angles, material, **settings)`` with the medium's Material, gravity and the
    execution settings of a sweep case."""
    from solvers.plasticity import Material

    settings = dict(settings)
    material = Material(mu_c=mu_c, rho_c=rho_c,
                        **{k: settings.pop(k) for k in _MATERIAL_KEYS if k in settings})
    params, _ = _keyword_parameters(rfp, ())
    if "gravity" in params:
        settings["gravity"] = g
    elif "g" in params:
        settings["g"] = g
    settings.update({k: v for k, v in _EXECUTION.items() if k in params})
    for key in CHECKPOINT_KEYS:  # given by the job; a solver without checkpoints runs without
        if key not in params:
            settings.pop(key, None)
    if "psi" in params and len(angles) == 3:
        settings["psi"] = angles[2]
        angles = angles[:2]
    return rfp(*angles, material, **settings)


def _plasticity_settings(settings, rfp=None, defaults=None):
    """The adapter's settings with rfp's and Material's defaults filled in."""
    from solvers.plasticity import Material

    rfp = rfp or _rfp()
    defaults = PLASTICITY_DEFAULTS if defaults is None else defaults
    execution = sorted(set(settings) & set(_EXECUTION))
    if execution:
        raise TypeError(f"{', '.join(execution)}: not a table setting (the job runs each case "
                        f"with {', '.join(f'{k}={_EXECUTION[k]}' for k in execution)})")
    runtime = sorted(set(settings) & set(CHECKPOINT_KEYS))
    if runtime:
        raise TypeError(f"{', '.join(runtime)}: not a table setting (the job gives each case "
                        f"its own checkpoint file; generate(checkpoint_every=...) sets how often)")
    settings = {**defaults, **settings}
    material = {k: settings.pop(k) for k in _MATERIAL_KEYS if k in settings}
    rfp_params, var_keyword = _keyword_parameters(
        rfp, _ANGLE_KEYS + ("material", "gravity", "g") + tuple(_EXECUTION) + CHECKPOINT_KEYS)
    out = _fill(rfp_params, var_keyword, settings, qualified_name(rfp))
    # Settings that a preset fills when left None are recorded with the preset's numbers, so
    # that a change of the preset is caught when a job resumes.
    for key, value in _presets(rfp).get(out.get("preset"), {}).items():
        if key in rfp_params and out.get(key) is None:  # rfp3d takes no extrapolate_speed
            out[key] = _jsonable(value)
    material_params, _ = _keyword_parameters(Material, ("mu_c", "rho_c"))
    out.update(_fill(material_params, False, material, "solvers.plasticity.Material"))
    # The bed rule's room is recorded only when a job changes it: tables made before the
    # setting existed used the rule, and they resume unchanged.
    if out.get("bed_room") is None:
        out.pop("bed_room", None)
    return out


plasticity_case.resolve_settings = _plasticity_settings


_POSITIVE = ("length", "depth", "speed", "travel")  # required positive numbers of rfp()
_POSITIVE_OR_NONE = ("thickness", "cells_per_length")


def _plasticity_check(medium, settings, positive=_POSITIVE):
    """Refuse, before any file or cluster exists, a medium or setting no case could run with.

    Raises
    ------
    ValueError
        Naming the setting (solvers.plasticity.InputError is a ValueError).
    """
    from solvers.plasticity import Material

    Material(mu_c=medium["mu_c"], rho_c=medium["rho_c"],
             **{k: settings[k] for k in _MATERIAL_KEYS if settings.get(k) is not None})
    for key in positive + _POSITIVE_OR_NONE:
        value = settings.get(key)
        if value is None and key in _POSITIVE_OR_NONE:
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not math.isfinite(value) or value <= 0:
            raise ValueError(f"setting {key} must be a finite positive number, got {value!r}")


plasticity_case.check = _plasticity_check


# ------------------------------------------------------------------ the 3D solver's adapter

def plasticity_case3d(beta, gamma, psi, *, mu_c, rho_c, g, **settings):
    """One case of a 3D table by the 3D plasticity solver,
    :func:`solvers.plasticity.case3d.rfp3d`.

    Parameters
    ----------
    beta, gamma, psi : float
        Angles (rad): the plate tilted by beta, turned by psi about the vertical, moving at
        gamma below the horizontal (:mod:`rft.tables.symmetry3d`).
    mu_c, rho_c, g : float
        Medium.
    **settings
        ``E`` and ``nu`` go to :class:`solvers.plasticity.Material`; the others (``length``,
        ``width`` -- default: ``length``, a square plate --, ``depth``, ``cells_per_length``,
        ``ppc``, ``speed``, ``travel``, ...) to ``rfp3d``.

    Returns
    -------
    The result of ``rfp3d``: alpha_x, alpha_z and, in its metadata, alpha_y (N/m^3), with
    their standard errors.
    """
    return _solve(_rfp3d(), (beta, gamma, psi), mu_c, rho_c, g, settings)


def _plasticity3d_settings(settings):
    """rfp3d's settings with the defaults filled in; a square plate unless a width is given."""
    settings = dict(settings)
    if settings.get("width", 0.0) is None:
        raise ValueError("setting width=None makes rfp3d's plate span the bed (plane strain), "
                         "which cannot turn by psi: give a plate width (m), or leave it out "
                         "for a square plate")
    defaults = dict(PLASTICITY_DEFAULTS)
    settings.setdefault("width", settings.get("length", defaults["length"]))
    return _plasticity_settings(settings, _rfp3d(), defaults)


plasticity_case3d.resolve_settings = _plasticity3d_settings
plasticity_case3d.check = lambda medium, settings: _plasticity_check(
    medium, settings, _POSITIVE + ("width",))
plasticity_case3d.angles = 3
# a 3D case runs for half an hour or more: the job gives it a checkpoint file (rfp3d's
# ``checkpoint``), so that a stopped job's running cases go on where they were
plasticity_case3d.checkpoints = True
