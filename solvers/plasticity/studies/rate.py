"""Speed and time-step dependence of raw alpha (no zero-speed extrapolation).

One rfp case at a list of (speed, CFL number) pairs, same grid, same material (so the same E and
elastic wave speed). If alpha depended on the physical group Pi = rho_c c_p V / P only, halving
the time step at fixed V would change nothing; if it depends on V / dt, halving dt at fixed V
reads like doubling V. Results in solvers/plasticity/NOTES.md ("the speed dependence").

Run:  python -m solvers.plasticity.studies.rate [--cells 8] [--beta 0] [--gamma 90]
          [--runs 0.2:0.3,0.1:0.3,0.05:0.3,0.05:0.15,0.1:0.15,0.025:0.15]
          [--contact rough|coulomb] [--mu-w 0] [--rounded] [--contact-blend step|ramp] [--flip F]
          [--volume-smoothing on|off]
          [--E PA]

prints one JSON line per run (speed m/s, cfl, dt s, steps, alpha and standard error N/m^3).
"""

import argparse
import json
import time

import numpy as np

from solvers.plasticity import case as rfp_module
from solvers.plasticity.material import Material

GLASS_BEADS_LP = Material(mu_c=0.38, rho_c=1638.0)
DEFAULT_RUNS = "0.2:0.3,0.1:0.3,0.05:0.3,0.05:0.15,0.1:0.15,0.025:0.15"


def raw_alpha(beta, gamma, speed, cfl, cells, length=0.0381, depth=0.0762, contact="rough",
              mu_w=0.0, rounded=False, contact_blend="step", flip=None, E=None,
              volume_smoothing=None):
    """rfp at one speed and CFL number, no extrapolation; returns (RFPResult, wall seconds).

    ``flip`` None is rfp's default; ``E`` None lets the solver choose the elastic modulus
    (0.4 % volumetric strain at its pressure scale).
    """
    material = GLASS_BEADS_LP if E is None else Material(mu_c=0.38, rho_c=1638.0, E=E)
    extra = {k: v for k, v in (("flip", flip), ("volume_smoothing", volume_smoothing))
             if v is not None}
    t0 = time.perf_counter()
    result = rfp_module.rfp(beta, gamma, material, length=length, depth=depth,
                            cells_per_length=cells, speed=speed, preset="production",
                            extrapolate_speed=False, contact=contact, mu_w=mu_w, rounded=rounded,
                            threads=1, cfl=cfl, contact_blend=contact_blend, **extra)
    return result, time.perf_counter() - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=int, default=8)
    ap.add_argument("--beta", type=float, default=0.0, help="deg")
    ap.add_argument("--gamma", type=float, default=90.0, help="deg")
    ap.add_argument("--runs", default=DEFAULT_RUNS, help="comma list of SPEED:CFL")
    ap.add_argument("--contact", default="rough", choices=("rough", "coulomb"))
    ap.add_argument("--mu-w", type=float, default=0.0, help="wall friction (coulomb contact)")
    ap.add_argument("--rounded", action="store_true", help="semicircular plate ends")
    ap.add_argument("--flip", type=float, default=None,
                    help="FLIP fraction of the velocity update (default: the solver's)")
    ap.add_argument("--E", type=float, default=None, help="elastic modulus (Pa; default: chosen)")
    ap.add_argument("--contact-blend", default="step", choices=("step", "ramp"))
    ap.add_argument("--volume-smoothing", default=None, choices=("on", "off"),
                    help="J-bar (default: the solver's)")
    a = ap.parse_args(argv)
    for item in a.runs.split(","):
        speed, cfl = (float(v) for v in item.split(":"))
        r, wall = raw_alpha(np.radians(a.beta), np.radians(a.gamma), speed, cfl, a.cells,
                            contact=a.contact, mu_w=a.mu_w, rounded=a.rounded,
                            contact_blend=a.contact_blend,
                            flip=a.flip, E=a.E,
                            volume_smoothing=None if a.volume_smoothing is None
                            else a.volume_smoothing == "on")
        print(json.dumps(dict(cells=a.cells, beta_deg=a.beta, gamma_deg=a.gamma, speed=speed,
                              contact=a.contact, mu_w=a.mu_w, rounded=a.rounded,
                              cfl=cfl, contact_blend=a.contact_blend, flip=r.metadata["flip"],
                              volume_smoothing=r.metadata["volume_smoothing"],
                              E=r.metadata["material"]["E"], dt=r.metadata["dt"],
                              steps=r.metadata["steps"],
                              alpha_x=r.alpha_x, alpha_z=r.alpha_z, stderr_x=r.stderr_x,
                              stderr_z=r.stderr_z, wall_s=wall)), flush=True)


if __name__ == "__main__":
    main()
