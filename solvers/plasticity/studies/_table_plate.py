"""The shipped table's plate pushed straight down, built by hand for the rate diagnostics.

The same bed, plate and start as ``rfp(0, pi/2, length=0.0381, depth=0.0762, ...)``, with the
Simulation exposed before settling so that a study can attach its own probes (rfp keeps its
Simulation inside, and has no CFL keyword: adding one would change the settings tables record).
"""

import numpy as np

from solvers.plasticity import Bed, Intruder, Plate, Simulation
from solvers.plasticity.material import Material

LENGTH, DEPTH = 0.0381, 0.0762
GLASS_BEADS_LP = Material(mu_c=0.38, rho_c=1638.0)


def plate_pushed_down(cfl, speed, cells=8, travel=0.5):
    """(sim, plate shape, push time travel L / speed in s) for the rfp(0, pi/2) case at ``cfl``.

    Run it for ``push_time + 0.5 * sim.intruders[0].ramp_time``, as rfp does.

    The bed follows ``solvers.plasticity.case._rfp_single`` for beta = 0, gamma = pi/2.
    """
    dx = LENGTH / cells
    thickness = 2.5 * dx
    hx, hz = 0.5 * LENGTH + thickness, thickness
    push = travel * LENGTH
    margin = max(2.0 * LENGTH, 1.6 * (DEPTH + hz))
    height = DEPTH + hz + push + 2.0 * LENGTH + 0.5 * DEPTH
    width = 2 * margin + 2 * hx
    width, height = np.ceil(width / dx) * dx, np.ceil(height / dx) * dx
    bed = Bed(width=width, height=height, dx=dx, ppc=2,
              headroom=min(0.5, max(0.2, 0.5 * LENGTH / height + 0.1)))
    plate = Plate(LENGTH, thickness, angle=0.0, part="plate")
    intruder = Intruder(plate, position=(margin + hx, height - DEPTH), velocity=(0.0, -speed),
                        contact="rough", name="plate")
    sim = Simulation(bed, GLASS_BEADS_LP, [intruder], threads=1, cfl=cfl)
    return sim, plate, push / speed
