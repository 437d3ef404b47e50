"""One 3D resistive-force-plot case: a rectangular plate at attack angle beta moving at intrusion
angle gamma in the x-z plane (psi = 0), by the 3D solver.

The frame and signs are :func:`~solvers.plasticity.rfp`'s (x = r_hat, z up, the plate's
normal in the x-z plane; the plate's width along y):

    alpha_x = -F . r_hat / (L W d),   alpha_z = F . z_hat / (L W d)

with F the grains' force on the plate (N), L its length, W its width and d the depth of its
centre. ``width=None`` spans the bed between its smooth side walls y = 0, y = B (the plate
reaches past both): that is plane strain by symmetry, the 2D solver's case, and W = B.

Not in this version: psi != 0 (motion out of the plate's x-z plane), thick plates, presets.
"""

import time

import numpy as np

from .errors import InputError
from .material import GLASS_BEADS
from .case import PRESETS, RFPResult, alpha_from_history, plate_bed_layout, plate_geometry
from .shapes3d import Plate3D, rotation_xz
from .simulation import CONTACT_FRONT, FLIP
from .simulation3d import Bed3D, Intruder3D, Simulation3D

SLAB_CELLS = 2
"""Cells across a slab bed for a plate spanning it (plane strain): any number gives the same
result by symmetry; two is the cheapest the bed allows."""


def rfp3d(beta, gamma, material=GLASS_BEADS, *, length, depth, width=None, cells_per_length=None,
          speed=None, travel=None, preset="production", contact="rough", mu_w=0.0, ppc=2,
          gravity=9.81, window_start=0.4, n_batches=10, threads=None, flip=FLIP, cfl=0.3,
          start="geostatic", contact_front=CONTACT_FRONT, elastic_strain=0.004,
          slab_cells=SLAB_CELLS, return_simulation=False):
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
    Others as :func:`~solvers.plasticity.rfp` (``preset`` sets cells_per_length, speed and
    travel).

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
        breadth = int(np.ceil((width + 2.0 * margin) / dx)) * dx
        plate_w = width
        area = length * width
    bed = Bed3D(width=bed_w, breadth=breadth, height=height, dx=dx, ppc=ppc, headroom=headroom)
    plate = Intruder3D(Plate3D(length, plate_w), position=(x0, 0.5 * breadth, z0),
                       rotation=rotation_xz(float(np.arctan2(tangent[1], tangent[0]))),
                       velocity=(speed * direction[0], 0.0, speed * direction[1]),
                       contact=contact, mu_w=mu_w, name="plate")
    t0 = time.perf_counter()
    sim = Simulation3D(bed, material, [plate], gravity=gravity, threads=threads, flip=flip,
                       cfl=cfl, start=start, contact_front=contact_front,
                       elastic_strain=elastic_strain)
    sim.settle()
    sim.run(D / speed + 0.5 * plate.ramp_time, record_every=10)
    wall = time.perf_counter() - t0
    mx, mz, sx, sz, moved, ax, az, sel = alpha_from_history(sim, (x0, z0), height, area, D,
                                                            window_start, n_batches, r_sign)
    m = sim.material
    meta = dict(length=length, width=width, depth=depth, cells_per_length=cells_per_length, dx=dx,
                dt=sim.dt, speed=speed, travel=D, ramp_time=plate.ramp_time, contact=contact,
                mu_w=mu_w, ppc=ppc, bed=(bed_w, breadth, height), n_points=len(sim.x),
                steps=sim.step_count, wall_time=wall, threads=sim.threads,
                material=dict(mu_c=m.mu_c, rho_c=m.rho_c, E=m.E, nu=m.nu), gravity=gravity,
                window_start=window_start, n_batches=n_batches, flip=sim.flip, cfl=cfl,
                start=start, contact_front=contact_front, elastic_strain=elastic_strain,
                held_points=sim.held_points, solver="3d")
    res = RFPResult(beta=float(beta), gamma=float(gamma), alpha_x=float(mx), alpha_z=float(mz),
                    stderr_x=float(sx), stderr_z=float(sz),
                    window=(float(moved[sel][0]), float(moved[sel][-1])),
                    history=dict(travel=moved, alpha_x=ax, alpha_z=az), metadata=meta)
    return (res, sim) if return_simulation else res
