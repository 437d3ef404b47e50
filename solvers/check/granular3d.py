"""The 3D plasticity solver as the checker's 3D granular medium (the seed's 3D V check).

:class:`PlasticitySolver3D` is the ``solver`` of :class:`~solvers.check.media.GranularMedium3D`:
it takes the parts as ``trimesh`` meshes in the check world (surface z = 0), makes each a rigid
part of one :class:`~solvers.plasticity.Intruder3D` (a flat rectangle becomes a zero-thickness
:class:`~solvers.plasticity.Box` by :func:`~solvers.plasticity.shapes3d.plate_from_mesh`, the
field contact's plate; a closed mesh a :class:`~solvers.plasticity.Mesh3D`), sizes a bed around
the body, settles it with the solver's default start (the K0 geostatic bed, then damped
settling), moves the body at the case's velocity, and returns each part's force averaged over
the steady window (batch-means standard errors) and the body's mean position there, as
:class:`~solvers.check.media.GranularMedium` does in plane strain. Parts alone run in the whole
body's bed (same walls, grid, stiffness and time step).

The measurement is :func:`~solvers.plasticity.case3d.rfp3d`'s (settle, run for the travel plus
half the velocity ramp, average from ``window_start`` of the travel); for a single plate in
rfp3d's bed the two agree to round-off (tests/test_check_granular3d.py).

Scaling. The seed's 3D V is two 20 cm square plates, centroid 0.6 m deep, in a medium of
rho_c = 4 g/cm^3 and mu = 0.4 (:data:`SEED_V_MATERIAL`). For a quasi-static frictional
continuum the force on a body depends on its shape, its size L, the weight density rho_c g and
the friction alone, ``F = rho_c g L^3 Psi(shape, depth / L, mu)`` (seed Eq. 1's dimensional
argument; the garden hoe of :mod:`solvers.plasticity.studies.scaling3d`). The solver keeps that
similarity when every length scales with L: the grid (``cells_per_side``), the travel (in plate
sides), the bed (in body sizes) and the elastic stiffness (set from rho_c g times the bed
height). Only the speed is fixed, so the Froude number V^2 / (g L) grows as L shrinks; the
solver is rate-independent within its noise at these speeds (scaling3d's ``rate`` study). So a
V of side L at depth 3 L gives the seed's forces times (0.2 m / L)^3, and the same relative
errors. Reduced runs use that (``rft check run --plate-side``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from solvers.plasticity.errors import InputError
from solvers.plasticity.material import Material

__all__ = ["PlasticitySolver3D", "plasticity_medium_3d", "shapes_from_meshes", "SEED_V_MATERIAL",
           "SEED_V_SPEED"]

SEED_V_MATERIAL = Material(mu_c=0.4, rho_c=4000.0)
"""The seed's medium for its 3D V: rho_c = 4 g/cm^3, mu = 0.4."""

SEED_V_SPEED = 0.2
"""Speed of the 3D V cases (m/s): the plasticity tables' (``solvers.plasticity.case.PRESETS``)."""


def shapes_from_meshes(meshes, origin, names=None):
    """Intruder shapes of the 3D solver for checker parts given as meshes.

    Parameters
    ----------
    meshes : list of trimesh.Trimesh
        Parts in the world frame: flat rectangles (open plates) or closed meshes.
    origin : (3,) float
        The body origin (world frame): the shapes are given from it.
    names : list of str, optional
        Part names; default ``part0``, ``part1``, ...

    Returns
    -------
    list of Box or Mesh3D
    """
    from solvers.plasticity.shapes3d import Mesh3D, plate_from_mesh

    names = names or [f"part{k}" for k in range(len(meshes))]
    if len(names) != len(meshes):
        raise InputError(f"{len(meshes)} meshes but {len(names)} part names")
    shapes = []
    for mesh, name in zip(meshes, names):
        if mesh.is_watertight:
            body = mesh.copy()
            body.apply_translation(-np.asarray(origin, float))
            shapes.append(Mesh3D(body, part=name))
        else:
            shapes.append(plate_from_mesh(mesh, part=name, origin=origin))
    return shapes


