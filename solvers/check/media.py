"""Media the checker runs in: a direct solver plus its RFT prediction.

A medium is any object with

* ``name`` (str) and ``dimension`` (2: plane strain, forces per metre; 3: forces in N);
* ``simulate(parts, motion, reference=None) -> SimulatedForces``: the direct simulation of the
  parts moving together as one rigid body (one part: that part alone). ``reference`` is the
  whole body's result when the parts are run alone, so that a medium can keep its numerics
  identical (the Stokes regularisation length);
* ``rft_prediction(parts, motion) -> RFTPrediction`` (or None when it has no RFT law).

:class:`GranularMedium` (plane-strain MPM, :mod:`solvers.plasticity`) and
:class:`ViscousMedium` (:mod:`solvers.stokes`) implement it, and :class:`GranularMedium3D`
around a 3D direct solver (:mod:`solvers.check.granular3d`: the 3D plasticity solver), taking
``trimesh`` parts like the viscous one.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, Sequence

import numpy as np

from solvers.check.types import Motion, Part, RFTPrediction, SimulatedForces

__all__ = ["Medium", "GranularMedium", "ViscousMedium", "GranularMedium3D", "run_times",
           "steady_part_forces"]

# Settling time in P-wave transits of the bed height (Simulation.settle's default).
SETTLE_TRANSITS = 20.0


class Medium(Protocol):
    """What the checker needs of a medium (see the module docstring)."""

    name: str
    dimension: int

    def simulate(self, parts: Sequence[Part], motion: Motion,
                 reference: SimulatedForces | None = None) -> SimulatedForces: ...

    def rft_prediction(self, parts: Sequence[Part], motion: Motion) -> RFTPrediction | None: ...


# --------------------------------------------------------------------------- granular

@dataclass
class GranularMedium:
    """Plane-strain frictional plasticity (MPM) and plane-strain RFT from a table.

    Parameters
    ----------
    material : solvers.plasticity.Material, optional
        Default the seed's glass beads.
    dx : float
        Grid spacing (m). Use the table's (its plate length / cells per length) so that
        simulation and RFT see the same resolution.
    travel : float
        Distance the body moves (m), at the motion's speed after the solver's velocity ramp.
    window_start : float
        Forces are averaged from this fraction of the travel (plus half the ramp) to the end.
    margin : float or None
        Grains around the body on every side, as a multiple of its extent. None (the default):
        the room the table's plates get (:func:`solvers.plasticity.case.failure_room`, with the
        body's extent as the plate length), which grows with depth; beds much smaller than that
        change the force (a circle moving sideways at margin 0.8 got four times the lift it
        gets at 1.6; solvers/check/studies/README.md, sessions 6 and 7). Parts alone run in
        the whole body's bed.
    ppc : int
        Material points per cell per direction.
    table : str or path-like, optional
        RFP table for the RFT prediction (``rft.get_backend("table", path=table)``).
    backend : rft.Backend, optional
        Or any backend directly.
    perimeter_bins : int
        Bins of the perimeter traction derived from the grid (0: none).
    contact_model : {"field", "node"}
        The solver's body contact (``solvers.plasticity.Simulation``); use the table's. The
        field contact takes zero-thickness plates (``Plate(length, 0.0)``, a ``Segment``); the
        node contact needs parts at least 2 cells thick.
    extrapolate_speed : bool
        Extrapolate forces to zero speed from two runs (the motion's speed and half of it);
        use it with tables made the same way (``rfp(..., extrapolate_speed=True)``). Since
        session 3 the solver's raw forces are flat in speed and the production tables are not
        extrapolated.
    threads : int, optional
        Numba threads of each simulation (with ``NUMBA_NUM_THREADS=1`` small cases run far
        faster on a busy machine).
    record_every : int
        Steps per recorded force sample.
    """

    material: object = None
    dx: float = 0.005
    travel: float = 0.02
    window_start: float = 0.4
    margin: float | None = None
    ppc: int = 2
    table: object = None
    backend: object = None
    perimeter_bins: int = 0
    contact_model: str = "field"
    threads: int | None = None
    extrapolate_speed: bool = False
    record_every: int = 10
    name: str = "granular"
    dimension: int = 2
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.material is None:
            from solvers.plasticity import GLASS_BEADS

            self.material = GLASS_BEADS
        if self.backend is None and self.table is not None:
            import rft

            self.backend = rft.get_backend("table", path=str(self.table))

    # ---- geometry of the bed
    def _bed_and_origin(self, shapes, motion):
        """Bed around the body and the check-world -> bed-frame shift (bed z = height + z)."""
        from solvers.plasticity import Bed
        from solvers.plasticity.case import failure_room

        radius = max(float(np.max(np.abs(np.concatenate(
            [_primitive_points(p) for s in shapes for p in s.primitives()])))), self.dx)
        depth = -float(motion.position[1])
        move = motion.velocity / np.linalg.norm(motion.velocity) * self.travel
        if depth <= 0.0:
            raise ValueError(f"body origin at depth {depth} m is not below the surface")
        if self.margin is None:
            side, below = failure_room(2 * radius, depth, radius)
        else:
            side = below = self.margin * 2 * radius
        side, below = side + 3 * self.dx, below + 3 * self.dx
        width = 2 * side + 2 * radius + abs(move[0])
        height = depth + radius + below + max(0.0, -move[1])
        cells = np.ceil(np.array([width, height]) / self.dx)
        width, height = cells * self.dx
        x0 = side + radius + max(0.0, -move[0])
        headroom = min(0.6, max(0.2, (2 * radius + self.travel) / height))
        bed = Bed(width=width, height=height, dx=self.dx, ppc=self.ppc, headroom=headroom)
        return bed, np.array([x0 - motion.position[0], height])

    def simulate(self, parts, motion, reference=None):
        """Direct MPM simulation of the parts moving together; forces in N/m (grains on parts).

        With ``extrapolate_speed`` the forces are extrapolated to zero speed from the motion's
        speed and half of it, ``F0 = 2 F(V/2) - F(V)``, as ``solvers.plasticity.rfp`` does for
        tables (the elastic device makes forces grow with speed, see solvers/plasticity/NOTES.md).
        """
        if not self.extrapolate_speed:
            return self._simulate_at(parts, motion, reference)
        fast = self._simulate_at(parts, motion, reference)
        slow = self._simulate_at(parts, Motion(motion.position, 0.5 * motion.velocity,
                                               motion.orientation, 0.5 * motion.angular_velocity),
                                 reference)
        meta = dict(fast.meta, extrapolated_from_speeds=[0.5 * fast.meta["speed"],
                                                         fast.meta["speed"]], speed=0.0)
        perimeter = fast.perimeter
        if perimeter is not None and slow.perimeter is not None:
            perimeter = dict(perimeter, traction=2 * slow.perimeter["traction"]
                             - fast.perimeter["traction"],
                             force=2 * slow.perimeter["force"] - fast.perimeter["force"])
        return SimulatedForces(part_forces=2 * slow.part_forces - fast.part_forces,
                               stderr=np.hypot(2 * slow.stderr, fast.stderr),
                               position=fast.position, perimeter=perimeter, meta=meta)

    def _simulate_at(self, parts, motion, reference):
        """One MPM run at the motion's speed."""
        from solvers.plasticity import Intruder, Simulation, Union

        shapes = [_named(p) for p in parts]
        if reference is not None and "bed_frame" in reference.meta:
            # a part alone runs in the whole body's bed: same walls, grid, stiffness, settling
            bed, shift = reference.meta["bed_frame"]
        else:
            bed, shift = self._bed_and_origin(shapes, motion)
        body = Intruder(Union(shapes), position=tuple(motion.position + shift),
                        angle=motion.orientation, velocity=tuple(motion.velocity),
                        omega=motion.angular_velocity, name="body")
        sim = Simulation(bed, self.material, [body], threads=self.threads,
                         contact_model=self.contact_model)
        speed = float(np.linalg.norm(motion.velocity))
        duration, window_t0 = run_times(self.travel, speed, body.ramp_time, self.window_start)
        # the solver's default settling time (Simulation.settle), stated so the sensor knows it
        settle = SETTLE_TRANSITS * bed.height / sim.material.p_wave_speed
        sensor = None
        if self.perimeter_bins:
            from solvers.check.traction import PerimeterSensor

            sensor = PerimeterSensor(sim, shapes, self.perimeter_bins, window_t0, settle)
        sim.settle(duration=settle)
        sim.run(duration, record_every=self.record_every)
        forces, errors, mean_pos, window = steady_part_forces(sim, [p.name for p in parts],
                                                              window_t0, shift)
        m = sim.material
        meta = {"dx": self.dx, "dt": sim.dt, "travel": self.travel, "speed": speed,
                "window_time_s": list(window), "bed": [bed.width, bed.height],
                "n_points": len(sim.x), "steps": sim.step_count, "ppc": self.ppc,
                "material": {"mu_c": m.mu_c, "rho_c": m.rho_c, "E": m.E, "nu": m.nu},
                "rest_force": sim.rest_force.tolist(), "contact_model": self.contact_model,
                "bed_frame": (bed, shift)}
        perimeter = None if sensor is None else sensor.result(shift)
        return SimulatedForces(part_forces=forces, stderr=errors, position=mean_pos,
                               perimeter=perimeter, meta=meta)

    def rft_prediction(self, parts, motion):
        """Plane-strain RFT from the table (None without one); forces in N/m."""
        if self.backend is None:
            return None
        from solvers.check.strip import plane_strain_rft

        return plane_strain_rft([_named(p) for p in parts], motion, self.backend)


def run_times(travel, speed, ramp_time, window_start):
    """(duration, window start) of a run (s, from the start of the motion): ``travel`` (m) at
    ``speed`` after a linear velocity ramp of ``ramp_time`` (which costs half of it), the window
    from ``window_start`` of the travel to the end (as ``solvers.plasticity.rfp`` measures)."""
    return (travel / speed + 0.5 * ramp_time,
            window_start * travel / speed + 0.5 * ramp_time)


def steady_part_forces(sim, part_names, window_t0, shift, intruder="body", n_batches=10):
    """Steady forces of one intruder's parts, their errors and the intruder's mean position.

    Parameters
    ----------
    sim : solvers.plasticity.Simulation or Simulation3D, after its run
    part_names : list of str
    window_t0 : float
        Window start (s since the motion started); the window ends at the last record.
    shift : (D,) float
        Check world -> bed frame shift of the body origin (subtracted from the position).

    Returns
    -------
    forces (P, D), stderr (P, D) (batch means, ``n_batches``), position (D,) (the mean over the
    window, check-world frame), window (2,) (s).
    """
    t, _, pos = sim.force_history()
    window = (window_t0, t[-1])
    forces, errors = [], []
    for name in part_names:
        mean, se, _ = sim.steady_force(window, part=(intruder, name), n_batches=n_batches)
        forces.append(mean)
        errors.append(se)
    sel = (t >= window[0]) & (t <= window[1])
    return np.array(forces), np.array(errors), pos[sel, 0].mean(axis=0) - shift, window


def _primitive_points(primitive):
    kind, _, radius, centre, vertices = primitive
    if kind == "circle":
        return np.concatenate([centre + radius, centre - radius])
    return np.ravel(vertices)


def _named(part):
    """The part's shape with every primitive tagged with the part's name."""
    return _Renamed(part.geometry, part.name)


@dataclass
class _Renamed:
    """A shape whose primitives all carry one part name (so the solver reports it as a part)."""

    shape: object
    part: str

    def primitives(self):
        return [(kind, self.part, r, c, v) for kind, _, r, c, v in self.shape.primitives()]

    def min_feature(self):
        return self.shape.min_feature()


# --------------------------------------------------------------------------- viscous

def _world_meshes(parts, motion):
    """Copies of the parts' meshes moved to the world frame by the motion's pose."""
    meshes = []
    for p in parts:
        mesh = p.geometry.copy()
        mesh.vertices = motion.position + mesh.vertices @ np.asarray(motion.orientation).T
        meshes.append(mesh)
    return meshes


@dataclass
class ViscousMedium:
    """Stokes fluid (regularised-Stokeslet BEM) and viscous RFT (local drag per area).

    Parameters
    ----------
    eta : float
        Viscosity (Pa s).
    free_surface_z : float or None
        Flat free-slip surface (None: unbounded fluid).
    options : dict
        Passed to ``solvers.stokes.StokesProblem``.
    patch_side : float, optional
        Side (m) of the patch the viscous-RFT coefficients are measured on; default the
        garden-hoe study's 1 cm (:func:`solvers.check.viscous.patch_drag_coefficients`).
    """

    eta: float = 15.0
    free_surface_z: float | None = None
    options: dict = field(default_factory=dict)
    patch_side: float | None = None
    name: str = "viscous"
    dimension: int = 3

    def simulate(self, parts, motion, reference=None):
        """Stokes forces (N) on each part while they move together."""
        from solvers.stokes import StokesProblem

        options = dict(self.options)
        if reference is not None and "eps" in reference.meta:
            # as solvers.stokes.superposition_test: the parts alone keep the whole's
            # regularisation length, so only which faces are present differs
            options["eps"] = reference.meta["eps"]
        problem = StokesProblem(_world_meshes(parts, motion), self.eta,
                                free_surface_z=self.free_surface_z, **options)
        result = problem.solve(motion.velocity, motion.angular_velocity, motion.position)
        return SimulatedForces(part_forces=np.asarray(result.part_forces),
                               stderr=np.zeros_like(result.part_forces),
                               position=motion.position.copy(),
                               meta={"eps": problem.eps, "faces": problem.n_faces,
                                     "eta": self.eta, "free_surface_z": self.free_surface_z})

    def rft_prediction(self, parts, motion):
        """Viscous RFT with patch coefficients (:mod:`solvers.check.viscous`)."""
        from solvers.check.viscous import ViscousDragBackend, patch_drag_coefficients, viscous_rft

        c = patch_drag_coefficients(self.eta, self.patch_side)
        prediction = viscous_rft([p.geometry for p in parts], motion,
                                 ViscousDragBackend(c["normal"], c["tangential"]))
        prediction.meta["coefficients"] = c
        return prediction


# --------------------------------------------------------------------------- 3D granular

@dataclass
class GranularMedium3D:
    """3D granular medium around a direct solver given as a function, and 3D RFT.

    For the seed's 3D V cases (:func:`solvers.check.cases.v_3d`); the 3D plasticity solver's
    driver is :class:`solvers.check.granular3d.PlasticitySolver3D`
    (:func:`solvers.check.granular3d.plasticity_medium_3d` builds the medium).

    Parameters
    ----------
    solver : callable
        ``solver(meshes, motion) -> (part_forces (P, 3), stderr (P, 3), position (3,)[, meta])``:
        ``meshes`` the parts in the world frame (``trimesh.Trimesh``, open plates allowed),
        ``motion`` the :class:`solvers.check.Motion`; forces of the grains on each part (N) while
        all move together, and the body-origin position they hold at. A solver that returns a
        ``meta`` dict with a ``"frame"`` entry (its bed, grid and travel) gets it back as
        ``solver(meshes, motion, frame=...)`` for the parts alone, so that they run in the whole
        body's bed.
    backend : rft.Backend, optional
        RFP law for the RFT prediction (a 3D table or fit).
    y_mirror : bool
        The solver is symmetric under the reflection y -> -y (a bed centred on the body in y):
        a sweep then derives a case that is a finished case's mirror image from it
        (:func:`solvers.check.checker.y_mirror_image`) instead of simulating it.
    """

    solver: object = None
    backend: object = None
    name: str = "granular"
    dimension: int = 3
    y_mirror: bool = False

    def simulate(self, parts, motion, reference=None):
        meshes = _world_meshes(parts, motion)
        frame = None if reference is None else reference.meta.get("frame")
        out = self.solver(meshes, motion) if frame is None else \
            self.solver(meshes, motion, frame=frame)
        forces, stderr, position = out[:3]
        return SimulatedForces(part_forces=np.asarray(forces, float),
                               stderr=np.asarray(stderr, float),
                               position=np.asarray(position, float),
                               meta=dict(out[3]) if len(out) > 3 else {})

    def rft_prediction(self, parts, motion):
        """3D RFT on the parts' two-sided surfaces, shadowed faces dropped."""
        if self.backend is None:
            return None
        from solvers.check.viscous import mesh_rft

        return mesh_rft([p.geometry for p in parts], motion, self.backend, occlusion=True)
