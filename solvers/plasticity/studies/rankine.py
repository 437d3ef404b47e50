"""Rankine earth pressure on a smooth vertical wall: passive (wall pushed into the bed) and active
(wall moving away), against the exact 0.5 K rho g H^2 (docs/conventions.md, exact solutions).

With a smooth wall, smooth floor and smooth far wall the Rankine state is homogeneous, so the
exact force holds at every instant once the bed is at the limit state; the bed's current width
and mass give it including the heave: F = 0.5 K g M^2 / (rho W^2) per unit thickness.

Run:  python -m solvers.plasticity.studies.rankine [cells_per_H ...] [--slab N]
      (--slab N: the 3D solver on a slab N cells thick between smooth walls, plane strain)
"""

import sys
import time

import numpy as np

from solvers.plasticity import GLASS_BEADS, Bed, Intruder, Polygon, Simulation


def rankine_simulation(mode, H=0.1, cells=16, width_over_H=2.0, speed=0.05,
                       material=GLASS_BEADS, threads=None, gravity=9.81, slab_cells=None):
    """The Rankine bed and its wall block, before settling (see :func:`rankine_case`).

    Returns (simulation, wall intruder, x of the wall face less the intruder's x, breadth:
    1 in 2D, the slab's B in 3D)."""
    dx = H / cells
    a = 6 * dx
    W0 = width_over_H * H
    sign = 1.0 if mode == "passive" else -1.0
    top = 1.4 * H
    if slab_cells is None:
        bed = Bed(width=a + W0, height=H, dx=dx, headroom=0.5)
        block = Polygon(np.array([[0.0, -0.5 * dx], [a, -0.5 * dx], [a, top], [0.0, top]]))
        wall = Intruder(block, velocity=(sign * speed, 0.0), contact="coulomb", mu_w=0.0, name="wall")
        return Simulation(bed, material, [wall], gravity=gravity, threads=threads), wall, a, 1.0
    from ..shapes3d import Box
    from ..simulation3d import Bed3D, Intruder3D, Simulation3D
    breadth = slab_cells * dx
    bed = Bed3D(width=a + W0, breadth=breadth, height=H, dx=dx, headroom=0.5)
    block = Box((a, breadth + 3 * dx, top + 0.5 * dx))
    wall = Intruder3D(block, position=(0.5 * a, 0.5 * breadth, 0.5 * (top - 0.5 * dx)),
                      velocity=(sign * speed, 0.0, 0.0), contact="coulomb", mu_w=0.0, name="wall")
    sim = Simulation3D(bed, material, [wall], gravity=gravity, threads=threads)
    return sim, wall, 0.5 * a, breadth


QUASI_STATIC_SPEED = 0.0125
"""Wall speed (m/s) of :func:`rankine_case`. The exact force is quasi-static; a wall started at
0.05 m/s sets the bed ringing (the force swings 0.87-1.02 of it at 16 cells) and the mean over
the last half of the travel reads 4 % low in the active case. Active / passive at 16 cells per
H: 0.957 / 0.988 at 0.05 m/s, 0.981 / 0.986 at 0.025, 1.001 / 0.984 at 0.0125, 1.000 / 0.982 at
0.00625 (session 9, NOTES.md)."""


def rankine_case(mode, H=0.1, cells=16, width_over_H=2.0, strain=0.02, speed=QUASI_STATIC_SPEED,
                 material=GLASS_BEADS, threads=None, gravity=9.81, slab_cells=None):
    """Return (F_measured / F_exact, details dict) for ``mode`` in {"passive", "active"}.

    The wall is a block filling x in [0, a] (a = 6 cells), over the full height; it moves by
    ``strain`` times the bed's width at ``speed`` (ramped), the force is averaged over the last
    half of the travel.

    ``slab_cells``: run the 3D solver instead, on a slab ``slab_cells`` cells thick between two
    smooth walls y = 0 and y = B (plane strain by symmetry), the block reaching 1.5 cells past
    both; forces and masses are then divided by B (per metre, as in 2D).
    """
    sim, wall, face, breadth = rankine_simulation(mode, H, cells, width_over_H, speed, material,
                                                  threads, gravity, slab_cells)
    bed = sim.bed
    dx = bed.dx
    a = 6 * dx
    W0 = width_over_H * H
    sim.settle()
    travel = strain * W0
    ramp = wall.ramp_time
    duration = travel / speed + 0.5 * ramp
    sim.run(duration, record_every=10)
    t, f, pos = sim.force_history(subtract_rest=False)
    sel = t > 0.5 * duration
    fx = -f[sel, 0, 0] / breadth  # force of the grains on the wall, into the wall (-x)
    wall_x = pos[sel, 0, 0] + face
    M = sim.mass.sum() / breadth
    rho = sim.mass.sum() / np.sum(sim.vol0 * sim.J)
    K = material.K_passive if mode == "passive" else 1.0 / material.K_passive
    W = bed.width - wall_x
    exact = 0.5 * K * gravity * M ** 2 / (rho * W ** 2)
    ratio = float(np.mean(fx / exact))
    rest = -sim.rest_force[0, 0] / breadth
    k0_ratio = rest / (0.5 * (1 - material.mu_c) * gravity * M ** 2 / (rho * (bed.width - a) ** 2))
    return ratio, dict(dx=dx, n_points=len(sim.x), steps=sim.step_count, k0_ratio=k0_ratio,
                       ratio_first=float(fx[0] / exact[0]), ratio_last=float(fx[-1] / exact[-1]),
                       force=fx, exact=exact)


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    slab = None
    if "--slab" in argv:
        i = argv.index("--slab")
        slab = int(argv[i + 1])
        del argv[i:i + 2]
    cells_list = [int(c) for c in argv] or [8, 16, 32]
    print(f"{'mode':8s} {'cells/H':>7s} {'F/F_exact':>9s} {'first':>7s} {'last':>7s} {'rest/K0':>8s} {'wall s':>7s}")
    for mode in ("passive", "active"):
        for cells in cells_list:
            t0 = time.perf_counter()
            r, d = rankine_case(mode, cells=cells, slab_cells=slab)
            print(f"{mode:8s} {cells:7d} {r:9.4f} {d['ratio_first']:7.4f} {d['ratio_last']:7.4f} "
                  f"{d['k0_ratio']:8.4f} {time.perf_counter() - t0:7.1f}", flush=True)


if __name__ == "__main__":
    main()