def _side(shape):
    """The smallest non-zero edge of a plate (its side), or a closed mesh's smallest extent."""
    size = np.asarray(shape.size if hasattr(shape, "size") else shape.mesh.extents, float)
    return float(size[size > 0].min())


@dataclass
class PlasticitySolver3D:
    """Direct 3D MPM of rigid parts moving together (``GranularMedium3D``'s ``solver``).

    Parameters
    ----------
    material : solvers.plasticity.Material
        Default the seed's 3D V medium (:data:`SEED_V_MATERIAL`).
    cells_per_side : float
        Grid cells along the smallest part's side (dx = that side / cells_per_side).
    ppc : int
        Material points per cell per direction.
    travel : float
        Distance the body moves (its velocity ramp included), in smallest-part sides.
    window_start : float
        Forces are averaged from this fraction of the travel to the end.
    margin : float
        Grains beyond the body's bounding box on every side (and below it), as a multiple of
        its largest extent, plus 3 cells. The body's travel is added on top.
    n_batches : int
        Batches of the batch-means standard errors.
    contact : {"rough", "coulomb"}; mu_w : float
        The bodies' surface (``Intruder3D``); rough as the solver's tables.
    threads : int, optional
        Numba threads of each simulation.
    record_every : int
        Steps per recorded force sample.
    checkpoints : str or path-like, optional
        A folder where each running simulation saves itself every ``checkpoint_every`` seconds
        of wall time (:class:`~solvers.plasticity.checkpoint.Checkpoint`, one file per body,
        motion, bed and settings); a call that finds its own file goes on from it and returns
        what it would have without the stop. A file is deleted when its simulation finishes.
        ``rft check run`` puts them beside its journal (``cases.jsonl.checkpoints/``).
    checkpoint_every : float
        Seconds between saves.

    Calling it runs one simulation: ``solver(meshes, motion, frame=None)`` returns
    ``(part_forces (P, 3) N, stderr (P, 3) N, position (3,) m, meta)``; ``meta["frame"]``
    (bed, shift, travel) passed back as ``frame`` runs other parts in the same bed.
    """

    material: Material = SEED_V_MATERIAL
    cells_per_side: float = 4
    ppc: int = 2
    travel: float = 0.4
    window_start: float = 0.4
    margin: float = 1.0
    n_batches: int = 10
    contact: str = "rough"
    mu_w: float = 0.0
    threads: int | None = None
    record_every: int = 10
    checkpoints: str | None = None
    checkpoint_every: float = 600.0

    def __post_init__(self):
        if not isinstance(self.material, Material):
            raise InputError("material must be a solvers.plasticity.Material")
        if not self.cells_per_side >= 1:
            raise InputError(f"cells_per_side must be >= 1, got {self.cells_per_side}")
        if not (self.travel > 0 and self.margin >= 0 and 0 <= self.window_start < 1):
            raise InputError(f"travel must be > 0, margin >= 0 and window_start in [0, 1); got "
                             f"{self.travel}, {self.margin}, {self.window_start}")

    # ---- the bed around the body
    def frame(self, shapes, motion):
        """The bed around ``shapes`` (body frame, from the body origin) and the travel.

        Returns
        -------
        dict
            ``bed`` (Bed3D), ``shift`` (3,) (bed position of the body origin = world position +
            shift; the surface z = 0 is the bed's top), ``travel`` (m).
        """
        from solvers.plasticity.simulation3d import Bed3D

        dx = min(_side(s) for s in shapes) / self.cells_per_side
        travel = self.travel * min(_side(s) for s in shapes)
        corners = np.concatenate([s.corners() for s in shapes])
        lo, hi = corners.min(axis=0), corners.max(axis=0)
        speed = float(np.linalg.norm(motion.velocity))
        move = motion.velocity / speed * travel
        depth = -float(motion.position[2])
        if depth - hi[2] <= 0.0:
            raise InputError(f"the body reaches {hi[2] - depth:.4g} m above the surface (body "
                             f"origin at depth {depth} m): it must be buried")
        if depth - hi[2] - move[2] <= 2 * dx:
            raise InputError(f"the body moving up by {move[2]:.4g} m would reach the surface")
        extent = hi - lo
        room = self.margin * extent.max() + 3.0 * dx
        sides = extent + np.abs(move) + 2.0 * room
        sides[2] = depth - lo[2] + room + max(0.0, -move[2])
        width, breadth, height = np.ceil(sides / dx - 1e-9) * dx
        headroom = min(0.6, max(0.2, (extent.max() + travel) / height))
        bed = Bed3D(width=width, breadth=breadth, height=height, dx=dx, ppc=self.ppc,
                    headroom=headroom)
        # the swept box centred in x and y (a symmetric body keeps its symmetry)
        x0, y0 = np.array([width, breadth]) / 2 - (lo[:2] + hi[:2] + move[:2]) / 2
        shift = np.array([x0, y0, height]) - [motion.position[0], motion.position[1], 0.0]
        return {"bed": bed, "shift": shift, "travel": travel}

    # ---- one simulation
    def __call__(self, meshes, motion, frame=None):
        from solvers.check.media import run_times, steady_part_forces
        from solvers.plasticity.checkpoint import run_to_end
        from solvers.plasticity.shapes3d import Union3D
        from solvers.plasticity.simulation3d import Intruder3D, Simulation3D

        if np.linalg.norm(motion.angular_velocity) > 0:
            raise InputError("the 3D solver moves bodies in translation only: angular velocity "
                             f"{np.asarray(motion.angular_velocity).tolist()} rad/s")
        speed = float(np.linalg.norm(motion.velocity))
        if not speed > 0:
            raise InputError("the body must move (zero velocity)")
        names = [f"part{k}" for k in range(len(meshes))]
        shapes = shapes_from_meshes(meshes, motion.position, names)
        if frame is None:
            _warn_out_of_regime(speed, min(_side(s) for s in shapes), self.cells_per_side)
            frame = self.frame(shapes, motion)
        bed, shift = frame["bed"], np.asarray(frame["shift"], float)
        body = Intruder3D(Union3D(shapes), position=tuple(motion.position + shift),
                          velocity=tuple(motion.velocity), contact=self.contact, mu_w=self.mu_w,
                          name="body")
        saver = self._checkpoint(meshes, motion, frame)

        def times(sim):  # (run time, window start): a resumed simulation's body has its ramp
            return run_times(frame["travel"], speed, sim.intruders[0].ramp_time,
                             self.window_start)

        sim, wall = run_to_end(saver, lambda: Simulation3D(bed, self.material, [body],
                                                           threads=self.threads),
                               lambda sim: times(sim)[0], record_every=self.record_every)
        window_t0 = times(sim)[1]
        forces, errors, position, window = steady_part_forces(sim, names, window_t0, shift,
                                                              n_batches=self.n_batches)
        m = sim.material
        meta = {"dx": bed.dx, "dt": sim.dt, "cells_per_side": self.cells_per_side,
                "ppc": self.ppc, "travel_m": frame["travel"], "speed": speed,
                "window_time_s": list(window), "bed": [bed.width, bed.breadth, bed.height],
                "n_points": len(sim.x), "steps": sim.step_count, "threads": sim.threads,
                "held_points": sim.held_points, "contact": self.contact,
                "material": {"mu_c": m.mu_c, "rho_c": m.rho_c, "E": m.E, "nu": m.nu},
                "wall_s": wall, "frame": frame, "solver": "solvers.plasticity.Simulation3D"}
        return forces, errors, position, meta

    def _checkpoint(self, meshes, motion, frame):
        """The Checkpoint of one simulation (None without ``checkpoints``): named by a digest
        of everything the simulation depends on, the parts' vertices and faces, the motion,
        the bed and the solver's settings."""
        if self.checkpoints is None:
            return None
        import hashlib
        import pickle
        from dataclasses import asdict

        from solvers.plasticity.checkpoint import Checkpoint

        settings = {k: v for k, v in asdict(self).items()
                    if k not in ("checkpoints", "checkpoint_every", "window_start", "n_batches")}
        bed = frame["bed"]
        what = (settings, [(np.asarray(m.vertices, float).tobytes(),
                            np.asarray(m.faces, np.int64).tobytes()) for m in meshes],
                np.asarray(motion.position, float).tobytes(),
                np.asarray(motion.velocity, float).tobytes(),
                (bed.width, bed.breadth, bed.height, bed.dx, bed.ppc, bed.headroom),
                np.asarray(frame["shift"], float).tobytes(), float(frame["travel"]))
        key = hashlib.sha256(pickle.dumps(what, protocol=4)).hexdigest()
        return Checkpoint(Path(self.checkpoints) / f"sim-{key[:24]}.pickle",
                          every=self.checkpoint_every, key=key)


