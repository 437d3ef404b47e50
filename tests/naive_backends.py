"""Slow, obvious reference implementations of the backends (test oracles).

Written straight from the published laws and docs/conventions.md with explicit angles and trig, one element
at a time in plain Python, so that they read like the reference and share no code with the
fast kernels (only the tolerance that says when a vector counts as vertical).
"""

from __future__ import annotations

import math

import numpy as np

from rft.angles import VERTICAL_RTOL

Z_HAT = np.array([0.0, 0.0, 1.0])

LI_GENERIC = dict(A00=0.206, A10=0.169, B11=0.212, B01=0.358, Bm11=0.055,
                  C11=-0.124, C01=0.253, Cm11=0.007, D10=0.088)


def frame(n, v):
    """r_hat, theta_hat of one element (section 2)."""
    v_h = np.array([v[0], v[1], 0.0])
    n_h = np.array([n[0], n[1], 0.0])
    if np.linalg.norm(v_h) > VERTICAL_RTOL * np.linalg.norm(v):
        r_hat = v_h / np.linalg.norm(v_h)
    elif np.linalg.norm(n_h) > VERTICAL_RTOL:
        r_hat = n_h / np.linalg.norm(n_h)
    else:
        r_hat = np.array([1.0, 0.0, 0.0])
    theta_hat = np.cross(Z_HAT, r_hat)
    return r_hat, theta_hat


def angles(n, v):
    """beta, gamma, psi of one element by the reference's rules."""
    r_hat, theta_hat = frame(n, v)
    vertical_motion = np.linalg.norm([v[0], v[1]]) <= VERTICAL_RTOL * np.linalg.norm(v)
    v_r = 0.0 if vertical_motion else float(np.dot(v, r_hat))
    gamma = math.atan2(-v[2], v_r)
    n_r, n_theta, n_z = float(np.dot(n, r_hat)), float(np.dot(n, theta_hat)), float(n[2])
    # acos(n_z) of a unit vector, in its well-conditioned form (acos loses half the digits
    # near n_z = +-1).
    acos_nz = math.atan2(math.hypot(n[0], n[1]), n_z)
    if n_r >= 0 and n_z >= 0:
        beta = -acos_nz
    elif n_r >= 0 and n_z < 0:
        beta = math.pi - acos_nz
    elif n_r < 0 and n_z >= 0:
        beta = acos_nz
    else:
        beta = -math.pi + acos_nz
    if math.hypot(n[0], n[1]) == 0.0:
        psi = 0.0                                    # vertical normal
    elif n_r == 0.0:
        psi = math.copysign(math.pi / 2, n_theta)   # atan(n_theta / 0+), see rft.angles
    else:
        psi = math.atan(n_theta / n_r)
    return beta, gamma, psi


def li2013_components(beta, gamma, c=LI_GENERIC, bug=None):
    """(alpha_x, alpha_z) of the Li 2013 Fourier form.

    ``bug`` reproduces known public bugs for mutation tests: ``"cm11_sin"`` (Cm11 multiplied by
    sin instead of cos) or ``"cd_swap"`` (the cos and sin terms of alpha_x swapped).
    """
    b, g = beta, gamma
    alpha_z = (c["A00"] + c["A10"] * math.cos(2 * b) + c["B11"] * math.sin(2 * b + g)
               + c["B01"] * math.sin(g) + c["Bm11"] * math.sin(-2 * b + g))
    if bug == "cm11_sin":
        alpha_x = (c["C11"] * math.cos(2 * b + g) + c["C01"] * math.cos(g)
                   + c["Cm11"] * math.sin(-2 * b + g) + c["D10"] * math.sin(2 * b))
    elif bug == "cd_swap":
        alpha_x = (c["C11"] * math.sin(2 * b + g) + c["C01"] * math.sin(g)
                   + c["Cm11"] * math.sin(-2 * b + g) + c["D10"] * math.cos(2 * b))
    else:
        alpha_x = (c["C11"] * math.cos(2 * b + g) + c["C01"] * math.cos(g)
                   + c["Cm11"] * math.cos(-2 * b + g) + c["D10"] * math.sin(2 * b))
    return alpha_x, alpha_z


def on_beta_cut(n, v):
    """Whether the normal's horizontal part is perpendicular to r_hat (beta's sign cut)."""
    r_hat, _ = frame(n, v)
    n_h = math.hypot(n[0], n[1])
    return n_h > 0.0 and abs(float(np.dot(n, r_hat))) <= VERTICAL_RTOL * n_h


def cut_elements():
    """(m, 3) normals and velocities of leading elements on beta's sign cut: motion in the x-z
    plane, normals in the y-z plane (n_r = 0 exactly), bottom faces moving down and top faces
    moving up."""
    tilts = np.radians([10.0, 35.0, 60.0, 80.0])
    n = np.array([[0.0, s * math.sin(t), -math.cos(t)] for t in tilts for s in (1.0, -1.0)])
    v = np.array([[1.0, 0.0, -d] for d in (0.2, 1.0, 4.0, 0.5) for _ in (1, 2)])
    return np.r_[n, -n], np.r_[v, v * [1.0, 1.0, -1.0]]


def off_the_cut(normals, velocities, shift):
    """The normals moved by ``shift`` along each element's r_hat and made unit again."""
    moved = np.array([n + shift * frame(n, v)[0] for n, v in zip(normals, velocities)])
    return moved / np.linalg.norm(moved, axis=1)[:, None]


