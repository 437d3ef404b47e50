"""An RFP table against the Li 2013 generic fit: scale, shape difference and zero contours.

Li's generic fit is normalised to alpha_z(0, pi/2) = 1, so a table is compared with it after
dividing by its own zeta = alpha_z(0, pi/2) (:func:`rft.tables.plot.reference_scale`): only the
shape of the force law is compared, as in the seed paper's Fig. 2. What comes out:

* zeta itself (N/m^3), the medium's scale;
* the RMS over the table's done cases of alpha/zeta - Li, per component (dimensionless);
* where the zero contours differ: the cases in which the table and the fit have opposite signs
  (ignoring values within ``sign_tolerance`` of zero, where a sign means nothing), along each
  beta row the gamma at which each component changes sign in the table and in the fit, and the
  contour's offset (table minus Li, degrees of gamma; positive: the table's contour is higher);
* the landmark ratios to zeta, table against Li (:data:`LANDMARKS`): the plate pulled straight
  up, a vertical plate dragged, a horizontal plate dragged (alpha_z(0, 0) is drag-induced lift,
  Li 0.375), a vertical plate pushed edge-on (alpha_z(90, 90), Li 0.13), and alpha_x(0, 90),
  which the mirror symmetry makes zero.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["LiComparison", "compare_with_li", "zero_crossings", "contour_offsets", "LANDMARKS"]

COMPONENTS = ("x", "z")
#: Landmark ratios alpha / zeta: name -> (component index, beta deg, gamma deg).
LANDMARKS = {
    "alpha_z(0, -90)": (1, 0.0, -90.0),    # plate pulled straight up (Li -0.25)
    "alpha_x(90, 0)": (0, 90.0, 0.0),      # vertical plate dragged (Li 0.370)
    "alpha_z(90, 0)": (1, 90.0, 0.0),      # (Li 0.037)
    "alpha_x(0, 0)": (0, 0.0, 0.0),        # horizontal plate dragged (Li 0.136)
    "alpha_z(0, 0)": (1, 0.0, 0.0),        # drag-induced lift (Li 0.375)
    "alpha_z(90, 90)": (1, 90.0, 90.0),    # vertical plate pushed edge-on (Li 0.128)
    "alpha_x(0, 90)": (0, 0.0, 90.0),      # zero by the mirror symmetry
}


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


def contour_offsets(crossings):
    """Offsets of a component's zero contour from Li's, per beta row.

    Parameters
    ----------
    crossings : list of (beta_deg, table_gammas_deg, li_gammas_deg)
        As in :attr:`LiComparison.crossings`.

    Returns
    -------
    list of (float, float)
        ``(beta_deg, offset_deg)``: for each of Li's crossings on a row, the nearest crossing of
        the table on that row minus Li's (positive: the table's contour is higher in gamma).
        Rows where either has no crossing give nothing.
    """
    out = []
    for beta, mine, li in crossings:
        for c in li:
            if mine:
                out.append((beta, float(min(mine, key=lambda t: abs(t - c)) - c)))
    return out


def _at(table, beta_deg, gamma_deg):
    """(alpha (2,), stderr (2,)) at an angle: the stored case on the grid, else bilinear
    (NaN where a neighbouring case is missing)."""
    from rft.tables.schema import DONE

    b, g = math.radians(beta_deg), math.radians(gamma_deg)
    i, j = int(np.argmin(np.abs(table.beta - b))), int(np.argmin(np.abs(table.gamma - g)))
    if abs(table.beta[i] - b) < 1e-9 and abs(table.gamma[j] - g) < 1e-9:
        if table.status[i, j] != DONE:
            return np.full(2, np.nan), np.full(2, np.nan)
        return table.alpha[i, j].copy(), table.stderr[i, j].copy()
    from scipy.interpolate import RegularGridInterpolator

    alpha = RegularGridInterpolator((table.beta, table.gamma), table.alpha)([[b, g]])[0]
    return alpha, np.full(2, np.nan)


def _landmarks(table, zeta):
    """{name: {"table", "stderr", "li"}} of :data:`LANDMARKS`, ratios to zeta."""
    from rft.backends.li2013 import rfp as li_rfp

    out = {}
    for name, (k, beta, gamma) in LANDMARKS.items():
        alpha, stderr = _at(table, beta, gamma)
        li = li_rfp(math.radians(beta), math.radians(gamma))[k]
        out[name] = {"table": float(alpha[k] / zeta), "stderr": float(stderr[k] / zeta),
                     "li": float(li)}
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
    offsets : dict
        Per component, :func:`contour_offsets` of its crossings: ``(beta_deg, offset_deg)``.
    landmarks : dict
        :data:`LANDMARKS` by name: ``{"table": alpha / zeta, "stderr": its standard error / zeta
        (NaN if unknown or interpolated), "li": Li's value}``; NaN where the table has no case.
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
    offsets: dict
    landmarks: dict
    n_points: int
    sign_tolerance: float

    def offset_range(self, component: str = "z"):
        """(min, mean, max) of a component's contour offsets in degrees (NaN if none)."""
        values = [o for _, o in self.offsets[component]]
        if not values:
            return math.nan, math.nan, math.nan
        return min(values), float(np.mean(values)), max(values)

    def to_dict(self) -> dict:
        """JSON-ready summary."""
        return {"zeta": self.zeta, "zeta_units": "N/m^3", "zeta_source": self.zeta_source,
                "rms": dict(self.rms), "max_abs": dict(self.max_abs),
                "sign_differs": {c: [list(p) for p in v] for c, v in self.sign_differs.items()},
                "crossings": {c: [[b, list(t), list(li)] for b, t, li in rows]
                              for c, rows in self.crossings.items()},
                "contour_offsets_deg": {c: [list(p) for p in v] for c, v in self.offsets.items()},
                "contour_offset_range_deg": {c: list(self.offset_range(c)) for c in COMPONENTS},
                "landmarks": {k: dict(v) for k, v in self.landmarks.items()},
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
    from rft.tables.schema import DONE, RFPTable, read_table, require_2d

    if not isinstance(table, RFPTable):
        table = read_table(table)
    require_2d(table, "the comparison with Li's fit")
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
                        offsets={c: contour_offsets(crossings[c]) for c in COMPONENTS},
                        landmarks=_landmarks(table, zeta),
                        n_points=int(np.count_nonzero(done)), sign_tolerance=sign_tolerance)
