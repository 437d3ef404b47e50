"""Two zero-thickness plates meeting at an apex (the seed's V, 135 deg), pushed down in a small
bed: does each apex placement run, and do the two arms carry the same force when the V sits on
the bed's mirror plane?

3-cell arms (L = 3 cm at dx = 1 cm) in a 14 x 10-cell bed, apex pointing down, 0.2 m/s, 200
steps after settling; prints the arms' vertical forces (N/m, mean of the last 5 records).
The placements are those of the 3D work's check (solvers/plasticity/NOTES.md, session 5).

Run:  python -m solvers.plasticity.studies.v_apex [X,Z ...]   (apex in cells)
"""

import sys

import numpy as np

from solvers.plasticity import GLASS_BEADS, Bed, Intruder, Plate, Simulation, Union

PLACEMENTS = ((7.3, 4.6), (7.37, 5.21), (7.5, 4.5), (7.0, 5.0), (7.0, 5.21))


def v_body(length=0.03, opening_deg=135.0):
    """The V as one union of two zero-thickness plates, apex at the body's origin."""
    half = np.radians(opening_deg) / 2

    def arm(sign):
        d = np.array([sign * np.sin(half), np.cos(half)])  # from the apex, up and out
        return Plate(length, 0.0, angle=float(np.arctan2(d[1], d[0])),
                     centre=tuple(0.5 * length * d), part=f"arm{sign:+d}")

    return Union([arm(-1), arm(1)])


def arm_forces(apex_cells, dx=0.01, steps=200):
    body = Intruder(v_body(), position=(apex_cells[0] * dx, apex_cells[1] * dx),
                    velocity=(0.0, -0.2))
    sim = Simulation(Bed(14 * dx, 10 * dx, dx=dx), GLASS_BEADS, [body], threads=1)
    sim.settle()
    sim.run(steps * sim.dt)
    _, f, _ = sim.force_history()
    return f[-5:, :, 1].mean(axis=0)


if __name__ == "__main__":
    wanted = [tuple(float(v) for v in a.split(",")) for a in sys.argv[1:]] or PLACEMENTS
    for apex in wanted:
        try:
            left, right = arm_forces(apex)
            print(f"apex {apex} cells: arms {left:.1f} / {right:.1f} N/m "
                  f"(difference {abs(left - right) / max(left, right):.0%})", flush=True)
        except Exception as err:  # a runaway is the finding, not a crash of the study
            print(f"apex {apex} cells: {type(err).__name__}: {str(err)[:120]}", flush=True)
