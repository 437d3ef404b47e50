"""The seed's viscous superposition test: V (135 deg) and flat (180 deg) pairs of plates.

Following the seed paper (000_7d20c5722f8fbb46.txt, Fig. 4 and S4): two square plates of
side 20 cm joined along an edge, moving as one rigid body at velocity v along +x in a
Stokes fluid with eta v = 15 N/m; then each plate alone, with exactly the pose and motion
it had in the V. Error per orientation |F - F_parts| / |F|, averaged over orientations
(seed: 36 % for the V, 42 % for the flat pair, in a viscous half-space).

Our reading of the geometry (the seed gives no more than this; see meshes.v_intruder):

* vertical alignment: V in the x-z plane, crease along y, phi = pitch about y;
* horizontal alignment: V in the x-y plane, crease along z, phi = yaw about z;
* phi = 0: crease (apex) leading along +x, wings swept back symmetrically; phi is swept
  over the full circle in 15 deg steps; "both leading" marks orientations where neither
  wing shadows the other (the seed's non-grey region).
* Media: unbounded fluid, and a half-space under a flat free-slip surface with the V's
  area centroid 0.6 m deep (the depth the seed gives for its granular runs; it gives none
  for the viscous ones).

Run:  python -m solvers.stokes.studies.v_superposition [--n 6] [--step 15] [--out FILE]
(default: about a minute on 2 cores).
"""

from __future__ import annotations

import argparse
import json
import pathlib
import time

import numpy as np

from solvers.stokes import StokesProblem
from solvers.stokes import meshes

SIDE = 0.2            # m
SPEED = 1.0           # m/s
ETA = 15.0            # Pa s, so eta v = 15 N/m as in the seed
DEPTH = 0.6           # m, centroid depth in the half-space runs
SEED_ERRORS = {135.0: 0.36, 180.0: 0.42}
RESULTS = pathlib.Path(__file__).resolve().parent / "results"


def superposition_case(v_angle, phi, alignment, n, free_surface_z):
    """Whole V against its wings alone for one orientation.

    Returns
    -------
    dict
        force_whole (3,), force_parts (3,), part forces, error and per-component errors.
    """
    center = (0.0, 0.0, -DEPTH if free_surface_z is not None else 0.0)
    wings = meshes.v_intruder(SIDE, v_angle, phi, alignment, n=n, center=center)
    velocity = np.array([SPEED, 0.0, 0.0])
    whole_problem = StokesProblem(wings, ETA, free_surface_z=free_surface_z)
    whole = whole_problem.solve(velocity, origin=center)
    alone = np.array([
        StokesProblem(wing, ETA, free_surface_z=free_surface_z,
                      eps=whole_problem.eps).solve(velocity, origin=center).force
        for wing in wings])
    parts = alone.sum(axis=0)
    norm = np.linalg.norm(whole.force)
    return {
        "v_angle_deg": v_angle, "phi_deg": phi, "alignment": alignment,
        "medium": "unbounded" if free_surface_z is None else "half-space",
        "both_leading": bool(meshes.wings_both_leading(v_angle, phi)),
        "force_whole": whole.force.tolist(), "force_parts": parts.tolist(),
        "part_forces_in_whole": whole.part_forces.tolist(),
        "part_forces_alone": alone.tolist(),
        "error": float(np.linalg.norm(whole.force - parts) / norm),
        "component_errors": (np.abs(whole.force - parts) / norm).tolist(),
    }


def summarise(rows):
    """Mean errors per (V angle, alignment, medium): all orientations and both-leading."""
    groups = {}
    for row in rows:
        key = (row["v_angle_deg"], row["alignment"], row["medium"])
        groups.setdefault(key, []).append(row)
    summary = []
    for (angle, alignment, medium), group in sorted(groups.items()):
        err = np.array([r["error"] for r in group])
        comp = np.array([r["component_errors"] for r in group])
        leading = np.array([r["both_leading"] for r in group])
        summary.append({
            "v_angle_deg": angle, "alignment": alignment, "medium": medium,
            "orientations": len(group),
            "mean_error": float(err.mean()), "max_error": float(err.max()),
            "min_error": float(err.min()),
            "mean_error_both_leading": float(err[leading].mean()) if leading.any() else None,
            "mean_component_errors": comp.mean(axis=0).tolist(),
            "seed_mean_error": SEED_ERRORS.get(angle),
        })
    return summary


