"""Each built-in law says what it is, where it comes from and when to use it (``rft backends``),
and the numbers the guidance quotes are what the code computes."""

import re

import numpy as np
import pytest

import rft
from rft.backends import _lookup
from rft.cli import main
from rft.pose import rotation_about_y
from rft.shapes import plate

SOURCES = {"li2013": "Science 339:1408", "rft3d": "PNAS 120:e2214017120",
           "dynamic": "Sci. Adv. 7:eabe0631", "table": "plane-strain plasticity solver"}


@pytest.mark.parametrize("name", sorted(SOURCES))
def test_guidance_says_what_where_when(name):
    guidance = _lookup(name).guidance
    assert guidance.startswith("What: ") and " When: " in guidance
    assert SOURCES[name] in guidance


def test_rft_backends_prints_the_guidance(capsys):
    assert main(["backends"]) == 0
    out = capsys.readouterr().out
    for name in SOURCES:
        assert re.search(rf"^{name} +\S", out, re.M)
    assert out.count("What: ") == len(SOURCES) and "PNAS 120:e2214017120" in out


@pytest.mark.parametrize("name, quoted", [("glass_beads_lp", ("0.49", "0.68", "1.2")),
                                          ("glass_beads_lp_grid_limit", ("0.45", "0.63", "0.98")),
                                          ("glass_beads_lp_grid_limit_faces",
                                           ("0.45", "0.63", "0.98")),
                                          ("glass_beads_lp_3d_4cells", ("1.05", "1.60", "4.4")),
                                          ("glass_beads_lp_3d_6cells", ("0.85", "1.36", "2.7"))])
def test_table_against_rft3d_ratios_quoted_are_measured(name, quoted):
    """The table's guidance quotes, for each shipped table, its force on a thin 5 cm square
    plate 5 cm deep over rft3d's: pushed down flat, pushed sideways standing, dragged flat."""
    table = rft.get_backend("table", name=name)
    rft3d = rft.get_backend("rft3d", mu=0.38, rho_c=1638.0)
    body = rft.Body(plate(0.05, 0.05, 0.001))
    motions = [(None, (0, 0, -0.01), 2), (rotation_about_y(np.pi / 2), (0.01, 0, 0), 0),
               (None, (0.01, 0, 0), 0)]
    for quoted, (rotation, velocity, axis) in zip(quoted, motions):
        forces = [rft.wrench(body, law, position=(0, 0, -0.05), rotation=rotation,
                             velocity=velocity).force[axis] for law in (table, rft3d)]
        half_unit = 0.5 * 10.0 ** -len(quoted.split(".")[1])  # the quoted digits, rounded
        assert abs(forces[0] / forces[1] - float(quoted)) <= half_unit, (quoted, forces)
        assert quoted in table.guidance
