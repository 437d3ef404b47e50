"""Checker: superposition against direct simulation, in grains and in a viscous fluid.

For a composite body (a list of parts), a motion and a medium the checker runs

(a) the direct simulation of the whole body,
(b) each part alone, with exactly the pose and motion it had in the whole,
(c) the RFT prediction from a table made by the same solver and material,

and reports ``|F - F_parts| / |F|`` and ``|F - F_RFT| / |F|`` per case and averaged over a sweep,
with and without the cases where a part is not on the leading surface.

>>> from solvers.check import check_case, cases, ViscousMedium             # doctest: +SKIP
>>> r = check_case(cases.viscous_v(135.0, 0.0, n=4), ViscousMedium(eta=15.0))
>>> r.superposition_error, r.rft_error

Media: :class:`GranularMedium` (plane-strain MPM, :mod:`solvers.plasticity`; RFT from an RFP
table through the 3D engine on extruded strips, :mod:`solvers.check.strip`),
:class:`GranularMedium3D` (the 3D plasticity solver on trimesh parts,
:mod:`solvers.check.granular3d`; 3D RFT from ``rft3d`` or a 3D table) and
:class:`ViscousMedium` (:mod:`solvers.stokes`; viscous RFT, :mod:`solvers.check.viscous`). Any
object with ``name``, ``dimension``, ``simulate`` and ``rft_prediction`` is a medium
(:class:`solvers.check.media.Medium`). Command line: ``rft check ...`` (:mod:`solvers.check.cli`).

Names are imported lazily so that ``import solvers.check`` touches no solver.
"""

from importlib import import_module

_LAZY = {
    "Part": "solvers.check.types", "Motion": "solvers.check.types",
    "SimulatedForces": "solvers.check.types", "RFTPrediction": "solvers.check.types",
    "CaseResult": "solvers.check.types",
    "Case": "solvers.check.checker", "check_case": "solvers.check.checker",
    "check_sweep": "solvers.check.checker", "summarise": "solvers.check.checker",
    "Medium": "solvers.check.media", "GranularMedium": "solvers.check.media",
    "ViscousMedium": "solvers.check.media", "GranularMedium3D": "solvers.check.media",
    "PlasticitySolver3D": "solvers.check.granular3d",
    "plasticity_medium_3d": "solvers.check.granular3d",
    "plane_strain_rft": "solvers.check.strip",
    "ViscousDragBackend": "solvers.check.viscous",
    "patch_drag_coefficients": "solvers.check.viscous",
    "write_report": "solvers.check.report",
}

__all__ = sorted(_LAZY) + ["cases"]


def __getattr__(name):
    if name == "cases":
        value = import_module("solvers.check.cases")
    elif name in _LAZY:
        value = getattr(import_module(_LAZY[name]), name)
    else:
        raise AttributeError(f"module 'solvers.check' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__():
    return __all__
