"""Re-evaluate the granular RFT predictions of a checker run with another RFP table.

Plane-strain runs (medium ``granular``) take a plane-strain table; 3D runs (``granular3d``, the
seed's 3D V) a 3D one.

The direct simulations (the expensive part) are kept; only ``F_RFT`` changes, evaluated at the
same poses (each case's mean position over its averaging window). Use it to see how the RFT
error depends on the table's resolution without rerunning the MPM.

Run::

    python -m solvers.check.studies.rescore_rft RESULTS.json --table TABLE.h5 --report DIR

``RESULTS`` may also be a run's journal (``cases.jsonl``), for a run still going: the cases
finished so far are rescored.
"""

from __future__ import annotations

import argparse
import json

from solvers.check import cases
from solvers.check.media import GranularMedium3D
from solvers.check.report import write_report
from solvers.check.strip import plane_strain_rft
from solvers.check.types import case_result_from_dict


def rebuild_case(parameters):
    """The checker case a result was made from (from its parameters): plane strain, or the
    3D V (whose parameters name its alignment)."""
    p = parameters
    if p["shape"] == "V" and "alignment" in p:
        return cases.v_3d(p["v_angle_deg"], p["phi_deg"], p["alignment"], n=p["n"],
                          side=p["side_m"], depth=p["depth_m"])
    if p["shape"] == "circle":
        return cases.circle(p["radius_m"], p["depth_m"], p["direction_deg"])
    if p["shape"] == "diamond":
        return cases.diamond(p["half_diagonal_m"], p["depth_m"], p["direction_deg"])
    if p["shape"] == "V":
        return cases.plane_v(p["v_angle_deg"], p["phi_deg"], p["length_m"], p["thickness_m"],
                             p["depth_m"])
    raise ValueError(f"cannot rebuild a {p['shape']!r} case")


def _group(parameters):
    """The report section of a journal entry (the checker CLI's group names)."""
    if parameters["shape"] != "V":
        return parameters["shape"]
    angle = parameters["v_angle_deg"]
    return "flat 180 deg" if angle == 180 else f"V {angle:g} deg"


def load_results(path):
    """{"sections": {group: {medium: [case dicts]}}, "notes": str} of a results.json, or built
    from a journal (JSON lines of {"settings", "result"}, the last entry of a case winning)."""
    if not str(path).endswith(".jsonl"):
        with open(path) as handle:
            return json.load(handle)
    cases_by_key = {}
    with open(path) as handle:
        for line in handle:
            if line.strip():
                r = json.loads(line)["result"]
                cases_by_key[(r["medium"], r["name"])] = r
    sections = {}
    for (medium, _), r in cases_by_key.items():
        sections.setdefault(_group(r["parameters"]), {}).setdefault(medium, []).append(r)
    return {"sections": sections, "notes": f"cases from the journal {path}"}


def rft_at_pose(result, backend):
    """The RFT prediction of ``backend`` for a granular case result, at the pose its direct
    simulation averaged over (the case rebuilt from its parameters; its own velocity)."""
    case = rebuild_case(result.parameters)
    motion = result.motion.moved_to(result.whole.position)
    if motion.dimension == 3:
        return GranularMedium3D(backend=backend).rft_prediction(case.parts, motion)
    return plane_strain_rft([q.geometry for q in case.parts], motion, backend)


def rescore(results_file, backend):
    """Sections of ``results_file`` with the granular RFT predictions recomputed."""
    data = load_results(results_file)
    sections = {}
    for group, by_medium in data["sections"].items():
        for medium, rows in by_medium.items():
            results = [case_result_from_dict(r) for r in rows]
            if medium in ("granular", "granular3d"):
                for r in results:
                    r.rft = rft_at_pose(r, backend)
            sections.setdefault(group, {})[medium] = results
    return sections, data.get("notes", "")


def main(argv=None):
    import rft

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", help="results.json of a checker run, or its cases.jsonl")
    parser.add_argument("--table", required=True, help="RFP table for the new RFT predictions")
    parser.add_argument("--report", required=True, help="folder for the new report")
    parser.add_argument("--allow-incomplete", action="store_true",
                        help="accept a table with pending cases (a lookup that needs one fails)")
    parser.add_argument("--method", choices=("linear", "cubic"), default="linear",
                        help="the table's interpolation between grid angles (rft.backends.table)")
    args = parser.parse_args(argv)
    sections, notes = rescore(args.results, rft.get_backend("table", path=args.table,
                                                           method=args.method,
                                                           allow_incomplete=args.allow_incomplete))
    notes = (f"RFT rescored with table `{args.table}` ({args.method} interpolation; direct "
             f"simulations from `{args.results}`). Original run: {notes}")
    paths = write_report(sections, args.report, notes=notes)
    print(f"wrote {paths['markdown']}, {paths['json']} and {len(paths['plots'])} plots")


if __name__ == "__main__":
    main()
