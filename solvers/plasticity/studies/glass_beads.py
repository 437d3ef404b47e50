"""The seed's glass beads (mu_c = 0.38, rho_c = 1638 kg/m^3): four RFP cases against Li 2013's
generic ratios, alpha_z(0, pi/2) = 1, alpha_z(0, -pi/2) = -0.25, alpha(pi/2, 0) = (0.370, 0.037),
alpha(0, 0) = (0.136, 0.375).

Run:  python -m solvers.plasticity.studies.glass_beads [cells_per_length] [out.npz] [threads] [speed]

With the production preset each alpha is the zero-speed extrapolation from runs at speed/2 and
speed (rfp's ``extrapolate_speed``); the raw values at both speeds are printed too.
"""

import sys

import numpy as np

from solvers.plasticity import GLASS_BEADS, rfp

CASES = [  # (name, beta, gamma, Li generic (alpha_x, alpha_z))
    ("alpha(0, pi/2)", 0.0, np.pi / 2, (0.0, 1.0)),
    ("alpha(0, -pi/2)", 0.0, -np.pi / 2, (0.0, -0.25)),
    ("alpha(pi/2, 0)", np.pi / 2, 0.0, (0.370, 0.037)),
    ("alpha(0, 0)", 0.0, 0.0, (0.136, 0.375)),
]


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    cells = int(argv[0]) if argv else 16
    out = argv[1] if len(argv) > 1 else None
    threads = int(argv[2]) if len(argv) > 2 else None
    speed = float(argv[3]) if len(argv) > 3 else 0.2
    length, depth = 0.05, 0.1
    print(f"glass beads, plate L = {length} m at depth {depth} m, {cells} cells per length")
    print(f"{'case':16s} {'alpha_x':>16s} {'alpha_z':>16s}  (N/cm^3)   ratio to alpha_z(0,pi/2)   Li     wall s")
    saved = {}
    ref = None
    for name, b, g, li in CASES:
        r = rfp(b, g, GLASS_BEADS, length=length, depth=depth, cells_per_length=cells, threads=threads,
                speed=speed)
        ax, az = r.alpha_x / 1e6, r.alpha_z / 1e6
        ref = az if ref is None else ref
        print(f"{name:16s} {ax:8.4f}+-{r.stderr_x / 1e6:.4f} {az:8.4f}+-{r.stderr_z / 1e6:.4f}   "
              f"({ax / ref:6.3f}, {az / ref:6.3f})   ({li[0]:.3f}, {li[1]:.3f})  {r.metadata['wall_time']:6.1f}",
              flush=True)
        for v, (bx, bz, sx, sz) in sorted(r.metadata.get("by_speed", {}).items()):
            print(f"    raw at {v:.3f} m/s: alpha = ({bx / 1e6:.4f}+-{sx / 1e6:.4f}, {bz / 1e6:.4f}+-{sz / 1e6:.4f})",
                  flush=True)
        key = name.replace(" ", "").replace("/", "_").replace(",", "_").replace("(", "_").replace(")", "")
        for k, v in r.history.items():
            saved[f"{key}_{k}"] = v
    if out:
        np.savez(out, **saved)


if __name__ == "__main__":
    main()
