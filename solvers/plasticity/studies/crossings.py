"""Do material points cross a zero-thickness plate? Count side changes in the plate's band.

The field contact keeps each point on its own side of a body (a step that would cross the
surface, taken relative to the moving body, carries the point with the body instead:
``Simulation.held_points`` counts those). This counts, independently of that mechanism, the
points within the plate's length and two cells of its line whose side of the line changes in a
step, for a plate of the shipped table (8 cells per length, bed 80 x 40 cells, 16 cells deep,
0.4 L of travel after the K0 start).

Run:  python -m solvers.plasticity.studies.crossings BETA,GAMMA [BETA,GAMMA ...]   (degrees)
"""

import sys

import numpy as np

from solvers.plasticity import Bed, Intruder, Plate, Simulation
from solvers.plasticity.studies._runs import GLASS_BEADS_LP, TABLE_PLATE


def side_changes(beta_deg, gamma_deg, speed=0.2, cells=8):
    """dict: steps, points, side changes in the plate's band, carried point-steps."""
    L = TABLE_PLATE["length"]
    dx = L / cells
    b, g = np.radians(beta_deg), np.radians(gamma_deg)
    bed = Bed(width=80 * dx, height=40 * dx, dx=dx)
    plate = Intruder(Plate(L, 0.0), position=(40 * dx, bed.height - 16 * dx), angle=b,
                     velocity=(speed * np.cos(g), speed * np.sin(g)))
    sim = Simulation(bed, GLASS_BEADS_LP, [plate], threads=1)
    sim.settle()
    along, normal = np.array([np.cos(b), np.sin(b)]), np.array([-np.sin(b), np.cos(b)])

    def sides():
        r = sim.x - sim.int_pos[0]
        band = (np.abs(r @ along) < 0.5 * L) & (np.abs(r @ normal) < 2 * dx)
        return np.sign(r @ normal), band

    before, _ = sides()
    changes = steps = 0
    sim.start_motion()
    end = sim.time + 0.4 * L / speed
    while sim.time < end:
        sim.step()
        steps += 1
        after, band = sides()
        changes += int(((after != before) & band).sum())
        before = after
    return dict(beta_deg=beta_deg, gamma_deg=gamma_deg, speed=speed, steps=steps,
                points=len(sim.x), side_changes=changes, carried_point_steps=sim.held_points)


if __name__ == "__main__":
    for arg in sys.argv[1:] or ["0,90", "0,0", "45,-30", "90,0"]:
        print(side_changes(*(float(v) for v in arg.split(","))), flush=True)
