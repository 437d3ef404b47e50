"""Symmetries of the plane-strain force law on a table's grid, and tables made to obey them.

For a plate that is symmetric under a half-turn (a zero-thickness or a rectangular plate) the
law has two symmetries (docs/conventions.md):

* the half-turn of the plate: ``alpha(beta + pi, gamma) = alpha(beta, gamma)``; on the Li square
  beta = -pi/2 and +pi/2 are the same plate;
* the mirror x -> -x: ``alpha_z(b, pi - g) = alpha_z(-b, g)`` and
  ``alpha_x(b, pi - g) = -alpha_x(-b, g)``. On the square, ``pi - g`` (modulo 2 pi) is a grid
  angle only for vertical motion, g = +-pi/2, where the mirror relates b and -b on one row.

Together they generate a group of four maps: identity, half-turn H, mirror M and M H. The
**orbit** of a grid case is the set of grid cases it maps to; alpha_z is the same on an orbit and
alpha_x the same up to the sign of the map (-1 for M and M H). On a grid symmetric about
beta = 0 the orbits are (``grid_orbits``):

* pairs {(-pi/2, g), (pi/2, g)} for every g (the half-turn);
* on the rows g = +-pi/2, pairs {(-b, g), (b, g)} (the mirror; for b = pi/2 the same pair as
  the half-turn's);
* singletons everywhere else.

Some orbits map a case onto itself with the sign -1: (0, +-pi/2) (M fixes it) and
(+-pi/2, +-pi/2) (M H fixes it). There alpha_x must vanish: a horizontal plate pushed straight
down and a vertical plate pushed along itself feel no sideways force. On the 15 deg grid
(13 x 13) that gives 11 x 12 + 2 x 7 = 146 orbits, 4 of them with alpha_x = 0.

:func:`symmetrize` replaces every orbit's values by their symmetric average, carrying the
errors (see there), and keeps the measured values in the table's ``raw_*`` datasets;
``rft tables symmetrize IN OUT`` writes the result as a new table file.

**One-face tables** (:mod:`rft.backends.table`: ``alpha`` the law of the plate's upper face,
normal (-sin beta, cos beta), and ``lower_alpha`` that of its lower face) have the same two
symmetries acting on the pair of laws. The half-turn turns the upper face into the lower one,
``upper(beta + pi, gamma) = lower(beta, gamma)``, so on the square ``upper(-pi/2, g) =
lower(pi/2, g)`` and ``lower(-pi/2, g) = upper(pi/2, g)``; the mirror keeps each face
(``upper(b, pi - g) = upper(-b, g)`` with alpha_x's sign flipped, likewise ``lower``). Their
product relates the two faces of the vertical plate moving vertically, ``upper(pi/2, +-pi/2) =
lower(pi/2, +-pi/2)`` with alpha_x's sign flipped. ``grid_orbits(..., faces=2)`` gives these
orbits over (face, beta, gamma); :func:`symmetrize` uses them for a one-face table, and the
plate's own law that such a table carries (``plate_alpha``) gets the plate's orbits.

Why the engine needs this: for exactly vertical motion :mod:`rft.angles` takes ``r_hat`` from
the element's own normal, so mirror-image elements of a body get mirror-image tractions from any
table; but a horizontal face (vertical normal) falls back to ``r_hat = x_hat`` and gets the
sideways traction ``-alpha_x(0, pi/2) x_hat``, which is a sideways force on a symmetric body unless
alpha_x(0, pi/2) = 0, and as the motion tilts away from vertical the lookups go from (b, pi/2) to
(-b, pi/2 - 0) for half the elements, so the force is continuous there only when the mirror pairs
agree. Likewise a vertical face whose n_z changes sign jumps from beta = -pi/2 to +pi/2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Orbit", "grid_orbits", "symmetrize", "symmetrize_file", "RAW_DATASETS"]

# The measured values kept in a symmetrised table, by dataset name.
RAW_DATASETS = {"raw_alpha": "alpha", "raw_stderr": "stderr", "raw_status": "status"}
_ANGLE_TOL = 1e-9  # rad: two angles closer than this are the same grid angle


@dataclass(frozen=True)
class Orbit:
    """Grid cases related by the symmetries.

    Attributes
    ----------
    members : tuple of (int, int)
        Distinct (i, j) indices into (beta, gamma); the first is the representative.
    signs : tuple of float
        ``alpha_x`` at member k is ``signs[k]`` times ``alpha_x`` at the representative.
    odd_fixed : bool
        A map of sign -1 takes a member onto itself: ``alpha_x`` must be zero on the orbit.
    """

    members: tuple
    signs: tuple
    odd_fixed: bool


def _images(b, g):
    """(face swapped, beta, gamma, sign of alpha_x) of the four maps of the group at one angle
    pair; the half-turn swaps a plate's two faces."""
    mirrored = math.remainder(math.pi - g, 2.0 * math.pi)  # into [-pi, pi]
    out = []
    for beta, gamma, sign in ((b, g, 1.0), (-b, mirrored, -1.0)):
        for shift in (0.0, math.pi, -math.pi):  # the half-turn, beta modulo pi
            out.append((shift != 0.0, beta + shift, gamma, sign))
    return out


