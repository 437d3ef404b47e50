"""Throughput of the plane-strain and 3D MPM steps (material-point updates per second).

A buried rough plate pushed down through a settled glass-bead bed: every step runs the full
P2G, grid update with intruder coupling and walls, G2P and the constitutive update. Timed with
the default field contact (a zero-thickness plate, and the 3-cell plate) and, in the same run
for the ratio, the node contact of sessions 1-3 (3-cell plate); then the 3D solver with a
zero-thickness square plate (field contact), in two beds: 1 cm cells (48 000 points, 13 % of
them within the plate's contact band, the points that take its surface tests) and 5 mm cells
(384 000 points, 3.6 %; a 6-cell 3D table case has 0.5-0.8 million points and 1.0-1.5 % in the
band, so the second is the nearer to the production runs). Prints a table, then one JSON object
per figure as the last lines.

On a machine shared with other jobs a thread count above one measures the load as much as the
kernels: the 3D lines also give the CPU time the process got per second of wall time (2.0 = both
threads ran all the time). ``--split`` adds the time of each phase of the 3D step (P2G, grid
update, G2P, constitutive update), wall and CPU, per thread count.

Run:  python benchmarks/bench_mpm.py [--dx DX] [--steps S] [--dx3d DX,DX] [--steps3d S] [--rfp]
      [--only3d] [--split]
"""

import argparse
import time

import numba
import numpy as np

from _common import Report
from solvers.plasticity import GLASS_BEADS, Bed, Intruder, Plate, Simulation


CONTACTS = {"field, zero-thickness plate": ("field", 0.0), "field, 3-cell plate": ("field", 3.0),
            "node, 3-cell plate": ("node", 3.0)}


def throughput(threads, dx=0.0025, steps=300, contact="field, zero-thickness plate"):
    numba.set_num_threads(threads)
    model, cells = CONTACTS[contact]
    bed = Bed(width=0.4, height=0.2, dx=dx)
    plate = Intruder(Plate(0.05, cells * dx), position=(0.2, 0.12), velocity=(0.0, -0.2),
                     ramp_time=1e-3)
    sim = Simulation(bed, GLASS_BEADS, [plate], threads=threads, contact_model=model)
    return _timed_steps(sim, steps, warm=20)


def _timed_steps(sim, steps, warm, cpu=False):
    """(point updates/s, points) of ``steps`` steps once the plate moves (after ``warm`` steps
    of settling, which compile the kernels, and ``warm`` of motion); ``cpu``: and the process
    CPU time per wall second over them."""
    _moving(sim, warm)
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(steps):
        sim.step()
    wall, used = time.perf_counter() - t0, time.process_time() - c0
    out = (len(sim.x) * steps / wall, len(sim.x))
    return out + (used / wall,) if cpu else out


def _moving(sim, warm):
    sim.settle(duration=warm * sim.dt)
    sim.start_motion()
    for _ in range(warm):
        sim.step()


def _sim_3d(threads, dx):
    """The 3D case: a 5 cm square plate pushed down at 0.2 m/s through a 20 x 20 x 15 cm bed
    (48 000 points at dx = 1 cm, 384 000 at 5 mm)."""
    from solvers.plasticity.shapes3d import Plate3D
    from solvers.plasticity.simulation3d import Bed3D, Intruder3D, Simulation3D
    numba.set_num_threads(threads)
    bed = Bed3D(width=0.2, breadth=0.2, height=0.15, dx=dx)
    plate = Intruder3D(Plate3D(0.05, 0.05), position=(0.1, 0.1, 0.09), velocity=(0.0, 0.0, -0.2),
                       ramp_time=1e-3)
    return Simulation3D(bed, GLASS_BEADS, [plate], threads=threads)


def throughput_3d(threads, dx=0.01, steps=100):
    """(point updates/s, points, CPU seconds per wall second, fraction of the points within the
    plate's contact band) of the 3D step."""
    from solvers.plasticity.kernels3d import NEAR_POINT

    sim = _sim_3d(threads, dx)
    near = float(np.mean(sim._sdf_points(sim.x, 0) < NEAR_POINT * dx))
    return _timed_steps(sim, steps, warm=10, cpu=True) + (near,)


PHASES = ("_p2g", "_grid_update", "_g2p", "_constitutive_update")


