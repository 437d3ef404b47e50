"""The garden-hoe scaling contrast (seed, Eq. 4-6): granular ~ L^2 per width, viscous ~ L.

Granular (plane strain, MPM): a vertical plate of length L with its top edge at the surface,
pushed horizontally; dimensional analysis gives F / W = rho_c g L^2 Psi, so RFT (depth-
proportional, hence also L^2) can be exact. Viscous: the Stokes study's square hoe
(``solvers/stokes/studies/results/plate_scaling.json``, read, not recomputed) gives F = eta L v
Psi, while viscous RFT with a fixed patch gives L^2.
"""

from __future__ import annotations

import json
import pathlib

import numpy as np

__all__ = ["garden_hoe_scaling", "viscous_hoe_scaling", "hoe_case", "fit_exponent"]

VISCOUS_CASE = "hoe vertical, pushed horizontally"


def fit_exponent(sizes, forces) -> float:
    """Least-squares slope of log |F| against log L."""
    return float(np.polyfit(np.log(sizes), np.log(np.abs(forces)), 1)[0])


def hoe_case(length, thickness, speed=0.2):
    """Plane-strain vertical plate, top edge at the surface, moving along +x."""
    from solvers.plasticity import Plate

    from solvers.check.checker import Case
    from solvers.check.types import Motion, Part

    plate = Part("hoe", Plate(length, thickness, angle=np.pi / 2))
    return Case(f"hoe L={length:g}", [plate], Motion((0.0, -0.5 * length), (speed, 0.0)),
                {"shape": "hoe", "length_m": length, "thickness_m": thickness})


def viscous_hoe_scaling(results_file=None) -> dict:
    """The viscous hoe's |F| against L from the Stokes study's results (fixed face size)."""
    if results_file is None:
        import solvers.stokes.studies as studies

        results_file = pathlib.Path(studies.__file__).parent / "results" / "plate_scaling.json"
    data = json.loads(pathlib.Path(results_file).read_text())
    case = next(c for c in data["cases"] if c["case"] == VISCOUS_CASE)
    fixed = next(m for m in case["meshings"] if m["meshing"] == "fixed h")
    direct = np.linalg.norm(fixed["forces_N"], axis=1)
    rft = np.linalg.norm(case["rft_forces_N"], axis=1)
    source = str(results_file)
    return {
        "viscous (3D Stokes, square hoe)": {
            "sizes_m": fixed["sizes_m"], "force": direct.tolist(), "unit": "N",
            "exponent": fit_exponent(fixed["sizes_m"], direct), "expected": "1",
            "source": source},
        f"viscous RFT (patch {case['rft_lambda_m']:g} m)": {
            "sizes_m": fixed["sizes_m"], "force": rft.tolist(), "unit": "N",
            "exponent": fit_exponent(fixed["sizes_m"], rft), "expected": "2 (wrong: L)",
            "source": source},
    }


def garden_hoe_scaling(sizes, *, dx=0.004, thickness_ratio=None, backend=None, threads=None,
                       travel_fraction=0.25, contact_model="field") -> dict:
    """Granular hoe force per width against L (MPM and, with a backend, RFT) and the viscous
    results of the Stokes study.

    The hoes are geometrically similar (thickness and travel proportional to L) on one grid
    spacing ``dx``, so only the grid resolution dx / L changes with L besides the size.

    Parameters
    ----------
    sizes : sequence of float
        Plate lengths L (m).
    dx : float
    thickness_ratio : float, optional
        Thickness / L; default 2.5 dx / min(sizes) (the solver's 2.5-cell plates at the
        smallest L).
    backend : rft.Backend, optional
        RFT law for the plane-strain prediction.
    travel_fraction : float
        Distance pushed, as a fraction of L.
    contact_model : {"field", "node"}
        The solver's body contact (:class:`solvers.check.media.GranularMedium`).

    Returns
    -------
    dict
        ``{label: {"sizes_m", "force" (|F|), "unit", "exponent", "expected"}}``.
    """
    from solvers.check.checker import check_case
    from solvers.check.media import GranularMedium

    ratio = 2.5 * dx / min(sizes) if thickness_ratio is None else thickness_ratio
    results = []
    for length in sizes:
        medium = GranularMedium(dx=dx, travel=travel_fraction * length, backend=backend,
                                threads=threads, contact_model=contact_model)
        results.append(check_case(hoe_case(length, ratio * length), medium))
    direct = [float(np.linalg.norm(r.force)) for r in results]
    out = {"granular (plane strain, MPM)": {
        "sizes_m": list(sizes), "force": direct, "unit": "N/m",
        "exponent": fit_exponent(sizes, direct), "expected": "2",
        "dx_m": dx, "thickness_over_length": ratio, "travel_over_length": travel_fraction,
        "forces_xz": [r.force.tolist() for r in results]}}
    if backend is not None:
        rft = [float(np.linalg.norm(r.rft.force)) for r in results]
        out["granular RFT (plane strain)"] = {
            "sizes_m": list(sizes), "force": rft, "unit": "N/m",
            "exponent": fit_exponent(sizes, rft), "expected": "2",
            "rft_errors": [r.rft_error for r in results]}
    out.update(viscous_hoe_scaling())
    return out
