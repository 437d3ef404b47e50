"""The one-face table written from per-face solver results (solvers.plasticity.studies.face_table):
which face of each run is the upper one."""

from __future__ import annotations

import json

import numpy as np
import pytest

import rft
from solvers.plasticity.studies import face_table


def _code(b, g):
    return 3 * abs(b) / 90 + (g + 90) / 90


def _face_alpha(size, g):
    """A dissipative alpha of magnitude ``size`` against the motion at gamma ``g`` deg."""
    return size * np.array([np.cos(np.radians(g)), np.sin(np.radians(g))])


def _journal(path):
    """Rows of the 90 deg grid (beta 0, 90 run; -90 is the +90 plate) whose leading face has
    |alpha| = 10 + code and trailing face 20 + code, so that each face is recognisable."""
    rows = []
    for b in (0.0, 90.0):
        for g in (-90.0, 0.0, 90.0):
            lead, trail = _face_alpha(10 + _code(b, g), g), _face_alpha(20 + _code(b, g), g)
            rows.append(dict(beta=b, gamma=g, cells=4, preset="quick",
                             alpha=list(lead + trail), stderr=[1.0, 1.0], wall_time=1.0,
                             faces={"leading": [*lead, 0.1, 0.1],
                                    "trailing": [*trail, 0.1, 0.1]}))
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))


@pytest.mark.parametrize("beta, gamma, upper_leads", [
    (0, 90, False),    # pushed down: the lower face leads
    (0, -90, True),    # pulled up: the upper face leads
    (0, 0, True),      # along itself: the tie goes to the upper face, as in plate_geometry
    (90, 0, False),    # vertical plate dragged +x: its upper face (normal -x) trails
    (-90, 0, True),    # the same plate named at -90: its upper face (normal +x) leads
])
def test_the_upper_face_is_the_face_with_normal_minus_sin_beta_cos_beta(tmp_path, beta, gamma,
                                                                        upper_leads):
    journal, table = tmp_path / "j.jsonl", tmp_path / "t.h5"
    _journal(journal)
    face_table.write_table(90.0, journal, table)
    law = rft.get_backend("table", path=table)
    assert law.one_face
    b, g = np.radians(beta), np.radians(gamma)
    up, down = np.array(law.rfp(b, g, face="upper")), np.array(law.rfp(b, g, face="lower"))
    lead = _face_alpha(10 + _code(beta, gamma), gamma)
    trail = _face_alpha(20 + _code(beta, gamma), gamma)
    np.testing.assert_allclose(up, lead if upper_leads else trail, atol=1e-12)
    np.testing.assert_allclose(down, trail if upper_leads else lead, atol=1e-12)
    np.testing.assert_allclose(np.array(law.rfp(b, g)), lead + trail, atol=1e-12)


def test_a_journal_of_another_flip_fraction_is_not_resumed(tmp_path):
    """The FLIP fraction sets the drag (NOTES.md, session 10): a journal made before the change
    (its rows name none: 0.99) is refused before any case runs, not topped up with new runs."""
    journal = tmp_path / "legacy.jsonl"
    _journal(journal)
    with pytest.raises(SystemExit, match="FLIP fraction"):
        face_table.run(90, journal, workers=1, cells=4, preset="quick")
