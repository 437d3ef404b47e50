"""3D MPM scenario: a granular bed in a box, gravity, rigid box and plate intruders; forces.

The same model and scheme as the plane-strain :class:`~solvers.plasticity.Simulation` (seed Eq.
S1/S2 through the shared constitutive update, APIC with a FLIP fraction, mirror walls, the K0
start, the field contact), on a 3D grid. :class:`Simulation3D` inherits the 2D driver's
settling, running, force records and checks; only the state, the grid and the four step kernels
(:mod:`.kernels3d`) are its own. The step (:meth:`Simulation.step`) is, in order::

    P2G                  mass, APIC momentum and stress divergence to the grid; material that
                         sees a node through an intruder goes to that node's second field
    grid update          gravity, damping, the five bed walls; the second fields meet the bodies
    G2P                  velocity (APIC + FLIP fraction) and velocity gradient back, advect, J
    constitutive update  seed Eq. S1/S2 (Jaumann trial stress, radial return, opening rule)

Intruders: boxes, zero-thickness plates and closed meshes (:class:`~.shapes3d.Mesh3D`, a
trimesh whose signed distance is sampled once), and unions of them, moving and turning at
prescribed velocities. Not yet in 3D: the node contact, J-bar, snapshots.

Example
-------
>>> from solvers.plasticity import GLASS_BEADS
>>> from solvers.plasticity.simulation3d import Bed3D, Intruder3D, Simulation3D
>>> from solvers.plasticity.shapes3d import Plate3D
>>> bed = Bed3D(width=0.2, breadth=0.2, height=0.1, dx=0.01)
>>> plate = Intruder3D(Plate3D(0.05, 0.05), position=(0.1, 0.1, 0.05), velocity=(0, 0, -0.1))
>>> sim = Simulation3D(bed, GLASS_BEADS, [plate])
>>> sim.settle(); sim.run(0.1)                                   # doctest: +SKIP
"""

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from . import kernels3d as K3
from .errors import InputError
from .kernels import CONTACT_COULOMB, CONTACT_ROUGH
from .shapes3d import volumes_of
from .simulation import CONTACT_FRONT, FLIP, Simulation

FIELD_REACH_3D = K3.NEAR_POINT
"""Cells beyond an intruder's bounding radius within which a point's stencil (1.5 cells in each
axis, so at most 2.6 cells away) can reach a node through the body, or a node within the contact
front (at most a cell) in front of it: 3.6. The kernels then test the point's distance to the
body itself (:data:`.kernels3d.NEAR_POINT`)."""


@dataclass
class Bed3D:
    """Box of grains on a flat floor between four smooth side walls.

    Parameters
    ----------
    width, breadth, height : float
        Bed size (m): the grains fill [0, width] x [0, breadth] x [0, height]; the free
        surface is z = height.
    dx : float
        Grid spacing (m); every side a whole number of cells.
    ppc : int
        Material points per cell per direction (2 gives 8 points per cell).
    headroom : float
        Empty grid above the surface, as a fraction of ``height``.

    The floor and the side walls are smooth, no-penetration symmetry planes on grid planes.
    """

    width: float
    breadth: float
    height: float
    dx: float
    ppc: int = 2
    headroom: float = 0.5

    def __post_init__(self):
        sides = (self.width, self.breadth, self.height)
        if not (all(s > 0 for s in sides) and self.dx > 0):
            raise InputError(f"bed width, breadth, height and dx must be > 0, got {sides}, {self.dx}")
        if min(sides) < 2 * self.dx:
            raise InputError(f"bed {sides} m spans fewer than 2 cells of dx={self.dx}")
        for s in sides:
            if abs(round(s / self.dx) * self.dx - s) > 1e-9 * s:
                raise InputError(f"bed {sides} m is not a whole number of cells of dx={self.dx}")
        if self.ppc < 1:
            raise InputError(f"ppc must be >= 1, got {self.ppc}")

    def cells(self):
        """(3,) int: cells along x, y, z."""
        return np.array([int(round(s / self.dx)) for s in (self.width, self.breadth, self.height)])


