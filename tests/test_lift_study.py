"""solvers.plasticity.studies.lift: the drag-induced lift study.

Its committed results file holds every run, so the study resumes without simulating; the tests
check that it does, that its table is the one solvers/plasticity/NOTES.md quotes (session 11),
and that a variant changes only what its label says.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

from solvers.plasticity.studies import lift

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "solvers/plasticity/studies/results/lift_flip_session10.jsonl"


def _printed_rows(capsys, tmp_path, only):
    out = tmp_path / "lift.jsonl"
    shutil.copy(RESULTS, out)
    before = out.read_text()
    lift.main(["--out", str(out), "--only", only])
    assert out.read_text() == before, "a recorded run was simulated again"
    text = capsys.readouterr().out
    assert "running" not in text
    return {label: line for label in only.split(",") for line in text.splitlines()
            if line.startswith(label)}


def _notes_row(label):
    """(drag / zeta, lift / zeta) of one variant in NOTES.md's session-11 table."""
    notes = (ROOT / "solvers/plasticity/NOTES.md").read_text()
    # that table only: other tables of NOTES.md have rows such as "16 cells" too
    table = notes[notes.index("| variant | alpha_x(0, 0) |"):]
    row = re.search(rf"^\| {re.escape(label)} \|(.*)$", table, flags=re.M).group(1)
    cells = [c.strip() for c in row.split("|") if c.strip()]
    return tuple(float(c.split("+-")[0]) for c in cells[3:5])


@pytest.mark.parametrize("label", ["reference (8 cells)", "Coulomb mu_w = 0.4", "16 cells",
                                   "depth d/L = 4", "bed room x 2"])
def test_the_committed_runs_give_the_notes_table(capsys, tmp_path, label):
    line = _printed_rows(capsys, tmp_path, label)[label]
    ratios = [float(x) for x in re.findall(r"(-?\d+\.\d+) \+-", line)]
    assert tuple(round(r, 3) for r in ratios) == _notes_row(label)


def test_each_variant_differs_from_the_reference_only_in_its_own_settings():
    reference = lift.runs_of(lift.VARIANTS["reference (8 cells)"])
    for label, changes in lift.VARIANTS.items():
        for ref, run in zip(reference, lift.runs_of(changes), strict=True):
            differ = {k for k in set(ref) | set(run) if ref.get(k) != run.get(k)}
            assert differ == set(changes), label
            assert (run["beta_deg"], run["gamma_deg"]) == (ref["beta_deg"], ref["gamma_deg"])


def test_an_unknown_variant_is_refused_by_name(tmp_path):
    with pytest.raises(SystemExit, match="unknown variants.*'thickness 0.5 L'"):
        lift.main(["--out", str(tmp_path / "x.jsonl"), "--only", "thickness 0.5 L"])
