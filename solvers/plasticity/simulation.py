"""Plane-strain MPM scenario: a granular bed, gravity, rigid intruders; forces and fields.

The time step (:meth:`Simulation.step`) is, in order::

    P2G                  mass, APIC momentum and stress divergence to the grid; material that
                         sees a node through an intruder goes to that node's second field
    grid update          gravity, damping, bed walls; the second fields meet the intruders
    G2P                  velocity (APIC + FLIP fraction) and velocity gradient back, advect, J
    constitutive update  seed Eq. S1/S2 (Jaumann trial stress, radial return, opening rule)

Example
-------
>>> from solvers.plasticity import Bed, Intruder, Plate, Simulation, GLASS_BEADS
>>> bed = Bed(width=0.3, height=0.15, dx=0.005)
>>> plate = Intruder(Plate(0.05, 0.0125), position=(0.15, 0.07), velocity=(0.1, 0.0))
>>> sim = Simulation(bed, GLASS_BEADS, [plate])
>>> sim.settle(); sim.run(0.2)                                   # doctest: +SKIP
"""

from dataclasses import dataclass

import numpy as np
import numba

from . import kernels as K
from .errors import InputError, SimulationError
from .material import Material
from .shapes import pack, part_areas
from .stats import batch_means


@dataclass
class Bed:
    """Rectangular bed of grains on a flat floor between two side walls.

    Parameters
    ----------
    width, height : float
        Bed size (m); the grains fill [0, width] x [0, height], the free surface is z = height.
    dx : float
        Grid spacing (m).
    ppc : int
        Material points per cell per direction (2 gives 4 points per cell).
    headroom : float
        Empty grid above the surface, as a fraction of ``height`` (room for heave and for
        intruders that stick out).

    Walls (sides and floor) are smooth, no-penetration symmetry planes on grid lines.
    """

    width: float
    height: float
    dx: float
    ppc: int = 2
    headroom: float = 0.5

    def __post_init__(self):
        if not (self.width > 0 and self.height > 0 and self.dx > 0):
            raise InputError(f"bed width, height and dx must be > 0, got {self.width}, {self.height}, {self.dx}")
        if self.width < 4 * self.dx or self.height < 4 * self.dx:
            raise InputError(f"bed {self.width} x {self.height} m spans fewer than 4 cells of dx={self.dx}")
        if self.ppc < 1:
            raise InputError(f"ppc must be >= 1, got {self.ppc}")


@dataclass
class Intruder:
    """A rigid body with prescribed motion.

    Parameters
    ----------
    shape : Circle, Polygon, Plate(...) or Union
        Body-frame signed-distance shape.
    position : (2,) float
        World position of the body origin (m).
    angle : float
        Rotation of the body frame (rad, counter-clockwise).
    velocity : (2,) float
        Target velocity of the body origin (m/s), reached after ``ramp_time``.
    omega : float
        Target angular velocity (rad/s).
    contact : {"rough", "coulomb"}
        ``"rough"``: no slip while in contact; ``"coulomb"``: slip with friction ``mu_w``
        (``mu_w=0`` is a smooth wall). Both let grains separate freely.
    mu_w : float
    ramp_time : float or None
        Time over which velocity rises smoothly (C1) from 0: a sudden start sends an elastic
        wave of amplitude about rho c V. ``None``: 10 P-wave transits of the bed height.
    name : str
    """

    shape: object
    position: tuple = (0.0, 0.0)
    angle: float = 0.0
    velocity: tuple = (0.0, 0.0)
    omega: float = 0.0
    contact: str = "rough"
    mu_w: float = 0.0
    ramp_time: float = None
    name: str = "intruder"

    def __post_init__(self):
        if self.contact not in ("rough", "coulomb"):
            raise InputError(f"contact must be 'rough' or 'coulomb', got {self.contact!r}")
        if self.mu_w < 0:
            raise InputError(f"mu_w must be >= 0, got {self.mu_w}")


@dataclass
class Snapshot:
    """Fields at one time.

    Attributes
    ----------
    time : float
    node_x, node_z : (nx,) and (nz,) float, grid coordinates
    velocity : (nx, nz, 2) float, node velocity (nan where no mass)
    speed : (nx, nz) float
    density : (nx, nz) float, kernel-weighted point mass over point volume (nan where empty)
    pressure : (nx, nz) float, mass-weighted point pressure (nan where empty)
    points : (n, 2) float, material point positions
    point_density, point_pressure : (n,) float
    intruders : list of (k, 2) float outlines of the intruders (world frame)
    rho_c : float
    """

    time: float
    node_x: np.ndarray
    node_z: np.ndarray
    velocity: np.ndarray
    speed: np.ndarray
    density: np.ndarray
    pressure: np.ndarray
    points: np.ndarray
    point_density: np.ndarray
    point_pressure: np.ndarray
    intruders: list
    rho_c: float


