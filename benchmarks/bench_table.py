"""Table backend throughput: lookups per second on one core.

A "lookup" is one leading element through :meth:`TableBackend.alpha`: input check, local frame
and angles (rft.angles), folding into the table's square, interpolation of (alpha_x, alpha_z),
and the world-frame traction. Random 3D leading elements; a 5 deg table (37 x 37) filled with the
Li 2013 generic fit. Also the angle-only path :meth:`TableBackend.rfp` and, for scale, li2013.

    python benchmarks/bench_table.py [--elements 1000000] [--step 5]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numba
import numpy as np

from _common import Report, best_time


def li_table(path: Path, step: float) -> None:
    from rft.backends.li2013 import rfp
    from rft.tables.schema import angle_grid, write_table

    beta, gamma = angle_grid(step, step)
    ax, az = rfp(*np.meshgrid(beta, gamma, indexing="ij"))
    write_table(path, beta, gamma, 1e5 * np.stack([ax, az], -1),
                medium={"mu_c": 0.38, "rho_c": 1638.0, "g": 9.81}, settings={},
                case_function="benchmark: li2013 generic x 1e5")


def leading_elements(m: int, rng: np.random.Generator):
    n = rng.normal(size=(m, 3))
    n /= np.linalg.norm(n, axis=1)[:, None]
    v = rng.normal(size=(m, 3))
    v[np.einsum("ij,ij->i", n, v) < 0] *= -1.0
    return n, v


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--elements", type=int, default=1_000_000)
    parser.add_argument("--step", type=float, default=5.0, help="table step (deg)")
    args = parser.parse_args()

    from rft.backends.li2013 import Li2013
    from rft.backends.table import TableBackend

    numba.set_num_threads(1)
    report = Report()
    rng = np.random.default_rng(0)
    n, v = leading_elements(args.elements, rng)
    beta, gamma = rng.uniform(-np.pi / 2, np.pi / 2, (2, args.elements))
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "li.h5"
        li_table(path, args.step)
        print(f"table: {int(180 / args.step) + 1} x {int(180 / args.step) + 1}, "
              f"{args.elements} random leading elements")
        for method in ("linear", "cubic"):
            backend = TableBackend(path, method=method)
            t = best_time(lambda: backend.alpha(n, v), repeat=5, min_time=0.2)
            report.add(f"table {method}: alpha(normals, velocities)", args.elements / t,
                       "lookups/s", 1)
            t = best_time(lambda: backend.rfp(beta, gamma), repeat=5, min_time=0.2)
            report.add(f"table {method}: rfp(beta, gamma)", args.elements / t, "lookups/s", 1)
    li = Li2013(zeta=1e5)
    t = best_time(lambda: li.alpha(n, v), repeat=5, min_time=0.2)
    report.add("li2013: alpha(normals, velocities) (reference)", args.elements / t,
               "lookups/s", 1)
    report.finish()


if __name__ == "__main__":
    main()
