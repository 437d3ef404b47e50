"""The checker: direct simulation of a composite body against its parts alone and against RFT.

>>> from solvers.check import check_case, ViscousMedium, cases            # doctest: +SKIP
>>> case = cases.viscous_v(135.0, phi_deg=0.0, n=4)
>>> result = check_case(case, ViscousMedium(eta=15.0))
>>> result.superposition_error, result.rft_error
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from solvers.check.types import CaseResult, Motion

__all__ = ["Case", "check_case", "check_sweep", "summarise", "SHADOW_TOLERANCE"]

# A part counts as off the leading surface when the rest of the body shadows more than this
# share of its leading area (plane-strain strips: the occlusion rays of the engine).
SHADOW_TOLERANCE = 0.05


@dataclass
class Case:
    """A composite body, its motion, and how to label it.

    Attributes
    ----------
    name : str
    parts : list of Part
    motion : Motion
    parameters : dict
        Case parameters for tables and plots (e.g. ``{"phi_deg": 45}``).
    all_leading : bool or None
        Whether every part is on the leading surface; None: decide from the RFT prediction's
        shadowed fractions (``SHADOW_TOLERANCE``).
    """

    name: str
    parts: list
    motion: Motion
    parameters: dict = field(default_factory=dict)
    all_leading: bool | None = None


def check_case(case, medium, *, rft=True, parts_alone=True, rerun_single=False) -> CaseResult:
    """Run one case: (a) the whole body, (b) each part alone, (c) RFT.

    Parameters
    ----------
    case : Case
    medium : Medium
        ``GranularMedium``, ``ViscousMedium`` or any object with the same interface.
    rft : bool
        Also compute the RFT prediction.
    parts_alone : bool
        Run the parts alone.
    rerun_single : bool
        Simulate a one-part body's part alone again instead of reusing the whole (the part alone
        *is* the body, so the default saves a run; True checks that path and the solver's
        determinism).

    Returns
    -------
    CaseResult
    """
    if case.motion.dimension != medium.dimension:
        raise ValueError(f"case {case.name!r} is {case.motion.dimension}D, medium "
                         f"{medium.name!r} is {medium.dimension}D")
    whole = medium.simulate(case.parts, case.motion)
    if len(case.parts) == 1 and not rerun_single:
        alone = [whole]
    elif not parts_alone:
        alone = []
    else:
        alone = [medium.simulate([p], case.motion, reference=whole) for p in case.parts]
    # RFT at the pose the simulated forces hold at (MPM: the window's mean position)
    prediction = medium.rft_prediction(case.parts, case.motion.moved_to(whole.position)) \
        if rft else None
    leading = case.all_leading
    if leading is None:
        leading = True if prediction is None else bool(
            np.all(prediction.shadowed_fraction <= SHADOW_TOLERANCE))
    return CaseResult(name=case.name, medium=medium.name, motion=case.motion,
                      part_names=[p.name for p in case.parts], whole=whole, alone=alone,
                      rft=prediction, all_leading=leading, parameters=dict(case.parameters))


def check_sweep(cases, medium, *, rft=True, progress=None, journal=None) -> list:
    """:func:`check_case` over a list of cases.

    Parameters
    ----------
    cases : iterable of Case
    medium : Medium
    progress : callable, optional
        Called as ``progress(result)`` after each case (resumed ones included).
    journal : solvers.check.journal.Journal, optional
        Cases it holds (same settings) are taken from it instead of run; each case run is
        appended to it as soon as it finishes, so an interrupted sweep loses nothing.

    Returns
    -------
    list of CaseResult
    """
    done = journal.load() if journal is not None else {}
    results = []
    for case in cases:
        result = done.get(journal.key(case, medium.name)) if done else None
        if result is None:
            result = check_case(case, medium, rft=rft)
            if journal is not None:
                journal.append(result)
        results.append(result)
        if progress is not None:
            progress(result)
    return results


def _mean(values):
    values = [v for v in values if v is not None]
    return float(np.mean(values)) if values else None


def summarise(results) -> dict:
    """Mean errors over a sweep, with and without the cases off the leading surface.

    Returns
    -------
    dict
        ``cases``, ``cases_all_leading``, ``superposition_error``, ``rft_error`` and
        ``rft_parts_error`` (RFT against the parts alone) (means over all cases),
        ``..._all_leading`` (means over leading cases only), ``max_superposition_error``.
    """
    lead = [r for r in results if r.all_leading]
    sup = [r.superposition_error for r in results if r.alone]
    return {
        "cases": len(results), "cases_all_leading": len(lead),
        "superposition_error": _mean(sup),
        "superposition_error_all_leading": _mean(
            [r.superposition_error for r in lead if r.alone]),
        "max_superposition_error": max(sup) if sup else None,
        "rft_error": _mean([r.rft_error for r in results]),
        "rft_error_all_leading": _mean([r.rft_error for r in lead]),
        "rft_parts_error": _mean([r.rft_parts_error for r in results]),
        "rft_parts_error_all_leading": _mean([r.rft_parts_error for r in lead]),
    }