CONTACT_MODELS = ("field", "node")
"""Intruder contact schemes. "field" (default): two velocity fields per node near a body, the
body acting at its own surface, any thickness (zero included). "node": the node contact of
sessions 1-3 (every node near the surface is pulled to the intruder's velocity, with a
``contact_blend``); kept to reproduce the tables made with it."""

CONTACT_BLENDS = {"step": (0.5, 0.0), "ramp": (1.0, 1.0)}
"""Node-contact blends by name, (out, width) in cells: weight 1 for sd <= (out - width) dx,
falling linearly to 0 at sd = out dx; width 0 is a step, every node with sd < out dx is
constrained. "step" was the default of session 3; "ramp" is the one-cell ramp of the first two
sessions. Only read with ``contact_model="node"``. See Simulation.__init__."""

CONTACT_FRONT = 0.5
"""Field contact: the grains' own field is constrained at nodes less than this many cells in
front of a body's surface (besides every node at or behind it, through the second field)."""

FIELD_REACH = 2.5
"""Cells beyond an intruder's bounding radius within which a material point's stencil (1.5 cells
in each axis, so at most 2.13 cells away) can reach a node through the body."""

VOLUME_SMOOTHING = False
"""Default of Simulation's ``volume_smoothing`` (J-bar). Off since session 3: with it alpha
depended on the time step about twice as much (NOTES.md), and with the mirror walls and FLIP a
settled bed passes the geostatic checks without it."""

FLIP = 0.99999
"""Default FLIP fraction of the point velocity update (0 is pure APIC). See Simulation.__init__.

0.99 until session 10. The APIC share 1 - flip removes the non-affine velocity every step, and
the drag of a plate moving along itself grew with (1 - flip) (V / dt)^2: the fixed-step speed
dependence of sessions 2-9 (NOTES.md, "Session 10"). At 1e-5 that group is small enough for
every case measured; 1e-6 gives the same alpha."""

LEGACY_FLIP = 0.99
"""The default FLIP fraction before session 10: records that name none were made with it."""


def _speed(velocity):
    """|velocity| of a 2- or 3-vector (np.hypot for two components, bit for bit)."""
    return float(np.hypot.reduce(np.asarray(velocity, float)))


def _smoothstep(s):
    s = min(max(s, 0.0), 1.0)
    return s * s * (3.0 - 2.0 * s)


