"""One resistive-force-plot (RFP) case: a plate at attack angle beta moving at intrusion angle gamma.

Conventions (docs/conventions.md, "The angles"): the simulation's x axis is r_hat, the
horizontal direction of motion; z up; gamma > 0 is downward motion, so the plate moves along
(cos gamma, -sin gamma); the plate's outward normals are +-(-sin beta, cos beta) (both faces
give the same beta); the traction is t / |z| = -alpha_x r_hat + alpha_z z_hat, so

    alpha_x = -F . r_hat / (L d),   alpha_z = F . z_hat / (L d)

with F the grains' force per unit thickness on the plate less its static part (the buoyancy
rho_c g A of the plate's area A, zero for the default zero-thickness plate; see
``Simulation.static_force``), L the plate length and d the depth of the plate's centre below the
undisturbed surface at each sample.

Vertical motion (gamma = +-pi/2): r_hat stays +x, the frame of Li's experiments and of the
smooth Fourier fits, so (beta, +-pi/2) for beta < 0 is the mirror image of (-beta, +-pi/2) and
alpha_z(b, pi/2) = alpha_z(-b, pi/2), alpha_x(b, pi/2) = -alpha_x(-b, pi/2)
(docs/conventions.md, "Symmetries"). The engine's rule for vertical motion (r_hat along the leading normal) picks the
member of that pair with n_r >= 0; both give the same world-frame force.
"""

import time
from dataclasses import dataclass, field

import numpy as np

from .errors import InputError
from .material import GLASS_BEADS, Material
from .faces import FaceSensor
from .progress import track as track_progress
from .regime import check_garden_hoe, check_rfp
from .shapes import Plate
from .simulation import CONTACT_FRONT, FLIP, VOLUME_SMOOTHING, Bed, Intruder, Simulation
from .stats import batch_means

PRESETS = {
    # production: 12 cells per length, one run at 0.2 m/s. Speed (session 3, NOTES.md, 8 cells,
    # alpha_z(0, pi/2), FLIP 0.99, step contact, no J-bar): 217.4 / 218.9 / 218.6 / 219.6 /
    # 223.2 kN/m^3 (standard errors 1.9-5.2) at 0.0125 / 0.025 / 0.05 / 0.1 / 0.2 m/s, and
    # 221.9 with dt / 4 at 0.05 m/s: no speed or time-step dependence beyond 2 %, so no
    # zero-speed extrapolation. Grid: studies/convergence.py (NOTES.md).
    "production": dict(cells_per_length=12, travel=0.5, speed=0.2, extrapolate_speed=False),
    "quick": dict(cells_per_length=8, travel=0.4, speed=0.2, extrapolate_speed=False),
}


@dataclass
class RFPResult:
    """alpha of one (beta, gamma) case.

    Attributes
    ----------
    beta, gamma : float (rad)
    alpha_x, alpha_z : float (N/m^3), sign as in docs/conventions.md
    stderr_x, stderr_z : float (N/m^3), batch-means standard errors over the window
    window : (2,) float, travel range (m) the mean is taken over
    history : dict of arrays ``travel`` (n,), ``alpha_x`` (n,), ``alpha_z`` (n,)
    metadata : dict, every setting of the run (dx, dt, E, bed, speed, travel, wall_time, ...)
    """

    beta: float
    gamma: float
    alpha_x: float
    alpha_z: float
    stderr_x: float
    stderr_z: float
    window: tuple
    history: dict = field(repr=False)
    metadata: dict = field(repr=False)


def plate_geometry(beta, gamma):
    """Unit vectors of one case in the simulation frame (x = r_hat, z up).

    Returns
    -------
    tangent : (2,) float, along the plate
    normal : (2,) float, outward normal of the leading face
    direction : (2,) float, unit velocity
    r_sign : float, +1: r_hat = +x (kept as a return value for callers that flip frames)
    """
    if not (-np.pi / 2 - 1e-12 <= gamma <= np.pi / 2 + 1e-12):
        raise InputError(f"gamma must lie in [-pi/2, pi/2], got {gamma}")
    if not (-np.pi / 2 - 1e-12 <= beta <= np.pi / 2 + 1e-12):
        raise InputError(f"beta must lie in [-pi/2, pi/2], got {beta}")
    tangent = np.array([np.cos(beta), np.sin(beta)])
    n = np.array([-np.sin(beta), np.cos(beta)])
    direction = np.array([np.cos(gamma), -np.sin(gamma)])
    if abs(direction[0]) < 1e-12:
        direction[0] = 0.0
    lead = n if n @ direction >= 0 else -n
    r_sign = 1.0
    return tangent, lead, direction, r_sign


