"""Stand-in case functions: literature fits instead of the solver.

For demonstrations and tests of the sweep machinery without the solver (a table in seconds)::

    rft tables generate --out demo.h5 --mu 0.38 --rho-c 1638 \\
        --case-function solvers.sweep.synthetic:li2013_case
    rft tables generate --out demo3d.h5 --mu 0.38 --rho-c 1638 --psi-step 30 \\
        --case-function solvers.sweep.synthetic:rft3d_case

The numbers are the literature fits (Li 2013's generic fit times a medium scale; the 3D-RFT of
``rft3d`` on the plate's leading face), not a computation: such a table records its case
function.
"""

from __future__ import annotations

import time

__all__ = ["li2013_case", "rft3d_case", "plate_normal", "default_zeta"]


def default_zeta(mu_c: float, rho_c: float, g: float) -> float:
    """A plausible medium scale (N/m^3): the 3D-RFT xi_n = rho_c g (894 mu^3 - 386 mu^2 + 89 mu)
    (Agarwal, Goldman & Kamrin 2023; docs/conventions.md); 4.36e5 N/m^3 for the seed's glass
    beads."""
    return rho_c * g * (894.0 * mu_c ** 3 - 386.0 * mu_c ** 2 + 89.0 * mu_c)


def li2013_case(beta, gamma, *, mu_c, rho_c, g, zeta=None, delay=0.0):
    """alpha of the Li generic fit times ``zeta`` at (beta, gamma).

    Parameters
    ----------
    beta, gamma : float
        Angles (rad).
    mu_c, rho_c, g : float
        Medium.
    zeta : float, optional
        Scale (N/m^3); default :func:`default_zeta`.
    delay : float
        Seconds to sleep, to imitate a slow solver.

    Returns
    -------
    dict
        ``{"alpha": (alpha_x, alpha_z), "stderr": (0, 0)}`` in N/m^3.
    """
    from rft.backends.li2013 import rfp

    if delay:
        time.sleep(delay)
    scale = default_zeta(mu_c, rho_c, g) if zeta is None else zeta
    ax, az = rfp(beta, gamma)
    return {"alpha": (scale * float(ax), scale * float(az)), "stderr": (0.0, 0.0)}


def plate_normal(beta, gamma, psi):
    """The normal of the plate of a 3D table case and the unit velocity, in the case's frame.

    The plate of :func:`solvers.plasticity.case3d.rfp3d`: tilted by beta in the x-z plane,
    turned by psi about z, moving at gamma below +x.

    Returns
    -------
    normal : (3,) float
        ``(-sin beta cos psi, -sin beta sin psi, cos beta)``.
    velocity : (3,) float
        ``(cos gamma, 0, -sin gamma)``. Components below 1e-12 are 0.
    """
    import numpy as np

    normal = np.array([-np.sin(beta) * np.cos(psi), -np.sin(beta) * np.sin(psi), np.cos(beta)])
    velocity = np.array([np.cos(gamma), 0.0, -np.sin(gamma)])
    # cos(pi/2) is 6e-17, not 0: snap such rounding so that a vertical plate's two faces get
    # n_z = 0 alike (rft3d's beta jumps with the sign of n_z)
    for v in (normal, velocity):
        v[np.abs(v) < 1e-12] = 0.0
    return normal, velocity


def rft3d_case(beta, gamma, psi, *, mu_c, rho_c, g, mu_s=0.4, delay=0.0):
    """alpha of a 3D table case by the 3D-RFT law (``rft3d``) on the plate's leading face.

    The face whose outward normal points along the motion; a plate moving in its own plane (no
    leading face) gets the mean of both faces. Like the solver's plate the result depends only
    on the unoriented plate and the motion.

    Parameters
    ----------
    beta, gamma, psi : float
        Angles (rad).
    mu_c, rho_c, g : float
        Medium (``rft3d``'s mu, rho_c, g).
    mu_s : float
        ``rft3d``'s surface friction.
    delay : float
        Seconds to sleep, to imitate a slow solver.

    Returns
    -------
    dict
        ``{"alpha": (alpha_x, alpha_y, alpha_z), "stderr": (0, 0, 0)}`` in N/m^3, with the
        traction ``-alpha_x x_hat - alpha_y y_hat + alpha_z z_hat`` of the case's frame.
    """
    import numpy as np

    from rft.backends.rft3d import RFT3D

    if delay:
        time.sleep(delay)
    law = RFT3D(mu=mu_c, rho_c=rho_c, g=g, mu_s=mu_s)
    normal, velocity = plate_normal(beta, gamma, psi)
    lead = float(normal @ velocity)
    if abs(lead) > 1e-12:
        t = law.alpha(np.sign(lead) * normal, velocity)
    else:
        t = 0.5 * (law.alpha(normal, velocity) + law.alpha(-normal, velocity))
    return {"alpha": (-float(t[0]), -float(t[1]), float(t[2])), "stderr": (0.0, 0.0, 0.0)}