@dataclass
class Intruder3D:
    """A rigid body moving and turning at prescribed velocities.

    Parameters
    ----------
    shape : Box, Mesh3D or Union3D (:mod:`.shapes3d`)
    position : (3,) float, world position of the body origin (m)
    rotation : (3, 3) float or None, columns are the body axes in the world frame
        (:func:`.shapes3d.rotation_xz`); None is the identity
    velocity : (3,) float, target velocity (m/s) of the body origin, reached after ``ramp_time``
    contact : {"rough", "coulomb"}; mu_w : float (see :class:`~solvers.plasticity.Intruder`)
    ramp_time : float or None, default 10 P-wave transits of the bed height
    name : str
    omega : (3,) float, target angular velocity (rad/s, world frame) about the body origin,
        ramped with the velocity; a surface point at r from the origin moves at
        velocity + omega x r. (The plane-strain solver's omega, counter-clockwise in the x-z
        plane, is (0, -omega, 0) here.)
    """

    shape: object
    position: tuple = (0.0, 0.0, 0.0)
    rotation: np.ndarray = None
    velocity: tuple = (0.0, 0.0, 0.0)
    contact: str = "rough"
    mu_w: float = 0.0
    ramp_time: float = None
    name: str = "intruder"
    omega: tuple = (0.0, 0.0, 0.0)

    def __post_init__(self):
        if self.contact not in ("rough", "coulomb"):
            raise InputError(f"contact must be 'rough' or 'coulomb', got {self.contact!r}")
        if self.mu_w < 0:
            raise InputError(f"mu_w must be >= 0, got {self.mu_w}")
        for name in ("position", "velocity", "omega"):
            value = np.asarray(getattr(self, name), float)
            if value.shape != (3,) or not np.all(np.isfinite(value)):
                raise InputError(f"intruder {name} must be three finite numbers, got {getattr(self, name)}")
        self.omega = np.asarray(self.omega, float)
        rot = np.eye(3) if self.rotation is None else np.asarray(self.rotation, float)
        if rot.shape != (3, 3) or not np.allclose(rot.T @ rot, np.eye(3), atol=1e-9) \
                or np.linalg.det(rot) < 0:
            raise InputError("intruder rotation must be a proper 3 x 3 rotation matrix")
        self.rotation = rot


