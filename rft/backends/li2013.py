"""Li, Zhang & Goldman (2013) granular RFT: the Fourier fit of the resistive force plots.

    alpha_z = A00 + A10 cos(2b) + B11 sin(2b+g) + B01 sin(g) + Bm11 sin(-2b+g)
    alpha_x = C11 cos(2b+g) + C01 cos(g) + Cm11 cos(-2b+g) + D10 sin(2b)

with beta, gamma of :mod:`rft.angles` and the traction per unit depth

    alpha_vec = -alpha_x r_hat + alpha_z z_hat                       (N/m^3)

(Li, Zhang & Goldman, Science 339:1408, 2013; signs as in docs/conventions.md). The fit describes plates whose normal lies in the
plane of motion (``n_theta = 0``); for such elements this is the law itself. For a 3D element
beta is taken from the full normal (``cos b = |n_z|``, the sign from ``n_r`` and ``n_z``) and the
traction is kept in the r-z plane: an approximation that ignores ``n_theta`` (use ``rft3d`` for a
law fitted to 3D elements). The sign of beta follows the sign of ``n_r``, so an out-of-plane
element whose normal is perpendicular to the horizontal motion (``n_r = 0``, ``n_theta != 0``)
sits on a jump of this extension (in-plane elements never do). There (``rft.angles.on_beta_cut``)
the traction is the mean of the two sides, alpha(b) and alpha(-b): the form is affine in
sin(2b) at fixed cos(2b), so that mean is the form with sin(2b) = 0. The mean is the value the
mirror symmetry asks of an element that is its own mirror image, and it does not depend on the
rounding of a mesh built symmetric (a symmetric body moving almost straight down gets no
sideways force from the faces on its mirror plane).

The kernel uses no trigonometric calls: cos/sin of beta and gamma come from the components
(:mod:`rft.angles`) and the combined angles from angle-sum identities.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numba import njit

from rft.angles import KERNEL_FLAGS, _element_trig, _on_beta_cut
from rft.backends._blocks import (
    BLOCK, N_ROWS, NX, NY, NZ, OX, OY, OZ, VX, VY, VZ, _is_bad, _load_block, _store_block,
    evaluate)
from rft.backends._validate import check_real
from rft.backends.base import Backend

__all__ = ["Li2013", "COEFFICIENT_NAMES", "GENERIC", "MEDIA", "fourier_alpha", "rfp"]

COEFFICIENT_NAMES = ("A00", "A10", "B11", "B01", "Bm11", "C11", "C01", "Cm11", "D10")

# Generic (dimensionless) fit, normalised so that alpha_z(0, pi/2) = 1 (sum of the A, B terms).
GENERIC = dict(A00=0.206, A10=0.169, B11=0.212, B01=0.358, Bm11=0.055,
               C11=-0.124, C01=0.253, Cm11=0.007, D10=0.088)

N_PER_CM3 = 1e6  # 1 N/cm^3 = 1e6 N/m^3: literature sets are given in N/cm^3.

# Per-medium full sets attributed to Li 2013 in third-party code, in N/cm^3. NOT checked against
# the paper's supplement: treat as unconfirmed.
_MEDIA_N_PER_CM3 = {
    "poppy_seeds_loose": dict(A00=0.051, A10=0.047, B11=0.053, B01=0.083, Bm11=0.020,
                              C11=-0.026, C01=0.057, Cm11=0.0, D10=0.025),
    "poppy_seeds_close": dict(A00=0.094, A10=0.092, B11=0.092, B01=0.151, Bm11=0.035,
                              C11=-0.039, C01=0.086, Cm11=0.018, D10=0.046),
}
MEDIA = {name: {k: c * N_PER_CM3 for k, c in coefs.items()}
         for name, coefs in _MEDIA_N_PER_CM3.items()}  # N/m^3
_MEDIA_DESCRIPTIONS = {
    "poppy_seeds_loose": "poppy seeds, loosely packed (Li 2013 set, unconfirmed)",
    "poppy_seeds_close": "poppy seeds, closely packed (Li 2013 set, unconfirmed)",
}


@njit(**KERNEL_FLAGS)
def _fourier_block(buf, c):
    """alpha of the elements of one scratch block (rows: see ``_blocks``); returns ``bad``."""
    a00, a10, b11, b01, bm11, c11, c01, cm11, d10 = (
        c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8])
    nxs, nys, nzs, vxs, vys, vzs = buf[NX], buf[NY], buf[NZ], buf[VX], buf[VY], buf[VZ]
    oxs, oys, ozs = buf[OX], buf[OY], buf[OZ]
    bad = False
    for j in range(buf.shape[1]):
        nx, ny, nz, vx, vy, vz = nxs[j], nys[j], nzs[j], vxs[j], vys[j], vzs[j]
        bad |= _is_bad(nx, ny, nz, vx, vy, vz)
        rx, ry, cb, sb, cg, sg, _, _ = _element_trig(nx, ny, nz, vx, vy, vz)
        cos2b = cb * cb - sb * sb
        # on beta's sign cut the mean of b and -b: the odd part in sin(2b) drops (docstring)
        sin2b = 0.0 if _on_beta_cut(nx, ny, rx, ry) else 2.0 * sb * cb
        # sin/cos of (2b + g) and (-2b + g) by the angle-sum identities.
        sin_p = sin2b * cg + cos2b * sg
        sin_m = cos2b * sg - sin2b * cg
        cos_p = cos2b * cg - sin2b * sg
        cos_m = cos2b * cg + sin2b * sg
        alpha_z = a00 + a10 * cos2b + b11 * sin_p + b01 * sg + bm11 * sin_m
        alpha_x = c11 * cos_p + c01 * cg + cm11 * cos_m + d10 * sin2b
        # Li's sign convention: t/|z| = -alpha_x r_hat + alpha_z z_hat.
        oxs[j] = -alpha_x * rx
        oys[j] = -alpha_x * ry
        ozs[j] = alpha_z
    return bad


@njit(**KERNEL_FLAGS)
def _fourier_kernel(normals, velocities, c, out):
    """alpha of every element into ``out``; returns whether any element was invalid."""
    buf = np.empty((N_ROWS, BLOCK))
    bad = False
    m = normals.shape[0]
    for start in range(0, m, BLOCK):
        count = min(BLOCK, m - start)
        _load_block(normals, velocities, start, count, buf)
        bad |= _fourier_block(buf, c)
        _store_block(buf, out, start, count)
    return bad


def _coefficient_vector(coefficients):
    """The 9 coefficients as a float array in ``COEFFICIENT_NAMES`` order (validated)."""
    if isinstance(coefficients, Mapping):
        unknown = set(coefficients) - set(COEFFICIENT_NAMES)
        missing = [k for k in COEFFICIENT_NAMES if k not in coefficients]
        if unknown or missing:
            raise ValueError(
                f"li2013: parameter 'coefficients' needs exactly the keys "
                f"{', '.join(COEFFICIENT_NAMES)}; unknown {sorted(unknown)}, missing {missing}")
        values = [coefficients[k] for k in COEFFICIENT_NAMES]
    else:
        values = list(coefficients)
        if len(values) != len(COEFFICIENT_NAMES):
            raise ValueError(f"li2013: parameter 'coefficients' needs 9 values in the order "
                             f"{', '.join(COEFFICIENT_NAMES)}, got {len(values)}")
    return np.array([check_real(f"coefficients[{k!r}]", x, backend="li2013")
                     for k, x in zip(COEFFICIENT_NAMES, values)])


def fourier_alpha(normals, velocities, coefficients=GENERIC):
    """World-frame alpha of the Li 2013 Fourier form for any coefficient set.

    Parameters
    ----------
    normals : (m, 3) float
        Outward unit normals, world frame (z up).
    velocities : (m, 3) float
        Element velocities, non-zero.
    coefficients : mapping or sequence of 9 float
        ``A00, A10, B11, B01, Bm11, C11, C01, Cm11, D10``; the result has their units.
        Default: the generic dimensionless set.

    Returns
    -------
    alpha : (m, 3) float
        ``-alpha_x r_hat + alpha_z z_hat``.
    """
    return _evaluate(normals, velocities, _coefficient_vector(coefficients))


def _evaluate(normals, velocities, coefficient_vector):
    return evaluate(_fourier_kernel, normals, velocities, coefficient_vector)


def rfp(beta, gamma, coefficients=GENERIC):
    """The resistive force plot (alpha_x, alpha_z) at angles beta, gamma (radians).

    For plots and tables. Straight from the formulas, with numpy trig.

    Parameters
    ----------
    beta, gamma : array_like float
        Angles, broadcast together.
    coefficients : mapping or sequence of 9 float
        As in :func:`fourier_alpha`.

    Returns
    -------
    alpha_x, alpha_z : ndarray float
        Components in Li's convention (traction ``-alpha_x r_hat + alpha_z z_hat``).
    """
    a00, a10, b11, b01, bm11, c11, c01, cm11, d10 = _coefficient_vector(coefficients)
    b, g = np.broadcast_arrays(np.asarray(beta, float), np.asarray(gamma, float))
    alpha_z = (a00 + a10 * np.cos(2 * b) + b11 * np.sin(2 * b + g) + b01 * np.sin(g)
               + bm11 * np.sin(-2 * b + g))
    alpha_x = (c11 * np.cos(2 * b + g) + c01 * np.cos(g) + cm11 * np.cos(-2 * b + g)
               + d10 * np.sin(2 * b))
    return alpha_x, alpha_z


def _medium_set(medium):
    """(coefficient vector in N/m^3, description) of a named medium."""
    if medium not in MEDIA:
        raise ValueError(f"li2013: unknown medium {medium!r}; known media: {', '.join(MEDIA)}")
    return _coefficient_vector(MEDIA[medium]), _MEDIA_DESCRIPTIONS[medium]


class Li2013(Backend):
    """Li, Zhang & Goldman (2013) RFT: Fourier fit of the resistive force plots.

    Give exactly one of ``zeta`` (generic fit scaled by the medium factor), ``medium`` (a named
    coefficient set) or ``coefficients`` (a user set, optionally scaled by ``zeta``).

    Parameters
    ----------
    zeta : float, optional
        Medium scale factor (N/m^3), the medium's alpha_z of a horizontal plate pushed straight
        down: ``alpha = zeta * alpha_generic``. With ``coefficients``: their scale factor.
    medium : str, optional
        Named coefficient set: ``"poppy_seeds_loose"`` or ``"poppy_seeds_close"`` (Li 2013 sets
        seen in third-party code, given in N/cm^3 and converted here with 1 N/cm^3 = 1e6 N/m^3;
        NOT confirmed against the paper's supplement).
    coefficients : mapping or sequence of 9 float, optional
        User set ``A00, A10, B11, B01, Bm11, C11, C01, Cm11, D10``; in N/m^3, or dimensionless
        when ``zeta`` is given too (``alpha = zeta * fit(coefficients)``).

    Notes
    -----
    Exact (it is the published law) for elements whose normal lies in the plane of motion
    (``n_theta = 0``); for other 3D elements the traction is kept in the r-z plane and beta comes
    from the full normal, an approximation. Quasi-static: slow intrusion (inertial number
    ``I << 1``), depth-proportional, in a loosely or closely packed dry medium.
    """

    name = "li2013"
    description = "Li, Zhang & Goldman 2013 Fourier fit (generic x zeta, or a medium set)"
    guidance = (
        "What: the 2D resistive force plots measured with small plates moving in their own "
        "plane (Li, Zhang & Goldman, Science 339:1408, 2013), as a 9-term Fourier fit; the "
        "generic shape times one number per medium, zeta = alpha_z of a horizontal plate pushed "
        "down (N/m^3). When: you know (or measure) zeta for your medium and the body moves "
        "mostly in the plane of its normals (legs, fins, plates); out-of-plane elements are "
        "approximated (traction kept in the r-z plane). Quasi-static.")
    medium = "generic"

    def __init__(self, zeta=None, medium=None, coefficients=None):
        if medium is not None and (zeta is not None or coefficients is not None):
            raise ValueError("li2013: give 'medium' alone (its set carries its own scale), "
                             "not together with 'zeta' or 'coefficients'")
        if zeta is None and medium is None and coefficients is None:
            raise ValueError(
                "li2013 needs one of: zeta (N/m^3, scales the generic fit), medium (one of "
                f"{', '.join(MEDIA)}), or coefficients (9 values {', '.join(COEFFICIENT_NAMES)})")
        self._zeta = None if zeta is None else check_real("zeta", zeta, minimum=0.0,
                                                          strict=True, backend="li2013")
        self._medium_name = medium
        self._user_coefficients = None
        if medium is not None:
            vector, self.medium = _medium_set(medium)
        elif coefficients is not None:
            vector = _coefficient_vector(coefficients)
            self._user_coefficients = dict(zip(COEFFICIENT_NAMES, vector.tolist()))
            if self._zeta is not None:
                vector = vector * self._zeta
            self.medium = "user coefficient set" + (
                "" if self._zeta is None else f" scaled by zeta = {self._zeta:g} N/m^3")
        else:
            vector = _coefficient_vector(GENERIC) * self._zeta
            self.medium = f"generic fit scaled by zeta = {self._zeta:g} N/m^3"
        self._coefficients = vector  # N/m^3, what the kernel uses

    @property
    def coefficients(self):
        """The coefficient set in use, scaled to N/m^3 (dict name -> float)."""
        return dict(zip(COEFFICIENT_NAMES, self._coefficients.tolist()))

    def alpha(self, normals, velocities):
        """Depth-proportional traction of leading elements (N/m^3).

        Parameters
        ----------
        normals : (m, 3) float
            Outward unit normals, world frame (z up).
        velocities : (m, 3) float
            Element velocities, non-zero; only the direction is used.

        Returns
        -------
        alpha : (m, 3) float
            ``-alpha_x r_hat + alpha_z z_hat`` in N/m^3.

        Raises
        ------
        ValueError
            On wrong shapes, non-finite entries, zero velocities or non-unit normals.
        """
        return _evaluate(normals, velocities, self._coefficients)

    def params(self):
        out = {}
        if self._zeta is not None:
            out["zeta"] = self._zeta
        if self._medium_name is not None:
            out["medium"] = self._medium_name
        if self._user_coefficients is not None:
            out["coefficients"] = dict(self._user_coefficients)
        return out

    @property
    def metadata(self):
        meta = super().metadata
        meta.update(
            reference="Li, Zhang & Goldman 2013, Science 339:1408",
            coefficients=self.coefficients,
            validity="quasi-static (inertial number I << 1), depth-proportional; exact for "
                     "elements with n in the plane of motion, approximate otherwise",
        )
        if self._medium_name is not None:
            meta["confirmed"] = False  # named sets not checked against the paper's supplement
        return meta
