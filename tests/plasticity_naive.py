"""Slow, obvious reference implementations the plasticity kernels are checked against."""

import itertools

import numpy as np


def bspline_weights(xi):
    """Quadratic B-spline N(r) = 3/4 - r^2 (|r| < 1/2), (3/2 - |r|)^2 / 2 (1/2 <= |r| < 3/2)
    evaluated at the three nearest nodes of position xi (grid units). Returns (base, (3,) w)."""
    base = int(np.floor(xi - 0.5))
    w = []
    for i in range(3):
        r = abs(xi - (base + i))
        w.append(0.75 - r * r if r < 0.5 else (0.5 * (1.5 - r) ** 2 if r < 1.5 else 0.0))
    return base, np.array(w)


def constitutive_point3(S, L, J, dt, bulk, shear, mu_c):
    """Seed Eq. S1/S2 with full 3x3 tensors: S the stress, L the velocity gradient
    (L[a, b] = d v_a / d x_b), J the volume ratio after the step. Returns the new 3x3 stress."""
    if J >= 1.0:
        return np.zeros((3, 3))
    D = 0.5 * (L + L.T)
    W = 0.5 * (L - L.T)
    I = np.eye(3)
    dev = lambda A: A - np.trace(A) / 3.0 * I
    # deviatoric trial: Jaumann rate of the deviator = 2 G D'
    s_tr = dev(S) + dt * (W @ dev(S) - dev(S) @ W + 2.0 * shear * dev(D))
    s_tr = dev(s_tr)
    P = -bulk * np.log(J)
    tau = np.sqrt(0.5 * np.sum(s_tr * s_tr))
    if tau > mu_c * P:
        s_tr = s_tr * (mu_c * P / tau)
    return s_tr - P * I


def constitutive_point(stress4, L, J, dt, bulk, shear, mu_c):
    """:func:`constitutive_point3` in plane strain (D_yy = W_y* = 0).

    stress4 = (sxx, szz, sxz, syy); L (2, 2) velocity gradient in (x, z); J after the step.
    Returns the new stress4.
    """
    sxx, szz, sxz, syy = stress4
    # 3x3 in axis order (x, y, z)
    S = np.array([[sxx, 0, sxz], [0, syy, 0], [sxz, 0, szz]], float)
    L3 = np.zeros((3, 3))
    L3[0, 0], L3[0, 2], L3[2, 0], L3[2, 2] = L[0, 0], L[0, 1], L[1, 0], L[1, 1]
    out = constitutive_point3(S, L3, J, dt, bulk, shear, mu_c)
    return np.array([out[0, 0], out[2, 2], out[0, 2], out[1, 1]])


def segment_meets_shape(a, b, primitive, samples=4001):
    """Whether the segment a-b meets a closed primitive, by brute force.

    ``primitive`` is one entry of ``shape.primitives()``. A circle or polygon: the segment is
    sampled densely and meets the shape if a sample lies inside or on it (returns None when the
    closest sample is within 1e-6 of the boundary: too close to call by sampling). A
    two-vertex segment: the two lines are intersected by solving a 2 x 2 linear system (None
    when near-parallel or the crossing is within 1e-9 of an end).
    """
    kind, _, radius, centre, verts = primitive
    a, b = np.asarray(a, float), np.asarray(b, float)
    if kind == "polygon" and len(verts) == 2:
        p, q = verts
        m = np.column_stack([b - a, p - q])
        if abs(np.linalg.det(m)) < 1e-12 * np.linalg.norm(b - a) * np.linalg.norm(q - p):
            return None
        t, u = np.linalg.solve(m, p - a)
        if min(abs(t), abs(t - 1), abs(u), abs(u - 1)) < 1e-9:
            return None
        return bool(0 <= t <= 1 and 0 <= u <= 1)
    s = np.linspace(0.0, 1.0, samples)[:, None]
    pts = a + s * (b - a)
    if kind == "circle":
        d = np.hypot(*(pts - centre).T) - radius
    else:
        d = np.array([_polygon_signed_distance(p, verts) for p in pts])
    if np.abs(d).min() < 1e-6:
        return None
    return bool((d < 0).any())


def _polygon_signed_distance(p, verts):
    best = np.inf
    inside = False
    for a, b in zip(verts, np.roll(verts, -1, axis=0)):
        t = np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0, 1)
        best = min(best, np.hypot(*(p - a - t * (b - a))))
        if (a[1] > p[1]) != (b[1] > p[1]):
            if p[0] < a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]):
                inside = not inside
    return -best if inside else best


def stencil(x, origin, dx):
    """The 3^d stencil nodes of one point: yields (node index tuple, weight, x_node - x)."""
    bases, weights = zip(*[bspline_weights((x[a] - origin[a]) / dx) for a in range(len(x))])
    for offs in itertools.product(range(3), repeat=len(x)):
        node = tuple(b + o for b, o in zip(bases, offs))
        w = np.prod([weights[a][o] for a, o in enumerate(offs)])
        yield node, w, np.asarray(origin) + np.array(node) * dx - x


