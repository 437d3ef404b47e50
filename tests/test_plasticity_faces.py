"""The force of each face of a table plate (solvers.plasticity.faces)."""

from __future__ import annotations

import numpy as np
import pytest

from solvers.plasticity import case, rfp
from solvers.plasticity.faces import FaceSensor

TINY = dict(length=0.04, depth=0.06, cells_per_length=4, travel=0.3, preset="quick",
            ppc=1, threads=1, n_batches=4)


def test_the_faces_share_the_plate_force_exactly_every_step(monkeypatch):
    """Leading + trailing = the plate's force at every step of the motion (the own field's
    part and the second field's part of each node's force, given to a side each)."""
    checked = []

    class Checked(FaceSensor):
        def _record(self):
            super()._record()
            leading, trailing = self._force[-1]
            total = self.sim.part_force[0]
            assert np.allclose(leading + trailing, total, rtol=1e-12,
                               atol=1e-12 * np.abs(total).max())
            checked.append(np.abs(leading).max() > 0 and np.abs(trailing).max() > 0)

    monkeypatch.setattr(case, "FaceSensor", Checked)
    r = rfp(np.radians(30.0), np.radians(45.0), **TINY)
    assert len(checked) > 50 and np.mean(checked) > 0.5  # both faces touched most steps
    lead, trail = r.metadata["faces"]["leading"], r.metadata["faces"]["trailing"]
    # the static parts cancel between the faces: their alphas add up to the plate's (the
    # plate's is sampled every 10th step, the faces' every step: within the noise)
    for k, total, err in ((0, r.alpha_x, r.stderr_x), (1, r.alpha_z, r.stderr_z)):
        assert lead[k] + trail[k] == pytest.approx(total, abs=3 * err + 0.02 * abs(total))


def test_a_plate_pushed_down_is_held_up_by_its_lower_face():
    r = rfp(0.0, np.radians(90.0), **TINY)
    lead, trail = r.metadata["faces"]["leading"], r.metadata["faces"]["trailing"]
    assert lead[1] > 0.8 * r.alpha_z > 0  # the lower face leads and carries the force
    assert abs(trail[1]) < 0.2 * r.alpha_z


def test_the_node_contact_has_no_faces_to_tell_apart():
    with pytest.raises(ValueError, match="field contact"):
        class Sim:
            contact_model = "node"
        FaceSensor(Sim(), (0.0, 1.0), 0.04)
