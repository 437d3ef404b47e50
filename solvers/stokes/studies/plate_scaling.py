"""The seed's garden-hoe scaling contrast in a viscous fluid: F grows as L, not L^2.

A square plate of side L (the seed's "garden hoe": top edge on the free surface, inclined
at beta from horizontal, moving at gamma from horizontal; and the same plate deep in
unbounded fluid) at four sizes. Dimensional analysis gives F_visc = eta L v Psi(beta,
gamma); viscous RFT with a local drag per area measured on a small patch of side lambda
gives F_RFT = (F(lambda) / lambda^2) L^2 (the patch moving alone, same beta, gamma), i.e.
L^2 and a ratio F_RFT / F = L / lambda that grows without bound.

Two meshings: "similar" (same n cells per side at every L: dimensional analysis then holds
to round-off, a check of the implementation) and "fixed h" (same absolute face size, so n
grows with L: the exponent then also carries the discretisation error, which is small).

With a flat free surface only motions tangent to it at the contact line (gamma = 0 for
the hoe) are well posed: a hoe moving down or up drags its contact line through a surface
that cannot deform, and the viscous force then diverges (logarithmically) under mesh
refinement -- the solver warns. The seed's granular hoe has no such restriction.

Run:  python -m solvers.stokes.studies.plate_scaling [--out FILE]   (about a minute)
"""

from __future__ import annotations

import argparse
import json
import pathlib
import time

import numpy as np
import trimesh

from solvers.stokes import StokesProblem
from solvers.stokes import meshes

ETA = 15.0
SPEED = 1.0
SIZES = (0.05, 0.1, 0.15, 0.2)      # m
H_FIXED = 0.2 / 24                  # m, face-grid spacing of the "fixed h" meshes
N_SIMILAR = 8
LAMBDA = 0.01                       # m, RFT reference patch
CASES = (
    # name, beta (deg), gamma (deg), free surface?
    ("hoe vertical, pushed horizontally", 90.0, 0.0, True),
    ("hoe beta=60, gamma=0", 60.0, 0.0, True),
    ("deep plate beta=45, gamma=-30 (unbounded)", 45.0, -30.0, False),
)
RESULTS = pathlib.Path(__file__).resolve().parent / "results"


def hoe_plate(side, beta_deg, n, top_at_surface):
    """Square plate, top edge along y at z = 0 (or centred at the origin), inclined beta.

    Returns
    -------
    trimesh.Trimesh
        Plate spanning u in [0, side] down-slope along (cos beta, 0, -sin beta) and
        w in [-side/2, side/2] along y.
    """
    template = meshes.square_plate(side, n)
    u = template.vertices[:, 0] + 0.5 * side
    w = template.vertices[:, 1]
    beta = np.radians(beta_deg)
    xyz = np.column_stack([u * np.cos(beta), w, -u * np.sin(beta)])
    if not top_at_surface:
        xyz -= xyz.mean(axis=0)
    return trimesh.Trimesh(xyz, template.faces.copy(), process=False)


def plate_force(side, beta, gamma, surface, n):
    """Force (3,) on the plate moving at speed SPEED in direction gamma (x-z plane)."""
    mesh = hoe_plate(side, beta, n, surface)
    g = np.radians(gamma)
    velocity = SPEED * np.array([np.cos(g), 0.0, np.sin(g)])
    problem = StokesProblem(mesh, ETA, free_surface_z=0.0 if surface else None)
    return problem.solve(velocity).force, problem.n_faces


def fit_exponent(sizes, magnitudes):
    """Slope of log |F| against log L (least squares)."""
    return float(np.polyfit(np.log(sizes), np.log(magnitudes), 1)[0])


def run_case(name, beta, gamma, surface):
    rows = []
    for meshing in ("similar", "fixed h"):
        forces, faces = [], []
        for side in SIZES:
            n = N_SIMILAR if meshing == "similar" else int(round(side / H_FIXED))
            f, nf = plate_force(side, beta, gamma, surface, n)
            forces.append(f)
            faces.append(nf)
        magnitudes = np.linalg.norm(forces, axis=1)
        rows.append({"meshing": meshing, "sizes_m": list(SIZES), "faces": faces,
                     "forces_N": np.array(forces).tolist(),
                     "force_over_eta_v_L": (magnitudes / (ETA * SPEED * np.array(SIZES))).tolist(),
                     "exponent": fit_exponent(SIZES, magnitudes)})
    # viscous RFT: traction of a lambda-patch moving alone, same orientation and motion; for
    # the hoe the patch is the top-edge patch at the surface, the seed's reference element
    patch, _ = plate_force(LAMBDA, beta, gamma, surface, 4)
    rft = np.array([patch * (side / LAMBDA) ** 2 for side in SIZES])
    direct = np.linalg.norm(rows[1]["forces_N"], axis=1)
    return {"case": name, "beta_deg": beta, "gamma_deg": gamma,
            "free_surface": surface, "meshings": rows,
            "rft_lambda_m": LAMBDA, "rft_forces_N": rft.tolist(),
            "rft_exponent": fit_exponent(SIZES, np.linalg.norm(rft, axis=1)),
            "rft_over_direct": (np.linalg.norm(rft, axis=1) / direct).tolist()}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(RESULTS / "plate_scaling.json"))
    args = parser.parse_args(argv)
    start = time.perf_counter()
    results = [run_case(*case) for case in CASES]
    print(f"Square plate, eta v = {ETA * SPEED:g} N/m, L = {SIZES} m")
    print(f"{'case':>42} {'meshing':>8} {'|F|/(eta v L) at each L':>34} {'exponent':>9}")
    for r in results:
        for m in r["meshings"]:
            ratios = " ".join(f"{x:7.3f}" for x in m["force_over_eta_v_L"])
            print(f"{r['case']:>42} {m['meshing']:>8} {ratios:>34} {m['exponent']:9.4f}")
        ratio = " ".join(f"{x:7.2f}" for x in r["rft_over_direct"])
        print(f"{'viscous RFT (lambda = 1 cm), F_RFT/F:':>42} {'':>8} {ratio:>34} "
              f"{r['rft_exponent']:9.4f}")
    out = pathlib.Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"eta_Pa_s": ETA, "speed_m_s": SPEED, "cases": results},
                              indent=1))
    print(f"\nwrote {out}  ({time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
