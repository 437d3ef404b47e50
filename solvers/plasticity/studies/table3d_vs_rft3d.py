"""A 3D RFP table against the 3D-RFT closed form (``rft3d``), case by case.

For every computed case (beta, gamma, psi) of a table made by ``rft tables generate
--psi-step``, the table's (alpha_x, alpha_y, alpha_z) beside ``rft3d``'s on the plate's
leading face at the same angles and medium (:func:`solvers.sweep.synthetic.rft3d_case`), in
units of each law's own alpha_z(0, 90 deg) (zeta), so that a law's shape is compared apart
from its scale; the scales themselves are printed first.

Run:  python -m solvers.plasticity.studies.table3d_vs_rft3d TABLE [--mu-s 0.4] [--json FILE]
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from rft.tables.schema import DONE, read_table
from solvers.sweep.synthetic import rft3d_case


def compare(path, mu_s=0.4):
    """Rows, one per computed case, and the two zetas.

    Returns
    -------
    rows : list of dict
        ``beta``, ``gamma``, ``psi`` (deg); ``table`` and ``rft3d``: (alpha_x, alpha_y,
        alpha_z) / zeta of each; ``stderr``: the table's standard errors / its zeta.
    zeta : dict
        ``{"table": ..., "rft3d": ...}``: alpha_z(0, 90 deg, psi 0) of each (N/m^3).
    """
    table = read_table(path)
    if not table.is3d:
        raise ValueError(f"{path} has no psi axis: it is not a 3D table")
    medium = dict(table.medium)
    medium = dict(mu_c=medium["mu_c"], rho_c=medium["rho_c"], g=medium.get("g", 9.81))
    i0 = int(np.argmin(abs(table.beta)))
    j90 = int(np.argmin(abs(table.gamma - np.pi / 2)))
    k0 = int(np.argmin(abs(table.psi)))
    if table.status[i0, j90, k0] != DONE:
        raise ValueError(f"{path}: the case (0, 90, 0) deg that sets the scale is not computed")
    zeta_table = float(table.alpha[i0, j90, k0, 2])
    zeta_rft3d = rft3d_case(0.0, np.pi / 2, 0.0, mu_s=mu_s, **medium)["alpha"][2]
    rows = []
    for i, j, k in zip(*np.nonzero(table.status == DONE)):
        b, g, p = table.beta[i], table.gamma[j], table.psi[k]
        exact = np.array(rft3d_case(b, g, p, mu_s=mu_s, **medium)["alpha"]) / zeta_rft3d
        rows.append(dict(beta=float(np.degrees(b)), gamma=float(np.degrees(g)),
                         psi=float(np.degrees(p)),
                         table=(table.alpha[i, j, k] / zeta_table).tolist(),
                         stderr=(table.stderr[i, j, k] / zeta_table).tolist(),
                         rft3d=exact.tolist()))
    return rows, {"table": zeta_table, "rft3d": float(zeta_rft3d)}


def summary(rows):
    """RMS over the cases of (table - rft3d) per component, in units of zeta, and the case
    with the largest |difference| of each."""
    diff = np.array([np.subtract(r["table"], r["rft3d"]) for r in rows])
    rms = np.sqrt(np.mean(diff ** 2, axis=0))
    worst = [rows[int(np.argmax(abs(diff[:, c])))] for c in range(3)]
    return rms, worst


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("table")
    ap.add_argument("--mu-s", type=float, default=0.4, help="rft3d's surface friction")
    ap.add_argument("--json", help="write the rows and zetas to this file")
    args = ap.parse_args(argv)
    rows, zeta = compare(args.table, args.mu_s)
    print(f"zeta = alpha_z(0, 90, 0): table {zeta['table'] / 1e6:.4f}, rft3d "
          f"{zeta['rft3d'] / 1e6:.4f} N/cm^3 (ratio {zeta['table'] / zeta['rft3d']:.3f})")
    print(f"{'beta':>5s} {'gamma':>5s} {'psi':>4s}   table / zeta (x, y, z) +- se"
          f"                    rft3d / zeta (x, y, z)")
    for r in rows:
        t = " ".join(f"{a:+.3f}+-{s:.3f}" for a, s in zip(r["table"], r["stderr"]))
        e = " ".join(f"{a:+.3f}" for a in r["rft3d"])
        print(f"{r['beta']:5.0f} {r['gamma']:5.0f} {r['psi']:4.0f}   {t}   {e}")
    rms, worst = summary(rows)
    for c, name in enumerate("xyz"):
        w = worst[c]
        print(f"alpha_{name}: RMS (table - rft3d) / zeta {rms[c]:.3f}; largest at "
              f"({w['beta']:.0f}, {w['gamma']:.0f}, {w['psi']:.0f}) deg: table "
              f"{w['table'][c]:+.3f}, rft3d {w['rft3d'][c]:+.3f}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"zeta": zeta, "rows": rows, "rms": rms.tolist()}, f, indent=1)


if __name__ == "__main__":
    main()