def scatter_mass_momentum(x, v, mass, origin, dx, shape):
    """Plain quadratic B-spline scatter of mass and momentum m v (no APIC term, no stress).

    x, v : (n, d) with d = 2 or 3; mass : (n,); shape : the node array's shape (d,), node
    index i at origin + i dx. Returns grid_m (shape) and grid_p (shape + (d,)); stencil nodes
    off the array are dropped (callers pad the array so that none are).
    """
    grid_m = np.zeros(shape)
    grid_p = np.zeros(tuple(shape) + (x.shape[1],))
    for p in range(len(x)):
        for node, w, _ in stencil(x[p], origin, dx):
            if all(0 <= i < n for i, n in zip(node, shape)):
                grid_m[node] += w * mass[p]
                grid_p[node] += w * mass[p] * v[p]
    return grid_m, grid_p


def mirror_images(x, v, mass, x_lo, x_hi, z_lo, y_lo=None, y_hi=None):
    """The points plus their mirror images in smooth walls x = x_lo, x = x_hi and z = z_lo
    (the last axis), and in 3D (``y_lo``, ``y_hi`` given) y = y_lo, y = y_hi.

    A mirror image has the reflected position and the normal velocity component reversed;
    the images reflected in two or three walls (edges, corners) are included. Returns x, v,
    mass of all images (the originals first).
    """
    d = x.shape[1]
    choices = [(None, x_lo, x_hi)]  # per axis: no reflection, or in one of its walls
    if d == 3:
        choices.append((None, y_lo, y_hi))
    choices.append((None, z_lo))
    xs, vs, ms = [], [], []
    for planes in itertools.product(*choices):
        xi, vi = x.copy(), v.copy()
        for axis, plane in enumerate(planes):
            if plane is not None:
                xi[:, axis] = 2 * plane - xi[:, axis]
                vi[:, axis] = -vi[:, axis]
        xs.append(xi)
        vs.append(vi)
        ms.append(mass)
    return np.concatenate(xs), np.concatenate(vs), np.concatenate(ms)


def p2g_3d(x, v, C, mass, vol, stress6, origin, dx, dt, shape):
    """3D APIC scatter with the internal force, one point and one node at a time.

    Node i gets m w (v + C (x_i - x_p)) + dt f_i, with the force of quadratic-B-spline APIC
    (MLS-MPM) f_i = -V sigma D^-1 (x_i - x_p) w, D^-1 = 4 / dx^2. stress6 = (sxx, syy, szz,
    syz, sxz, sxy). Returns mass (shape), momentum plus impulse (shape + (3,)) and the
    transferred velocity alone (momentum / mass, 0 where empty).
    """
    grid_m = np.zeros(shape)
    grid_p = np.zeros(tuple(shape) + (3,))
    grid_f = np.zeros(tuple(shape) + (3,))
    for p in range(len(x)):
        sxx, syy, szz, syz, sxz, sxy = stress6[p]
        S = np.array([[sxx, sxy, sxz], [sxy, syy, syz], [sxz, syz, szz]])
        for node, w, r in stencil(x[p], origin, dx):
            grid_m[node] += w * mass[p]
            grid_p[node] += w * mass[p] * (v[p] + C[p] @ r)
            grid_f[node] += -dt * vol[p] * 4.0 / dx ** 2 * w * (S @ r)
    with np.errstate(invalid="ignore", divide="ignore"):
        v_star = np.where(grid_m[..., None] > 0, grid_p / grid_m[..., None], 0.0)
    return grid_m, grid_p + grid_f, v_star


def g2p_3d(x, v, grid_v, grid_v_star, flip, origin, dx, dt):
    """3D APIC gather with a FLIP fraction. Returns the new velocities, C (n, 3, 3) (C = 4 /
    dx^2 sum w v_i (x_i - x_p)^T), the advected positions and ln det(I + dt C)."""
    n = len(x)
    v_new, C, x_new, dlogJ = np.zeros((n, 3)), np.zeros((n, 3, 3)), x.copy(), np.zeros(n)
    for p in range(n):
        v_pic = np.zeros(3)
        v_star = np.zeros(3)
        for node, w, r in stencil(x[p], origin, dx):
            v_pic += w * grid_v[node]
            v_star += w * grid_v_star[node]
            C[p] += 4.0 / dx ** 2 * w * np.outer(grid_v[node], r)
        v_new[p] = v_pic + flip * (v[p] - v_star)
        x_new[p] = x[p] + dt * v_pic
        dlogJ[p] = np.log(np.linalg.det(np.eye(3) + dt * C[p]))
    return v_new, C, x_new, dlogJ


def segment_meets_box(a, b, half, samples=20001):
    """Whether the body-frame segment a-b meets the closed box |x_i| <= half_i, by sampling
    (None when the nearest sample is within 1e-9 of the surface: too close to call). A zero
    half extent is a plate: the segment is intersected with its plane instead (None when an
    end lies within 1e-12 of the plane)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    zero = np.flatnonzero(np.asarray(half) == 0)
    if zero.size:
        ax = zero[0]
        if min(abs(a[ax]), abs(b[ax])) < 1e-12:
            return None
        if np.sign(a[ax]) == np.sign(b[ax]):
            return False
        t = a[ax] / (a[ax] - b[ax])
        q = np.abs(a + t * (b - a)) - half
        if np.abs(np.delete(q, ax)).min() < 1e-9:
            return None
        return bool(np.all(np.delete(q, ax) <= 0))
    s = np.linspace(0.0, 1.0, samples)[:, None]
    q = (np.abs(a + s * (b - a)) - half).max(axis=1)
    if np.abs(q).min() < 1e-9 * np.abs(b - a).max() + 1e-12:
        return None
    return bool((q <= 0).any())
