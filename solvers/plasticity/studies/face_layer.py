"""A zero-thickness plate moving along itself: how much of the grain layer next to its faces is
open (J >= 1, below rho_c: no stress) and how often its through-nodes are held, at one speed.

Diagnostic for the V / dt dependence of alpha(0, 0) (NOTES.md, session 4): the shipped table's
beads and plate, 8 cells per length, a bed of 80 x 40 cells, the plate 16 cells deep, pushed
0.4 L along itself after the K0 start.

Run:  python -m solvers.plasticity.studies.face_layer [--flip F] [--volume-smoothing] SPEED ...

prints one dict per speed; ``bands`` gives, for layers of the points above and below the plate
(distance in cells, negative below), the number of points, their mean J and open share at the end.
"""

import argparse

import numpy as np

from solvers.plasticity import Bed, Intruder, Plate, Simulation
from solvers.plasticity.studies._runs import GLASS_BEADS_LP, TABLE_PLATE


BANDS = ((-1, -0.5), (-0.5, 0), (0, 0.5), (0.5, 1), (1, 2), (2, 4))  # cells from the plate


def face_layer(speed, cells=8, **options):
    """dict: through-nodes per step, the share of them held, the open share and mean J of the
    points within a cell of the faces at the end, the same by distance band, and the mean drag
    and lift (N/m) over the second half. ``options`` go to Simulation (flip, volume_smoothing)."""
    L = TABLE_PLATE["length"]
    dx = L / cells
    bed = Bed(width=80 * dx, height=40 * dx, dx=dx)
    plate = Intruder(Plate(L, 0.0), position=(30 * dx, bed.height - 16 * dx),
                     velocity=(speed, 0.0))
    sim = Simulation(bed, GLASS_BEADS_LP, [plate], threads=1, **options)
    sim.settle()
    counts = []
    grid_update = sim._grid_update

    def counting_grid_update():
        grid_update()
        i0, i1, j0, j1 = sim._box
        through = sim.grid1[i0:i1, j0:j1, 0] > 0
        held = np.abs(sim.node_force[i0:i1, j0:j1]).sum(axis=-1) > 0
        counts.append((through.sum(), (through & held).sum()))

    sim._grid_update = counting_grid_update
    sim.run(0.4 * L / speed + 0.5 * plate.ramp_time)
    late = np.array(counts[len(counts) // 2:])
    x, z = sim.int_pos[0]
    near = (np.abs(sim.x[:, 0] - x) < 0.5 * L) & (np.abs(sim.x[:, 1] - z) < dx)
    t, f, _ = sim.force_history()
    d = (sim.x[:, 1] - z) / dx
    bands = {}
    for lo, hi in BANDS:
        m = (np.abs(sim.x[:, 0] - x) < 0.5 * L) & (d >= lo) & (d < hi)
        bands[f"{lo}..{hi}"] = (int(m.sum()), round(float(sim.J[m].mean()), 4),
                                round(float(np.mean(sim.J[m] >= 1.0)), 2))
    return dict(speed=speed, options=options, through_nodes=float(late[:, 0].mean()),
                held_share=float(late[:, 1].sum() / late[:, 0].sum()),
                open_share=float(np.mean(sim.J[near] >= 1.0)), mean_J=float(sim.J[near].mean()),
                drag=float(-f[len(t) // 2:, 0, 0].mean()), lift=float(f[len(t) // 2:, 0, 1].mean()),
                bands=bands)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("speeds", type=float, nargs="*", default=[0.2, 0.05])
    ap.add_argument("--flip", type=float, default=None)
    ap.add_argument("--volume-smoothing", action="store_true")
    a = ap.parse_args()
    opts = {k: v for k, v in (("flip", a.flip), ("volume_smoothing", a.volume_smoothing or None))
            if v is not None}
    for v in a.speeds:
        print(face_layer(v, **opts), flush=True)