def _warn_out_of_regime(speed, side, cells_per_side):
    """RegimeWarning where the 2D tables' checks (:mod:`solvers.plasticity.regime`) would
    object: a rate number V / sqrt(g L) above their warning level, or fewer cells per plate side
    than ``rfp`` accepts (its discretisation error passes 50 % there)."""
    import warnings

    from solvers.plasticity.errors import RegimeWarning
    from solvers.plasticity.regime import MIN_CELLS_PER_LENGTH, RATE_CHECKED, RATE_WARN

    rate = speed / np.sqrt(9.81 * side)
    if rate > RATE_WARN:
        warnings.warn(f"V/sqrt(gL) = {rate:.3g} (V {speed:g} m/s, plate side {side:g} m) is above "
                      f"the {RATE_CHECKED} up to which the solver was checked rate-independent: "
                      "the forces may include inertia", RegimeWarning, stacklevel=3)
    if cells_per_side < MIN_CELLS_PER_LENGTH:
        warnings.warn(f"{cells_per_side:g} cells per plate side is under the {MIN_CELLS_PER_LENGTH} "
                      "that rfp requires: a reduced-resolution run", RegimeWarning, stacklevel=3)


def plasticity_medium_3d(solver=None, *, table=None, backend=None, name="granular3d",
                         **settings):
    """The checker's 3D granular medium: :class:`PlasticitySolver3D` and 3D RFT.

    Parameters
    ----------
    solver : PlasticitySolver3D, optional
        Default ``PlasticitySolver3D(**settings)``.
    table : str or path-like, optional
        A 3D RFP table (``rft.get_backend("table", path=table)``) for the RFT prediction.
    backend : rft.Backend, optional
        Or any backend; default (no table) ``rft3d`` for the solver's material (its mu_c and
        rho_c; the closed form's own surface friction).
    name : str
        Medium name in reports and journals.

    Returns
    -------
    solvers.check.media.GranularMedium3D
    """
    import rft
    from solvers.check.media import GranularMedium3D

    solver = PlasticitySolver3D(**settings) if solver is None else solver
    if backend is None:
        backend = (rft.get_backend("table", path=str(table)) if table is not None else
                   rft.get_backend("rft3d", mu=solver.material.mu_c, rho_c=solver.material.rho_c))
    # its bed is centred on the body in y (PlasticitySolver3D.frame) and its grid and points are
    # laid out symmetrically about that centre: a body's mirror image in y feels the mirrored
    # forces (to 8e-7 of the largest part force in the session-15 sweep, where both ran)
    return GranularMedium3D(solver=solver, backend=backend, name=name,
                            y_mirror=isinstance(solver, PlasticitySolver3D))
