"""Scaling checks of the 3D solver: alpha proportional to rho_c g, rate independence at matched
V / dt, and the seed's garden hoe (force ~ L^3 for geometrically similar bodies).

The seed's dimensional argument: for a quasi-static frictional-plastic continuum the force on a
body depends only on its shape, its size L, the weight density rho_c g and the friction
coefficients, so F = rho_c g L^3 Psi(shape, mu_c, mu_w). Its garden hoe is a square plate of
side L with its top edge at the free surface; the whole family is exact for RFT.

The solver has numerical scales the continuum lacks: the elastic stiffness (set from rho_c g
times the bed height, so it scales with the body), the time step dt (proportional to dx / c_p)
and, from session 3 on, a known time-step error that depends on V / dt (NOTES.md). So:

* ``rhog``: the square plate of :func:`~solvers.plasticity.case3d.rfp3d` with rho_c doubled
  (the discrete problem is then the same with every mass and stress doubled: alpha / (rho_c g)
  equal to round-off) and with g doubled at V sqrt(2) (the same V dt / dx and V^2 / g L: equal
  within the run's noise; round-off grows through the opening rule's thresholds).
* ``rate``: the same plate at (V, CFL) and (V / 2, CFL / 2), equal V / dt (equal within noise
  expected), and at (V / 2, CFL) to show the V / dt effect beside it.
* ``hoe``: the garden hoe at sizes L, all lengths of the bed scaled with it, at the same cells
  per length and the same speed (``--froude``: V proportional to sqrt(L), the exact similarity
  of the discrete problem; ``--same-dt``: the CFL number scaled so that every size runs at the
  first size's time step, the same V / dt at the same V); prints the mean force over the window
  of travel and the exponent of a least-squares fit |F| ~ L^n.

Run:  python -m solvers.plasticity.studies.scaling3d {rhog,rate,hoe} [--cells N] [--ppc P]
      [--travel T] [--threads T] [--sizes L1,L2,...] [--froude | --same-dt] [--out FILE.jsonl]

Each run appends one JSON line to ``--out`` if given.
"""

import argparse
import json
import time

import numpy as np

from ..case3d import rfp3d
from ..material import GLASS_BEADS, Material
from ..shapes3d import Plate3D, rotation_xz
from ..simulation3d import Bed3D, Intruder3D, Simulation3D
from ..stats import batch_means

PLATE = dict(length=0.0381, depth=0.0762)
"""The shipped table's plate (L = 3.81 cm, centre 7.62 cm deep), square in 3D."""


def plate_alpha(material=GLASS_BEADS, gravity=9.81, speed=0.2, cfl=0.3, cells=4, ppc=1,
                travel=0.3, threads=1, beta=0.0, gamma=np.pi / 2, **kw):
    """alpha (N/m^3) of the square plate of :data:`PLATE` (pushed down flat by default) by
    :func:`rfp3d`; returns (alpha (2,), stderr (2,), metadata)."""
    r = rfp3d(beta, gamma, material, **PLATE, width=PLATE["length"], cells_per_length=cells,
              ppc=ppc, travel=travel, speed=speed, cfl=cfl, gravity=gravity, threads=threads,
              n_batches=8, **kw)
    return (np.array([r.alpha_x, r.alpha_z]), np.array([r.stderr_x, r.stderr_z]), r.metadata)


def hoe_force(length, cells=4, beta=np.pi / 2, gamma=0.0, speed=0.2, ppc=1, travel=0.3,
              window_start=0.4, n_batches=8, threads=1, material=GLASS_BEADS, gravity=9.81, cfl=0.3):
    """The garden hoe: a zero-thickness square plate of side ``length``, turned by ``beta`` in
    the x-z plane (its edge along y at the free surface), moving at ``speed`` along (cos gamma,
    0, -sin gamma) (the project's intrusion angle: gamma > 0 into the bed; default a vertical
    plate pushed horizontally). Every length of the bed is a fixed multiple of ``length`` (whole cells of
    dx = length / cells), so bodies of different sizes are geometrically similar.

    Returns dict: force (3,) the mean force of the grains on the plate (N) over the travel
    window [window_start, 1] x travel x length, its batch-means standard error, and the run's
    points, steps and wall time.
    """
    dx = length / cells
    half_x = 0.5 * length * abs(np.cos(beta))
    half_z = 0.5 * length * abs(np.sin(beta))
    D = travel * length
    whole = lambda v: int(np.ceil(v / dx - 1e-9)) * dx  # noqa: E731
    # room for a passive wedge ahead (about 1.5 plate heights for a wall), the travel, and the
    # flow round the plate's ends in y and below it
    behind, ahead, side, below = whole(1.0 * length), whole(2.0 * length + D), whole(1.5 * length), \
        whole(1.5 * length)
    width = behind + 2 * whole(half_x) + ahead
    breadth = 2 * side + whole(length)
    height = whole(2 * half_z) + below
    bed = Bed3D(width=width, breadth=breadth, height=height, dx=dx, ppc=ppc, headroom=0.5)
    plate = Intruder3D(Plate3D(length, length), position=(behind + whole(half_x), 0.5 * breadth,
                                                          height - half_z),
                       rotation=rotation_xz(beta),
                       velocity=(speed * np.cos(gamma), 0.0, -speed * np.sin(gamma)), name="hoe")
    t0 = time.perf_counter()
    sim = Simulation3D(bed, material, [plate], gravity=gravity, threads=threads, cfl=cfl)
    sim.settle()
    sim.run(D / speed + 0.5 * plate.ramp_time, record_every=10)
    wall = time.perf_counter() - t0
    _, f, pos = sim.force_history()
    moved = np.linalg.norm(pos[:, 0] - pos[0, 0], axis=1)
    sel = moved >= window_start * D
    mean, err = batch_means(f[sel, 0], n_batches)
    return dict(length=length, cells=cells, beta=float(beta), gamma=float(gamma), speed=speed, cfl=cfl,
                force=np.asarray(mean).tolist(), stderr=np.asarray(err).tolist(), dt=sim.dt,
                n_points=len(sim.x), steps=sim.step_count, wall_s=wall)