def split_3d(threads, dx=0.01, steps=40):
    """Wall and CPU ms per step of each phase of the 3D step, and of the rest (the driver's
    Python between them), best of three rounds of ``steps`` steps."""
    sim = _sim_3d(threads, dx)
    _moving(sim, 10)
    best = {}
    for _ in range(3):
        wall = dict.fromkeys(PHASES + ("rest",), 0.0)
        cpu = dict(wall)
        for _ in range(steps):
            t_step, c_step = time.perf_counter(), time.process_time()
            sim._set_intruder_velocity()
            for name in PHASES:
                t0, c0 = time.perf_counter(), time.process_time()
                getattr(sim, name)()
                wall[name] += time.perf_counter() - t0
                cpu[name] += time.process_time() - c0
            sim._advance_intruders()
            sim.time += sim.dt
            sim.step_count += 1
            wall["rest"] += time.perf_counter() - t_step
            cpu["rest"] += time.process_time() - c_step
        for name in PHASES:  # the rest: the whole step less its phases
            wall["rest"] -= wall[name]
            cpu["rest"] -= cpu[name]
        for name in wall:
            w, c = 1e3 * wall[name] / steps, 1e3 * cpu[name] / steps
            if name not in best or w < best[name][0]:
                best[name] = (w, c)
    return best, len(sim.x)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dx", type=float, default=0.0025)
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--dx3d", default="0.01,0.005",
                    help="comma list of the 3D beds' cell sizes (m)")
    ap.add_argument("--steps3d", type=int, default=100,
                    help="steps timed at dx = 1 cm (fewer in finer beds: as many point updates)")
    ap.add_argument("--only3d", action="store_true", help="time the 3D step alone")
    ap.add_argument("--rfp", action="store_true", help="also time one production rfp case")
    ap.add_argument("--split", action="store_true",
                    help="also time each phase of the 3D step (wall and CPU ms per step)")
    a = ap.parse_args(argv)
    report = Report()
    nmax = numba.config.NUMBA_NUM_THREADS
    for contact in ([] if a.only3d else CONTACTS):
        base = None
        for th in sorted({1, nmax}):
            rate, n = throughput(th, a.dx, a.steps, contact)
            base = rate if base is None else base
            print(f"{contact}: {n} points, {th} thread(s): {rate / 1e6:.2f} M point updates/s, "
                  f"speed-up {rate / base:.2f} over one thread")
            report.add(f"mpm point updates ({contact})", rate, "1/s", th)
    beds = [float(d) for d in a.dx3d.split(",")]
    for dx in beds:
        base = None
        steps = max(10, int(round(a.steps3d * (dx / 0.01) ** 3)))
        bed = "" if dx == 0.01 else f", dx {dx:g} m"  # the first bed keeps its old row names
        for th in sorted({1, nmax}):
            rate, n, busy, near = throughput_3d(th, dx, steps)
            base = rate if base is None else base
            print(f"3D, square zero-thickness plate, dx {dx:g} m: {n} points ({100 * near:.1f} % "
                  f"in the contact band), {th} thread(s): {rate / 1e6:.2f} M point updates/s, "
                  f"speed-up {rate / base:.2f} over one thread, {busy:.2f} CPU s per s")
            report.add(f"mpm3d point updates (field, zero-thickness square plate{bed})", rate,
                       "1/s", th)
            report.add(f"mpm3d CPU seconds per wall second{bed}", busy, "1", th)
    for th in sorted({1, nmax}) if a.split else ():
        phases, n = split_3d(th, beds[0])
        total = sum(w for w, _ in phases.values())
        print(f"3D step, {th} thread(s), {n} points, ms per step (wall / CPU): " + ", ".join(
            f"{name.strip('_')} {w:.2f} / {c:.2f}" for name, (w, c) in phases.items())
            + f"; total {total:.2f} ms wall")
        for name, (w, _) in phases.items():
            report.add(f"mpm3d step phase {name.strip('_')} wall time", w * 1e-3, "s", th)
    if a.rfp:
        from solvers.plasticity import rfp
        numba.set_num_threads(nmax)
        t0 = time.perf_counter()
        r = rfp(0.0, np.pi / 2, GLASS_BEADS, length=0.05, depth=0.1)
        wall = time.perf_counter() - t0
        print(f"production rfp case alpha_z(0, pi/2): {r.alpha_z / 1e6:.4f} N/cm^3, {wall:.1f} s "
              f"({r.metadata['n_points']} points, {r.metadata['steps']} steps)")
        report.add("rfp production case wall time", wall, "s", nmax)
    report.finish()


if __name__ == "__main__":
    main()
