"""Pictures of an RFP table: alpha_x and alpha_z over (beta, gamma) next to the Li 2013 fit.

The layout follows the seed paper's Fig. 2: one map per component, zero contours drawn, the
table on the top row and Li's generic fit on the bottom row, scaled to the table's own
alpha_z(0, pi/2) so that only the shape is compared. Shown in N/cm^3 (1 N/cm^3 = 1e6 N/m^3), the
unit of the literature plots. Pending and failed cases are left blank.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

__all__ = ["plot_table", "reference_scale"]

N_PER_CM3 = 1e6  # N/m^3 in one N/cm^3


def reference_scale(table) -> tuple[float, str]:
    """The table's alpha_z(0, pi/2) (N/m^3) and how it was found.

    The stored value when (0, pi/2) is a done grid point, else bilinear interpolation, else
    (missing cases there) the Fourier fit's zeta.
    """
    from rft.tables.fit import fit_fourier
    from rft.tables.schema import DONE

    b, g = np.abs(table.beta), np.abs(table.gamma - math.pi / 2)
    i, j = int(np.argmin(b)), int(np.argmin(g))
    if b[i] < 1e-9 and g[j] < 1e-9 and table.status[i, j] == DONE:
        return float(table.alpha[i, j, 1]), "table value at (0, 90) deg"
    from scipy.interpolate import RegularGridInterpolator

    value = float(RegularGridInterpolator((table.beta, table.gamma), table.alpha[..., 1])(
        [[0.0, math.pi / 2]])[0])
    if math.isfinite(value):
        return value, "table interpolated at (0, 90) deg"
    return fit_fourier(table).zeta, "Fourier fit of the table at (0, 90) deg"


def plot_table(table, out=None, *, dpi=150, title=None):
    """Maps of alpha_x and alpha_z of a table beside the scaled Li generic fit.

    Parameters
    ----------
    table : RFPTable or str or path-like
        The table (a file is read without requiring it complete).
    out : str or path-like, optional
        Image file to write (format from the suffix).
    dpi : int
        Resolution of the written image.
    title : str, optional
        Figure title; default names the file and the medium.

    Returns
    -------
    matplotlib.figure.Figure
    """
    try:
        import matplotlib

        if out is not None:
            matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt
        from matplotlib.colors import TwoSlopeNorm
    except ImportError as err:  # optional extra
        raise ImportError("plotting tables needs matplotlib: pip install "
                          "'granular-rft[plot]'") from err
    from rft.backends.li2013 import rfp as li_rfp
    from rft.tables.schema import DONE, RFPTable, read_table, require_2d

    if not isinstance(table, RFPTable):
        table = read_table(table)
    require_2d(table, "the table maps")
    scale, how = reference_scale(table)
    b_deg, g_deg = np.degrees(table.beta), np.degrees(table.gamma)
    values = np.where((table.status == DONE)[..., None], table.alpha, np.nan) / N_PER_CM3
    fine_b, fine_g = np.linspace(-90, 90, 181), np.linspace(-90, 90, 181)
    li_x, li_z = li_rfp(*np.meshgrid(np.radians(fine_b), np.radians(fine_g), indexing="ij"))
    li = np.stack([li_x, li_z], axis=-1) * scale / N_PER_CM3

    fig, axes = plt.subplots(2, 2, figsize=(10, 8.4), sharex=True, sharey=True,
                             constrained_layout=True)
    rows = ((b_deg, g_deg, values, "table"), (fine_b, fine_g, li, "Li 2013 generic x zeta"))
    for c, label in enumerate(("alpha_x", "alpha_z")):
        both = np.concatenate([values[..., c][np.isfinite(values[..., c])], li[..., c].ravel()])
        low, high = min(both.min(), -1e-12), max(both.max(), 1e-12)
        norm = TwoSlopeNorm(vmin=low, vcenter=0.0, vmax=high)
        levels = np.unique(np.r_[np.linspace(low, 0, 9), np.linspace(0, high, 13)])
        for r, (x, y, data, name) in enumerate(rows):
            ax = axes[r, c]
            z = np.ma.masked_invalid(data[..., c].T)  # rows of the image are gamma
            filled = ax.contourf(x, y, z, levels=levels, norm=norm, cmap="RdBu_r", extend="both")
            if np.nanmin(data[..., c]) < 0 < np.nanmax(data[..., c]):
                ax.contour(x, y, z, levels=[0.0], colors="k", linewidths=1.5)
            if r == 0:
                missing = np.argwhere(table.status != DONE)
                if len(missing):
                    ax.plot(b_deg[missing[:, 0]], g_deg[missing[:, 1]], "x", color="0.3",
                            ms=5, label="pending/failed")
                    ax.legend(loc="lower right", fontsize=8)
            ax.set_title(f"{label}: {name}")
            ax.set_xticks(np.arange(-90, 91, 45))
            ax.set_yticks(np.arange(-90, 91, 45))
            if r == 1:
                ax.set_xlabel("beta (deg)")
            if c == 0:
                ax.set_ylabel("gamma (deg)")
        fig.colorbar(filled, ax=axes[:, c], label=f"{label} (N/cm^3)", shrink=0.9)
    medium = table.medium
    name = Path(table.path).name if table.path else "RFP table"
    fig.suptitle(title or (f"{name}: mu_c = {medium['mu_c']:g}, rho_c = "
                           f"{medium['rho_c']:g} kg/m^3; zeta = {scale / N_PER_CM3:.4g} N/cm^3 "
                           f"({how}); black: zero contour"), fontsize=10)
    if out is not None:
        fig.savefig(out, dpi=dpi)
    return fig