def failure_room(size, depth, half_height, bed_room=None):
    """Grains to leave beside and below a buried body for its failure zones (m): (side, below).

    A passive wedge reaches the surface about 1.5 (depth + half height) ahead of a pushed wall,
    and the zone under a body pushed down reaches about two body sizes below it. The table's
    plates (``size`` their length) and the checker's bodies (``size`` their extent) share this
    rule, so that both see the same walls, relative to their failure zones. ``bed_room``
    multiplies both (None: 1): a plate pushed down needs about twice the rule's room
    (alpha_z(0, 90) +11 % at 2x, then converged; NOTES.md, session 7), a body does not.
    """
    scale = 1.0 if bed_room is None else float(bed_room)
    return scale * max(2.0 * size, 1.6 * (depth + half_height)), scale * (2.0 * size + 0.5 * depth)


def plate_bed_layout(tangent, direction, length, depth, thickness, D, dx, bed_room=None):
    """The bed around a buried plate (shared with the 3D case, :mod:`.case3d`).

    Room for the failure zones (a passive wedge reaches the surface about 1.5 (depth + hz)
    ahead of a pushed wall) and for the travel ``D`` along ``direction`` (2,) (x, z).

    Returns (width, height, x0, z0, headroom, margin): the bed (whole cells of ``dx``), the
    plate centre at the start and the horizontal room left on each side of the plate.
    """
    hx = 0.5 * length * abs(tangent[0]) + thickness
    hz = 0.5 * length * abs(tangent[1]) + thickness
    if depth <= hz:
        raise InputError(f"plate at depth {depth} m reaches the surface (half height {hz:.3g} m)")
    if direction[1] > 0 and depth - D * direction[1] <= hz + 2 * dx:
        raise InputError(f"plate moving up by {D * direction[1]:.3g} m would leave the bed (depth {depth} m)")
    margin, below = failure_room(length, depth, hz, bed_room)
    down = max(0.0, -D * direction[1])
    height = depth + hz + down + below
    xs_travel = D * direction[0]
    width = 2 * margin + 2 * hx + abs(xs_travel)
    width, height = int(np.ceil(width / dx)) * dx, int(np.ceil(height / dx)) * dx
    x0 = margin + hx + max(0.0, -xs_travel)
    z0 = height - depth
    headroom = min(0.5, max(0.2, 0.5 * length / height + 0.1))
    return width, height, x0, z0, headroom, margin


def alpha_from_history(sim, start, height, area, D, window_start, n_batches, r_sign=1.0):
    """alpha of a plate run: the force (less its static part) over ``area`` (L per metre in
    2D, L W in 3D) times the depth of the plate's centre at each sample, and its steady mean.

    ``start`` = (x0, z0), the plate centre at the start; the plate's motion is in the x-z
    plane (the last axis is z in 2D and in 3D).

    Returns (alpha_x, alpha_z, stderr_x, stderr_z, moved, ax, az, sel): the means and their
    batch-means standard errors over the window ``moved >= window_start D``, and the samples.
    """
    t, f, pos = sim.force_history()
    moved = np.hypot(pos[:, 0, 0] - start[0], pos[:, 0, -1] - start[1])
    d = height - pos[:, 0, -1]
    ax = -r_sign * f[:, 0, 0] / (area * d)
    az = f[:, 0, -1] / (area * d)
    sel = moved >= window_start * D
    if sel.sum() < 2 * n_batches:
        raise InputError(f"only {sel.sum()} force samples in the steady window; raise travel")
    (mx, mz), (sx, sz) = batch_means(np.column_stack([ax[sel], az[sel]]), n_batches)
    return mx, mz, sx, sz, moved, ax, az, sel