class Simulation:
    """Explicit plane-strain MPM of a granular bed with rigid intruders.

    Parameters
    ----------
    bed : Bed
    material : Material
        If ``material.E`` is None it is chosen so that the elastic volumetric strain is
        ``elastic_strain`` at ``pressure_scale``.
    intruders : list of Intruder
    gravity : float
        m/s^2, acting along -z.
    start : {"geostatic", "ramp"}
        ``"geostatic"``: points start with sigma_zz = -rho_c g depth, sigma_xx = sigma_yy =
        K0 sigma_zz (K0 = 1 - mu_c, Jaky) and the matching elastic J; ``"ramp"``: stress-free at
        rho_c with gravity raised linearly over the first ``settle`` (the seed's procedure).
    pressure_scale : float or None
        Largest pressure expected (Pa); default K_p^2 rho_c g height.
    elastic_strain : float
        Target elastic volumetric strain at ``pressure_scale``.
    cfl : float
        dt = cfl dx / (c_p + max intruder speed).
    dt : float or None
        Explicit time step; checked against the CFL limit.
    threads : int or None
        Numba threads (default: all); material points are split into this many blocks.
    flip : float
        FLIP fraction of the point velocity update, in [0, 1): the point keeps this fraction of
        the part of its velocity the grid could not represent (0: APIC).
    contact_model : {"field", "node"}
        Intruder contact scheme (:data:`CONTACT_MODELS`).
    contact_front : float
        Field contact: cells in front of a body's surface within which the grains' own field is
        constrained too (:data:`CONTACT_FRONT`).
    contact_blend : {"step", "ramp"}
        Node contact only: how the constraint ends outside the surface (:data:`CONTACT_BLENDS`).
    volume_smoothing : bool
        J-bar: replace each point's volume change per step by its kernel average over the
        neighbouring points (NOTES.md says when it matters).
    """

    def __init__(self, bed, material, intruders=(), gravity=9.81, start="geostatic",
                 pressure_scale=None, elastic_strain=0.004, cfl=0.3, dt=None, threads=None,
                 flip=FLIP, contact_blend="step", volume_smoothing=VOLUME_SMOOTHING,
                 contact_model="field", contact_front=CONTACT_FRONT):
        self._set_options(bed, material, intruders, gravity, start, pressure_scale, elastic_strain,
                          cfl, dt, threads, flip, contact_blend, volume_smoothing, contact_model,
                          contact_front)
        dx = bed.dx
        # grid: 3 cells of margin left, right and below; headroom above
        self.origin = np.array([-3.0 * dx, -3.0 * dx])
        self.nx = int(np.ceil(bed.width / dx)) + 7
        self.nz = int(np.ceil(bed.height * (1.0 + bed.headroom) / dx)) + 7
        # a point's stencil fits the grid while it stays in this box
        self.safe_lo = self.origin + 1.0 * dx
        self.safe_hi = self.origin + np.array([self.nx - 2.0, self.nz - 2.0]) * dx
        # wall planes (smooth symmetry walls) on node lines x = 0, x = width, z = 0
        self.i_lo = 3
        self.i_hi = 3 + int(round(bed.width / dx))
        self.j_lo = 3
        self._pack_intruders()
        self._check_intruders_inside()
        self._init_points()

        self.grid_m = np.zeros((self.nx, self.nz))
        self.grid_v = np.zeros((self.nx, self.nz, 2))
        self._grid_v_star = np.zeros((self.nx, self.nz, 2))
        self._buf_p = np.zeros((self.threads, self.nx, self.nz, 5))  # P2G's and J-bar's scratch
        self._status = np.zeros((self.threads, 4))
        self.held_points = 0  # point-steps carried by an intruder so as not to cross it (field contact)
        self.side_mask = np.zeros(len(self.x), np.int64)
        self.grid1 = np.zeros((self.nx, self.nz, 10))
        self._buf1 = np.zeros((self.threads, self.nx, self.nz, 10))
        self._grid_mv = np.zeros((self.nx, self.nz, 2))
        self.dlogJ = np.zeros(len(self.x))
        self.part_force = np.zeros((len(self.part_names), 2))
        self.node_force = np.zeros((self.nx, self.nz, 2))  # each node's share of part_force
        self.field1_force = np.zeros((self.nx, self.nz, 2))  # its second field's part
        self._init_run_state()

    def _set_options(self, bed, material, intruders, gravity, start, pressure_scale,
                     elastic_strain, cfl, dt, threads, flip, contact_blend, volume_smoothing,
                     contact_model, contact_front):
        """Check and store the options every solver shares (this one and the 3D one): the
        material's elasticity, the time step, the contact and transfer settings."""
        if not isinstance(material, Material):
            raise InputError("material must be a solvers.plasticity.Material")
        if start not in ("geostatic", "ramp"):
            raise InputError(f"start must be 'geostatic' or 'ramp', got {start!r}")
        if not gravity >= 0:
            raise InputError(f"gravity must be >= 0, got {gravity}")
        self.bed = bed
        if contact_model not in CONTACT_MODELS:
            raise InputError(f"contact_model must be one of {CONTACT_MODELS}, got {contact_model!r}")
        self.contact_model = contact_model
        if not 0.0 <= contact_front <= 1.0:
            raise InputError(f"contact_front must be in [0, 1] cells, got {contact_front}")
        self.contact_front = float(contact_front)
        # Field contact (default): the material on each side of a body keeps its own velocity at
        # the nodes near it, so the body acts at its surface; see kernels._field_contact.
        # Node contact: every node within half a cell of the surface takes the intruder's velocity,
        # the others are free (a step, no partial weights). A partial weight w, applied every
        # step, is a relaxation toward the intruder velocity at rate ~ w / dt: the slip it leaves
        # is ~ (1 - w) / w * dt * (grain force / node mass), so the effective size of the
        # intruder, and the force, depended on V / dt (session 3: a one-cell ramp read 6.3 %
        # higher when dt was halved at fixed V; the step 4.6 % with APIC, 1.5 % with FLIP 0.8).
        # Half a cell makes the constrained nodes' envelope sit, on average, on the surface.
        if contact_blend not in CONTACT_BLENDS:
            raise InputError(f"contact_blend must be one of {sorted(CONTACT_BLENDS)}, "
                             f"got {contact_blend!r}")
        self.blend = CONTACT_BLENDS[contact_blend]
        # Velocity transfer: APIC's grid -> points -> grid round trip drops the non-affine part
        # of the velocity field every step, a loss per step, so with APIC alone alpha kept
        # rising as dt fell at fixed V. A FLIP fraction keeps that part on the points. Session 3
        # (NOTES.md; 8 cells, 0.05 m/s, CFL 0.3 -> 0.075, i.e. dt / 4): APIC + ramp +12.2 %,
        # APIC + step +9.9 %, FLIP 0.8 +5.1 %, FLIP 0.8 without J-bar +4.3 %, 0.95 without
        # J-bar +2.1 %, 0.99 without J-bar +1.5 % (1.3 standard errors). Rankine stays within
        # 4 % at every setting tried. Session 10: that case is the least sensitive one; the
        # plate moving along itself is flat in speed and step only with 1 - flip near 1e-5.
        if not 0.0 <= flip < 1.0:
            raise InputError(f"flip must be in [0, 1), got {flip}")
        self.flip = float(flip)
        self.volume_smoothing = bool(volume_smoothing)
        self.intruders = list(intruders)
        self.g = float(gravity)
        self.start = start
        dx = bed.dx
        if pressure_scale is None:
            pressure_scale = material.K_passive ** 2 * material.rho_c * max(self.g, 1e-12) * bed.height
        self.material = material.with_elasticity_for(pressure_scale, elastic_strain)
        c = self.material.p_wave_speed
        # the fastest surface point: translation plus turning (omega a number in 2D, a vector
        # in 3D) at the body's bounding radius
        vmax = max([_speed(it.velocity) + float(np.linalg.norm(it.omega)) * self._radius(it)
                    for it in self.intruders] + [0.0])
        self._vmax = vmax
        dt_max = 0.5 * dx / (c + vmax)  # beyond ~0.5 explicit MPM with APIC blows up
        self.dt = cfl * dx / (c + vmax) if dt is None else float(dt)
        if not (0 < self.dt <= dt_max):
            raise InputError(f"dt={self.dt:.3g} s violates the CFL limit 0.5 dx/(c_p + v) = {dt_max:.3g} s "
                             f"(dx={dx}, c_p={c:.3g} m/s, E={self.material.E:.3g} Pa)")
        for it in self.intruders:
            if it.ramp_time is None:
                it.ramp_time = 10.0 * bed.height / c
            feat = it.shape.min_feature()
            if contact_model == "node" and feat < 2.0 * dx:
                raise InputError(f"intruder {it.name!r}: smallest feature {feat:.3g} m is under 2 cells "
                                 f"(dx={dx}); the grid cannot keep its faces apart (give plates a "
                                 f"thickness of at least 2 dx)")
        self.threads = numba.config.NUMBA_NUM_THREADS if threads is None else int(threads)
        if not 1 <= self.threads <= numba.config.NUMBA_NUM_THREADS:
            raise InputError(f"threads must be in 1..{numba.config.NUMBA_NUM_THREADS}, got {threads}")

    def _init_run_state(self):
        """Clock, motion, settling and force-record state (after the grid and the parts)."""
        self.time = 0.0
        self.step_count = 0
        self.motion_time = None  # set by start_motion()
        self.gravity_scale = 1.0 if self.start == "geostatic" else 0.0
        self.damping_rate = 0.0
        self.rest_force = np.zeros_like(self.part_force)
        self._static_force = None  # Simulation.static_force, computed on first use
        self._hist_t, self._hist_f, self._hist_pos = [], [], []
        self._loop = None  # a settle() or run() in progress (Simulation._pending_loop)
        self.v_limit = (10.0 * np.sqrt(2.0 * max(self.g, 1e-12) * self.nz * self.bed.dx)
                        + 10.0 * self._vmax)

    # ------------------------------------------------------------------ setup
    @staticmethod
    def _radius(it):
        return float(pack([it.shape])["bound_radius"][0])

    def _pack_intruders(self):
        n = len(self.intruders)
        packed = pack([it.shape for it in self.intruders]) if n else None
        if packed is None:
            z = np.zeros(0, np.int64)
            packed = dict(prim_start=z, prim_count=z, prim_kind=z, prim_part=z, prim_vstart=z,
                          prim_vcount=z, prim_radius=np.zeros(0), prim_centre=np.zeros((0, 2)),
                          verts=np.zeros((1, 2)), bound_radius=np.zeros(0), part_names=[])
        self.part_names = [(self.intruders[k].name, p) for k, p in packed.pop("part_names")]
        self._bound_radius = packed.pop("bound_radius")
        self._shape_arrays = packed
        s = packed
        self._bodies = None  # set below, after the intruder state arrays exist
        self.int_pos = np.array([it.position for it in self.intruders], float).reshape(n, 2)
        self.int_angle = np.array([it.angle for it in self.intruders], float)
        self.int_vel = np.zeros((n, 2))
        self.int_omega = np.zeros(n)
        self.int_contact = np.array([K.CONTACT_ROUGH if it.contact == "rough" else K.CONTACT_COULOMB
                                     for it in self.intruders], np.int64)
        self.int_mu = np.array([it.mu_w for it in self.intruders], float)
        self._bodies = (self.int_pos, self.int_angle, s["prim_start"], s["prim_count"],
                        s["prim_kind"], s["prim_part"], s["prim_vstart"], s["prim_vcount"],
                        s["prim_radius"], s["prim_centre"], s["verts"], self.int_vel,
                        self.int_omega)
        reach = self._bound_radius + FIELD_REACH * self.bed.dx
        self._reach = reach if self.contact_model == "field" else np.full(n, -1.0)

    def _sdf_points(self, pts, k):
        out = np.empty(len(pts))
        s = self._shape_arrays
        K._points_sdf(pts, k, self.int_pos, self.int_angle, s["prim_start"], s["prim_count"],
                      s["prim_kind"], s["prim_part"], s["prim_vstart"], s["prim_vcount"],
                      s["prim_radius"], s["prim_centre"], s["verts"], out)
        return out

    def outline(self, k, n=400):
        """World-frame outline (m, 2) of intruder k, traced from its signed distance (for plots)."""
        r = self._bound_radius[k] * 1.05
        g = np.linspace(-r, r, 161)
        X, Z = np.meshgrid(g + self.int_pos[k, 0], g + self.int_pos[k, 1], indexing="ij")
        d = self._sdf_points(np.column_stack([X.ravel(), Z.ravel()]), k).reshape(X.shape)
        return X, Z, d

    def _check_intruders_inside(self):
        lo = self.origin + 2 * self.bed.dx
        hi = self.origin + np.array([self.nx - 3, self.nz - 3]) * self.bed.dx
        for k, it in enumerate(self.intruders):
            X, Z, d = self.outline(k)
            inside = d < 0.75 * (X[1, 0] - X[0, 0])  # a zero-thickness plate has no d < 0
            xs, zs = X[inside], Z[inside]
            if xs.size == 0:
                raise InputError(f"intruder {it.name!r} has no interior")
            if xs.min() < lo[0] or xs.max() > hi[0] or zs.min() < lo[1] or zs.max() > hi[1]:
                raise InputError(
                    f"intruder {it.name!r} spans x in [{xs.min():.4g}, {xs.max():.4g}], z in "
                    f"[{zs.min():.4g}, {zs.max():.4g}] m, outside the grid [{lo[0]:.4g}, {hi[0]:.4g}] x "
                    f"[{lo[1]:.4g}, {hi[1]:.4g}] (bed {self.bed.width} x {self.bed.height} m, "
                    f"headroom {self.bed.headroom})")

    def _init_points(self):
        bed, mat = self.bed, self.material
        dx, q = bed.dx, bed.ppc
        nxc = int(round(bed.width / dx))
        nzc = int(round(bed.height / dx))
        if abs(nxc * dx - bed.width) > 1e-9 * bed.width or abs(nzc * dx - bed.height) > 1e-9 * bed.height:
            raise InputError(f"bed {bed.width} x {bed.height} m is not a whole number of cells of dx={dx}")
        offs = (np.arange(q) + 0.5) / q
        cx = (np.arange(nxc)[:, None] + offs[None, :]).ravel() * dx
        cz = (np.arange(nzc)[:, None] + offs[None, :]).ravel() * dx
        X, Z = np.meshgrid(cx, cz, indexing="ij")
        pts = np.column_stack([X.ravel(), Z.ravel()])
        keep = np.ones(len(pts), bool)
        for k in range(len(self.intruders)):
            keep &= self._sdf_points(pts, k) >= 0.0
            # a point exactly on a zero-thickness plate belongs to neither side
            keep &= self._sdf_points(pts, k) > 1e-9 * dx
        pts = pts[keep]
        # sort by cell (row-major in x) so neighbouring points touch neighbouring grid memory
        order = np.lexsort((pts[:, 1], np.floor(pts[:, 0] / dx)))
        pts = np.ascontiguousarray(pts[order])
        n = len(pts)
        self.x = pts
        self.v = np.zeros((n, 2))
        self.C = np.zeros((n, 2, 2))
        self.vol0 = np.full(n, (dx / q) ** 2)
        self.mass = self.vol0 * mat.rho_c
        self.stress = np.zeros((n, 4))
        self.J = np.ones(n)
        if self.start == "geostatic":
            szz, k0, self.J = self._geostatic(bed.height - pts[:, 1])
            self.stress[:, K.SZZ] = szz
            self.stress[:, K.SXX] = k0 * szz
            self.stress[:, K.SYY] = k0 * szz
            self.vol0 = self.vol0 / self.J  # keep the initial volume = cell volume / ppc^2
            self.mass = self.vol0 * mat.rho_c

    def _geostatic(self, depth):
        """The K0 start at ``depth`` (n,): sigma_zz (n,), K0 = 1 - mu_c (Jaky; the horizontal
        stresses are K0 sigma_zz) and the elastic J (n,) of that pressure (P = -K ln J)."""
        mat = self.material
        szz = -mat.rho_c * self.g * depth
        k0 = 1.0 - mat.mu_c
        p = -(1.0 + 2.0 * k0) * szz / 3.0
        return szz, k0, np.exp(-np.maximum(p, 1e-12 * mat.bulk) / mat.bulk)

    # ------------------------------------------------------------------ the step
    def _field_box(self):
        """(i0, i1, j0, j1) (3D: and k0, k1): the nodes a point can reach through an intruder."""
        if self.contact_model != "field" or not len(self.intruders):
            return (0,) * (2 * self.origin.size)
        dx = self.bed.dx
        r = (self._reach + 2.0 * dx)[:, None]
        lo = np.floor(((self.int_pos - r).min(axis=0) - self.origin) / dx).astype(int)
        hi = np.ceil(((self.int_pos + r).max(axis=0) - self.origin) / dx).astype(int) + 1
        shape = self.grid_m.shape  # (nx, nz), or (nx, ny, nz) in 3D
        return tuple(int(b) for a in range(len(lo)) for b in (max(lo[a], 0), min(hi[a], shape[a])))

    def _p2g(self):
        self._box = self._field_box()
        K._p2g(self.x, self.v, self.C, self.mass, self.vol0, self.J, self.stress, self.origin,
               self.bed.dx, self.dt, self.threads, self.grid_m, self.grid_v, self._grid_v_star,
               self._buf_p, self._bodies, self._reach, self._box, self.side_mask,
               self.grid1, self._buf1)

    def _grid_update(self):
        s = self._shape_arrays
        damping = np.exp(-self.damping_rate * self.dt)
        gravity = np.array([0.0, -self.g * self.gravity_scale])
        K._grid_update(self.grid_m, self.grid_v, self.origin, self.bed.dx, self.dt, gravity, damping,
                       self.i_lo, self.i_hi, self.j_lo, self.blend[0], self.blend[1],
                       self.int_pos, self.int_angle, self.int_vel, self.int_omega, self.int_contact,
                       self.int_mu, self._bound_radius, s["prim_start"], s["prim_count"],
                       s["prim_kind"], s["prim_part"], s["prim_vstart"], s["prim_vcount"],
                       s["prim_radius"], s["prim_centre"], s["verts"], self.part_force,
                       self.contact_model == "field", self.grid1, self._box, self.contact_front,
                       self._reach, self.node_force, self.field1_force)

    def _g2p(self):
        K._g2p(self.x, self.v, self.C, self.mass, self.dlogJ, self.grid_v, self._grid_v_star,
               self.flip, self.origin, self.bed.dx, self.dt, self.threads, self.safe_lo,
               self.safe_hi, self._status, self.volume_smoothing, self._grid_mv, self._buf_p,
               self.side_mask, self.grid1, self._bodies, self._reach)
        self._check()  # before anything reads the grid at the new positions

    def _constitutive_update(self):
        m = self.material
        K._constitutive_update(self.x, self.C, self.J, self.dlogJ, self.stress, self._grid_mv,
                               self.origin, self.bed.dx, self.dt, m.bulk, m.shear, m.mu_c,
                               self.threads, self.volume_smoothing)

    def step(self):
        """Advance one time step: P2G, grid update, G2P, constitutive update."""
        # numba's thread count is per calling thread; a pool wider than our blocks would make
        # every parallel region wait for idle threads (ms each on a loaded machine)
        if numba.get_num_threads() != self.threads:
            numba.set_num_threads(self.threads)
        self._set_intruder_velocity()
        self._p2g()
        self._grid_update()
        self._g2p()
        self._constitutive_update()
        self._advance_intruders()
        self.time += self.dt
        self.step_count += 1

    # ------------------------------------------------------------------ motion, checks
    def _set_intruder_velocity(self):
        for k, it in enumerate(self.intruders):
            if self.motion_time is None:
                r = 0.0
            else:
                r = _smoothstep((self.time - self.motion_time) / it.ramp_time) if it.ramp_time > 0 else 1.0
            self.int_vel[k] = r * np.asarray(it.velocity, float)
            self.int_omega[k] = r * it.omega

    def _advance_intruders(self):
        self.int_pos += self.dt * self.int_vel
        self.int_angle += self.dt * self.int_omega

    def parameters(self):
        m = self.material
        return dict(dx=self.bed.dx, dt=self.dt, E=m.E, nu=m.nu, mu_c=m.mu_c, rho_c=m.rho_c,
                    g=self.g, n_points=len(self.x), bed=f"{self.bed.width}x{self.bed.height}")

    def _check(self):
        vmax2 = self._status[:, 0].max()
        n_out = int(self._status[:, 1].sum())
        self.held_points += int(self._status[:, 3].sum())
        if self._status[:, 2].sum() > 0 or not np.isfinite(vmax2):
            raise SimulationError("nan", "a material point velocity became NaN/inf", self.time,
                                  self.step_count, self.parameters())
        if vmax2 > self.v_limit ** 2:
            raise SimulationError("runaway", f"point speed {np.sqrt(vmax2):.3g} m/s exceeds "
                                  f"{self.v_limit:.3g} m/s", self.time, self.step_count, self.parameters())
        if n_out:
            raise SimulationError("left_domain", f"{n_out} material points left the grid", self.time,
                                  self.step_count, self.parameters())

    # ------------------------------------------------------------------ drivers
    def _steps_for(self, duration):
        return max(1, int(np.ceil(duration / self.dt)))

    def settle(self, duration=None, damping_rate=None, rest_fraction=0.25, *, on_step=None,
               resume=False):
        """Damped settling with the intruders at rest; records the rest force.

        Parameters
        ----------
        duration : float or None
            Default 20 P-wave transits of the bed height (``start="ramp"``: gravity rises over
            the first half).
        damping_rate : float or None
            Grid velocity decay rate (1/s); default c_p / height (about critical for the
            fundamental mode).
        rest_fraction : float
            The mean force over this last fraction of the settling is the measured at-rest
            force (``rest_force``; :meth:`force_history` subtracts it on request, and the
            buoyancy by default).
        on_step : callable, optional
            Called as ``on_step(sim)`` after every step, with the settling's own progress on the
            simulation (a :class:`~solvers.plasticity.checkpoint.Checkpoint` saves it there).
        resume : bool
            Go on with a settling that stopped part-way (a simulation loaded from a checkpoint)
            instead of starting one; with none part-way, start one.
        """
        c = self.material.p_wave_speed
        H = self.bed.height
        n = self._steps_for(20.0 * H / c if duration is None else duration)
        loop = self._pending_loop("settle", resume, n)
        if loop is None:
            self.damping_rate = c / H if damping_rate is None else damping_rate
            loop = self._loop = dict(kind="settle", n=n, done=0,
                                     n_rest=max(1, int(rest_fraction * n)),
                                     acc=np.zeros_like(self.rest_force))
        n, n_rest, acc = loop["n"], loop["n_rest"], loop["acc"]
        for s in range(loop["done"], n):
            if self.start == "ramp":
                self.gravity_scale = min(1.0, 2.0 * s / n)
            self.step()
            if s >= n - n_rest:
                acc += self.part_force
            loop["done"] = s + 1
            if on_step is not None:
                on_step(self)
        self._loop = None
        self.gravity_scale = 1.0
        self.damping_rate = 0.0
        self.rest_force = acc / n_rest

    def start_motion(self):
        """Start the intruders' velocity ramps now."""
        if self.motion_time is None:
            self.motion_time = self.time

    def run(self, duration, record_every=10, callback=None, *, on_step=None, resume=False):
        """Move the intruders for ``duration`` seconds, recording the force every few steps.

        The force recorded is the mean over each ``record_every`` steps (no aliasing of the
        step-scale noise). ``callback(sim)`` is called after each record; ``on_step`` and
        ``resume`` as in :meth:`settle` (a resumed run must ask for the same number of steps).
        """
        n = self._steps_for(duration)  # once: a progress bar counts its calls (progress.track)
        loop = self._pending_loop("run", resume, n, record_every)
        if loop is None:
            self.start_motion()
            loop = self._loop = dict(kind="run", n=n, done=0,
                                     record_every=record_every, count=0,
                                     acc=np.zeros_like(self.part_force))
        n, acc = loop["n"], loop["acc"]
        for s in range(loop["done"], n):
            self.step()
            acc += self.part_force
            loop["count"] += 1
            if loop["count"] == record_every or s == n - 1:
                self._hist_t.append(self.time - self.motion_time)
                self._hist_f.append(acc / loop["count"])
                self._hist_pos.append(self.int_pos.copy())
                acc[:] = 0.0
                loop["count"] = 0
                if callback is not None:
                    callback(self)
            loop["done"] = s + 1
            if on_step is not None:
                on_step(self)
        self._loop = None

    def _pending_loop(self, kind, resume, n=None, record_every=None):
        """The progress of a ``kind`` loop stopped part-way, to go on with (``resume``), or None
        to start one. The progress lives on the simulation (``_loop``), so that a checkpoint
        saved between two steps holds all of it."""
        loop = self._loop
        if not resume or loop is None:
            return None
        if loop["kind"] != kind:
            raise InputError(f"cannot resume a {kind}: the simulation stopped part-way through a "
                             f"{loop['kind']} ({loop['done']} of {loop['n']} steps); resume that")
        asked = {"steps": n, "record_every": record_every}
        stored = {"steps": loop["n"], "record_every": loop.get("record_every")}
        differ = [f"{k} {asked[k]} (the stopped {kind}'s: {stored[k]})" for k in asked
                  if asked[k] is not None and asked[k] != stored[k]]
        if differ:
            raise InputError(f"cannot resume the {kind} with other settings: {', '.join(differ)}")
        return loop

    def static_force(self):
        """(n_parts, 2) float: the force of a geostatic bed on each part at rest, its buoyancy.

        In any bed whose stress depends on depth alone (sigma_zz = -rho_c g depth, sigma_xx =
        sigma_yy = K sigma_zz with any constant K), the net traction on a closed body is the
        volume integral of div sigma = rho_c g z_hat: (0, rho_c g A) per metre of thickness, A
        the part's area (:func:`part_areas`). A zero-thickness plate has none.
        """
        if self._static_force is None:  # the shapes never change: sample their areas once
            out = np.zeros((len(self.part_names), 2))
            rho_g = self.material.rho_c * self.g
            for it in self.intruders:
                for name, area in part_areas(it.shape).items():
                    out[self.part_names.index((it.name, name)), 1] = rho_g * area
            self._static_force = out
        return self._static_force.copy()

    def force_history(self, subtract="static", subtract_rest=None):
        """Recorded forces of the grains on each intruder part.

        Parameters
        ----------
        subtract : {"static", "rest", None}
            What to take off every sample: ``"static"`` the buoyancy (:meth:`static_force`;
            independent of how the bed was settled), ``"rest"`` the force measured at the end
            of :meth:`settle` (which does depend on it: a bed settled by a gravity ramp can hang
            on a thick plate), None nothing.
        subtract_rest : bool or None
            Older spelling: True is ``"rest"``, False is None.

        Returns
        -------
        t : (n,) float, time since motion started
        force : (n, n_parts, 2) float (3 in 3D), N per metre of thickness (N in 3D)
        position : (n, n_intruders, 2 or 3) float, intruder origin positions
        """
        if subtract_rest is not None:
            subtract = "rest" if subtract_rest else None
        if subtract not in ("static", "rest", None):
            raise InputError(f"subtract must be 'static', 'rest' or None, got {subtract!r}")
        t = np.array(self._hist_t)
        f = np.array(self._hist_f).reshape((len(t),) + self.part_force.shape)
        if subtract == "static":
            f = f - self.static_force()[None]
        elif subtract == "rest":
            f = f - self.rest_force[None]
        pos = np.array(self._hist_pos).reshape((len(t),) + self.int_pos.shape)
        return t, f, pos

    def steady_force(self, window, part=0, n_batches=10):
        """Mean force on one part over a time window with its batch-means standard error.

        Parameters
        ----------
        window : (t0, t1) float, times since motion started
        part : int or (intruder name, part name)

        Returns
        -------
        mean : (2,) float, stderr : (2,) float, window : (2,) float (the samples' span)
        """
        if not isinstance(part, (int, np.integer)):
            part = self.part_names.index(tuple(part))
        t, f, _ = self.force_history()
        sel = (t >= window[0]) & (t <= window[1])
        if sel.sum() < 2:
            raise InputError(f"window {window} holds {sel.sum()} force samples")
        mean, se = batch_means(f[sel, part], n_batches)
        return mean, se, (t[sel][0], t[sel][-1])

    # ------------------------------------------------------------------ fields
    def point_pressure(self):
        """(n,) float: P = -(sxx + szz + syy) / 3 of every material point."""
        return -(self.stress[:, K.SXX] + self.stress[:, K.SZZ] + self.stress[:, K.SYY]) / 3.0

    def point_density(self):
        """(n,) float: rho_c / J."""
        return self.material.rho_c / self.J

    def snapshot(self):
        """Current velocity, speed, density and pressure fields (:class:`Snapshot`)."""
        dx = self.bed.dx
        xi = (self.x - self.origin) / dx
        base = (xi - 0.5).astype(np.int64)
        f = xi - base
        w = [0.5 * (1.5 - f) ** 2, 0.75 - (f - 1.0) ** 2, 0.5 * (f - 0.5) ** 2]
        vol = self.vol0 * self.J
        P = self.point_pressure()
        m_acc = np.zeros((self.nx, self.nz))
        v_acc = np.zeros((self.nx, self.nz))
        p_acc = np.zeros((self.nx, self.nz))
        mv_acc = np.zeros((self.nx, self.nz, 2))
        for i in range(3):
            for j in range(3):
                ww = w[i][:, 0] * w[j][:, 1]
                idx = (base[:, 0] + i, base[:, 1] + j)
                np.add.at(m_acc, idx, ww * self.mass)
                np.add.at(v_acc, idx, ww * vol)
                np.add.at(p_acc, idx, ww * self.mass * P)
                np.add.at(mv_acc, idx, (ww * self.mass)[:, None] * self.v)
        with np.errstate(invalid="ignore", divide="ignore"):
            empty = m_acc < 1e-6 * self.mass.max()
            vel = mv_acc / m_acc[..., None]
            vel[empty] = np.nan
            dens = m_acc / v_acc
            dens[empty] = np.nan
            pres = p_acc / m_acc
            pres[empty] = np.nan
        outlines = [self.outline(k) for k in range(len(self.intruders))]
        return Snapshot(time=self.time, node_x=self.origin[0] + dx * np.arange(self.nx),
                        node_z=self.origin[1] + dx * np.arange(self.nz), velocity=vel,
                        speed=np.hypot(vel[..., 0], vel[..., 1]), density=dens, pressure=pres,
                        points=self.x.copy(), point_density=self.point_density(), point_pressure=P,
                        intruders=outlines, rho_c=self.material.rho_c)