def print_orientation_table(rows, v_angle, alignment, medium):
    print(f"\n{v_angle:.0f} deg, {alignment}, {medium}: force / (eta v L), L = {SIDE} m")
    print(f"{'phi':>5} {'lead':>4} {'Fx':>8} {'Fy':>8} {'Fz':>8} | {'Fx_p':>8} {'Fy_p':>8} "
          f"{'Fz_p':>8} | {'err %':>6}")
    unit = ETA * SPEED * SIDE
    for r in rows:
        if (r["v_angle_deg"], r["alignment"], r["medium"]) != (v_angle, alignment, medium):
            continue
        f = np.array(r["force_whole"]) / unit
        p = np.array(r["force_parts"]) / unit
        print(f"{r['phi_deg']:5.0f} {'y' if r['both_leading'] else '-':>4} "
              f"{f[0]:8.3f} {f[1]:8.3f} {f[2]:8.3f} | {p[0]:8.3f} {p[1]:8.3f} {p[2]:8.3f} | "
              f"{100 * r['error']:6.1f}")


def print_summary(summary):
    print("\nSuperposition error |F - F_parts| / |F|, mean over orientations")
    print(f"{'V':>5} {'alignment':>10} {'medium':>10} {'n':>3} {'mean %':>7} "
          f"{'lead %':>7} {'min %':>6} {'max %':>6} {'x/y/z comp %':>18} {'seed %':>7}")
    for s in summary:
        comp = "/".join(f"{100 * c:.0f}" for c in s["mean_component_errors"])
        lead = s["mean_error_both_leading"]
        seed = s["seed_mean_error"]
        print(f"{s['v_angle_deg']:5.0f} {s['alignment']:>10} {s['medium']:>10} "
              f"{s['orientations']:3d} {100 * s['mean_error']:7.1f} "
              f"{'' if lead is None else f'{100 * lead:.1f}':>7} {100 * s['min_error']:6.1f} "
              f"{100 * s['max_error']:6.1f} {comp:>18} "
              f"{'' if seed is None else f'{100 * seed:.0f}':>7}")


def resolution_check(ns, phis=(0.0, 45.0, 90.0)):
    """Superposition error of the unbounded vertical V and flat pair against mesh size."""
    rows = []
    for n in ns:
        for angle in (135.0, 180.0):
            for phi in phis:
                r = superposition_case(angle, phi, "vertical", n, None)
                rows.append({"n": n, "faces_per_plate": 4 * n * n, "v_angle_deg": angle,
                             "phi_deg": phi, "error": r["error"],
                             "Fx_whole": r["force_whole"][0]})
    return rows


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=12, help="grid cells per plate side")
    parser.add_argument("--step", type=float, default=15.0, help="phi step, degrees")
    parser.add_argument("--resolution", default="6,8,12,16",
                        help="comma-separated n values for the resolution check ('' to skip)")
    parser.add_argument("--out", default=str(RESULTS / "v_superposition.json"))
    args = parser.parse_args(argv)
    start = time.perf_counter()
    phis = np.arange(0.0, 360.0, args.step)
    rows = []
    for medium_z in (None, 0.0):
        for angle in (135.0, 180.0):
            for alignment in ("vertical", "horizontal"):
                for phi in phis:
                    rows.append(superposition_case(angle, float(phi), alignment, args.n,
                                                   medium_z))
    for angle in (135.0, 180.0):
        for alignment in ("vertical", "horizontal"):
            print_orientation_table(rows, angle, alignment, "half-space")
    summary = summarise(rows)
    print_summary(summary)
    resolution = []
    if args.resolution:
        resolution = resolution_check([int(v) for v in args.resolution.split(",")])
        print("\nResolution check (unbounded, vertical): superposition error % and Fx/(eta v L)")
        print(f"{'n':>3} {'faces/plate':>11} {'V':>5} {'phi':>5} {'err %':>7} {'Fx':>8}")
        for r in resolution:
            print(f"{r['n']:3d} {r['faces_per_plate']:11d} {r['v_angle_deg']:5.0f} "
                  f"{r['phi_deg']:5.0f} {100 * r['error']:7.2f} "
                  f"{r['Fx_whole'] / (ETA * SPEED * SIDE):8.4f}")
    out = pathlib.Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({
        "parameters": {"side_m": SIDE, "speed_m_s": SPEED, "eta_Pa_s": ETA,
                       "eta_v_N_m": ETA * SPEED, "depth_m": DEPTH, "n": args.n,
                       "faces_per_plate": 4 * args.n**2, "phi_step_deg": args.step},
        "summary": summary, "cases": rows, "resolution": resolution}, indent=1))
    print(f"\nwrote {out}  ({time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
