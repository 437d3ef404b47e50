"""Pictures of a run: flow field (speed contours with velocity arrows, like the seed's Fig. 1) and
density field (open vs dense, like its Fig. S2). matplotlib is imported only when these are called.
"""

import numpy as np


def _mpl():
    try:
        import matplotlib
        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("plots need matplotlib: pip install 'granular-rft[plot]'") from exc
    return plt


def _as_snapshot(obj):
    return obj.snapshot() if hasattr(obj, "snapshot") else obj


def _outline(ax, snap, **kw):
    for X, Z, d in snap.intruders:
        ax.contourf(X, Z, d, levels=[-1e9, 0.0], colors=kw.get("fill", "0.35"), zorder=3)
        ax.contour(X, Z, d, levels=[0.0], colors="k", linewidths=0.8, zorder=4)


def _finish(fig, ax, snap, path, title):
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    ax.set_title(title)
    pts = snap.points
    pad = 0.02 * (pts[:, 0].max() - pts[:, 0].min())
    ax.set_xlim(pts[:, 0].min() - pad, pts[:, 0].max() + pad)
    ax.set_ylim(pts[:, 1].min() - pad, pts[:, 1].max() + 4 * pad)
    if path is not None:
        fig.savefig(path, dpi=130, bbox_inches="tight")
    return fig


def plot_flow(run, path=None, *, arrow_every=2, ax=None, title=None):
    """Speed contours with velocity arrows.

    Parameters
    ----------
    run : Simulation or Snapshot
    path : str or None
        PNG to write.
    arrow_every : int
        One arrow per this many grid nodes in each direction.

    Returns
    -------
    matplotlib Figure
    """
    plt = _mpl()
    snap = _as_snapshot(run)
    fig, ax = (plt.subplots(figsize=(8, 4.5)) if ax is None else (ax.figure, ax))
    X, Z = np.meshgrid(snap.node_x, snap.node_z, indexing="ij")
    speed = np.ma.masked_invalid(snap.speed)
    vmax = np.nanpercentile(snap.speed, 99.5) if np.isfinite(snap.speed).any() else 1.0
    cs = ax.contourf(X, Z, speed, levels=np.linspace(0, max(vmax, 1e-12), 21), cmap="viridis", extend="max")
    fig.colorbar(cs, ax=ax, label="speed (m/s)", shrink=0.8)
    s = slice(None, None, arrow_every)
    u = np.ma.masked_invalid(snap.velocity[s, s, 0])
    w = np.ma.masked_invalid(snap.velocity[s, s, 1])
    ax.quiver(X[s, s], Z[s, s], u, w, color="w", scale=vmax * 40 if vmax > 0 else None, width=0.0022, zorder=2)
    _outline(ax, snap)
    return _finish(fig, ax, snap, path, title or f"flow field, t = {snap.time:.3f} s")


def plot_density(run, path=None, *, ax=None, title=None, open_floor=0.99):
    """Density field rho / rho_c on the grid: open (rho < rho_c, red) vs dense (blue).

    The grid density is the kernel-weighted point mass over the kernel-weighted point volume, so
    partly filled nodes at the free surface read the local density, not a low one.
    ``open_floor`` (fraction of rho_c) is the bottom of the colour scale.
    """
    plt = _mpl()
    from matplotlib.colors import TwoSlopeNorm
    snap = _as_snapshot(run)
    fig, ax = (plt.subplots(figsize=(8, 4.5)) if ax is None else (ax.figure, ax))
    X, Z = np.meshgrid(snap.node_x, snap.node_z, indexing="ij")
    r = np.ma.masked_invalid(snap.density / snap.rho_c)
    top = 1.0 + 0.2 * (1.0 - open_floor)
    pm = ax.pcolormesh(X, Z, np.clip(r, open_floor, top), cmap="RdBu", shading="nearest",
                       norm=TwoSlopeNorm(vcenter=1.0, vmin=open_floor, vmax=top))
    fig.colorbar(pm, ax=ax, label="rho / rho_c", shrink=0.8)
    _outline(ax, snap)
    n_open = int(np.sum(snap.point_density < snap.rho_c))
    return _finish(fig, ax, snap, path,
                   title or f"open (rho < rho_c, red; {n_open} points) vs dense (blue), t = {snap.time:.3f} s")


def plot_force_history(result, path=None, ax=None):
    """alpha_x and alpha_z of an :class:`RFPResult` against travel, with the steady window."""
    plt = _mpl()
    fig, ax = (plt.subplots(figsize=(6, 3.5)) if ax is None else (ax.figure, ax))
    h = result.history
    L = result.metadata["length"]
    ax.plot(h["travel"] / L, h["alpha_x"] / 1e6, label="alpha_x")
    ax.plot(h["travel"] / L, h["alpha_z"] / 1e6, label="alpha_z")
    ax.axvspan(result.window[0] / L, result.window[1] / L, color="0.9", zorder=0, label="steady window")
    for v, e in ((result.alpha_x, result.stderr_x), (result.alpha_z, result.stderr_z)):
        ax.axhline(v / 1e6, color="k", lw=0.6)
    ax.set_xlabel("travel / L")
    ax.set_ylabel("alpha (N/cm^3)")
    ax.legend(fontsize=8)
    if path is not None:
        fig.savefig(path, dpi=130, bbox_inches="tight")
    return fig
