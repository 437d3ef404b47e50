"""How far RFT's perimeter tractions are from the direct simulation's, normal and tangential apart.

The checker's circle and diamond runs record the simulated traction in bins along the outline
(``perimeter``) and RFT's traction per surface element (``rft_elements``). This averages RFT's
elements over each simulation bin (weighted by element length), resolves both on the outline's
normal and tangent at the bin, and reports per case and component:

* the resultant's miss, |F_c - F_c,RFT| / |F| for c = normal and tangential, where F_c is the
  force of that component of the traction alone (F = F_n + F_t for both); by the triangle
  inequality the two add up to at least the binned perimeter's RFT error, which is the case's
  to within the small difference between the perimeter's force and the case's (0.1 points on
  the committed runs);
* the profile's miss, sum_bins |t_c - t_c,RFT| L / sum_bins |t| L, which local errors that
  cancel in the resultant do not hide.

Run (from the repository root; any checker results.json with RFT, e.g. a ``rescore_rft`` one)::

    python -m solvers.check.studies.perimeter_agreement RUN/results.json [RUN2/results.json ...]
"""

from __future__ import annotations

import argparse

import numpy as np

from solvers.check.report import outline_frame
from solvers.check.studies.rescore_rft import load_results
from solvers.check.types import case_result_from_dict

COMPONENTS = ("normal", "tangential")


def bin_of(bin_s, bin_length, element_s):
    """Index of the simulation bin [s - L/2, s + L/2) holding each element centre: (n_elements,)."""
    lower = np.asarray(bin_s) - 0.5 * np.asarray(bin_length)
    which = np.searchsorted(lower, element_s, side="right") - 1
    if np.any(which < 0) or np.any(np.asarray(element_s) >= lower[-1] + bin_length[-1]):
        raise ValueError("RFT elements lie outside the simulation's perimeter bins")
    return which


def rft_on_bins(bin_s, bin_length, element_s, element_length, element_traction):
    """RFT's traction averaged over each simulation bin: (n_bins, 2).

    Bins are [s - L/2, s + L/2) in arc length; an element belongs to the bin holding its centre.
    """
    which, n_bins = bin_of(bin_s, bin_length, element_s), len(bin_s)
    weight = np.bincount(which, element_length, minlength=n_bins)
    if np.any(weight == 0):
        raise ValueError("a perimeter bin holds no RFT element; use fewer bins")
    summed = np.column_stack([np.bincount(which, element_length * element_traction[:, k],
                                          minlength=n_bins) for k in range(2)])
    return summed / weight[:, None]


def perimeter_agreement(result):
    """{"normal": {"resultant": r, "profile": p}, "tangential": {...}} for one case result."""
    per, e = result.whole.perimeter, result.rft.elements
    s = np.asarray(e["s"])
    normal_at, tangent_at = outline_frame(s, e["normal"], per["s"])
    length = np.asarray(per["bin_length"])
    simulated = np.asarray(per["traction"])
    predicted = rft_on_bins(per["s"], length, s, np.asarray(e["length_or_area"]),
                            np.asarray(e["traction"]))
    scale_force = np.linalg.norm(result.force)
    scale_profile = np.sum(np.linalg.norm(simulated, axis=1) * length)
    out = {}
    for name, direction in zip(COMPONENTS, (normal_at, tangent_at)):
        t_sim = np.einsum("ij,ij->i", simulated, direction)
        t_rft = np.einsum("ij,ij->i", predicted, direction)
        force_sim = (length * t_sim) @ direction
        force_rft = (length * t_rft) @ direction
        out[name] = {"resultant": float(np.linalg.norm(force_sim - force_rft) / scale_force),
                     "profile": float(np.sum(np.abs(t_sim - t_rft) * length) / scale_profile),
                     "force": force_sim.tolist(), "force_rft": force_rft.tolist()}
    return out


def perimeter_cases(path):
    """(name, result) of every case in ``path`` that has perimeter bins and RFT elements."""
    for by_medium in load_results(path)["sections"].values():
        for rows in by_medium.values():
            for row in rows:
                result = case_result_from_dict(row)
                if result.whole.perimeter is not None and result.rft is not None \
                        and result.rft.elements:
                    yield result.name, result


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", nargs="+", help="checker results.json files with RFT")
    args = parser.parse_args(argv)
    print(f"{'case':18s} {'RFT error':>9s}   resultant miss (normal / tangential)   "
          "profile miss (normal / tangential)")
    for path in args.results:
        print(path)
        for name, result in perimeter_cases(path):
            a = perimeter_agreement(result)
            n_res, t_res, n_pro, t_pro = (100 * a[c][m] for m in ("resultant", "profile")
                                          for c in COMPONENTS)
            print(f"{name:18s} {100 * result.rft_error:8.1f} %   {n_res:6.1f} % / {t_res:5.1f} %"
                  f"                  {n_pro:6.1f} % / {t_pro:5.1f} %")


if __name__ == "__main__":
    main()
