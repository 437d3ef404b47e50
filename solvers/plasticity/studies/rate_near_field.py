"""Pressure, J, open and yielded fractions of the grains below the plate, by distance from it.

Same case as rate_perimeter.py; sampled every 50 steps over the steady window. Bands are signed
distances from the plate surface in cells, for points below the plate's centre (the leading side).

Run:  python -m solvers.plasticity.studies.rate_near_field CFL SPEED   (one JSON line;
      std_lnJ is the spread of ln J over the band's points and samples)
Result (NOTES.md): within one cell of the plate 11.5 % of the points are open (J >= 1, no stress)
at CFL 0.3 and 7.0 % at CFL 0.15, in a zone whose mean pressure is 11 kPa.
"""
import json
import sys
import numpy as np

from solvers.plasticity.studies._table_plate import plate_pushed_down
from solvers.plasticity import kernels as K
cfl, V = float(sys.argv[1]), float(sys.argv[2])
sim, plate, duration = plate_pushed_down(cfl, V)
dx = sim.bed.dx
sim.settle()
bands = [(0, 1), (1, 2), (2, 4), (4, 8)]  # distance from the plate surface, cells
acc = {b: np.zeros(6) for b in bands}; n = [0]
def sample(s):
    if s.time - s.motion_time < 0.4 * duration:
        return
    sd = s._sdf_points(s.x, 0) / dx
    P = s.point_pressure()
    sxx, szz, sxz, syy = (s.stress[:, k] for k in (K.SXX, K.SZZ, K.SXZ, K.SYY))
    tau = np.sqrt(0.5 * ((sxx + P) ** 2 + (szz + P) ** 2 + (syy + P) ** 2) + sxz ** 2)
    below = s.x[:, 1] < s.int_pos[0, 1]   # the leading side
    for lo, hi in bands:
        sel = below & (sd >= lo) & (sd < hi)
        acc[(lo, hi)] += [sel.sum(), P[sel].sum(), (s.J[sel] >= 1).sum(), (tau[sel] / np.maximum(P[sel], 1e-9) > 0.38 * 0.999).sum(), np.log(s.J[sel]).sum(), (np.log(s.J[sel]) ** 2).sum()]
    n[0] += 1
sim.run(duration + 0.5 * sim.intruders[0].ramp_time, record_every=50, callback=sample)
out = {}
for b, a in acc.items():
    out[f"{b[0]}-{b[1]} cells"] = dict(points=a[0] / n[0], mean_P=a[1] / a[0], open=a[2] / a[0], at_yield=a[3] / a[0], mean_lnJ=a[4] / a[0], std_lnJ=float(np.sqrt(a[5] / a[0] - (a[4] / a[0]) ** 2)))
print(json.dumps(dict(cfl=cfl, speed=V, samples=n[0], bands=out)), flush=True)