def _grid_index(axis, value):
    """Index of ``value`` on ``axis`` (within _ANGLE_TOL), or None."""
    k = int(np.argmin(np.abs(axis - value)))
    return k if abs(axis[k] - value) <= _ANGLE_TOL else None


def grid_orbits(beta, gamma, *, faces=1) -> list[Orbit]:
    """The orbits of the half-turn and mirror symmetries on a table's grid.

    Parameters
    ----------
    beta : (nb,) float
        Plate angles (rad), strictly increasing over [-pi/2, pi/2], symmetric about 0.
    gamma : (ng,) float
        Motion angles (rad), strictly increasing over [-pi/2, pi/2].
    faces : {1, 2}
        1: a plate's law, members ``(i, j)``; 2: a one-face table's pair of laws, members
        ``(f, i, j)`` with f = 0 the upper face and 1 the lower one (module docstring).

    Returns
    -------
    list of Orbit
        Every grid case (of every face) in exactly one orbit, in the order of the first member
        (row-major).

    Raises
    ------
    ValueError
        The beta axis is not symmetric about 0 (the mirror image of a grid case on the rows
        gamma = +-pi/2 would not be a grid case), an axis does not reach +-pi/2, or ``faces``
        is not 1 or 2.
    """
    beta, gamma = np.asarray(beta, float), np.asarray(gamma, float)
    if faces not in (1, 2):
        raise ValueError(f"faces must be 1 (a plate law) or 2 (a one-face table), got {faces!r}")
    for name, axis in (("beta", beta), ("gamma", gamma)):
        if axis.ndim != 1 or axis.size < 2 or abs(axis[0] + math.pi / 2) > _ANGLE_TOL \
                or abs(axis[-1] - math.pi / 2) > _ANGLE_TOL:
            raise ValueError(f"{name} must be an axis from -pi/2 to pi/2 (rad)")
    if not np.allclose(beta, -beta[::-1], rtol=0.0, atol=_ANGLE_TOL):
        raise ValueError("the beta axis is not symmetric about 0, so mirror images of its "
                         "angles are not grid angles; symmetrize needs beta = -beta[::-1] (deg: "
                         + ", ".join(f"{x:g}" for x in np.round(np.degrees(beta), 6)) + ")")
    seen = np.zeros((faces, beta.size, gamma.size), dtype=bool)
    orbits = []
    for f, i, j in np.ndindex(seen.shape):
        if seen[f, i, j]:
            continue
        signs = {}  # member (f, i, j) -> set of signs by which it is reached
        for swapped, b, g, sign in _images(beta[i], gamma[j]):
            ii, jj = _grid_index(beta, b), _grid_index(gamma, g)
            if ii is not None and jj is not None:
                ff = (1 - f) if swapped and faces == 2 else f
                signs.setdefault((ff, ii, jj), set()).add(sign)
        members = sorted(signs, key=lambda m: m != (f, i, j))  # the representative first
        for m in members:
            seen[m] = True
        orbits.append(Orbit(members=tuple(m[1:] if faces == 1 else m for m in members),
                            signs=tuple(min(signs[m]) if len(signs[m]) == 1 else 0.0
                                        for m in members),
                            odd_fixed=any(len(s) > 1 for s in signs.values())))
    return orbits