def rfp(beta, gamma, material=GLASS_BEADS, *, length, depth, thickness=None, cells_per_length=None,
        speed=None, travel=None, preset="production", contact="rough", mu_w=0.0, ppc=2,
        gravity=9.81, window_start=0.4, n_batches=10, threads=None, rounded=False,
        extrapolate_speed=None, flip=FLIP, cfl=0.3, contact_blend="step",
        volume_smoothing=VOLUME_SMOOTHING, contact_model="field", start="geostatic",
        contact_front=CONTACT_FRONT, elastic_strain=0.004, bed_room=None,
        return_simulation=False):
    """Compute alpha(beta, gamma) for a plate in plane strain.

    Parameters
    ----------
    beta, gamma : float
        Attack and intrusion angles (rad), in [-pi/2, pi/2].
    material : Material
    length : float
        Plate length L (m).
    depth : float
        Depth of the plate centre below the surface at the start (m); the plate must be buried
        (depth > half its vertical extent).
    thickness : float or None
        Plate thickness (m); default 0, the seed's rigid surface (``contact_model="node"``: 2.5
        cells, the least that contact keeps two faces apart with).
    cells_per_length : int or None
        L / dx; default from ``preset``.
    speed : float or None
        Plate speed (m/s); default from ``preset``. Raw alpha is flat in speed within 2 % from
        0.0125 to 0.2 m/s (NOTES.md); above that the elastic device's Pi = rho_c c_p V / P stops
        being small.
    travel : float or None
        Distance moved, as a fraction of L; default from ``preset``.
    preset : {"production", "quick"}
        Defaults for resolution and travel ("quick": 8 cells per length, about 10x cheaper).
    contact, mu_w : plate surface, "rough" (no slip) or "coulomb" with friction mu_w
    window_start : float
        The steady window is travel in [window_start, 1] x travel.
    threads : int or None
    rounded : bool
        Semicircular plate ends instead of square corners.
    extrapolate_speed : bool or None
        Run at ``speed`` and ``speed / 2`` and return the linear extrapolation to zero speed,
        alpha_0 = 2 alpha(V/2) - alpha(V) (standard error sqrt(4 se(V/2)^2 + se(V)^2)); the raw
        values are in ``metadata["by_speed"]``. Default from ``preset``.
    flip : float
        FLIP fraction of the velocity transfer (:class:`Simulation`); 0 is APIC.
    cfl : float
        Time step as a fraction of the elastic CFL limit dx / (c_p + V).
    contact_blend : {"step", "ramp"}
        How the plate's constraint ends outside its surface (:class:`Simulation`).
    volume_smoothing : bool
        J-bar (:class:`Simulation`).
    contact_model : {"field", "node"}
        Contact scheme (:class:`Simulation`); "node" reproduces the tables of sessions 1-3.
    start : {"geostatic", "ramp"}
        Bed preparation (:class:`Simulation`).
    contact_front : float
        Field contact: cells in front of the surface where the grains are constrained too.
    elastic_strain : float
        Sets E when ``material.E`` is None (:class:`Simulation`): a quarter of it is 4 E.
    bed_room : float or None
        The grains left beside and under the plate, as a multiple of :func:`failure_room`'s
        (None: 1, the tables made so far; 2 is bed-converged for the plate pushed down).
    return_simulation : bool
        Also return the :class:`Simulation` (for snapshots and plots).

    Returns
    -------
    RFPResult (and the Simulation if ``return_simulation``)
    """
    check_rfp(locals())  # inputs, regime and cost, before anything runs (regime.py)
    if preset not in PRESETS:
        raise InputError(f"preset must be one of {sorted(PRESETS)}, got {preset!r}")
    p = PRESETS[preset]
    speed = p["speed"] if speed is None else speed
    extrapolate_speed = p["extrapolate_speed"] if extrapolate_speed is None else extrapolate_speed
    kw = dict(length=length, depth=depth, thickness=thickness, cells_per_length=cells_per_length,
              travel=travel, preset=preset, contact=contact, mu_w=mu_w, ppc=ppc, gravity=gravity,
              window_start=window_start, n_batches=n_batches, threads=threads, rounded=rounded,
              flip=flip, cfl=cfl, contact_blend=contact_blend, volume_smoothing=volume_smoothing,
              contact_model=contact_model, start=start, contact_front=contact_front,
              elastic_strain=elastic_strain, bed_room=bed_room)
    if not extrapolate_speed:
        return _rfp_single(beta, gamma, material, speed=speed, return_simulation=return_simulation, **kw)
    fast, sim = _rfp_single(beta, gamma, material, speed=speed, return_simulation=True, **kw)
    slow = _rfp_single(beta, gamma, material, speed=0.5 * speed, **kw)
    ext = RFPResult(
        beta=fast.beta, gamma=fast.gamma,
        alpha_x=2 * slow.alpha_x - fast.alpha_x, alpha_z=2 * slow.alpha_z - fast.alpha_z,
        stderr_x=float(np.hypot(2 * slow.stderr_x, fast.stderr_x)),
        stderr_z=float(np.hypot(2 * slow.stderr_z, fast.stderr_z)),
        window=slow.window, history=slow.history,
        metadata=dict(slow.metadata, speed=0.0, extrapolated_from=(0.5 * speed, speed),
                      wall_time=slow.metadata["wall_time"] + fast.metadata["wall_time"],
                      by_speed={0.5 * speed: (slow.alpha_x, slow.alpha_z, slow.stderr_x, slow.stderr_z),
                                speed: (fast.alpha_x, fast.alpha_z, fast.stderr_x, fast.stderr_z)}))
    return (ext, sim) if return_simulation else ext


