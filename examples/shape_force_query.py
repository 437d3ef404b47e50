"""Force on a body from a mesh file against depth, for a few directions of motion.

    python examples/shape_force_query.py [MESH] [--backend rft3d] [--out force_vs_depth.png]

MESH defaults to the C-shaped leg shipped next to this script (metres, hip at the origin).
Each direction is one batched call of :func:`rft.wrench` over all depths.
"""

import argparse
from pathlib import Path

import numpy as np

import rft

HERE = Path(__file__).resolve().parent

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("mesh", nargs="?", default=HERE / "c_leg.stl")
parser.add_argument("--backend", default="rft3d")
parser.add_argument("--out", default="force_vs_depth.png")
args = parser.parse_args()

body = rft.Body(args.mesh)
params = {"rft3d": {"mu": 0.38, "rho_c": 1638.0}, "li2013": {"zeta": 1e6}}.get(args.backend, {})
backend = rft.get_backend(args.backend, **params)
bottom = float(body.mesh.bounds[0, 2])  # lowest point of the mesh, body frame

# Positions of the body origin such that the lowest point is 0 to 10 cm deep.
depth = np.linspace(0.0, 0.10, 21)
position = np.column_stack([np.zeros_like(depth), np.zeros_like(depth), -depth - bottom])
speed = 0.01  # m/s: quasi-static, the law depends only on the direction
directions = {"down": (0.0, 0.0, -1.0), "forward (+x)": (1.0, 0.0, 0.0),
              "backward (-x)": (-1.0, 0.0, 0.0), "down 45 deg": (0.7071, 0.0, -0.7071)}

print(f"{args.mesh}: {len(body.areas)} faces; backend {backend!r}")
forces = {}
for label, direction in directions.items():
    result = rft.wrench(body, backend, position=position, rotation=np.eye(3),
                        velocity=speed * np.asarray(direction))
    forces[label] = np.asarray(result.force)
    print(f"\nmoving {label}\n  depth (cm)     F_x (N)     F_y (N)     F_z (N)")
    for d, f in zip(depth[::4], forces[label][::4]):
        print(f"  {100 * d:9.1f}  {f[0]:10.4f}  {f[1]:10.4f}  {f[2]:10.4f}")

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("\nmatplotlib not installed: no plot (pip install 'granular-rft[plot]')")
else:
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.8), sharex=True)
    for label, force in forces.items():
        axes[0].plot(100 * depth, force[:, 0], label=label)
        axes[1].plot(100 * depth, force[:, 2], label=label)
    axes[0].set(xlabel="depth of lowest point (cm)", ylabel="$F_x$ (N)")
    axes[1].set(xlabel="depth of lowest point (cm)", ylabel="$F_z$ (N)")
    axes[1].legend()
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"\nwrote {args.out}")
