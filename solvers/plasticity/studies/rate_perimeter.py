"""Where along the plate does the V/dt-dependent force sit? Perimeter tractions at two CFLs.

The rfp(0, pi/2) case of the shipped table's plate (L = 3.81 cm at 7.62 cm, 8 cells, rough),
built by hand so that the checker's PerimeterSensor can be attached before settling.

Run:  python -m solvers.plasticity.studies.rate_perimeter CFL SPEED   (one JSON line)
Result (solvers/plasticity/NOTES.md): at 0.05 m/s, CFL 0.3 -> 0.15 adds 46 N/m (6 %), about
40 of it in the bins at the plate's ends and bottom corners, 6 along the bottom face.
"""
import json, sys, time
import numpy as np
from solvers.plasticity import Bed, Intruder, Plate, Simulation
from solvers.plasticity.material import Material
from rft.check.traction import PerimeterSensor
cfl, V = float(sys.argv[1]), float(sys.argv[2])
L, depth, cells = 0.0381, 0.0762, 8
dx = L / cells; t = 2.5 * dx; D = 0.5 * L
hx, hz = 0.5 * L + t, t
margin = max(2.0 * L, 1.6 * (depth + hz)); below = 2.0 * L + 0.5 * depth
height = depth + hz + D + below; width = 2 * margin + 2 * hx
ncx, ncz = int(np.ceil(width / dx)), int(np.ceil(height / dx)); width, height = ncx * dx, ncz * dx
bed = Bed(width=width, height=height, dx=dx, ppc=2, headroom=min(0.5, max(0.2, 0.5 * L / height + 0.1)))
mat = Material(mu_c=0.38, rho_c=1638.0)
plate = Plate(L, t, angle=0.0, part="plate")
it = Intruder(plate, position=(margin + hx, height - depth), velocity=(0.0, -V), contact="rough", name="plate")
sim = Simulation(bed, mat, [it], threads=1, cfl=cfl)
settle = 20.0 * sim.bed.height / sim.material.p_wave_speed
duration = D / V + 0.5 * it.ramp_time
sensor = PerimeterSensor(sim, [plate], bins=24, window_start=0.4 * duration, settle_duration=settle)
sim.settle()
sim.run(duration, record_every=10)
res = sensor.result(shift=np.zeros(2))
print(json.dumps(dict(cfl=cfl, speed=V, s=res["s"].tolist(), point=res["point"].tolist(),
                      traction=res["traction"].tolist(), force=res["force"].tolist(),
                      bin_length=res["bin_length"].tolist())), flush=True)