def exponent(sizes, forces):
    """Least-squares exponent n of |F| ~ L^n."""
    return float(np.polyfit(np.log(sizes), np.log(np.linalg.norm(forces, axis=1)), 1)[0])


def _record(out, record):
    print(json.dumps(record))
    if out:
        with open(out, "a") as fh:
            fh.write(json.dumps(record) + "\n")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("study", choices=("rhog", "rate", "hoe"))
    ap.add_argument("--cells", type=int, default=4, help="cells per plate length")
    ap.add_argument("--ppc", type=int, default=1, help="points per cell per direction")
    ap.add_argument("--travel", type=float, default=0.3, help="travel, fraction of L")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--sizes", default="0.04,0.06,0.08", help="hoe: plate sides L (m)")
    ap.add_argument("--froude", action="store_true", help="hoe: speed proportional to sqrt(L)")
    ap.add_argument("--same-dt", action="store_true",
                    help="hoe: CFL number proportional to 1/sqrt(L), so every size runs at the first "
                         "size's time step (and V / dt) at a fixed speed")
    ap.add_argument("--speed", type=float, default=0.2, help="speed (m/s; hoe: at the first size)")
    ap.add_argument("--out", default=None, help="append each result to this JSON-lines file")
    a = ap.parse_args(argv)
    kw = dict(cells=a.cells, ppc=a.ppc, travel=a.travel, threads=a.threads)
    rho, g, V = GLASS_BEADS.rho_c, 9.81, a.speed
    if a.study == "rhog":
        runs = {"base": dict(), "rho x 2": dict(material=Material(GLASS_BEADS.mu_c, 2 * rho)),
                "g x 2, V x sqrt 2": dict(gravity=2 * g, speed=V * np.sqrt(2))}
        base = None
        for name, over in runs.items():
            settings = dict(dict(speed=V, gravity=g), **over)
            alpha, err, meta = plate_alpha(**settings, **kw)
            weight = meta["material"]["rho_c"] * meta["gravity"]
            scaled = alpha / weight
            base = scaled if base is None else base
            _record(a.out, dict(study="rhog", run=name, **kw, alpha=alpha.tolist(),
                                stderr=err.tolist(), alpha_over_rho_g=scaled.tolist(),
                                ratio_to_base=(scaled / base).tolist(), wall_s=meta["wall_time"]))
    elif a.study == "rate":
        runs = {"V, CFL": (V, 0.3), "V/2, CFL/2 (same V/dt)": (V / 2, 0.15),
                "V/2, CFL (V/dt halved)": (V / 2, 0.3)}
        base = None
        for name, (speed, cfl) in runs.items():
            alpha, err, meta = plate_alpha(speed=speed, cfl=cfl, **kw)
            base = alpha if base is None else base
            _record(a.out, dict(study="rate", run=name, speed=speed, cfl=cfl, dt=meta["dt"], **kw,
                                alpha=alpha.tolist(), stderr=err.tolist(),
                                ratio_to_base=(alpha / base).tolist(), wall_s=meta["wall_time"]))
    else:
        sizes = [float(s) for s in a.sizes.split(",")]
        forces = []
        for L in sizes:
            speed = V * np.sqrt(L / sizes[0]) if a.froude else V
            cfl = 0.3 * np.sqrt(sizes[0] / L) if a.same_dt else 0.3
            r = hoe_force(L, speed=speed, cfl=cfl, **kw)
            forces.append(r["force"])
            _record(a.out, dict(study="hoe", froude=a.froude, same_dt=a.same_dt, **r))
        n = exponent(sizes, forces)
        _record(a.out, dict(study="hoe", froude=a.froude, same_dt=a.same_dt, sizes=sizes,
                            cells=a.cells, ppc=a.ppc, travel=a.travel, exponent=n))


if __name__ == "__main__":
    main()
