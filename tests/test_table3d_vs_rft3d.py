"""The case-by-case comparison of a 3D table with rft3d (solvers.plasticity.studies.table3d_vs_rft3d)."""

import numpy as np
import pytest

from _table_helpers import MEDIUM, rft3d_values
from rft.tables.schema import angle_grid, psi_grid, write_table
from solvers.plasticity.studies.table3d_vs_rft3d import compare, main, summary


def _table(path, values, beta, gamma, psi):
    write_table(path, beta, gamma, values, medium=MEDIUM, psi=psi, settings={"source": "test"},
                case_function="tests")


def test_a_scaled_rft3d_table_has_rft3d_shape_and_one_changed_case_is_named(tmp_path, capsys):
    """Twice rft3d's law has rft3d's shape (differences 0 in units of each zeta, the ratio of
    the zetas 2); raise one case's alpha_y by 0.1 of the table's zeta and the summary names that
    case, with the RMS of one 0.1 among the cases."""
    beta, gamma = angle_grid(45.0, 45.0)
    psi = psi_grid(45.0)
    values = 2.0 * rft3d_values(beta, gamma, psi)
    path = tmp_path / "t.h5"
    _table(path, values, beta, gamma, psi)
    rows, zeta = compare(path)
    assert len(rows) == values[..., 0].size
    assert zeta["table"] == pytest.approx(2.0 * zeta["rft3d"], rel=1e-12)
    rms, _ = summary(rows)
    np.testing.assert_allclose(rms, 0.0, atol=1e-12)

    i, j, k = 3, 1, 2  # (45, -45, 90) deg
    values[i, j, k, 1] += 0.1 * zeta["table"]
    path = tmp_path / "changed.h5"
    _table(path, values, beta, gamma, psi)
    rows, _ = compare(path)
    rms, worst = summary(rows)
    assert rms[1] == pytest.approx(0.1 / np.sqrt(len(rows)), rel=1e-9)
    assert (worst[1]["beta"], worst[1]["gamma"], worst[1]["psi"]) == pytest.approx((45, -45, 90))
    main([str(path)])
    assert "alpha_y: RMS" in capsys.readouterr().out


def test_a_2d_table_is_refused(tmp_path):
    from _table_helpers import li_table

    li_table(tmp_path / "flat.h5", step=45.0)
    with pytest.raises(ValueError, match="not a 3D table"):
        compare(tmp_path / "flat.h5")
