"""One 3D resistive-force-plot case: a rectangular plate at attack angle beta and out-of-plane
angle psi moving at intrusion angle gamma, by the 3D solver.

The frame and signs are :func:`~solvers.plasticity.rfp`'s: x = r_hat (the horizontal direction
of motion), y = theta_hat = z_hat x r_hat, z up; the motion is in the x-z plane. The plate is
turned by beta in the x-z plane (its normal (-sin beta, 0, cos beta)), then by psi about the
vertical, so its normal's horizontal part makes the angle psi with r_hat (docs/conventions.md:
psi = atan(n_theta / n_r)). With F the grains' force on the plate (N), L its length, W its width
and d the depth of its centre:

    alpha_x = -F . r_hat / (L W d),   alpha_z = F . z_hat / (L W d)

and, in ``metadata``, ``alpha_y = -F . theta_hat / (L W d)`` (signed as alpha_x; zero at psi = 0
by symmetry; how a 3D table will name it is for the table schema to decide). ``width=None``
spans the bed between its smooth side walls y = 0, y = B (the plate reaches past both): plane
strain by symmetry, the 2D solver's case, W = B (psi must be 0).

Not in this version: thick plates, the regime and cost checks of :func:`rfp`, speed
extrapolation.
"""


import numba
import numpy as np

from .errors import InputError
from .material import GLASS_BEADS
from .case import PRESETS, RFPResult, alpha_from_history, plate_bed_layout, plate_geometry
from .stats import batch_means
from .shapes3d import Plate3D, rotation_xz, rotation_z
from .simulation import CONTACT_FRONT, FLIP
from .simulation3d import Bed3D, Intruder3D, Simulation3D
from .checkpoint import Checkpoint, run_to_end

SLAB_CELLS = 2
"""Cells across a slab bed for a plate spanning it (plane strain): any number gives the same
result by symmetry; two is the cheapest the bed allows."""


