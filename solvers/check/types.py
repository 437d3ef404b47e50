"""Data types of the checker: parts, motions, simulated forces, RFT predictions, case results.

Frames (docs/conventions.md): the check world has z up and the free surface at z = 0, so a
buried body has z < 0. Plane-strain media use the (x, z) plane and report forces per metre of
thickness (N/m); 3D media report N.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Part", "Motion", "SimulatedForces", "RFTPrediction", "CaseResult"]


@dataclass
class Part:
    """One part of a composite body, in the body frame.

    Attributes
    ----------
    name : str
    geometry : object
        Medium-specific shape in the body frame: a plane-strain shape of
        :mod:`solvers.plasticity.shapes` (``Circle``, ``Polygon``, ``Plate(...)``, ``Union``)
        for 2D media, a ``trimesh.Trimesh`` for 3D media.
    """

    name: str
    geometry: object


@dataclass
class Motion:
    """Pose and rigid motion of the whole body (every part moves with it).

    A body point ``x_b`` sits at ``position + R(orientation) x_b`` and moves at
    ``velocity + omega x (x - position)``.

    Attributes
    ----------
    position : (2,) or (3,) float
        Body origin, check-world frame (surface z = 0; (x, z) in plane strain).
    velocity : (2,) or (3,) float
        Velocity of the body origin (m/s).
    orientation : float or (3, 3) float
        Plane strain: angle (rad, counter-clockwise in the (x, z) plane, x towards z).
        3D: body-to-world rotation matrix. Default identity.
    angular_velocity : float or (3,) float
        Plane strain: rate of ``orientation`` (rad/s); 3D: world vector. Default zero.
    """

    position: np.ndarray
    velocity: np.ndarray
    orientation: object = None
    angular_velocity: object = None

    def __post_init__(self):
        self.position = np.asarray(self.position, dtype=float)
        self.velocity = np.asarray(self.velocity, dtype=float)
        if self.position.shape != self.velocity.shape or self.position.shape not in ((2,), (3,)):
            raise ValueError(f"position and velocity must both be (2,) or (3,), got "
                             f"{self.position.shape} and {self.velocity.shape}")
        if self.dimension == 2:
            self.orientation = float(self.orientation or 0.0)
            self.angular_velocity = float(self.angular_velocity or 0.0)
        else:
            self.orientation = (np.eye(3) if self.orientation is None
                                else np.asarray(self.orientation, dtype=float))
            self.angular_velocity = (np.zeros(3) if self.angular_velocity is None
                                     else np.asarray(self.angular_velocity, dtype=float))

    @property
    def dimension(self) -> int:
        """2 (plane strain) or 3."""
        return self.position.shape[0]

    def moved_to(self, position) -> "Motion":
        """The same motion with the body origin at ``position`` (same orientation)."""
        return Motion(position, self.velocity, self.orientation, self.angular_velocity)

    def as_dict(self) -> dict:
        return {"position": self.position.tolist(), "velocity": self.velocity.tolist(),
                "orientation": np.asarray(self.orientation).tolist(),
                "angular_velocity": np.asarray(self.angular_velocity).tolist()}


@dataclass
class SimulatedForces:
    """A medium's direct simulation of a set of parts moving together.

    Attributes
    ----------
    part_forces : (P, D) float
        Force of the medium on each part while they move together (N/m in 2D, N in 3D).
    stderr : (P, D) float
        Statistical standard error of each force (zeros for a deterministic solver).
    position : (D,) float
        Body-origin position at which the forces hold (for MPM: the mean over the averaging
        window, where the RFT prediction is then evaluated).
    perimeter : dict or None
        Traction along the perimeter, when the medium provides it: ``s`` (n,) arc length (m),
        ``point`` (n, D), ``traction`` (n, D) (N/m^2), ``part`` (n,) int.
    meta : dict
        Solver settings and anything a later run with the same numerics needs.
    """

    part_forces: np.ndarray
    stderr: np.ndarray
    position: np.ndarray
    perimeter: dict | None = None
    meta: dict = field(default_factory=dict)

    @property
    def force(self) -> np.ndarray:
        """(D,) float: total force on the parts."""
        return self.part_forces.sum(axis=0)


@dataclass
class RFTPrediction:
    """RFT forces on a composite body.

    Attributes
    ----------
    force : (D,) float
        RFT force on the whole body (its leading surface, shadowed elements dropped).
    part_forces : (P, D) float
        RFT force on each part within the whole.
    elements : dict
        Per-element data: ``point`` (n, D) centres, ``normal`` (n, D), ``traction`` (n, D)
        (N/m^2), ``length_or_area`` (n,), ``part`` (n,) int, ``leading`` (n,) bool.
    shadowed_fraction : (P,) float
        Fraction of each part's leading area (as if alone) that the rest of the body shadows.
    meta : dict
    """

    force: np.ndarray
    part_forces: np.ndarray
    elements: dict
    shadowed_fraction: np.ndarray
    meta: dict = field(default_factory=dict)


def relative_error(force, reference) -> float:
    """``|reference - force| / |reference|``."""
    reference = np.asarray(reference, dtype=float)
    return float(np.linalg.norm(reference - np.asarray(force)) / np.linalg.norm(reference))


@dataclass
class CaseResult:
    """One checked case: direct simulation, parts alone, RFT.

    Attributes
    ----------
    name : str
    medium : str
    motion : Motion
    part_names : list of str
    whole : SimulatedForces
    alone : list of SimulatedForces
        Each part alone (one row each), same pose and motion.
    rft : RFTPrediction or None
    all_leading : bool
        False where a part is not on the leading surface (the seed's grey regions).
    parameters : dict
        Case parameters (e.g. ``phi_deg``) for tables and plots.
    """

    name: str
    medium: str
    motion: Motion
    part_names: list
    whole: SimulatedForces
    alone: list
    rft: RFTPrediction | None
    all_leading: bool
    parameters: dict = field(default_factory=dict)

    @property
    def force(self) -> np.ndarray:
        """(D,) direct force on the whole body."""
        return self.whole.force

    @property
    def force_parts(self) -> np.ndarray:
        """(D,) sum of the parts' forces, each part alone."""
        return np.sum([a.part_forces[0] for a in self.alone], axis=0)

    @property
    def superposition_error(self) -> float:
        """``|F - F_parts| / |F|``."""
        return relative_error(self.force_parts, self.force)

    @property
    def rft_error(self) -> float | None:
        """``|F - F_RFT| / |F|`` (None without an RFT prediction)."""
        return None if self.rft is None else relative_error(self.rft.force, self.force)

    @property
    def rft_parts_error(self) -> float | None:
        """``|F_parts - F_RFT| / |F_parts|``: RFT against the parts simulated alone, the local
        law's own miss without the parts' interaction (None without RFT or parts alone)."""
        if self.rft is None or not self.alone:
            return None
        return relative_error(self.rft.force, self.force_parts)

    def as_dict(self, elements: bool | None = None) -> dict:
        """Every number of the case, JSON-ready.

        Parameters
        ----------
        elements : bool, optional
            Include the RFT per-element data; default only for plane-strain cases (a 3D
            mesh's faces would make the file large, and they can be recomputed).
        """
        if elements is None:
            elements = self.motion.dimension == 2
        out = {
            "name": self.name, "medium": self.medium, "parameters": self.parameters,
            "motion": self.motion.as_dict(), "part_names": self.part_names,
            "all_leading": self.all_leading,
            "force": self.force.tolist(), "force_parts": self.force_parts.tolist(),
            "superposition_error": self.superposition_error,
            "part_forces_in_whole": self.whole.part_forces.tolist(),
            "part_forces_alone": [a.part_forces[0].tolist() for a in self.alone],
            "stderr_whole": self.whole.stderr.tolist(),
            "stderr_alone": [a.stderr[0].tolist() for a in self.alone],
            "position_whole": self.whole.position.tolist(),
            "simulation_meta": _jsonable(self.whole.meta),
        }
        if self.whole.perimeter is not None:
            out["perimeter"] = _jsonable(self.whole.perimeter)
        if self.rft is not None:
            out.update({
                "rft_force": self.rft.force.tolist(), "rft_error": self.rft_error,
                "rft_parts_error": self.rft_parts_error,
                "rft_part_forces": self.rft.part_forces.tolist(),
                "shadowed_fraction": self.rft.shadowed_fraction.tolist(),
                "rft_meta": _jsonable(self.rft.meta),
            })
            if elements:
                out["rft_elements"] = _jsonable(self.rft.elements)
        return out


def case_result_from_dict(data: dict) -> CaseResult:
    """Inverse of :meth:`CaseResult.as_dict` (arrays back as numpy; for merging reports)."""
    a = np.asarray
    motion = Motion(data["motion"]["position"], data["motion"]["velocity"],
                    data["motion"]["orientation"], data["motion"]["angular_velocity"])
    whole = SimulatedForces(a(data["part_forces_in_whole"], float), a(data["stderr_whole"], float),
                            a(data["position_whole"], float), _arrays(data.get("perimeter")),
                            data.get("simulation_meta", {}))
    if len(data["part_names"]) == 1:
        alone = [whole]
    else:
        alone = [SimulatedForces(a([f], float), a([e], float), whole.position)
                 for f, e in zip(data["part_forces_alone"], data["stderr_alone"])]
    rft = None
    if "rft_force" in data:
        rft = RFTPrediction(a(data["rft_force"], float), a(data["rft_part_forces"], float),
                            _arrays(data.get("rft_elements", {})),
                            a(data["shadowed_fraction"], float),
                            data.get("rft_meta", {}))
    return CaseResult(data["name"], data["medium"], motion, list(data["part_names"]), whole,
                      alone, rft, bool(data["all_leading"]), dict(data["parameters"]))


def _arrays(mapping):
    if mapping is None:
        return None
    return {k: np.asarray(v) if isinstance(v, list) else v for k, v in mapping.items()}


def _jsonable(value):
    """Arrays and numpy scalars in nested dicts and lists to plain Python."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if hasattr(value, "__dataclass_fields__"):  # e.g. the solver's Bed
        return {f: _jsonable(getattr(value, f)) for f in value.__dataclass_fields__}
    return value