def _orbit_average(x, sx, odd_fixed):
    """Symmetric average of one component over an orbit's done members and its error.

    ``x``: the members' values brought to the representative (times their signs); ``sx``: their
    standard errors. The average is the plain mean. Its error adds in quadrature the members'
    own errors combined as fully correlated, mean(sx), and the scatter's standard error of the
    mean, sqrt(sum (x - mean)^2 / (n (n - 1))) (half the difference for a pair), so that a
    disagreement beyond the errors widens the error. Correlated, because the members need not be
    independent runs: beta = -pi/2 and +pi/2 are the same plate, and a deterministic solver gives
    them the same numbers (the shipped table's are bit-identical), which averaging must not
    count as two measurements. Where the component must vanish the value is exactly 0 and the
    error the largest sqrt(x^2 + sx^2): it covers every measured value.
    """
    n = x.size
    if odd_fixed:
        return 0.0, float(np.max(np.sqrt(x ** 2 + sx ** 2)))
    mean = float(np.mean(x))
    scatter = float(np.sum((x - mean) ** 2) / (n * (n - 1))) if n > 1 else 0.0
    return mean, float(math.sqrt(np.mean(sx) ** 2 + scatter))


def _asymmetry(x, sx, odd_fixed):
    """Disagreements of an orbit's members in units of their standard errors.

    Every pair's |x_k - x_l| / sqrt(sx_k^2 + sx_l^2), or where the component must vanish every
    |x_k| / sx_k; 0 for equal values, NaN where an error is unknown (NaN), inf for a
    disagreement with zero error.
    """
    if odd_fixed:
        diff, err = np.abs(x), sx
    else:
        k, l = np.triu_indices(x.size, 1)
        diff, err = np.abs(x[k] - x[l]), np.sqrt(sx[k] ** 2 + sx[l] ** 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(diff == 0.0, 0.0, diff / err)


def _average_orbit(orbit, laws, errors, status, beta, gamma, names):
    """Symmetric average of one orbit's done members, or None if none is done.

    ``laws``, ``errors``: (faces, nb, ng, 2) stacks of a table's laws (one, or a one-face
    table's upper and lower) and their standard errors; ``status``: (nb, ng); ``names``: the
    laws' names, for the comparisons.

    Returns
    -------
    mean : (2,) float
        (alpha_x at the representative, alpha_z).
    error : (2,) float
        Their standard errors (:func:`_orbit_average`).
    comparisons : list of (float, str)
        Each asymmetry of :func:`_asymmetry` with the component and angles it belongs to.
    """
    from rft.tables.schema import DONE

    cases = [m if len(m) == 3 else (0, *m) for m in orbit.members]  # (face, i, j)
    done = [k for k, m in enumerate(cases) if status[m[1:]] == DONE]
    if not done:
        return None
    members = [cases[k] for k in done]
    values = np.array([laws[m] for m in members])
    errs = np.array([errors[m] for m in members])
    # alpha_x brought to the representative; where it must vanish the sign is moot (0 here)
    values[:, 0] *= [orbit.signs[k] or 1.0 for k in done]
    mean, error, comparisons = np.empty(2), np.empty(2), []
    f, i, j = members[0]
    at = f"({math.degrees(beta[i]):.4g}, {math.degrees(gamma[j]):.4g}) deg"
    law = f"{names[f]} " if len(names) > 1 else ""
    for c, name in enumerate(("alpha_x", "alpha_z")):
        fixed = orbit.odd_fixed and c == 0
        mean[c], error[c] = _orbit_average(values[:, c], errs[:, c], fixed)
        if len(members) > 1 or fixed:
            comparisons += [(float(r), f"{law}{name} at (beta, gamma) = {at}")
                            for r in _asymmetry(values[:, c], errs[:, c], fixed)]
    return mean, error, comparisons


def _symmetrize_laws(laws, errors, status, beta, gamma, names):
    """Every orbit of a stack of laws (``faces`` = len(names)) replaced by its symmetric
    average (:func:`_average_orbit`); returns the new laws, errors, the cases known by symmetry
    only (nb, ng) bool, the comparisons and the number of orbits and of those with alpha_x = 0."""
    from rft.tables.schema import DONE

    orbits = grid_orbits(beta, gamma, faces=len(names))
    laws, errors = np.array(laws, dtype=float), np.array(errors, dtype=float)
    out, out_err = laws.copy(), errors.copy()
    filled = np.zeros(status.shape, dtype=bool)
    found = []
    for orbit in orbits:
        averaged = _average_orbit(orbit, laws, errors, status, beta, gamma, names)
        if averaged is None:
            continue  # no done member: nothing known
        mean, error, comparisons = averaged
        found += comparisons
        for m, sign in zip(orbit.members, orbit.signs):
            m = m if len(m) == 3 else (0, *m)
            filled[m[1:]] |= status[m[1:]] != DONE
            out[m] = (sign * mean[0] + 0.0, mean[1])  # + 0.0: a zero alpha_x is +0.0
            out_err[m] = error
    return out, out_err, filled, found, len(orbits), sum(o.odd_fixed for o in orbits)


def symmetrize(table):
    """The table with every orbit of :func:`grid_orbits` replaced by its symmetric average.

    Per orbit and component, over the orbit's done members (alpha_x brought to the
    representative with the map's sign): the plain mean, with the error of
    :func:`_orbit_average` (the members' errors combined as correlated, and the spread between
    members);
    where alpha_x must vanish it is exactly 0 with an error covering the measured values. Pending
    and failed members of an orbit with a done member are filled from it (they are known by
    symmetry; their ``error`` message stays). Every stored case then obeys the symmetries
    exactly, to the bit (alpha_x flips only its sign).

    A one-face table (:mod:`rft.backends.table`) is averaged over the orbits of its pair of face
    laws (``grid_orbits(..., faces=2)``, module docstring): ``alpha`` and ``lower_alpha`` (with
    ``lower_stderr``) together, and the plate law it carries in ``plate_alpha`` (if any) over
    the plate's orbits.

    Parameters
    ----------
    table : RFPTable or str or path-like
        A valid table (a file is read and validated), not symmetrised before.

    Returns
    -------
    RFPTable
        Same grid, medium and settings. ``extra`` holds the measured values (``raw_alpha``,
        ``raw_stderr``, ``raw_status``, and for a one-face table ``raw_lower_alpha``,
        ``raw_lower_stderr`` and, if present, ``raw_plate_alpha``, ``raw_plate_stderr``);
        ``attrs`` adds ``symmetrized`` (when and how),
        ``symmetry_orbits``, ``symmetry_zero_alpha_x`` (orbits where alpha_x is 0),
        ``symmetry_filled`` (cases filled from their orbit), ``symmetry_max_asymmetry``
        (the largest disagreement between members, or of alpha_x from 0 where it must vanish,
        in units of its standard error; comparisons whose errors are unknown are left out, and
        it is NaN when all are),
        ``symmetry_max_asymmetry_at`` (which component at which angles) and
        ``symmetry_git_commit`` (this code). ``path`` is None.

    Raises
    ------
    ValueError
        The table was symmetrised already, its beta axis is not symmetric about 0, or a
        one-face table has no ``lower_stderr``.
    """
    from dataclasses import replace

    from rft.backends.table import LOWER_ALPHA, LOWER_STDERR, _is_one_face
    from rft.tables.schema import DONE, RFPTable, _now, provenance, read_table, require_2d

    if not isinstance(table, RFPTable):
        table = read_table(table)
    require_2d(table, "symmetrize (2D orbits)")
    where = f"{table.path}: " if table.path else ""
    if "symmetrized" in table.attrs or any(name.startswith("raw_") for name in table.extra):
        raise ValueError(f"{where}the table is symmetrised already (its measured values are in "
                         f"raw_alpha); symmetrise the original table instead")
    laws, names = {"alpha": ("alpha", "stderr")}, ("alpha",)
    if _is_one_face(table):
        if LOWER_STDERR not in table.extra:
            raise ValueError(f"{where}a one-face table needs {LOWER_STDERR!r} to be symmetrised")
        laws = {"upper": ("alpha", "stderr"), "lower": (LOWER_ALPHA, LOWER_STDERR)}
        names = ("upper", "lower")
    data = dict(table.extra, alpha=table.alpha, stderr=table.stderr)
    stacked = [np.stack([data[laws[n][k]] for n in names]) for k in (0, 1)]
    new, new_err, filled, found, n_orbits, n_zero = _symmetrize_laws(
        *stacked, table.status, table.beta, table.gamma, names)
    extra = dict(table.extra, raw_alpha=table.alpha, raw_stderr=table.stderr,
                 raw_status=table.status)
    for k, n in enumerate(names[1:], start=1):
        value_name, error_name = laws[n]
        extra.update({f"raw_{value_name}": data[value_name], f"raw_{error_name}": data[error_name],
                      value_name: new[k], error_name: new_err[k]})
    if len(names) > 1 and "plate_alpha" in table.extra and "plate_stderr" in table.extra:
        plate, plate_err, *_ = _symmetrize_laws(
            table.extra["plate_alpha"][None], table.extra["plate_stderr"][None], table.status,
            table.beta, table.gamma, ("plate",))
        extra.update(raw_plate_alpha=table.extra["plate_alpha"],
                     raw_plate_stderr=table.extra["plate_stderr"],
                     plate_alpha=plate[0], plate_stderr=plate_err[0])
    status = np.where(filled, DONE, table.status).astype(table.status.dtype)
    worst, worst_at = _largest(found)
    attrs = dict(table.attrs)
    attrs.update(
        symmetrized=(f"{_now()}: each orbit of the half-turn and mirror symmetries replaced by "
                     f"its mean (rft.tables.symmetry.symmetrize"
                     f"{', both face laws together' if len(names) > 1 else ''}); measured values "
                     f"in raw_alpha, raw_stderr, raw_status"
                     f"{' and raw_lower_*' if len(names) > 1 else ''}"),
        symmetry_orbits=n_orbits,
        symmetry_zero_alpha_x=n_zero,
        symmetry_filled=int(filled.sum()),
        symmetry_max_asymmetry=worst,
        symmetry_max_asymmetry_at=worst_at,
        symmetry_git_commit=provenance()["git_commit"])
    return replace(table, alpha=new[0], stderr=new_err[0], status=status, attrs=attrs,
                   extra=extra, path=None)


def _largest(found):
    """The largest asymmetry with a known error, and where (saying how many had none)."""
    known = [item for item in found if not math.isnan(item[0])]
    unknown = len(found) - len(known)
    if not found:
        return math.nan, "nothing to compare: no orbit with two done members or a zero alpha_x"
    if not known:
        return math.nan, "unknown: the members' standard errors are NaN"
    value, where = max(known, key=lambda item: item[0])
    if unknown:
        where += f" ({unknown} of {len(found)} comparisons without a known error left out)"
    return value, where


def symmetrize_file(path, out, *, overwrite: bool = False):
    """Read table ``path``, symmetrise it (:func:`symmetrize`) and write it to ``out``.

    Returns
    -------
    RFPTable
        The written table, as read back from ``out`` (validated).
    """
    from rft.tables.schema import read_table, save_table

    save_table(symmetrize(read_table(path)), out, overwrite=overwrite)
    return read_table(out)