def _rfp_single(beta, gamma, material, *, length, depth, thickness, cells_per_length, speed, travel,
                preset, contact, mu_w, ppc, gravity, window_start, n_batches, threads, rounded,
                flip, cfl, contact_blend, volume_smoothing, contact_model, start, contact_front,
                elastic_strain, bed_room, return_simulation=False):
    """One run of :func:`rfp` at one speed."""
    p = PRESETS[preset]
    cells_per_length = p["cells_per_length"] if cells_per_length is None else cells_per_length
    travel = p["travel"] if travel is None else travel
    if not (length > 0 and depth > 0 and speed > 0 and travel > 0):
        raise InputError(f"length, depth, speed, travel must be > 0; got {length}, {depth}, {speed}, {travel}")
    if not isinstance(material, Material):
        raise InputError("material must be a solvers.plasticity.Material")
    dx = length / cells_per_length
    if thickness is None:
        thickness = 0.0 if contact_model == "field" else 2.5 * dx
    if not thickness >= 0:
        raise InputError(f"plate thickness must be >= 0, got {thickness}")
    if contact_model == "node" and thickness < 2.0 * dx:
        raise InputError(f"plate thickness {thickness:.3g} m is under 2 cells (dx = {dx:.3g} m): "
                         f"the grid cannot keep its two faces apart; raise thickness or cells_per_length")
    tangent, lead, direction, r_sign = plate_geometry(beta, gamma)
    D = travel * length
    if bed_room is not None and not bed_room > 0:
        raise InputError(f"bed_room must be > 0 (a multiple of the rule's room), got {bed_room}")
    width, height, x0, z0, headroom, _ = plate_bed_layout(tangent, direction, length, depth,
                                                          thickness, D, dx, bed_room)
    bed = Bed(width=width, height=height, dx=dx, ppc=ppc, headroom=headroom)
    plate = Plate(length, thickness, angle=float(np.arctan2(tangent[1], tangent[0])),
                  rounded=rounded, part="plate")
    intruder = Intruder(plate, position=(x0, z0), velocity=tuple(speed * direction),
                        contact=contact, mu_w=mu_w, name="plate")
    t0 = time.perf_counter()
    sim = Simulation(bed, material, [intruder], gravity=gravity, threads=threads, flip=flip, cfl=cfl,
                     contact_blend=contact_blend, volume_smoothing=volume_smoothing,
                     contact_model=contact_model, start=start, contact_front=contact_front,
                     elastic_strain=elastic_strain)
    track_progress(sim, f"rfp beta={np.degrees(beta):.3g} gamma={np.degrees(gamma):.3g} deg")
    faces = (FaceSensor(sim, lead, length, start=(x0, z0), from_travel=window_start * D)
             if contact_model == "field" else None)
    sim.settle()
    duration = D / speed + 0.5 * intruder.ramp_time
    sim.run(duration, record_every=10)
    wall = time.perf_counter() - t0
    mx, mz, sx, sz, moved, ax, az, sel = alpha_from_history(sim, (x0, z0), height, length, D,
                                                            window_start, n_batches, r_sign)
    by_face = None if faces is None else faces.alpha((x0, z0), length, D, window_start, n_batches)
    m = sim.material
    meta = dict(length=length, depth=depth, thickness=thickness, cells_per_length=cells_per_length,
                dx=dx, dt=sim.dt, speed=speed, travel=D, ramp_time=intruder.ramp_time,
                contact=contact, mu_w=mu_w, ppc=ppc, rounded=rounded, bed=(width, height), n_points=len(sim.x),
                steps=sim.step_count, wall_time=wall, threads=sim.threads,
                material=dict(mu_c=m.mu_c, rho_c=m.rho_c, E=m.E, nu=m.nu), gravity=gravity,
                rest_force=sim.rest_force[0].tolist(), static_force=sim.static_force()[0].tolist(),
                window_start=window_start,
                n_batches=n_batches, r_sign=r_sign, flip=sim.flip, cfl=cfl,
                contact_blend=contact_blend, volume_smoothing=volume_smoothing,
                contact_model=contact_model, start=start, contact_front=contact_front,
                elastic_strain=elastic_strain, held_points=sim.held_points, faces=by_face)
    res = RFPResult(beta=float(beta), gamma=float(gamma), alpha_x=float(mx), alpha_z=float(mz),
                    stderr_x=float(sx), stderr_z=float(sz),
                    window=(float(moved[sel][0]), float(moved[sel][-1])),
                    history=dict(travel=moved, alpha_x=ax, alpha_z=az), metadata=meta)
    return (res, sim) if return_simulation else res


