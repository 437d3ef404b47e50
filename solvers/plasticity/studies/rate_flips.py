"""Count grid nodes that switch between constrained and free from one step to the next.

Same case as rate_perimeter.py. A node counts as constrained in a step when the grid update
changed its velocity beyond gravity and damping (walls included, so the constrained count is
mostly the walls' nodes; the flips are the intruder's). Steady window only.

Run:  python -m solvers.plasticity.studies.rate_flips CFL SPEED   (one JSON line)
Result (NOTES.md): 0.06-0.07 flips a step at CFL 0.3 and 0.15, i.e. twice the flips per second
at half the step, but their impulses (about m V each) add up to ~7 N/m of the 46 N/m difference.
"""
import json
import sys
import numpy as np

from solvers.plasticity.studies._table_plate import plate_pushed_down
cfl, V = float(sys.argv[1]), float(sys.argv[2])
sim, plate, duration = plate_pushed_down(cfl, V)
sim.settle()
state = {"prev": None, "flips": 0, "steps": 0, "constrained": 0, "partial": 0}
inner = sim._grid_update
def wrapped():
    gm = sim.grid_m.copy(); p = sim.grid_v.copy()
    inner()
    if sim.motion_time is None or sim.time - sim.motion_time < 0.4 * duration:
        return
    damping = np.exp(-sim.damping_rate * sim.dt)
    with np.errstate(invalid="ignore", divide="ignore"):
        free = (p / gm[..., None] + sim.dt * np.array([0.0, -sim.g])) * damping
    changed = (gm > 0) & (np.abs(sim.grid_v - free).sum(axis=-1) > 1e-12)
    if state["prev"] is not None:
        state["flips"] += int(np.count_nonzero(changed != state["prev"]))
    state["prev"] = changed; state["steps"] += 1; state["constrained"] += int(changed.sum())
sim._grid_update = wrapped
sim.run(duration + 0.5 * sim.intruders[0].ramp_time, record_every=10)
s = state["steps"]
print(json.dumps(dict(cfl=cfl, speed=V, dt=sim.dt, steps=s, flips_per_step=state["flips"] / s,
                      constrained_per_step=state["constrained"] / s,
                      flips_per_second=state["flips"] / (s * sim.dt))), flush=True)
