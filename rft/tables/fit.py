"""Least-squares fit of an RFP table to the Li 2013 Fourier form.

    alpha_z = A00 + A10 cos(2b) + B11 sin(2b+g) + B01 sin(g) + Bm11 sin(-2b+g)
    alpha_x = C11 cos(2b+g) + C01 cos(g) + Cm11 cos(-2b+g) + D10 sin(2b)

Both components are linear in their coefficients, so the fit is two ordinary linear least-squares
problems (5 and 4 unknowns) over the done cases of the table. The result exports a table as a
compact law (:meth:`FourierFit.backend` gives an ``li2013`` backend) and compares it with the
literature: :attr:`FourierFit.generic` divides by the fit's own alpha_z(0, pi/2), the
normalisation of Li's generic set.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["FourierFit", "fit_fourier", "design_matrices"]

Z_TERMS = ("A00", "A10", "B11", "B01", "Bm11")
X_TERMS = ("C11", "C01", "Cm11", "D10")


def design_matrices(beta, gamma):
    """Li-form basis functions at the given angles.

    Parameters
    ----------
    beta, gamma : (m,) float
        Angles (rad).

    Returns
    -------
    z_basis : (m, 5) float
        Columns for A00, A10, B11, B01, Bm11.
    x_basis : (m, 4) float
        Columns for C11, C01, Cm11, D10.
    """
    b, g = np.asarray(beta, dtype=float), np.asarray(gamma, dtype=float)
    z_basis = np.column_stack([np.ones_like(b), np.cos(2 * b), np.sin(2 * b + g), np.sin(g),
                               np.sin(-2 * b + g)])
    x_basis = np.column_stack([np.cos(2 * b + g), np.cos(g), np.cos(-2 * b + g), np.sin(2 * b)])
    return z_basis, x_basis


@dataclass
class FourierFit:
    """The Li 2013 Fourier form fitted to a table.

    Attributes
    ----------
    coefficients : dict
        ``A00 ... D10`` in N/m^3 (the li2013 order).
    rms : dict
        Root-mean-square residual per component, ``{"x": ., "z": .}`` (N/m^3).
    max_abs : dict
        Largest absolute residual per component (N/m^3).
    n_points : int
        Done cases used.
    scale : float
        Largest |alpha| of the table (N/m^3), for relative figures.
    """

    coefficients: dict
    rms: dict
    max_abs: dict
    n_points: int
    scale: float

    @property
    def zeta(self) -> float:
        """The fit's alpha_z(0, pi/2) = A00 + A10 + B11 + B01 + Bm11 (N/m^3)."""
        return float(sum(self.coefficients[k] for k in Z_TERMS))

    @property
    def generic(self) -> dict:
        """Coefficients divided by :attr:`zeta`: comparable with Li's generic set."""
        return {k: v / self.zeta for k, v in self.coefficients.items()}

    @property
    def relative_rms(self) -> float:
        """Largest component rms residual over the table's largest |alpha|."""
        return max(self.rms.values()) / self.scale if self.scale > 0 else math.nan

    def rfp(self, beta, gamma):
        """(alpha_x, alpha_z) of the fitted law at angles beta, gamma (rad), N/m^3."""
        z_basis, x_basis = design_matrices(np.ravel(beta), np.ravel(gamma))
        shape = np.broadcast(np.asarray(beta), np.asarray(gamma)).shape
        cz = np.array([self.coefficients[k] for k in Z_TERMS])
        cx = np.array([self.coefficients[k] for k in X_TERMS])
        return (x_basis @ cx).reshape(shape), (z_basis @ cz).reshape(shape)

    def backend(self):
        """The fit as an ``li2013`` backend (coefficients in N/m^3)."""
        from rft.backends.li2013 import Li2013

        return Li2013(coefficients=self.coefficients)

    def to_dict(self) -> dict:
        """JSON-ready summary."""
        return {"coefficients": dict(self.coefficients), "units": "N/m^3",
                "zeta": self.zeta, "generic": self.generic, "rms": dict(self.rms),
                "max_abs": dict(self.max_abs), "relative_rms": self.relative_rms,
                "n_points": self.n_points}


def fit_fourier(table) -> FourierFit:
    """Least-squares fit of the Li 2013 Fourier form to a table's done cases.

    Parameters
    ----------
    table : RFPTable or str or path-like
        A table, or a file to read (pending and failed cases are left out).

    Returns
    -------
    FourierFit

    Raises
    ------
    ValueError
        Fewer than 5 done cases, or done cases that do not determine the coefficients.
    """
    from rft.tables.schema import DONE, RFPTable, read_table, require_2d

    if not isinstance(table, RFPTable):
        table = read_table(table)
    require_2d(table, "the Li-form fit")
    b, g = np.meshgrid(table.beta, table.gamma, indexing="ij")
    done = table.status == DONE
    if np.count_nonzero(done) < len(Z_TERMS):
        raise ValueError(f"a Fourier fit needs at least {len(Z_TERMS)} done cases, the table "
                         f"has {np.count_nonzero(done)}")
    z_basis, x_basis = design_matrices(b[done], g[done])
    alpha = table.alpha[done]
    coefficients, rms, max_abs = {}, {}, {}
    for basis, column, names, label in ((x_basis, 0, X_TERMS, "x"), (z_basis, 1, Z_TERMS, "z")):
        solution, _, rank, _ = np.linalg.lstsq(basis, alpha[:, column], rcond=None)
        if rank < basis.shape[1]:
            raise ValueError(f"the done cases do not determine the alpha_{label} coefficients "
                             f"(rank {rank} of {basis.shape[1]}): too few distinct angles")
        residual = alpha[:, column] - basis @ solution
        coefficients.update(zip(names, solution.tolist()))
        rms[label] = float(np.sqrt(np.mean(residual ** 2)))
        max_abs[label] = float(np.abs(residual).max())
    ordered = {k: coefficients[k] for k in Z_TERMS + X_TERMS}  # li2013 order
    return FourierFit(coefficients=ordered, rms=rms, max_abs=max_abs,
                      n_points=int(np.count_nonzero(done)), scale=float(np.abs(alpha).max()))