def rfp3d(beta, gamma, material=GLASS_BEADS, *, length, depth, width=None, psi=0.0,
          cells_per_length=None,
          speed=None, travel=None, preset="production", contact="rough", mu_w=0.0, ppc=2,
          gravity=9.81, window_start=0.4, n_batches=10, threads=None, flip=FLIP, cfl=0.3,
          start="geostatic", contact_front=CONTACT_FRONT, elastic_strain=0.004,
          slab_cells=SLAB_CELLS, return_simulation=False, checkpoint=None,
          checkpoint_every=600.0):
    """alpha(beta, gamma) of a zero-thickness rectangular plate, 3D solver.

    Parameters
    ----------
    beta, gamma : float
        Attack and intrusion angles (rad), in [-pi/2, pi/2].
    length : float
        Plate length L (m), in the x-z plane.
    depth : float
        Depth of the plate centre at the start (m).
    width : float or None
        Plate width W along y (m); None: the plate spans a slab bed ``slab_cells`` cells wide
        between smooth walls (plane strain).
    psi : float
        Out-of-plane angle (rad), in [-pi/2, pi/2]: the plate turned about the vertical.
    Others as :func:`~solvers.plasticity.rfp` (``preset`` sets cells_per_length, speed and
    travel).
    checkpoint : str or path-like, optional
        A file to save the running case to every ``checkpoint_every`` seconds of wall time
        (:class:`~solvers.plasticity.checkpoint.Checkpoint`). If it holds a save of this same
        case by this same code, the case goes on from there, and ends with the numbers it would
        have given without the stop; the file is deleted when the case finishes.
        ``metadata["resumed_after"]`` is the wall time (s) the case had taken at that save (0:
        it started afresh; None: no checkpoint), ``metadata["wall_time"]`` the whole case's.

    Returns
    -------
    RFPResult (alpha in N/m^3; ``metadata`` holds the run's settings), and the
    :class:`Simulation3D` if ``return_simulation``.
    """
    if preset not in PRESETS:
        raise InputError(f"preset must be one of {sorted(PRESETS)}, got {preset!r}")
    p = PRESETS[preset]
    cells_per_length = p["cells_per_length"] if cells_per_length is None else cells_per_length
    speed = p["speed"] if speed is None else speed
    travel = p["travel"] if travel is None else travel
    if not (length > 0 and depth > 0 and speed > 0 and travel > 0):
        raise InputError(f"length, depth, speed, travel must be > 0; got {length}, {depth}, {speed}, {travel}")
    if width is not None and not width > 0:
        raise InputError(f"plate width must be > 0 or None (span the bed), got {width}")
    if not -np.pi / 2 - 1e-12 <= psi <= np.pi / 2 + 1e-12:
        raise InputError(f"psi must lie in [-pi/2, pi/2], got {psi}")
    if width is None and psi != 0.0:
        raise InputError("a plate spanning the bed (width=None) cannot turn out of plane: psi must be 0")
    dx = length / cells_per_length
    tangent, lead, direction, r_sign = plate_geometry(beta, gamma)
    D = travel * length
    bed_w, height, x0, z0, headroom, margin = plate_bed_layout(tangent, direction, length, depth,
                                                               0.0, D, dx)
    if width is None:
        breadth = slab_cells * dx
        plate_w = breadth + 3.0 * dx  # past both walls: the grains see a plate without ends in y
        area = length * breadth
    else:
        # the plate turned by psi spans at most W |cos psi| + L |sin psi| across y
        across = width * abs(np.cos(psi)) + length * abs(np.sin(psi))
        breadth = int(np.ceil((across + 2.0 * margin) / dx)) * dx
        plate_w = width
        area = length * width
    bed = Bed3D(width=bed_w, breadth=breadth, height=height, dx=dx, ppc=ppc, headroom=headroom)
    plate = Intruder3D(Plate3D(length, plate_w), position=(x0, 0.5 * breadth, z0),
                       rotation=rotation_z(psi) @ rotation_xz(np.arctan2(tangent[1], tangent[0])),
                       velocity=(speed * direction[0], 0.0, speed * direction[1]),
                       contact=contact, mu_w=mu_w, name="plate")
    case = dict(beta=float(beta), gamma=float(gamma), material=material, length=length,
                depth=depth, width=width, psi=float(psi), cells_per_length=cells_per_length,
                speed=speed, travel=travel, contact=contact, mu_w=mu_w, ppc=ppc,
                gravity=gravity, flip=flip, cfl=cfl, start=start, contact_front=contact_front,
                elastic_strain=elastic_strain, slab_cells=slab_cells,
                threads=numba.config.NUMBA_NUM_THREADS if threads is None else int(threads))
    saver = None if checkpoint is None else Checkpoint(checkpoint, every=checkpoint_every,
                                                       key=case)

    def build():
        return Simulation3D(bed, material, [plate], gravity=gravity, threads=threads, flip=flip,
                            cfl=cfl, start=start, contact_front=contact_front,
                            elastic_strain=elastic_strain)

    # a resumed simulation's own plate carries the ramp time it was given
    sim, wall = run_to_end(saver, build, lambda s: D / speed + 0.5 * s.intruders[0].ramp_time,
                           record_every=10)
    mx, mz, sx, sz, moved, ax, az, sel = alpha_from_history(sim, (x0, z0), height, area, D,
                                                            window_start, n_batches, r_sign)
    t, f, pos = sim.force_history()
    ay = -f[:, 0, 1] / (area * (height - pos[:, 0, 2]))
    (my,), (sy,) = batch_means(ay[sel][:, None], n_batches)
    m = sim.material
    meta = dict(alpha_y=float(my), stderr_y=float(sy), psi=float(psi), length=length, width=width,
                depth=depth, cells_per_length=cells_per_length, dx=dx, dt=sim.dt, speed=speed, travel=D, ramp_time=sim.intruders[0].ramp_time, contact=contact,
                mu_w=mu_w, ppc=ppc, bed=(bed_w, breadth, height), n_points=len(sim.x),
                steps=sim.step_count, wall_time=wall, threads=sim.threads,
                material=dict(mu_c=m.mu_c, rho_c=m.rho_c, E=m.E, nu=m.nu), gravity=gravity,
                window_start=window_start, n_batches=n_batches, flip=sim.flip, cfl=cfl,
                start=start, contact_front=contact_front, elastic_strain=elastic_strain,
                held_points=sim.held_points, solver="3d",
                resumed_after=None if saver is None else saver.elapsed)
    res = RFPResult(beta=float(beta), gamma=float(gamma), alpha_x=float(mx), alpha_z=float(mz),
                    stderr_x=float(sx), stderr_z=float(sz),
                    window=(float(moved[sel][0]), float(moved[sel][-1])),
                    history=dict(travel=moved, alpha_x=ax, alpha_z=az), metadata=meta)
    return (res, sim) if return_simulation else res