class Simulation3D(Simulation):
    """Explicit 3D MPM of a granular bed with rigid intruders (boxes, plates, meshes).

    Parameters as :class:`~solvers.plasticity.Simulation` (``bed`` a :class:`Bed3D`,
    ``intruders`` :class:`Intruder3D`), less the options the 3D solver does not have yet: the
    contact is the field contact, no J-bar.
    """

    field_wall_normal = False
    """Whether the second field (field contact) keeps its wall-normal velocity on the wall
    planes. False (the default): it is zeroed, as the first field's is, which is what the
    mirror symmetry asks. True: the 2D solver's rule, under which a slab between smooth walls
    y = 0, y = B reproduces the 2D solver to round-off (tests/test_plasticity3d.py); the two
    differ only where a body's second field meets the floor or a side wall (there the 2D
    second field keeps the step's gravity, dt g)."""

    def __init__(self, bed, material, intruders=(), gravity=9.81, start="geostatic",
                 pressure_scale=None, elastic_strain=0.004, cfl=0.3, dt=None, threads=None,
                 flip=FLIP, contact_front=CONTACT_FRONT):
        if not isinstance(bed, Bed3D):
            raise InputError("bed must be a Bed3D")
        if not all(isinstance(it, Intruder3D) for it in intruders):
            raise InputError("intruders must be Intruder3D")
        self._set_options(bed, material, intruders, gravity, start, pressure_scale, elastic_strain,
                          cfl, dt, threads, flip, "step", False, "field", contact_front)
        dx = bed.dx
        cells = bed.cells()
        # grid: 3 cells of margin beyond the four side walls and below the floor; headroom above
        self.origin = np.full(3, -3.0 * dx)
        self.nx, self.ny = cells[0] + 7, cells[1] + 7
        self.nz = int(np.ceil(bed.height * (1.0 + bed.headroom) / dx)) + 7
        shape = (self.nx, self.ny, self.nz)
        self.safe_lo = self.origin + 1.0 * dx
        self.safe_hi = self.origin + (np.array(shape) - 2.0) * dx
        # wall planes on node planes x = 0, x = width, y = 0, y = breadth, z = 0
        self.walls = np.array([3, 3 + cells[0], 3, 3 + cells[1], 3], np.int64)
        self._pack_intruders()
        self._check_intruders_inside()
        self._init_points()
        n = len(self.x)
        self.grid = np.zeros(shape + (4,))   # mass, momentum -> velocity
        self.grid_m = self.grid[..., 0]
        self._grid_v_star = np.zeros(shape + (4,))  # v_star and a zero: one vec4 a node
        self._buf = np.zeros((self.threads,) + shape + (K3.BUF_CHANNELS,))
        self._rows = np.zeros((self.threads, 2), np.int64)  # node layers each block touches
        self.grid1 = np.zeros(shape + (K3.F1_SIZE,))
        self._buf1 = np.zeros((self.threads,) + shape + (K3.F1_SIZE,))
        self._status = np.zeros((self.threads, 4))
        self.held_points = 0  # point-steps carried by an intruder so as not to cross it
        self.side_mask = np.zeros(n, np.int64)
        self.dlogJ = np.zeros(n)
        self.part_force = np.zeros((len(self.part_names), 3))
        self._init_run_state()

    def __setstate__(self, state):
        # pickling (a checkpoint) copies a view: tie the mass channel to the grid again
        self.__dict__.update(state)
        self.grid_m = self.grid[..., 0]

    # ------------------------------------------------------------------ setup
    @staticmethod
    def _radius(it):
        return it.shape.bound_radius()

    def _pack_intruders(self):
        """Intruder and box arrays for the kernels (:mod:`.kernels3d`, ``bodies``)."""
        its = self.intruders
        n = len(its)
        self.part_names = []
        start, count, off, rot, half, part, owner = [], [], [], [], [], [], []
        kind, grid, values = [], [], [np.zeros(0)]
        # a sampled body's lattice covers the band the kernels read (K3.NEAR_POINT cells)
        margin = (K3.NEAR_POINT + 1.0) * self.bed.dx
        for k, it in enumerate(its):
            boxes = it.shape.boxes()
            start.append(len(owner))
            count.append(len(boxes))
            for b in boxes:
                if (it.name, b.part) not in self.part_names:
                    self.part_names.append((it.name, b.part))
                part.append(self.part_names.index((it.name, b.part)))
                owner.append(k)
                off.append(np.asarray(b.centre, float))  # body frame; placed each step
                rot.append(b.rotation)
                half.append(b.half)
                if getattr(b, "kind", "box") == "grid":
                    origin, h, v = b.sample(self.bed.dx, margin)
                    kind.append(K3.PRIM_GRID)
                    grid.append(list(origin) + [h, *v.shape, sum(len(a) for a in values)])
                    values.append(v.ravel())
                else:
                    kind.append(K3.PRIM_BOX)
                    grid.append([0.0] * 8)
        self.int_pos = np.array([it.position for it in its], float).reshape(n, 3)
        self.int_rot = np.array([it.rotation for it in its], float).reshape(n, 3, 3)
        self._prim_owner = np.asarray(owner, np.int64)
        self._prim_off = np.asarray(off, float).reshape(-1, 3)
        self._prim_body_rot = np.asarray(rot, float).reshape(-1, 3, 3)
        self._prim_pos = np.empty_like(self._prim_off)
        self._prim_rot = np.empty_like(self._prim_body_rot)
        self._place_primitives()
        self._prim = (np.asarray(start, np.int64), np.asarray(count, np.int64), self._prim_pos,
                      self._prim_rot,
                      np.asarray(half, float).reshape(-1, 3), np.asarray(part, np.int64),
                      np.asarray(kind, np.int64), np.asarray(grid, float).reshape(-1, 8),
                      np.concatenate(values))
        self.int_vel = np.zeros((n, 3))
        self.int_omega = np.zeros((n, 3))
        self.int_contact = np.array([CONTACT_ROUGH if it.contact == "rough" else CONTACT_COULOMB
                                     for it in its], np.int64)
        self.int_mu = np.array([it.mu_w for it in its], float)
        self._bodies = (self.int_pos,) + self._prim
        self._bound_radius = np.array([it.shape.bound_radius() for it in its])
        self._reach = self._bound_radius + FIELD_REACH_3D * self.bed.dx

    def _place_primitives(self):
        """Each box's world centre and axes from its body's position and rotation."""
        body_rot = self.int_rot[self._prim_owner]
        self._prim_pos[:] = self.int_pos[self._prim_owner] + np.einsum("pij,pj->pi", body_rot,
                                                                       self._prim_off)
        self._prim_rot[:] = body_rot @ self._prim_body_rot

    def _advance_intruders(self):
        """Move each body by dt v and turn it by dt omega about its origin (the rotation by the
        vector dt omega, composed on the left: omega is in the world frame)."""
        self.int_pos += self.dt * self.int_vel
        turning = np.flatnonzero(np.any(self.int_omega != 0.0, axis=1))
        if len(turning):
            step = Rotation.from_rotvec(self.dt * self.int_omega[turning]).as_matrix()
            self.int_rot[turning] = step @ self.int_rot[turning]
        self._place_primitives()

    def _sdf_points(self, pts, k):
        out = np.empty(len(pts))
        K3._points_sdf(np.ascontiguousarray(pts, float), k, self._bodies, out)
        return out

    def _check_intruders_inside(self):
        """Every intruder's corners within the grid, one cell clear of its edge: a box may reach
        past a side wall (a plate spanning the bed) but not off the grid."""
        dx = self.bed.dx
        lo = self.origin + dx
        hi = self.origin + (np.array([self.nx, self.ny, self.nz]) - 2.0) * dx
        for k, it in enumerate(self.intruders):
            corners = self.int_pos[k] + it.shape.corners() @ it.rotation.T
            if np.any(corners < lo) or np.any(corners > hi):
                raise InputError(
                    f"intruder {it.name!r} spans {corners.min(axis=0).round(5).tolist()} to "
                    f"{corners.max(axis=0).round(5).tolist()} m, outside the grid "
                    f"{lo.round(5).tolist()} to {hi.round(5).tolist()} (bed {self.bed.width} x "
                    f"{self.bed.breadth} x {self.bed.height} m, headroom {self.bed.headroom})")

    def _init_points(self):
        bed = self.bed
        dx, q = bed.dx, bed.ppc
        offs = (np.arange(q) + 0.5) / q
        axes = [(np.arange(c)[:, None] + offs[None, :]).ravel() * dx for c in bed.cells()]
        X, Y, Z = np.meshgrid(*axes, indexing="ij")
        pts = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
        for k in range(len(self.intruders)):
            # outside every body; a point exactly on a zero-thickness plate belongs to no side
            pts = pts[self._sdf_points(pts, k) > 1e-9 * dx]
        # sort by cell (x, then y) so neighbouring points touch neighbouring grid memory
        cell = np.floor(pts[:, :2] / dx)
        pts = np.ascontiguousarray(pts[np.lexsort((pts[:, 2], cell[:, 1], cell[:, 0]))])
        n = len(pts)
        self.x = pts
        self.v = np.zeros((n, 3))
        self.C = np.zeros((n, 3, 3))
        self.vol0 = np.full(n, (dx / q) ** 3)
        self.stress = np.zeros((n, 6))
        self.J = np.ones(n)
        if self.start == "geostatic":
            szz, k0, self.J = self._geostatic(bed.height - pts[:, 2])
            self.stress[:, K3.ZZ] = szz
            self.stress[:, K3.XX] = k0 * szz
            self.stress[:, K3.YY] = k0 * szz
            self.vol0 = self.vol0 / self.J  # keep the initial volume = cell volume / ppc^3
        self.mass = self.vol0 * self.material.rho_c

    # ------------------------------------------------------------------ the step
    def _p2g(self):
        self._box = self._field_box()
        K3._p2g(self.x, self.v, self.C, self.mass, self.vol0, self.J, self.stress, self.origin,
                self.bed.dx, self.dt, self.threads, self.grid, self._grid_v_star, self._buf,
                self._rows, self._bodies, self._reach, self._box, self.side_mask, self.grid1, self._buf1)

    def _grid_update(self):
        damping = np.exp(-self.damping_rate * self.dt)
        gravity = np.array([0.0, 0.0, -self.g * self.gravity_scale])
        K3._grid_update(self.grid, self.origin, self.bed.dx, self.dt, gravity, damping, self.walls,
                        self._bodies, self.int_vel, self.int_omega, self.int_contact, self.int_mu,
                        self.part_force, self.grid1, self._box, self.contact_front, self._reach,
                        self.field_wall_normal)

    def _g2p(self):
        K3._g2p(self.x, self.v, self.C, self.dlogJ, self.grid, self._grid_v_star, self.flip,
                self.origin, self.bed.dx, self.dt, self.threads, self.safe_lo, self.safe_hi,
                self._status, self.side_mask, self.grid1, self._bodies, self.int_vel,
                self.int_omega, self._reach)
        self._check()

    def _constitutive_update(self):
        m = self.material
        K3._constitutive_update(self.C, self.J, self.dlogJ, self.stress, self.dt, m.bulk, m.shear,
                                m.mu_c, self.threads)

    # ------------------------------------------------------------------ results
    def parameters(self):
        out = super().parameters()
        out["bed"] = f"{self.bed.width}x{self.bed.breadth}x{self.bed.height}"
        return out

    def static_force(self):
        """(n_parts, 3) float: the buoyancy rho_c g V (up) of each part (zero for
        zero-thickness plates): the net traction of a geostatic bed on a closed body. V sums
        the part's boxes (overlaps counted twice; a box reaching past a wall counts whole)."""
        out = np.zeros((len(self.part_names), 3))
        for it in self.intruders:
            for part, volume in volumes_of(it.shape).items():
                out[self.part_names.index((it.name, part)), 2] = self.material.rho_c * self.g * volume
        return out

    def point_pressure(self):
        """(n,) float: P = -(sxx + syy + szz) / 3 of every material point."""
        return -self.stress[:, :3].sum(axis=1) / 3.0

    def snapshot(self):
        raise NotImplementedError("snapshots of the 3D solver are not written yet")

    def outline(self, k, n=400):
        raise NotImplementedError("outlines of 3D intruders are not written yet")
