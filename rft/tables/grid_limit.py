"""Tables made at several grid spacings, extrapolated to zero spacing.

A plasticity table converges in the solver's grid spacing ``h = length / cells_per_length``,
slowly for the plates moving along themselves (the contact acts about a cell from the plate, so
an edge-on plate meets the grains with a blunt end of width O(h)). Bodies have no such ends, and
their direct simulations converge faster, so a table at one resolution carries its plates'
O(h) error into RFT. :func:`grid_limit` fits ``alpha = alpha_0 + b h`` to each (beta, gamma,
component) of tables that differ only in their resolution, by least squares weighted with their
standard errors, and returns ``alpha_0`` as a table of the same schema. With three or more
resolutions the fit's chi-square (one value per entry, in ``extra["grid_limit_chi2"]``) tests
the first-order model.
"""

from __future__ import annotations

import datetime
import json
from dataclasses import replace

import numpy as np

from rft.tables.schema import DONE, PENDING, RFPTable, TableError, read_table

__all__ = ["grid_limit", "grid_limit_file", "grid_spacing", "fit_line"]

# Settings that may differ between the tables of one extrapolation.
_FREE_SETTINGS = ("cells_per_length",)


def grid_spacing(table: RFPTable) -> float:
    """The table's grid spacing, its plate length / cells per length (m).

    Raises
    ------
    TableError
        The settings do not record both.
    """
    s = table.settings
    if s.get("length") is None or s.get("cells_per_length") is None:
        raise TableError(f"{table.path or 'table'}: settings record no plate length and cells "
                         "per length, so its grid spacing is unknown")
    return float(s["length"]) / float(s["cells_per_length"])


def _check_alike(tables):
    first = tables[0]
    for t in tables[1:]:
        name = t.path or "a table"
        if first.psi is not None or t.psi is not None:
            raise TableError("grid_limit takes 2D tables only")
        if not (np.array_equal(first.beta, t.beta) and np.array_equal(first.gamma, t.gamma)):
            raise TableError(f"{name}: its (beta, gamma) grid differs from {first.path}'s")
        if first.medium != t.medium:
            raise TableError(f"{name}: medium {t.medium} differs from {first.medium}")
        keys = (set(first.settings) | set(t.settings)) - set(_FREE_SETTINGS)
        differ = sorted(k for k in keys if first.settings.get(k) != t.settings.get(k))
        if differ:
            raise TableError(f"{name}: settings {differ} differ from {first.path}'s; the tables "
                             "of one extrapolation may differ only in cells_per_length")


def fit_line(h, a, s):
    """Weighted least-squares line a = a0 + b h through points with standard errors ``s``:
    (a0, its standard error, b, the chi-square). Also used for the checker's direct forces
    (``solvers.check.studies.grid_limit_forces``)."""
    weights = 1.0 / s  # np.polyfit weights multiply the residuals: 1/sigma for Gaussian errors
    coef, cov = np.polyfit(h, a, 1, w=weights, cov="unscaled")
    chi2 = float(np.sum(((np.polyval(coef, h) - a) * weights) ** 2))
    return coef[1], float(np.sqrt(cov[1, 1])), coef[0], chi2


def _extrapolate(h, alphas, stderrs, done):
    """Per entry of the stacked (T, nb, ng, C) arrays: intercept, its error, slope, chi-square."""
    alpha, stderr = np.stack(alphas), np.stack(stderrs)
    floor = 1e-12 * np.nanmax(np.abs(alpha[:, done]))
    stderr = np.where(np.isfinite(stderr) & (stderr > floor), stderr, floor)
    out = [np.full(alpha.shape[1:], np.nan) for _ in range(4)]
    for i, j in zip(*np.nonzero(done)):
        for c in range(alpha.shape[-1]):
            fit = fit_line(h, alpha[:, i, j, c], stderr[:, i, j, c])
            for o, value in zip(out, fit):
                o[i, j, c] = value
    if len(h) == 2:
        out[3][:] = np.nan  # a line through two points has no chi-square
    return out


def _extra_pairs(tables):
    """(values, errors) pairs of extra datasets every table holds, e.g. a one-face table's
    ``lower_alpha`` and ``lower_stderr``."""
    names = set.intersection(*(set(t.extra) for t in tables))
    return [(n, n.replace("alpha", "stderr")) for n in sorted(names)
            if n.endswith("_alpha") and n.replace("alpha", "stderr") in names]


