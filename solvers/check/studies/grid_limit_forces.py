"""The checker's direct forces at several grid spacings, extrapolated to zero spacing.

RFT from a grid-limit table (``rft tables grid-limit``) is the continuum model's prediction at
zero grid spacing; the direct simulations it is checked against converge in dx too. This fits
``F = F_0 + b dx^p`` to each force component of each case run at two or more spacings (weighted
least squares with the runs' standard errors, :func:`rft.tables.grid_limit.fit_line` in
``dx^p``), prints the forces and the fit, and writes a checker report whose direct forces are
the ``F_0`` (the parts' too), with the RFT of a table at the finest run's pose. With three
spacings the fit's chi-square (one degree of freedom) tests the model, and the printed ratio
``(F_1 - F_2) / (F_2 - F_3)`` of successive changes says the order: for spacings h, 2h/3, h/2
(8, 12, 16 cells) it is 2 at first order and 2.86 at second.

Run (from the repository root)::

    python -m solvers.check.studies.grid_limit_forces RUN_8/results.json RUN_12/results.json \\
        RUN_16/results.json --order 1 --table TABLE.h5 [--method cubic] --report DIR

Inputs may be journals (``cases.jsonl``), and one spacing may come in several files (a run per
shape); a case is extrapolated from every spacing it was run at, and left out (said so) if run at
one only.
"""

from __future__ import annotations

import argparse
import copy

import numpy as np

from rft.tables.grid_limit import fit_line
from solvers.check.studies.rescore_rft import load_results, rft_at_pose
from solvers.check.types import case_result_from_dict

# Force arrays of a case dict that are extrapolated, with their standard errors.
_FORCES = (("part_forces_in_whole", "stderr_whole"), ("part_forces_alone", "stderr_alone"))


def _granular_cases(path):
    """{(group, name): case dict} of a checker run's granular cases."""
    data = load_results(path)
    return {(group, r["name"]): r for group, by_medium in data["sections"].items()
            for r in by_medium.get("granular", [])}


def extrapolate_case(runs, order=1):
    """One case's dicts at several spacings -> the finest's dict with forces at dx -> 0.

    Parameters
    ----------
    runs : list of dict
        The case's result dicts (``CaseResult.as_dict``), each with ``simulation_meta["dx"]``.
    order : float
        The power p of ``F = F_0 + b dx^p``.

    Returns
    -------
    dict
        The finest run's dict with every part force replaced by ``F_0`` and its error by the
        intercept's, ``force`` and ``force_parts`` summed again, the perimeter dropped (it is
        the finest run's, not extrapolated), and ``simulation_meta["grid_limit"]`` holding the
        spacings, the forces at each, the order and the chi-square per component of the whole
        (summed over its parts; None for two spacings).
    """
    dx = np.array([r["simulation_meta"]["dx"] for r in runs], dtype=float)
    if len(np.unique(dx)) != len(dx) or len(dx) < 2:
        raise ValueError(f"{runs[0]['name']}: needs two or more distinct spacings, got {dx}")
    finest = copy.deepcopy(runs[int(np.argmin(dx))])
    x = dx ** order
    chi2 = None
    for forces, errors in _FORCES:
        values = np.array([r[forces] for r in runs], dtype=float)  # (runs, parts, D)
        sigma = np.array([r[errors] for r in runs], dtype=float)
        sigma = np.where(sigma > 0, sigma, 1e-12 * np.abs(values).max())
        fits = [[fit_line(x, values[:, p, c], sigma[:, p, c]) for c in range(values.shape[2])]
                for p in range(values.shape[1])]
        finest[forces] = [[f[0] for f in part] for part in fits]
        finest[errors] = [[f[1] for f in part] for part in fits]
        if forces == "part_forces_in_whole":
            chi2 = [sum(part[c][3] for part in fits) for c in range(values.shape[2])]
    finest["force"] = np.sum(finest["part_forces_in_whole"], axis=0).tolist()
    finest["force_parts"] = np.sum(finest["part_forces_alone"], axis=0).tolist()
    finest.pop("perimeter", None)
    finest["simulation_meta"]["grid_limit"] = {
        "dx": dx.tolist(), "order": order, "force": [r["force"] for r in runs],
        "chi2": chi2 if len(dx) > 2 else None}
    return finest


def main(argv=None):
    import rft
    from solvers.check.report import write_report

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", nargs="+", help="results.json (or cases.jsonl) of each run")
    ap.add_argument("--order", type=float, default=1.0, help="p of F = F_0 + b dx^p")
    ap.add_argument("--table", required=True, help="RFP table for the RFT predictions")
    ap.add_argument("--method", choices=("linear", "cubic"), default="linear")
    ap.add_argument("--report", required=True, help="folder for the report")
    a = ap.parse_args(argv)
    if len(a.results) < 2:
        ap.error("give runs at two or more grid spacings")
    by_case = {}  # (group, name) -> the case's dicts from every input (any input, any spacing)
    for path in a.results:
        for key, case in _granular_cases(path).items():
            by_case.setdefault(key, []).append(case)
    spacings = {k: {c["simulation_meta"]["dx"] for c in v} for k, v in by_case.items()}
    left = sorted(name for (_, name), dx in spacings.items() if len(dx) < 2)
    if left:
        print(f"left out (run at one spacing only): {', '.join(left)}")
    keys = [k for k in by_case if len(spacings[k]) >= 2]
    backend = rft.get_backend("table", path=a.table, method=a.method)
    sections = {}
    for group, name in keys:
        case = extrapolate_case(by_case[(group, name)], a.order)
        meta = case["simulation_meta"]["grid_limit"]
        f = np.array(meta["force"])
        ratio = ((f[0] - f[1]) / (f[1] - f[2])).round(2).tolist() if len(f) == 3 else None
        print(f"{name}: F at dx {meta['dx']} = {f.round(1).tolist()} -> {np.round(case['force'], 1)}"
              f" (chi2 {np.round(meta['chi2'], 2).tolist() if meta['chi2'] else '-'}, ratio of "
              f"changes {ratio})")
        result = case_result_from_dict(case)
        result.rft = rft_at_pose(result, backend)
        sections.setdefault(group, {}).setdefault("granular", []).append(result)
    notes = (f"Direct forces extrapolated to zero grid spacing (F = F_0 + b dx^{a.order:g}, "
             f"weighted least squares) from {', '.join(f'`{p}`' for p in a.results)}; RFT from "
             f"`{a.table}` ({a.method} interpolation) at the finest run's mean pose. Perimeter "
             f"tractions are not extrapolated and not shown.")
    paths = write_report(sections, a.report, title="RFT check against grid-limit direct forces",
                         notes=notes)
    print(f"wrote {paths['markdown']} and {paths['json']}")


if __name__ == "__main__":
    main()
