"""An RFP table against the Li 2013 generic fit: scale, shape difference and zero contours.

Li's generic fit is normalised to alpha_z(0, pi/2) = 1, so a table is compared with it after
dividing by its own zeta = alpha_z(0, pi/2) (:func:`rft.tables.plot.reference_scale`): only the
shape of the force law is compared, as in the seed paper's Fig. 2. Three figures come out:

* zeta itself (N/m^3), the medium's scale;
* the RMS over the table's done cases of alpha/zeta - Li, per component (dimensionless);
* where the zero contours differ: the cases in which the table and the fit have opposite signs
  (ignoring values within ``sign_tolerance`` of zero, where a sign means nothing), and, along each
  beta row, the gamma at which each component changes sign in the table and in the fit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["LiComparison", "compare_with_li", "zero_crossings"]

COMPONENTS = ("x", "z")


def zero_crossings(values, axis):
    """Where a sampled function changes sign, by linear interpolation between samples.

    Parameters
    ----------
    values : (n,) float
        Samples; NaN (missing) samples are skipped, so a crossing is interpolated between the
        nearest finite samples on either side.
    axis : (n,) float
        Increasing sample positions.

    Returns
    -------
    list of float
        Positions of the sign changes; a sample exactly zero is a crossing when the samples
        around it have opposite signs (or it ends the line next to a nonzero one).
    """
    v, a = np.asarray(values, float), np.asarray(axis, float)
    keep = np.isfinite(v)
    v, a = v[keep], a[keep]
    out = []
    for k in range(v.size - 1):
        left, right = v[k], v[k + 1]
        if left * right < 0:
            out.append(float(a[k] + (a[k + 1] - a[k]) * left / (left - right)))
        elif left == 0.0 and right != 0.0 and (k == 0 or v[k - 1] * right < 0):
            out.append(float(a[k]))
    if v.size > 1 and v[-1] == 0.0 and v[-2] != 0.0:
        out.append(float(a[-1]))
    return out


@dataclass
class LiComparison:
    """A table next to the Li generic fit.

    Attributes
    ----------
    zeta : float
        The table's alpha_z(0, pi/2), N/m^3.
    zeta_source : str
        How zeta was found (stored value, interpolated, or the Fourier fit).
    rms : dict
        ``{"x": ., "z": .}``: RMS of alpha/zeta - Li over the done cases (dimensionless).
    max_abs : dict
        Largest |alpha/zeta - Li| per component.
    sign_differs : dict
        Per component, the (beta, gamma) pairs in degrees where the table and the fit have
        opposite signs and both exceed ``sign_tolerance`` in magnitude.
    crossings : dict
        Per component, a list over beta rows of ``(beta_deg, table_gammas_deg, li_gammas_deg)``:
        the zero crossings along gamma.
    n_points : int
        Done cases compared.
    sign_tolerance : float
    """

    zeta: float
    zeta_source: str
    rms: dict
    max_abs: dict
    sign_differs: dict
    crossings: dict
    n_points: int
    sign_tolerance: float

    def to_dict(self) -> dict:
        """JSON-ready summary."""
        return {"zeta": self.zeta, "zeta_units": "N/m^3", "zeta_source": self.zeta_source,
                "rms": dict(self.rms), "max_abs": dict(self.max_abs),
                "sign_differs": {c: [list(p) for p in v] for c, v in self.sign_differs.items()},
                "crossings": {c: [[b, list(t), list(li)] for b, t, li in rows]
                              for c, rows in self.crossings.items()},
                "n_points": self.n_points, "sign_tolerance": self.sign_tolerance}


def compare_with_li(table, *, sign_tolerance: float = 0.02) -> LiComparison:
    """Compare a table's done cases with the Li 2013 generic fit scaled to the table's zeta.

    Parameters
    ----------
    table : RFPTable or str or path-like
        The table (a file is read without requiring it complete).
    sign_tolerance : float
        |alpha/zeta| below which a sign is not compared (the fit's own accuracy is a few per cent
        of zeta).

    Returns
    -------
    LiComparison

    Raises
    ------
    ValueError
        No done cases, or a zeta that is not a positive number.
    """
    from rft.backends.li2013 import rfp as li_rfp
    from rft.tables.plot import reference_scale
    from rft.tables.schema import DONE, RFPTable, read_table

    if not isinstance(table, RFPTable):
        table = read_table(table)
    done = table.status == DONE
    if not done.any():
        raise ValueError("the table has no done cases to compare")
    zeta, source = reference_scale(table)
    if not (math.isfinite(zeta) and zeta > 0):
        raise ValueError(f"the table's alpha_z(0, 90 deg) is {zeta!r} ({source}); a comparison "
                         f"with the Li fit needs a positive number")
    b, g = np.meshgrid(table.beta, table.gamma, indexing="ij")
    li = np.stack(li_rfp(b, g), axis=-1)
    mine = np.where(done[..., None], table.alpha / zeta, np.nan)
    diff = mine - li
    rms, max_abs, sign_differs, crossings = {}, {}, {}, {}
    beta_deg, gamma_deg = (np.round(np.degrees(a), 9) for a in (table.beta, table.gamma))
    for k, name in enumerate(COMPONENTS):
        d = diff[..., k][done]
        rms[name] = float(np.sqrt(np.mean(d ** 2)))
        max_abs[name] = float(np.abs(d).max())
        opposite = (done & (mine[..., k] * li[..., k] < 0)
                    & (np.abs(mine[..., k]) > sign_tolerance)
                    & (np.abs(li[..., k]) > sign_tolerance))
        sign_differs[name] = [(float(beta_deg[i]), float(gamma_deg[j]))
                              for i, j in np.argwhere(opposite)]
        crossings[name] = [(float(beta_deg[i]), zero_crossings(mine[i, :, k], gamma_deg),
                            zero_crossings(li[i, :, k], gamma_deg))
                           for i in range(table.beta.size)]
    return LiComparison(zeta=float(zeta), zeta_source=source, rms=rms, max_abs=max_abs,
                        sign_differs=sign_differs, crossings=crossings,
                        n_points=int(np.count_nonzero(done)), sign_tolerance=sign_tolerance)