def grid_limit(tables) -> RFPTable:
    """Extrapolate tables that differ only in resolution to zero grid spacing (first order).

    Parameters
    ----------
    tables : sequence of RFPTable or str or path-like
        At least two 2D tables on the same (beta, gamma) grid, with the same medium and settings
        but ``cells_per_length`` (files are read and validated), at distinct spacings.

    Returns
    -------
    RFPTable
        Same grid and medium. ``alpha`` is the fit's intercept ``alpha_0`` where every table has
        the case done (elsewhere pending), ``stderr`` its standard error from the tables' errors
        (a zero error is taken as 1e-12 of the scale of alpha: the exact zeros of a symmetrised
        table stay zero). ``settings`` are the tables' with ``cells_per_length`` None and
        ``grid_limit_cells_per_length`` the list used; ``attrs`` record the sources and the
        model (and, for symmetrised sources, that the fit is symmetric); ``extra`` holds
        ``grid_limit_chi2`` (nb, ng, 2), the fit's chi-square per entry (NaN for two tables: a
        line through two points has none), and ``grid_limit_slope`` (nb, ng, 2) in N/m^3 per m
        of spacing.

    Raises
    ------
    TableError
        Fewer than two tables, tables that differ in more than resolution, repeated spacings,
        a mix of symmetrised and measured tables, or 3D tables.
    """
    tables = [t if isinstance(t, RFPTable) else read_table(t) for t in tables]
    if len(tables) < 2:
        raise TableError(f"grid_limit needs tables at two or more resolutions, got {len(tables)}")
    _check_alike(tables)
    symmetrised = ["symmetrized" in t.attrs for t in tables]
    if len(set(symmetrised)) > 1:
        raise TableError("grid_limit: the tables mix symmetrised and measured ones "
                         f"(symmetrised: {symmetrised}); symmetrise all of them or none")
    symmetrised = symmetrised[0]
    h = np.array([grid_spacing(t) for t in tables])
    if len(np.unique(h)) != len(h):
        raise TableError(f"grid_limit needs distinct grid spacings, got {h.tolist()} m")

    done = np.all(np.stack([t.status for t in tables]) == DONE, axis=0)
    alpha, stderr, slope, chi2 = _extrapolate(h, [t.alpha for t in tables],
                                              [t.stderr for t in tables], done)
    extra = {"grid_limit_chi2": chi2, "grid_limit_slope": slope}
    for name, err_name in _extra_pairs(tables):
        extra[name], extra[err_name], _, extra[f"grid_limit_chi2_{name}"] = _extrapolate(
            h, [t.extra[name] for t in tables], [t.extra[err_name] for t in tables], done)

    cells = [t.settings["cells_per_length"] for t in tables]
    settings = dict(tables[0].settings, cells_per_length=None, grid_limit_cells_per_length=cells)
    now = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    # the settings attributes are written afresh from ``settings`` (schema.save_table); what
    # describes one source file alone (its symmetry statistics, cases copied into it) is dropped
    attrs = {k: v for k, v in tables[0].attrs.items()
             if k not in ("settings", "reused_cases")
             and not k.startswith(("solver.", "symmetry_"))}
    if symmetrised:
        attrs["symmetrized"] = ("every source was symmetrised (rft.tables.symmetry) before the "
                                "fit, so the fit is symmetric; raw_* are the fit of the sources' "
                                "raw_*")
    attrs.update(grid_limit=(f"{now}: alpha = alpha_0 + b h fitted per entry by weighted least "
                             "squares (rft.tables.grid_limit), alpha_0 stored"),
                 grid_limit_sources=json.dumps([str(t.path) for t in tables]),
                 grid_limit_spacings_m=json.dumps(h.tolist()))
    # wall time and attempts: the sum over the tables, the cost of the extrapolated case
    return replace(tables[0], alpha=alpha, stderr=stderr,
                   status=np.where(done, DONE, PENDING).astype(np.int8),
                   error=np.where(done, "", tables[0].error),
                   wall_time=np.sum([t.wall_time for t in tables], axis=0),
                   attempts=np.sum([t.attempts for t in tables], axis=0).astype(np.int16),
                   settings=settings, attrs=attrs, path=None,
                   extra=extra)


def grid_limit_file(paths, out, *, overwrite: bool = False) -> RFPTable:
    """Read the tables at ``paths``, extrapolate them (:func:`grid_limit`), write ``out``.

    Returns
    -------
    RFPTable
        The written table, as read back from ``out`` (validated).
    """
    from rft.tables.schema import save_table

    save_table(grid_limit(paths), out, overwrite=overwrite)
    return read_table(out)
