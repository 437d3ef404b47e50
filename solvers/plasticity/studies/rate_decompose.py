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
import json, sys
import numpy as np
from solvers.plasticity import Bed, Intruder, Plate, Simulation
from solvers.plasticity import kernels as K
from solvers.plasticity.material import Material
cfl, V = float(sys.argv[1]), float(sys.argv[2])
L, depth, cells = 0.0381, 0.0762, 8
dx = L / cells; t = 2.5 * dx; D = 0.5 * L
hx, hz = 0.5 * L + t, t
margin = max(2.0 * L, 1.6 * (depth + hz)); below = 2.0 * L + 0.5 * depth
height = depth + hz + D + below; width = 2 * margin + 2 * hx
ncx, ncz = int(np.ceil(width / dx)), int(np.ceil(height / dx)); width, height = ncx * dx, ncz * dx
bed = Bed(width=width, height=height, dx=dx, ppc=2, headroom=min(0.5, max(0.2, 0.5 * L / height + 0.1)))
it = Intruder(Plate(L, t, angle=0.0, part="plate"), position=(margin + hx, height - depth), velocity=(0.0, -V), contact="rough", name="plate")
sim = Simulation(bed, Material(mu_c=0.38, rho_c=1638.0), [it], threads=1, cfl=cfl)
sim.settle()
duration = D / V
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
sim.run(duration + 0.5 * it.ramp_time, record_every=10)
n = acc.pop("steps")
print(json.dumps(dict(cfl=cfl, speed=V, steps=n, rest=sim.rest_force[0].tolist(),
                      **{k: (v / n).tolist() for k, v in acc.items()})), flush=True)