def li2013(normals, velocities, c=LI_GENERIC, scale=1.0, bug=None):
    """World alpha (m, 3) = scale * (-alpha_x r_hat + alpha_z z_hat); on beta's sign cut the
    mean of the law at beta and -beta (docs/conventions.md)."""
    out = np.empty((len(normals), 3))
    for i, (n, v) in enumerate(zip(normals, velocities)):
        beta, gamma, _ = angles(n, v)
        alpha_x, alpha_z = li2013_components(beta, gamma, c, bug)
        if on_beta_cut(n, v):
            other_x, other_z = li2013_components(-beta, gamma, c, bug)
            alpha_x, alpha_z = 0.5 * (alpha_x + other_x), 0.5 * (alpha_z + other_z)
        r_hat, _ = frame(n, v)
        out[i] = scale * (-alpha_x * r_hat + alpha_z * Z_HAT)
    return out


def rft3d_features(beta, gamma, psi):
    """The 20 monomials T of section 3, in the reference's order."""
    x1 = math.sin(gamma)
    x2 = math.cos(beta)
    x3 = math.cos(psi) * math.cos(gamma) * math.sin(beta) + math.sin(gamma) * math.cos(beta)
    return np.array([1, x1, x2, x3, x1**2, x2**2, x3**2, x1 * x2, x2 * x3, x3 * x1, x1**3,
                     x2**3, x3**3, x1 * x2**2, x2 * x1**2, x2 * x3**2, x3 * x2**2, x3 * x1**2,
                     x1 * x3**2, x1 * x2 * x3])


def rft3d_generic(normals, velocities, coefficients):
    """alpha_gen (m, 3) of 3D-RFT: f1 n' + f2 v_hat + f3 g_hat, world frame."""
    c = np.asarray(coefficients)
    out = np.empty((len(normals), 3))
    for i, (n, v) in enumerate(zip(normals, velocities)):
        beta, gamma, psi = angles(n, v)
        f1, f2, f3 = c @ rft3d_features(beta, gamma, psi)
        alpha_r = f1 * math.sin(beta) * math.cos(psi) + f2 * math.cos(gamma)
        alpha_theta = f1 * math.sin(beta) * math.sin(psi)
        alpha_z = -f1 * math.cos(beta) - f2 * math.sin(gamma) - f3
        r_hat, theta_hat = frame(n, v)
        out[i] = alpha_r * r_hat + alpha_theta * theta_hat + alpha_z * Z_HAT
    return out


def rft3d(normals, velocities, coefficients, xi_n, mu_s):
    """3D-RFT alpha (m, 3) with the normal/tangential split, flips and friction cap."""
    generic = rft3d_generic(normals, velocities, coefficients)
    out = np.empty_like(generic)
    for i, (n, v, a) in enumerate(zip(normals, velocities, generic)):
        n, v = np.asarray(n, float), np.asarray(v, float)
        a_dot_n = float(np.dot(a, n))
        alpha_n = abs(a_dot_n) * (-n)            # always compressive
        alpha_t = a - a_dot_n * n
        # must oppose the motion (threshold: see rft.backends.rft3d.FLIP_RTOL)
        if np.dot(alpha_t, v) > 1e-12 * np.linalg.norm(alpha_t) * np.linalg.norm(v):
            alpha_t = -alpha_t
        t_norm = np.linalg.norm(alpha_t)
        factor = 1.0 if t_norm == 0 else min(mu_s * np.linalg.norm(alpha_n) / t_norm, 1.0)
        out[i] = xi_n * (alpha_n + factor * alpha_t)
    return out


def xi_n(mu, rho_c, g=9.81):
    return rho_c * g * (894 * mu**3 - 386 * mu**2 + 89 * mu)


def dynamic_surface_traction(normals, velocities, lam, rho):
    """-n lambda rho (n . v)^2 on leading elements, 0 on the others."""
    out = np.zeros((len(normals), 3))
    for i, (n, v) in enumerate(zip(normals, velocities)):
        v_n = float(np.dot(n, v))
        if v_n > 0:
            out[i] = -np.asarray(n) * lam * rho * v_n**2
    return out


def random_leading_elements(m, seed=0):
    """m random (unit normal, velocity) pairs with n . v > 0, plus the special cases
    (vertical motion, vertical normals, in-plane elements, axis-aligned vectors)."""
    rng = np.random.default_rng(seed)
    n = rng.normal(size=(m, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    v = rng.normal(size=(m, 3)) * rng.uniform(0.01, 3.0, size=(m, 1))
    special_n = np.array([[0, 0, -1], [0, 0, 1], [1, 0, 0], [0, -1, 0], [1, 0, -1],
                          [-1, 0, 1], [0.6, 0.8, 0], [0, 0, -1], [0.3, 0.4, -0.866], [0, 1, 0]],
                         float)
    special_v = np.array([[0, 0, -1], [0, 0, 2], [1, 0, 0], [0, -1, 0.5], [0, 0, -1],
                          [0, 0, 1], [1, 1, 0], [1, 0, -1], [0, 0, -0.5], [0.2, 1, 0]], float)
    special_n /= np.linalg.norm(special_n, axis=1, keepdims=True)
    n = np.concatenate([special_n, n])
    v = np.concatenate([special_v, v])
    flip = np.einsum("ij,ij->i", n, v) < 0
    v[flip] *= -1
    return n, v
