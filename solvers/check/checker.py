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

__all__ = ["Case", "check_case", "check_sweep", "summarise", "y_mirror_image", "SHADOW_TOLERANCE",
           "MIRROR_Y"]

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


def check_case(case, medium, *, rft=True, parts_alone=True, rerun_single=False,
               simulated=None) -> CaseResult:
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
    simulated : tuple, optional
        ``(whole, alone)``, the direct simulations already known (e.g. a mirror image's,
        :func:`y_mirror_image`): only RFT is computed.

    Returns
    -------
    CaseResult
    """
    if case.motion.dimension != medium.dimension:
        raise ValueError(f"case {case.name!r} is {case.motion.dimension}D, medium "
                         f"{medium.name!r} is {medium.dimension}D")
    if simulated is not None:
        whole, alone = simulated
    else:
        whole, alone = _simulate(case, medium, parts_alone, rerun_single)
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


def _simulate(case, medium, parts_alone, rerun_single):
    """(whole, alone): the direct simulations of :func:`check_case`."""
    whole = medium.simulate(case.parts, case.motion)
    if len(case.parts) == 1 and not rerun_single:
        alone = [whole]
    elif not parts_alone:
        alone = []
    else:
        alone = [medium.simulate([p], case.motion, reference=whole) for p in case.parts]
    return whole, alone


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
    finished = []  # (case, result) pairs: the mirror images a later case may be
    for case in cases:
        result = done.get(journal.key(case, medium.name)) if done else None
        if result is None:
            image = y_mirror_image(case, finished) if getattr(medium, "y_mirror", False) \
                else None
            result = check_case(case, medium, rft=rft, simulated=image)
            if journal is not None:
                journal.append(result)
        results.append(result)
        finished.append((case, result))
        if progress is not None:
            progress(result)
    return results


# ------------------------------------------------------------------ mirror images
MIRROR_Y = np.diag([1.0, -1.0, 1.0])
"""The reflection y -> -y: it maps the 3D checker's bed (centred in y, gravity along -z) onto
itself, so a body and its mirror image feel mirrored forces."""


def y_mirror_image(case, finished, *, tol=1e-9):
    """The direct simulations of a 3D ``case`` derived from a finished case that is its mirror
    image in y (the reflection :data:`MIRROR_Y`), or None if none is.

    A finished case B is ``case``'s image when ``case``'s parts, reflected in the world frame,
    are B's parts (each part onto one of B's, vertex for vertex within ``tol`` times the body's
    size) and its body origin and velocity are B's reflected, in translation (no spin). In a
    medium symmetric under the reflection (``medium.y_mirror``), every force of ``case`` is then
    B's reflected (part i the image of its part of B), and so are
    the positions; the standard errors are B's.

    Parameters
    ----------
    case : Case
    finished : list of (Case, CaseResult)
        Cases already simulated (a result holds its whole body's run and each part's alone).

    Returns
    -------
    (SimulatedForces, list of SimulatedForces) or None
        ``(whole, alone)`` for :func:`check_case`; the whole body's ``meta`` names the image
        (``"mirror_image_of"``).
    """
    motion = case.motion
    if motion.dimension != 3 or np.any(motion.angular_velocity != 0):
        return None
    reflected = [_world_vertices(p, motion) @ MIRROR_Y for p in case.parts]
    for other, result in finished:
        if result.whole.perimeter is not None or not _reflected_motion(motion, other.motion, tol):
            continue
        order = _image_order(reflected, other, tol)
        if order is None:
            continue
        whole = _reflect(result.whole, order, {"mirror_image_of": other.name})
        if len(case.parts) == 1:
            return whole, [whole]
        return whole, [_reflect(result.alone[k], [0]) for k in order] if result.alone else []
    return None


def _reflected_motion(motion, other, tol):
    """Whether ``other`` (a Motion) is the translation ``motion`` reflected in y."""
    speed = max(1.0, np.abs(motion.velocity).max())
    return (other.dimension == 3 and not np.any(other.angular_velocity != 0)
            and np.allclose(MIRROR_Y @ motion.position, other.position, rtol=0, atol=tol)
            and np.allclose(MIRROR_Y @ motion.velocity, other.velocity, rtol=0, atol=tol * speed))


def _world_vertices(part, motion):
    return motion.position + np.asarray(part.geometry.vertices) @ motion.orientation.T


def _image_order(reflected, other, tol):
    """``order[i]``: the part of case ``other`` that is reflected part i (None if one is not)."""
    from scipy.spatial import cKDTree  # nearest vertices: the images' vertices come in any order

    if len(other.parts) != len(reflected):
        return None
    targets = [_world_vertices(p, other.motion) for p in other.parts]
    scale = max(np.ptp(np.vstack(targets), axis=0).max(), 1e-300)
    order, free = [], set(range(len(targets)))
    for vertices in reflected:
        match = next((k for k in sorted(free) if len(targets[k]) == len(vertices)
                      and cKDTree(targets[k]).query(vertices)[0].max() <= tol * scale
                      and cKDTree(vertices).query(targets[k])[0].max() <= tol * scale), None)
        if match is None:
            return None
        order.append(match)
        free.discard(match)
    return order


def _reflect(forces, order, note=None):
    """``forces`` (SimulatedForces) reflected in y, its rows taken in ``order``."""
    from solvers.check.types import SimulatedForces

    return SimulatedForces(part_forces=forces.part_forces[order] @ MIRROR_Y,
                           stderr=forces.stderr[order].copy(),
                           position=MIRROR_Y @ forces.position,
                           meta={**forces.meta, **(note or {})})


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