def garden_hoe(beta, gamma, material=GLASS_BEADS, *, length, cells_per_length=8, speed=0.2,
               travel=0.3, contact="rough", mu_w=0.0, gravity=9.81, window_start=0.5,
               n_batches=8, threads=None, thickness=0.0):
    """Force per unit thickness on a plate whose top edge touches the surface (the seed's garden
    hoe, exact RFT: F = rho_c g L^2 Psi(beta, gamma, mu_c, mu_w) in plane strain). ``thickness``
    (m) defaults to 0, the seed's rigid surface.

    Returns
    -------
    force : (2,) float (N/m), stderr : (2,) float, metadata : dict
    """
    check_garden_hoe(locals())  # inputs, regime and cost, before anything runs (regime.py)
    dx = length / cells_per_length
    tangent, lead, direction, r_sign = plate_geometry(beta, gamma)
    hz = 0.5 * length * abs(tangent[1])
    hx = 0.5 * length * abs(tangent[0]) + thickness
    D = travel * length
    ncx = int(np.ceil((2 * max(2.5 * length, 0.0) + 2 * hx + D * abs(direction[0])) / dx))
    ncz = int(np.ceil((2 * hz + 2.0 * length + D * max(0.0, -direction[1])) / dx))
    width, height = ncx * dx, ncz * dx
    x0 = 2.5 * length + hx + max(0.0, -D * direction[0])
    z0 = height - hz  # top edge (the plate's upper end) at the surface
    bed = Bed(width=width, height=height, dx=dx, headroom=0.4)
    plate = Plate(length, thickness, angle=float(np.arctan2(tangent[1], tangent[0])))
    it = Intruder(plate, position=(x0, z0), velocity=tuple(speed * direction), contact=contact,
                  mu_w=mu_w, name="hoe")
    sim = Simulation(bed, material, [it], gravity=gravity, threads=threads)
    track_progress(sim, "garden hoe")
    sim.settle()
    sim.run(D / speed + 0.5 * it.ramp_time, record_every=10)
    t, f, pos = sim.force_history()
    moved = np.hypot(pos[:, 0, 0] - x0, pos[:, 0, 1] - z0)
    sel = moved >= window_start * D
    mean, se = batch_means(f[sel, 0], n_batches)
    return mean, se, dict(dx=dx, dt=sim.dt, n_points=len(sim.x), steps=sim.step_count, E=sim.material.E)
