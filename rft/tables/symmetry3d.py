"""Symmetries of the 3D force law alpha(beta, gamma, psi) of a plate, and what they save a sweep.

A 3D table case (``solvers.plasticity.case3d.rfp3d``) is a flat rectangular plate in a bed with
a horizontal free surface and uniform gravity -z, moving in the x-z plane (x = r_hat, y =
theta_hat, docs/conventions.md) at the angle gamma below the horizontal. The plate is tilted by
beta in the x-z plane (normal (-sin beta, 0, cos beta)), then turned by psi about the vertical,
so its normal is ``n(beta, psi) = (-sin beta cos psi, -sin beta sin psi, cos beta)``; one pair
of its edges stays horizontal (along ``Rz(psi) y_hat``). alpha = (alpha_x, alpha_y, alpha_z) is
the grains' force per area and depth, with the traction ``-alpha_x r_hat - alpha_y theta_hat +
alpha_z z_hat``.

The bed is unchanged by rotations about the vertical and by reflections in vertical planes, and
the plate is unoriented (both faces are the same body). That gives these relations, each exact
for the solver's plate (not only for RFT; S1-S3 hold for the solver to round-off,
tests/test_plasticity3d_symmetry.py):

S1 -- mirror in the vertical plane of the motion (y -> -y). It keeps the motion, maps the plate
    (beta, psi) to (beta, -psi) (edges included) and flips the y force::

        alpha(beta, gamma, -psi) = (alpha_x, -alpha_y, alpha_z)(beta, gamma, psi)

    so a table need store only psi in [0, pi/2], and alpha_y = 0 at psi = 0.
S2 -- psi = +-pi/2 is one plate twice: ``n(beta, pi/2) = n(-beta, -pi/2)`` (same edges), so
    ``alpha(beta, gamma, pi/2) = alpha(-beta, gamma, -pi/2)``; with S1,
    ``alpha(-beta, gamma, pi/2) = (alpha_x, -alpha_y, alpha_z)(beta, gamma, pi/2)``, and
    alpha_y = 0 at (0, gamma, pi/2) and (+-pi/2, gamma, pi/2).
S3 -- beta = +-pi/2 is one plate twice (its two faces): ``alpha(-pi/2, gamma, psi) =
    alpha(pi/2, gamma, psi)``.
S4 -- vertical motion (gamma = +-pi/2) is unchanged by any rotation about z; the rotation by psi
    takes the plate (beta, 0) to (beta, psi) and turns the horizontal force with it::

        alpha_x(beta, +-pi/2, psi) = alpha_x(beta, +-pi/2, 0) cos psi
        alpha_y(beta, +-pi/2, psi) = alpha_x(beta, +-pi/2, 0) sin psi

    and the half-turn takes (beta, 0) to (-beta, 0):
    ``alpha(-beta, +-pi/2, 0) = (-alpha_x, -alpha_y, alpha_z)(beta, +-pi/2, 0)`` (the
    plane-strain mirror of docs/conventions.md), so alpha_x = 0 at beta = 0 and +-pi/2 there.
    The solver's grid has only the quarter turns of this symmetry: its result for a plate
    diagonal to the grid differs by discretisation (solvers/sweep/README.md measures it); the
    sweep computes psi = 0, the plate along the grid.

One more relation is an assumption, not a symmetry of the solver's plate, and is used only when
asked for (``horizontal_plate=True``, the default of the sweep):

A -- a horizontal plate (beta = 0) has a vertical normal, and an RFT law depends on the normal
    and the motion only, so alpha(0, gamma, psi) = alpha(0, gamma, 0) (and alpha_y = 0). The
    solver's square plate turned by psi about its normal is the same normal at another in-plane
    orientation (edge-first at psi = 0, corner-first at 45 deg): the difference is the plate's
    shape, which RFT does not tabulate. The engine gives every vertical normal psi = 0
    (:mod:`rft.angles`), and a table that varied with psi at beta = 0 would make the law jump
    there as the normal tilts from vertical in different directions.

:func:`canonical` maps any grid case to the one case of its class that a sweep computes
(beta in (-pi/2, pi/2], psi in [0, pi/2], beta >= 0 at psi = pi/2, and psi = 0 with beta >= 0
for vertical motion, psi = 0 at beta = 0 under A), with the matrix that carries alpha there back;
:func:`grid_plan` applies it to a table's grid. On a grid of 15 deg steps in beta and gamma and
psi in [0, 90] deg (13 x 13 x 7 = 1183 stored cases) a sweep computes 817 cases, against 2197 for
psi over [-90, 90] without the symmetries (2.7x fewer); on 30 deg steps, 103 of 196 (7 x 7 x 4;
637 for the full psi range).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["canonical", "grid_plan", "GridPlan", "MIRROR", "fold_angles"]

_TOL = 1e-9  # rad: angles closer than this are the same grid angle
_HALF_PI = 0.5 * math.pi

#: S1's map of (alpha_x, alpha_y, alpha_z): the y component flips.
MIRROR = np.diag([1.0, -1.0, 1.0])
_HALF_TURN = np.diag([-1.0, -1.0, 1.0])  # S4's rotation by pi about z


def _rotation(psi):
    """S4: (alpha_x, alpha_y) turned by psi about z (alpha_z unchanged)."""
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _near(a, b):
    return abs(a - b) <= _TOL


def canonical(beta, gamma, psi, *, horizontal_plate=True):
    """The case a sweep computes for (beta, gamma, psi), and how alpha maps back.

    Parameters
    ----------
    beta, gamma, psi : float
        Angles (rad) in [-pi/2, pi/2].
    horizontal_plate : bool
        Use assumption A (module docstring): at beta = 0 the law does not depend on psi.

    Returns
    -------
    (beta, gamma, psi) : tuple of float
        The canonical case.
    T : (3, 3) float
        ``alpha(given case) = T @ alpha(canonical case)``.
    """
    b, g, p = float(beta), float(gamma), float(psi)
    for name, x in (("beta", b), ("gamma", g), ("psi", p)):
        if not (math.isfinite(x) and abs(x) <= _HALF_PI + _TOL):
            raise ValueError(f"{name} must lie in [-pi/2, pi/2] rad, got {x!r}")
    T = np.eye(3)
    if p < -_TOL:  # S1
        p, T = -p, T @ MIRROR
    p = max(p, 0.0)
    if _near(abs(g), _HALF_PI):  # S4: turn to psi = 0, then the half-turn to beta >= 0
        T = T @ _rotation(p)
        p = 0.0
        if b < -_TOL:
            b, T = -b, T @ _HALF_TURN
        return (max(b, 0.0), g, p), T
    if _near(b, -_HALF_PI):  # S3
        b = _HALF_PI
    if _near(p, _HALF_PI) and b < -_TOL:  # S2, then S1
        b, T = -b, T @ MIRROR
    if horizontal_plate and _near(b, 0.0):  # A
        p = 0.0
    return (b, g, p), T


def _generators(b, g, p):
    """Images of one case under each symmetry, as ((beta, gamma, psi), G) with
    ``alpha(case) = G @ alpha(image)``; only images inside the square."""
    out = [((b, g, -p), MIRROR)]  # S1
    if _near(abs(p), _HALF_PI):
        out.append(((-b, g, -p), np.eye(3)))  # S2
    if _near(abs(b), _HALF_PI):
        out.append(((-b, g, p), np.eye(3)))  # S3
    if _near(abs(g), _HALF_PI) and _near(p, 0.0):
        out.append(((-b, g, 0.0), _HALF_TURN))  # S4's half-turn
    return out


def _fixed_projector(case, horizontal_plate):
    """Projector onto the alpha that the symmetries mapping ``case`` onto itself allow.

    Each symmetry G whose image of ``case`` has ``case`` as its canonical case gives
    ``alpha = G T alpha``; the projector is onto the common null space of every ``G T - I``
    (e.g. alpha_y = 0 at psi = 0).
    """
    rows = []
    for image, G in _generators(*case):
        image = tuple(min(max(x, -_HALF_PI), _HALF_PI) for x in image)
        back, T = canonical(*image, horizontal_plate=horizontal_plate)
        if all(_near(x, y) for x, y in zip(back, case)):
            rows.append(G @ T - np.eye(3))
    if not rows:
        return np.eye(3)
    _, s, vt = np.linalg.svd(np.vstack(rows))
    rank = int(np.sum(s > 1e-9))
    basis = vt[rank:]
    projector = basis.T @ basis
    projector[np.abs(projector) < 1e-12] = 0.0
    return projector


@dataclass(frozen=True)
class GridPlan:
    """Which cases of a 3D grid a sweep computes, and how the others follow from them.

    Attributes
    ----------
    computed : list of (int, int, int)
        Grid indices (i, j, k) of the canonical cases, in row-major order.
    source : dict
        ``(i, j, k) -> ((i', j', k'), T)`` for every grid case: its canonical case and the
        (3, 3) matrix with ``alpha[i, j, k] = T @ alpha[i', j', k']`` (identity for a computed
        case).
    projector : dict
        ``(i, j, k) -> P`` for each computed case: the measured alpha is stored as ``P @
        alpha`` (components a symmetry forces to zero, such as alpha_y at psi = 0, are stored as
        exactly 0).
    horizontal_plate : bool
        Whether assumption A was used.
    """

    computed: list
    source: dict
    projector: dict
    horizontal_plate: bool

    def images(self, index):
        """[(grid index, T)] of the cases filled from computed case ``index`` (itself excluded)."""
        return [(cell, T) for cell, (src, T) in self.source.items()
                if src == tuple(index) and cell != tuple(index)]


def _grid_index(axis, value):
    k = int(np.argmin(np.abs(axis - value)))
    return k if abs(axis[k] - value) <= _TOL else None


def grid_plan(beta, gamma, psi, *, horizontal_plate=True) -> GridPlan:
    """:func:`canonical` on every case of a 3D table's grid.

    Parameters
    ----------
    beta : (nb,) float
        Plate angles (rad) from -pi/2 to pi/2, symmetric about 0.
    gamma : (ng,) float
        Motion angles (rad) from -pi/2 to pi/2.
    psi : (np,) float
        Out-of-plane angles (rad) from 0 to pi/2, or from -pi/2 to pi/2 symmetric about 0.
    horizontal_plate : bool
        Use assumption A (module docstring).

    Returns
    -------
    GridPlan

    Raises
    ------
    ValueError
        The grid does not hold the canonical case of one of its cases (beta not symmetric about
        0, psi without 0, ...).
    """
    axes = [np.asarray(a, dtype=float) for a in (beta, gamma, psi)]
    source, computed, projector = {}, [], {}
    for cell in np.ndindex(*(a.size for a in axes)):
        angles = [a[k] for a, k in zip(axes, cell)]
        target, T = canonical(*angles, horizontal_plate=horizontal_plate)
        index = tuple(_grid_index(a, x) for a, x in zip(axes, target))
        if None in index:
            raise ValueError(
                f"the grid does not hold the case that (beta, gamma, psi) = "
                f"({', '.join(f'{math.degrees(x):.6g}' for x in angles)}) deg maps to by the "
                f"symmetries ({', '.join(f'{math.degrees(x):.6g}' for x in target)}) deg: a 3D "
                f"grid needs beta symmetric about 0 and psi from 0 (or symmetric about 0) to 90")
        source[cell] = (index, T)
        if index == cell:
            computed.append(cell)
            projector[cell] = _fixed_projector(tuple(angles), horizontal_plate)
    return GridPlan(computed=computed, source=source, projector=projector,
                    horizontal_plate=horizontal_plate)


def fold_angles(beta, gamma, psi):
    """Any angles to the equivalent case with all three in [-pi/2, pi/2].

    beta is a plate orientation (period pi: the other face); psi + pi turns the plate by a
    half-turn about z, which is the plate -beta at psi; motion with gamma beyond +-pi/2 (towards
    -r_hat) is the half-turn of the case (-beta, pi - gamma, psi) (S4's half-turn of the whole
    scene, not only of vertical motion).

    Returns
    -------
    beta, gamma, psi : float
    T : (3, 3) float
        ``alpha(given) = T @ alpha(folded)``.
    """
    b, g, p = float(beta), float(gamma), float(psi)
    T = np.eye(3)
    g = math.remainder(g, 2.0 * math.pi)
    if abs(g) > _HALF_PI:
        b, g, T = -b, math.copysign(math.pi, g) - g, T @ _HALF_TURN
    p = math.remainder(p, 2.0 * math.pi)
    if abs(p) > _HALF_PI:
        b, p = -b, p - math.copysign(math.pi, p)
    b = math.remainder(b, math.pi)
    return b, g, p, T
