"""Shared helpers of the table tests: Li-fit tables and slow numpy oracles."""

from __future__ import annotations

import numpy as np

from rft.tables.schema import angle_grid, write_table

MEDIUM = {"mu_c": 0.38, "rho_c": 1638.0, "g": 9.81}
ZETA = 2.0e5  # N/m^3: any medium scale; the Li generic fit times this fills the tables


def li_values(beta, gamma, zeta=ZETA):
    """(nb, ng, 2) Li 2013 generic fit times zeta on the grid beta x gamma."""
    from rft.backends.li2013 import rfp

    b, g = np.meshgrid(beta, gamma, indexing="ij")
    ax, az = rfp(b, g)
    return zeta * np.stack([ax, az], axis=-1)


def li_table(path, step=5.0, zeta=ZETA, settings=None):
    """Write a complete table of the Li generic fit; returns (beta, gamma, values)."""
    beta, gamma = angle_grid(step, step)
    values = li_values(beta, gamma, zeta)
    write_table(path, beta, gamma, values, medium=MEDIUM,
                settings=settings if settings is not None else {"source": "li2013 generic"},
                case_function="tests li2013 generic fit")
    return beta, gamma, values


def one_face_table(path, upper, lower, step=5.0, settings=None):
    """Write a complete one-face table (rft.backends.table) of the laws ``upper`` and ``lower``
    ((nb, ng, 2) on the grid of ``step`` deg); returns (beta, gamma)."""
    from dataclasses import replace

    from rft.backends.table import FACE_LAW, LOWER_ALPHA, ONE_FACE
    from rft.tables.schema import read_table, save_table

    beta, gamma = angle_grid(step, step)
    write_table(path, beta, gamma, upper, medium=MEDIUM,
                settings=settings if settings is not None else {"source": "tests"},
                case_function="tests one-face law")
    table = read_table(path)
    save_table(replace(table, attrs=dict(table.attrs, **{FACE_LAW: ONE_FACE}),
                       extra={LOWER_ALPHA: np.asarray(lower, float)}), path, overwrite=True)
    return beta, gamma


def leading_elements(m, rng):
    """(m, 3) unit normals and (m, 3) velocities with n . v > 0, with the special cases mixed in:
    downward and upward normals, horizontal normals, vertical velocities, in-plane elements."""
    n = rng.normal(size=(m, 3))
    n /= np.linalg.norm(n, axis=1)[:, None]
    v = rng.normal(size=(m, 3)) * rng.uniform(1e-3, 1.0, size=(m, 1))
    k = m // 8
    n[:k] = [0.0, 0.0, -1.0]                                       # horizontal plate, bottom
    n[k:2 * k] = [0.0, 0.0, 1.0]                                   # top face
    n[2 * k:3 * k, 2] = 0.0                                        # vertical plates
    n[2 * k:3 * k] /= np.linalg.norm(n[2 * k:3 * k], axis=1)[:, None]
    v[3 * k:4 * k, :2] = 0.0                                       # vertical motion
    # normals in the plane of the motion (n_theta = 0), where the Li form is the law itself
    v_h = v[4 * k:5 * k, :2] / np.linalg.norm(v[4 * k:5 * k, :2], axis=1)[:, None]
    a, c = rng.normal(size=(2, k, 1))
    n[4 * k:5 * k] = np.column_stack([a * v_h, c])
    n[4 * k:5 * k] /= np.linalg.norm(n[4 * k:5 * k], axis=1)[:, None]
    flip = np.einsum("ij,ij->i", n, v) < 0
    v[flip] *= -1.0
    keep = np.abs(np.einsum("ij,ij->i", n, v)) > 1e-9 * np.linalg.norm(v, axis=1)
    return n[keep], v[keep]


def alpha_reference(normals, velocities, rfp):
    """Slow numpy oracle of a table backend's alpha: angles and frame from rft.angles, the law
    rfp(beta, gamma) -> (alpha_x, alpha_z), traction -alpha_x r_hat + alpha_z z_hat; on beta's
    sign cut (rft.angles.on_beta_cut) the mean of the law at beta and -beta."""
    from rft.angles import element_angles, local_frame, on_beta_cut

    beta, gamma, _ = element_angles(normals, velocities)
    r_hat, _, z_hat = local_frame(normals, velocities)
    ax, az = rfp(beta, gamma)
    cut = on_beta_cut(normals, velocities)
    mx, mz = rfp(-beta, gamma)
    ax, az = np.where(cut, 0.5 * (ax + mx), ax), np.where(cut, 0.5 * (az + mz), az)
    return -ax[:, None] * r_hat + az[:, None] * z_hat


def rft3d_values(beta, gamma, psi, medium=MEDIUM):
    """(nb, ng, np, 3) alpha of the 3D-RFT law on the plate's leading face
    (:func:`solvers.sweep.synthetic.rft3d_case`) on the grid beta x gamma x psi."""
    from solvers.sweep.synthetic import rft3d_case

    out = np.empty((len(beta), len(gamma), len(psi), 3))
    for i, j, k in np.ndindex(*out.shape[:3]):
        out[i, j, k] = rft3d_case(beta[i], gamma[j], psi[k], **medium)["alpha"]
    return out


def rft3d_table(path, step=45.0, psi_step=45.0, settings=None):
    """Write a complete 3D table of the 3D-RFT plate law; returns (beta, gamma, psi, values)."""
    from rft.tables.schema import psi_grid

    beta, gamma = angle_grid(step, step)
    psi = psi_grid(psi_step)
    values = rft3d_values(beta, gamma, psi)
    write_table(path, beta, gamma, values, medium=MEDIUM, psi=psi,
                settings=settings if settings is not None else {"source": "rft3d plate"},
                case_function="tests rft3d plate law")
    return beta, gamma, psi, values
