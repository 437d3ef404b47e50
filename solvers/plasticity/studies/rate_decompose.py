"""Split the plate force into its parts at the nodes the plate constrains.

Same case as rate_perimeter.py. At each constrained node, the force of the grains on the plate is
-m (v_after - v_free) / dt = f_int + m g + (p_kin - m v_after) / dt, where f_int is the grains'
stress divergence (a second P2G with zero velocities puts dt f_int on the grid), and p_kin is the
transferred momentum without it (the "mismatch" term). The sum is checked against the solver's
own part force (equal to round-off). Steady window only.

Run:  python -m solvers.plasticity.studies.rate_decompose CFL SPEED   (one JSON line, N/m)
Result (NOTES.md): CFL 0.3 -> 0.15 at 0.05 m/s raises the stress part 723 -> 759 and the
mismatch part 28 -> 38: three quarters of the V/dt drag is stress in the grains at the plate.
"""
import json
import sys
import numpy as np

from solvers.plasticity.studies._table_plate import LENGTH, plate_pushed_down
from solvers.plasticity import kernels as K
cfl, V = float(sys.argv[1]), float(sys.argv[2])
sim, plate, duration = plate_pushed_down(cfl, V)
dx = sim.bed.dx
hx, hz = 0.5 * LENGTH + 2.5 * dx, 2.5 * dx  # the probed box's half extents, less 3 dx
sim.settle()
acc = {"stress": np.zeros(2), "mismatch": np.zeros(2), "gravity": np.zeros(2), "total": np.zeros(2), "kernel": np.zeros(2), "steps": 0}
zeros_v = np.zeros_like(sim.v); zeros_C = np.zeros_like(sim.C)
gm_s = np.zeros_like(sim.grid_m); gp_s = np.zeros_like(sim.grid_v)
inner = sim._grid_update
def wrapped():
    active = sim.motion_time is not None and sim.time - sim.motion_time >= 0.4 * duration
    if not active:
        return inner()
    K._p2g(sim.x, zeros_v, zeros_C, sim.mass, sim.vol0, sim.J, sim.stress, sim.origin, sim.bed.dx,
           sim.dt, sim.threads, gm_s, gp_s, sim._buf_m, sim._buf_p)   # dt * f_int on the grid
    gm = sim.grid_m.copy(); p = sim.grid_v.copy()
    inner()
    c = sim.int_pos[0]
    i0, i1 = int((c[0] - hx - 3 * dx - sim.origin[0]) / dx), int((c[0] + hx + 3 * dx - sim.origin[0]) / dx) + 1
    j0, j1 = int((c[1] - hz - 3 * dx - sim.origin[1]) / dx), int((c[1] + hz + 3 * dx - sim.origin[1]) / dx) + 1
    m = gm[i0:i1, j0:j1]; has = m > 0
    g = np.array([0.0, -sim.g]) * sim.dt
    v_free = np.where(has[..., None], p[i0:i1, j0:j1] / np.where(has, m, 1)[..., None] + g, 0.0)
    v_after = sim.grid_v[i0:i1, j0:j1]
    touched = has & (np.abs(v_after - v_free).sum(axis=-1) > 1e-14)
    mt = m[touched][:, None]
    f_int = gp_s[i0:i1, j0:j1][touched] / sim.dt
    p_kin = p[i0:i1, j0:j1][touched] - gp_s[i0:i1, j0:j1][touched]
    acc["stress"] += f_int.sum(axis=0)
    acc["gravity"] += (mt * g / sim.dt).sum(axis=0)
    acc["mismatch"] += ((p_kin - mt * v_after[touched]) / sim.dt).sum(axis=0)
    acc["total"] += (-mt * (v_after[touched] - v_free[touched]) / sim.dt).sum(axis=0)
    acc["kernel"] += sim.part_force[0]
    acc["steps"] += 1
sim._grid_update = wrapped
sim.run(duration + 0.5 * sim.intruders[0].ramp_time, record_every=10)
n = acc.pop("steps")
print(json.dumps(dict(cfl=cfl, speed=V, steps=n, rest=sim.rest_force[0].tolist(),
                      **{k: (v / n).tolist() for k, v in acc.items()})), flush=True)
