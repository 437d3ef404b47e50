"""Numba kernels of the 3D MPM step (private; the driver is ``simulation3d.py``).

The same scheme as the plane-strain kernels (:mod:`.kernels`), whose helpers it shares: the
B-spline weights, the point blocks, the constitutive update (:func:`.kernels._stress_update`, one
function for both solvers) and the contact velocity (:func:`.kernels._contact_velocity3`).

Layout of the state arrays (n material points, grid of nx by ny by nz nodes, node (i, j, k) at
``origin + (i, j, k) * dx``; axes (x, y, z), z up):

* ``x``, ``v`` : (n, 3) float64, positions and velocities
* ``C``      : (n, 3, 3) float64, APIC affine matrix, also the velocity gradient
  ``C[a, b] = d v_a / d x_b``
* ``J``      : (n,) float64, volume ratio det F (density rho_c / J)
* ``stress`` : (n, 6) float64, Cauchy stress (sxx, syy, szz, syz, sxz, sxy)
* ``grid``   : (nx, ny, nz, 4) float64, mass and momentum; the grid update turns the momentum
  into the node velocity in place (``grid[..., 1:4]``)
* ``grid_v_star`` : (nx, ny, nz, 4) float64, the transferred velocity alone (for FLIP),
  and a zero (so that a node's values fill one :mod:`.simd` vector)
* ``grid1``  : (nx, ny, nz, 14) float64, the field contact's second velocity field near the
  intruders (components in :data:`F1_MASS` ...), and ``side_mask`` (n,) int64, each point's
  stencil nodes that are through a body (27 bits, bit 9 i + 3 j + k)

Intruders are unions of primitives, boxes or sampled signed distances: ``bodies`` = (pos (m, 3)
the intruders' centres, prim_start (m,) and prim_count (m,) each intruder's primitives, then per
primitive: prim_pos (P, 3) its world centre, prim_rot (P, 3, 3) its rotation (columns: its axes
in the world frame), prim_half (P, 3) its half extents, prim_part (P,) its part index,
prim_kind (P,) :data:`PRIM_BOX` or :data:`PRIM_GRID`, prim_grid (P, 8) a grid primitive's
lattice (origin (3) in its frame, spacing, nodes n0, n1, n2, offset into ``sdf``), sdf (N,) the
lattices' values). A box's zero half extent is a zero-thickness rectangular plate; a node
exactly on it belongs to the side its axis points to (the 2D solver's rule: a node on a plate
belongs to the side to its left). A grid primitive is a closed body (a mesh) whose signed
distance was sampled once on a lattice (:class:`.shapes3d.Mesh3D`), read by trilinear
interpolation.

Kernels that loop over material points split them into ``n_blocks`` contiguous blocks run under
``prange``; P2G scatters into one grid buffer per block and reduces afterwards (no atomics,
deterministic sums for a given block count).
"""

import numpy as np
from numba import njit, prange

from .simd import vec4, vec4_add_to, vec4_fma, vec4_get, vec4_load, vec4_scale
from .kernels import (CONTACT_COULOMB, _block_bounds, _bspline_weights, _contact_velocity3,
                      _exp_small, _log_near_one, _stress_update)

# Stress component indices.
XX, YY, ZZ, YZ, XZ, XY = 0, 1, 2, 3, 4, 5

# Components of the second field grid1 (field contact).
F1_MASS = 0          # mass
F1_MOM = 1           # momentum plus internal impulse (3); the node velocity after the update
F1_MOM_STAR = 4      # transferred momentum alone (3); transferred velocity after the update
F1_NORMAL = 7        # mass-weighted outward normal of the points seeing the node through a body (3)
F1_BODY = 10         # mass-weighted intruder index
F1_FRONT = 11        # mass-weighted outward normal of the near points of the first field (3)
F1_SIZE = 14

BUF_CHANNELS = 8     # P2G's block buffer a node: mass, momentum (3), impulse (3), 0 (two vec4)

NO_WALL = -(1 << 30)  # a wall index outside every grid: no upper wall in z

PRIM_BOX = 0    # a box or zero-thickness plate, exact distance and clipping
PRIM_GRID = 1   # a signed distance sampled on a lattice (a mesh)
FAR = 1e30      # the distance read off a grid primitive's lattice: no surface near

# Which components are the x, y, z components of vectors (reversed when folded at a wall).
MAIN_AXIS = np.array([[0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], np.bool_)
FIELD1_AXIS = np.zeros((3, F1_SIZE), np.bool_)
for _a in range(3):
    for _c in (F1_MOM, F1_MOM_STAR, F1_NORMAL, F1_FRONT):
        FIELD1_AXIS[_a, _c + _a] = True


@njit(cache=True, inline="always")
def _pick(i, a, b, c):
    return a if i == 0 else (b if i == 1 else c)


STENCIL_REACH = 1.5 * np.sqrt(3.0)
"""Cells: the farthest a point's stencil node lies from it (1.5 cells in each axis)."""
NEAR_POINT = STENCIL_REACH + 1.0
"""Cells: a point farther than this from every body cannot see a node through one, nor
contribute to the outward normal of a node less than a cell in front of a surface (the field
contact's front is at most one cell): it skips the field contact's tests."""

# ---------------------------------------------------------------------------- box geometry
@njit(cache=True, inline="always")
def _to_body(px, py, pz, k, pos, rot):
    """World point -> body frame of intruder k (R^T (p - centre))."""
    rx = px - pos[k, 0]
    ry = py - pos[k, 1]
    rz = pz - pos[k, 2]
    return (rot[k, 0, 0] * rx + rot[k, 1, 0] * ry + rot[k, 2, 0] * rz,
            rot[k, 0, 1] * rx + rot[k, 1, 1] * ry + rot[k, 2, 1] * rz,
            rot[k, 0, 2] * rx + rot[k, 1, 2] * ry + rot[k, 2, 2] * rz)


@njit(cache=True)
def _box_sdf(px, py, pz, k, pos, rot, half):
    """Signed distance (negative inside) of a world point to box k and the outward unit
    normal (the distance's gradient, world frame). For a zero-thickness plate the normal
    points to the point's side; on the plate itself, along the body axis of zero extent."""
    b0, b1, b2 = _to_body(px, py, pz, k, pos, rot)
    q0 = abs(b0) - half[k, 0]
    q1 = abs(b1) - half[k, 1]
    q2 = abs(b2) - half[k, 2]
    s0 = 1.0 if b0 >= 0.0 else -1.0
    s1 = 1.0 if b1 >= 0.0 else -1.0
    s2 = 1.0 if b2 >= 0.0 else -1.0
    o0 = max(q0, 0.0)
    o1 = max(q1, 0.0)
    o2 = max(q2, 0.0)
    d = np.sqrt(o0 * o0 + o1 * o1 + o2 * o2)
    if d > 0.0:
        g0 = s0 * o0 / d
        g1 = s1 * o1 / d
        g2 = s2 * o2 / d
    else:  # inside or on the surface: the face nearest
        d = max(q0, max(q1, q2))
        g0 = s0 if q0 == d else 0.0
        g1 = s1 if (q1 == d and g0 == 0.0) else 0.0
        g2 = s2 if (g0 == 0.0 and g1 == 0.0) else 0.0
    return (d, rot[k, 0, 0] * g0 + rot[k, 0, 1] * g1 + rot[k, 0, 2] * g2,
            rot[k, 1, 0] * g0 + rot[k, 1, 1] * g1 + rot[k, 1, 2] * g2,
            rot[k, 2, 0] * g0 + rot[k, 2, 1] * g1 + rot[k, 2, 2] * g2)


@njit(cache=True)
def _segment_hits_box(ax, ay, az, bx, by, bz, k, pos, rot, half):
    """True when the world segment a-b meets box k (closed), the field contact's test of
    whether a point and a node lie on the same side of the body's surface.

    Slab clipping in the body frame (:func:`_body_segment_hits_box`)."""
    a0, a1, a2 = _to_body(ax, ay, az, k, pos, rot)
    b0, b1, b2 = _to_body(bx, by, bz, k, pos, rot)
    return _body_segment_hits_box(a0, a1, a2, b0, b1, b2, half[k, 0], half[k, 1], half[k, 2])


@njit(cache=True, inline="always")
def _body_segment_hits_box(a0, a1, a2, b0, b1, b2, h0, h1, h2):
    """True when the segment a-b, in the body frame of a box of half extents (h0, h1, h2),
    meets the box (closed).

    An axis of zero half extent is the plane of a zero-thickness plate: the segment meets it
    only when a and b lie on different sides, an end exactly on the plane counting as on the
    positive side (so a node on the plate belongs to that side, and a point there sees it
    through the plate). Those sign tests come first: they need no division and reject most
    segments (the answer is the same in any axis order: the clipped interval is an
    intersection)."""
    for axis in range(3):
        if _pick(axis, h0, h1, h2) == 0.0:
            if (_pick(axis, a0, a1, a2) >= 0.0) == (_pick(axis, b0, b1, b2) >= 0.0):
                return False
    t_lo = 0.0
    t_hi = 1.0
    for axis in range(3):
        pa = _pick(axis, a0, a1, a2)
        pb = _pick(axis, b0, b1, b2)
        h = _pick(axis, h0, h1, h2)
        u = pb - pa
        if h > 0.0:
            if u == 0.0:
                if abs(pa) > h:
                    return False
                continue
            t1 = (-h - pa) / u
            t2 = (h - pa) / u
            if t1 > t2:
                t1, t2 = t2, t1
        else:
            t1 = pa / (pa - pb)
            t2 = t1
        t_lo = max(t_lo, t1)
        t_hi = min(t_hi, t2)
        if t_lo > t_hi:
            return False
    return True


@njit(cache=True, inline="always")
def _body_grid_sdf(b0, b1, b2, meta, q, sdf):
    """Trilinear interpolation of grid primitive q's sampled signed distance at the body-frame
    point b, and the interpolant's gradient (body frame, not normalised): (d, g0, g1, g2).
    Off the lattice: (:data:`FAR`, 0, 0, 1)."""
    h = meta[q, 3]
    n0, n1, n2 = int(meta[q, 4]), int(meta[q, 5]), int(meta[q, 6])
    u0 = (b0 - meta[q, 0]) / h
    u1 = (b1 - meta[q, 1]) / h
    u2 = (b2 - meta[q, 2]) / h
    if not (0.0 <= u0 <= n0 - 1 and 0.0 <= u1 <= n1 - 1 and 0.0 <= u2 <= n2 - 1):
        return FAR, 0.0, 0.0, 1.0
    i = min(int(u0), n0 - 2)
    j = min(int(u1), n1 - 2)
    k = min(int(u2), n2 - 2)
    f0, f1, f2 = u0 - i, u1 - j, u2 - k
    base = int(meta[q, 7]) + (i * n1 + j) * n2 + k
    c000 = sdf[base]
    c001 = sdf[base + 1]
    c010 = sdf[base + n2]
    c011 = sdf[base + n2 + 1]
    c100 = sdf[base + n1 * n2]
    c101 = sdf[base + n1 * n2 + 1]
    c110 = sdf[base + n1 * n2 + n2]
    c111 = sdf[base + n1 * n2 + n2 + 1]
    # along the last axis, then the middle, then the first
    c00 = c000 + f2 * (c001 - c000)
    c01 = c010 + f2 * (c011 - c010)
    c10 = c100 + f2 * (c101 - c100)
    c11 = c110 + f2 * (c111 - c110)
    c0 = c00 + f1 * (c01 - c00)
    c1 = c10 + f1 * (c11 - c10)
    d = c0 + f0 * (c1 - c0)
    g0 = (c1 - c0) / h
    g1 = ((1.0 - f0) * (c01 - c00) + f0 * (c11 - c10)) / h
    e0 = (1.0 - f1) * (c001 - c000) + f1 * (c011 - c010)
    e1 = (1.0 - f1) * (c101 - c100) + f1 * (c111 - c110)
    g2 = ((1.0 - f0) * e0 + f0 * e1) / h
    return d, g0, g1, g2


@njit(cache=True)
def _grid_sdf(px, py, pz, q, pos, rot, meta, sdf):
    """Signed distance (negative inside) of a world point to grid primitive q and the outward
    unit normal there (the interpolant's gradient, world frame)."""
    b0, b1, b2 = _to_body(px, py, pz, q, pos, rot)
    d, g0, g1, g2 = _body_grid_sdf(b0, b1, b2, meta, q, sdf)
    norm = np.sqrt(g0 * g0 + g1 * g1 + g2 * g2)
    if norm > 0.0:
        g0, g1, g2 = g0 / norm, g1 / norm, g2 / norm
    else:
        g0, g1, g2 = 0.0, 0.0, 1.0
    return (d, rot[q, 0, 0] * g0 + rot[q, 0, 1] * g1 + rot[q, 0, 2] * g2,
            rot[q, 1, 0] * g0 + rot[q, 1, 1] * g1 + rot[q, 1, 2] * g2,
            rot[q, 2, 0] * g0 + rot[q, 2, 1] * g1 + rot[q, 2, 2] * g2)


@njit(cache=True)
def _segment_hits_grid(ax, ay, az, bx, by, bz, q, pos, rot, meta, sdf):
    """True when the world segment a-b reaches grid primitive q (its interpolated distance
    <= 0 somewhere on it), the field contact's test for a sampled body.

    Sphere tracing from a, by the distance read (at least a quarter of the lattice spacing a
    step), then b itself: exact where the interpolant is a distance (1-Lipschitz); a body
    thinner than the lattice spacing can be missed."""
    a0, a1, a2 = _to_body(ax, ay, az, q, pos, rot)
    b0, b1, b2 = _to_body(bx, by, bz, q, pos, rot)
    u0, u1, u2 = b0 - a0, b1 - a1, b2 - a2
    length = np.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
    d_a = _body_grid_sdf(a0, a1, a2, meta, q, sdf)[0]
    if d_a <= 0.0:
        return True
    if d_a > length:
        return False
    d_b = _body_grid_sdf(b0, b1, b2, meta, q, sdf)[0]
    if d_b <= 0.0:
        return True
    if d_b > length:
        return False
    min_step = 0.25 * meta[q, 3]
    t = 0.0
    d = d_a
    while True:
        t += max(d, min_step)
        if t >= length:
            return False
        r = t / length
        d = _body_grid_sdf(a0 + r * u0, a1 + r * u1, a2 + r * u2, meta, q, sdf)[0]
        if d <= 0.0:
            return True


@njit(cache=True)
def _intruder_sdf(px, py, pz, k, bodies):
    """Signed distance of a world point to intruder k (the union of its boxes), the outward
    normal there and the part index of the nearest box: (d, nx, ny, nz, part)."""
    _, start, count, qpos, qrot, qhalf, qpart, qkind, qgrid, sdf = bodies
    best, bnx, bny, bnz, part = 1e300, 0.0, 0.0, 1.0, -1
    for q in range(start[k], start[k] + count[k]):
        if qkind[q] == PRIM_BOX:
            d, nxo, nyo, nzo = _box_sdf(px, py, pz, q, qpos, qrot, qhalf)
        else:
            d, nxo, nyo, nzo = _grid_sdf(px, py, pz, q, qpos, qrot, qgrid, sdf)
        if d < best:
            best, bnx, bny, bnz, part = d, nxo, nyo, nzo, qpart[q]
    return best, bnx, bny, bnz, part


@njit(cache=True)
def _segment_hits_intruder(ax, ay, az, bx, by, bz, k, bodies):
    """True when the world segment a-b meets any primitive of intruder k."""
    _, start, count, qpos, qrot, qhalf, _, qkind, qgrid, sdf = bodies
    for q in range(start[k], start[k] + count[k]):
        if qkind[q] == PRIM_BOX:
            if _segment_hits_box(ax, ay, az, bx, by, bz, q, qpos, qrot, qhalf):
                return True
        elif _segment_hits_grid(ax, ay, az, bx, by, bz, q, qpos, qrot, qgrid, sdf):
            return True
    return False


@njit(cache=True, inline="always")
def _nearest_intruder(px, py, pz, pos, reach):
    """Index of the intruder whose centre is nearest the point within its ``reach``, or -1."""
    best = -1
    best_r2 = 1e300
    for k in range(pos.shape[0]):
        if reach[k] < 0.0:
            continue
        rx = px - pos[k, 0]
        ry = py - pos[k, 1]
        rz = pz - pos[k, 2]
        r2 = rx * rx + ry * ry + rz * rz
        if r2 <= reach[k] * reach[k] and r2 < best_r2:
            best = k
            best_r2 = r2
    return best


@njit(cache=True, inline="always")
def _body_velocity(px, py, pz, k, pos, vel, omega):
    """Velocity of intruder k's surface at world point p: v + omega x (p - centre), with the
    body turning at ``omega`` (n_int, 3) (rad/s, world frame) about its position ``pos``."""
    rx = px - pos[k, 0]
    ry = py - pos[k, 1]
    rz = pz - pos[k, 2]
    return (vel[k, 0] + omega[k, 1] * rz - omega[k, 2] * ry,
            vel[k, 1] + omega[k, 2] * rx - omega[k, 0] * rz,
            vel[k, 2] + omega[k, 0] * ry - omega[k, 1] * rx)


@njit(cache=True, inline="always")
def _point_sides(px, py, pz, ix, iy, iz, origin, dx, bodies, reach):
    """Which of a point's 27 stencil nodes (base ix, iy, iz) lie through an intruder from it.

    Returns (mask, k, nx, ny, nz): the 27-bit mask, the nearest intruder within reach (-1 if
    none) and the outward unit normal of its surface at the point. A node's bit is set when the
    segment from the point to it meets any primitive of the intruder (:func:`_segment_hits_box`,
    evaluated box by box with the point taken to each box's frame once;
    :func:`_segment_hits_grid`)."""
    best = _nearest_intruder(px, py, pz, bodies[0], reach)
    if best < 0:
        return 0, -1, 0.0, 0.0, 0.0
    sd, nxo, nyo, nzo, _ = _intruder_sdf(px, py, pz, best, bodies)
    if sd > NEAR_POINT * dx:  # no stencil node or front node of this point is near the body
        return 0, -1, 0.0, 0.0, 0.0
    mask = 0
    if sd > STENCIL_REACH * dx:  # no segment to a stencil node can meet the body
        return mask, best, nxo, nyo, nzo
    _, start, count, qpos, qrot, qhalf, _, qkind, qgrid, sdf = bodies
    for q in range(start[best], start[best] + count[best]):
        if qkind[q] != PRIM_BOX:
            for i in range(3):
                xn = origin[0] + (ix + i) * dx
                for j in range(3):
                    yn = origin[1] + (iy + j) * dx
                    for k in range(3):
                        bit = 1 << (9 * i + 3 * j + k)
                        if not mask & bit and _segment_hits_grid(
                                px, py, pz, xn, yn, origin[2] + (iz + k) * dx, q, qpos, qrot,
                                qgrid, sdf):
                            mask |= bit
            continue
        h0, h1, h2 = qhalf[q, 0], qhalf[q, 1], qhalf[q, 2]
        a0, a1, a2 = _to_body(px, py, pz, q, qpos, qrot)
        for i in range(3):
            xn = origin[0] + (ix + i) * dx
            for j in range(3):
                yn = origin[1] + (iy + j) * dx
                for k in range(3):
                    bit = 1 << (9 * i + 3 * j + k)
                    if mask & bit:
                        continue
                    zn = origin[2] + (iz + k) * dx
                    b0, b1, b2 = _to_body(xn, yn, zn, q, qpos, qrot)
                    if _body_segment_hits_box(a0, a1, a2, b0, b1, b2, h0, h1, h2):
                        mask |= bit
    return mask, best, nxo, nyo, nzo


# ---------------------------------------------------------------------------- P2G
@njit(cache=True, inline="always")
def _scatter(bb, b1, mask, near, kp, pn, node, frac, w, lanes):
    """Add one point's mass, APIC momentum m (v + C r) and force (stress . r), r = x_node -
    x_p (the stress premultiplied by -dt V D^-1), to its 27 stencil nodes: to the block buffer
    ``bb`` (flat, :data:`BUF_CHANNELS` a node: node (i ny + j) nz + k at 8 ((i ny + j) nz + k))
    or, for the nodes of ``mask``, to the second field ``b1``. ``near`` (a constant at each
    call, so the far call compiles without the tests): the point is near intruder ``kp``, whose
    outward normal at the point is pn; its own-field nodes then add that normal to the second
    field's front normal.
    A node's eight channels (m, m v + m C r, stress . r, 0) are affine in r, so they are
    carried as :mod:`.simd` vectors: ``lanes`` = (c, d_x, d_y, d_z), each as two vectors
    (lanes 0-3, then 4-7), the channels at r = 0 and their change per metre of r along x, y and z.
    Summed axis by axis so that the loop over the last axis does the least. The point's
    values come packed: ``node`` = (ix, iy, iz, ny, nz), its base node and the grid's strides;
    ``frac`` = (fx, fy, fz, dx); ``w`` its nine B-spline weights (x, y, z)."""
    ix, iy, iz, ny, nz = node
    fx, fy, fz, dx = frac
    wx0, wx1, wx2, wy0, wy1, wy2, wz0, wz1, wz2 = w
    c_lo, c_hi, dx_lo, dx_hi, dy_lo, dy_hi, dz_lo, dz_hi = lanes
    pnx, pny, pnz = pn
    for i in range(3):
        wx = _pick(i, wx0, wx1, wx2)
        dpx = (i - fx) * dx
        lo_i = vec4_fma(dx_lo, dpx, c_lo)
        hi_i = vec4_scale(dx_hi, dpx)  # no force at r = 0
        for j in range(3):
            wxy = wx * _pick(j, wy0, wy1, wy2)
            dpy = (j - fy) * dx
            lo_ij = vec4_fma(dy_lo, dpy, lo_i)
            hi_ij = vec4_fma(dy_hi, dpy, hi_i)
            row = ((ix + i) * ny + iy + j) * nz + iz
            for k in range(3):
                wn = wxy * _pick(k, wz0, wz1, wz2)
                dpz = (k - fz) * dx
                lo = vec4_scale(vec4_fma(dz_lo, dpz, lo_ij), wn)  # m, momentum (3)
                hi = vec4_scale(vec4_fma(dz_hi, dpz, hi_ij), wn)  # force (3), 0
                if near:
                    wm = vec4_get(lo, 0)
                    gi, gj, gk = ix + i, iy + j, iz + k
                    if mask & (1 << (9 * i + 3 * j + k)):
                        c = b1[gi, gj, gk]
                        c[F1_MASS] += wm
                        for a in range(3):
                            c[F1_MOM + a] += vec4_get(lo, 1 + a) + vec4_get(hi, a)
                            c[F1_MOM_STAR + a] += vec4_get(lo, 1 + a)
                        c[F1_NORMAL] += wm * pnx
                        c[F1_NORMAL + 1] += wm * pny
                        c[F1_NORMAL + 2] += wm * pnz
                        c[F1_BODY] += wm * kp
                        continue
                    # the grains' own field next to a body: its outward normal
                    b1[gi, gj, gk, F1_FRONT] += wm * pnx
                    b1[gi, gj, gk, F1_FRONT + 1] += wm * pny
                    b1[gi, gj, gk, F1_FRONT + 2] += wm * pnz
                q = BUF_CHANNELS * (row + k)
                vec4_add_to(bb, q, lo)
                vec4_add_to(bb, q + 4, hi)


@njit(cache=True, parallel=True, fastmath=True)
def _p2g(x, v, C, mass, vol0, J, stress, origin, dx, dt, n_blocks, grid, grid_v_star, buf,
         rows, bodies, reach, box, side_mask, grid1, buf1):
    """Scatter mass, APIC momentum and internal force (dt * div sigma) to the grid.

    ``buf`` (n_blocks, nx, ny, nz, :data:`BUF_CHANNELS`) is scratch (mass, momentum,
    impulse, 0 per block); ``grid``
    and ``grid_v_star`` are overwritten. Each block touches only the node layers
    ``rows[b, 0] <= i < rows[b, 1]`` its points reach (``rows`` (n_blocks, 2) int64, set here):
    the points are sorted by x at the start, so a block clears and the reduction reads a slab
    of the grid, not all of it, once per block. Material that sees a node through an intruder goes to
    the node's second field ``grid1`` (only the node box ``box`` = (i0, i1, j0, j1, k0, k1) of
    it and of ``buf1`` (n_blocks, nx, ny, nz, 14) is touched) and sets the node's bit in
    ``side_mask``, as in the 2D :func:`.kernels._p2g`.
    """
    if buf.shape[4] != BUF_CHANNELS or not buf.flags.c_contiguous:
        raise ValueError("P2G's buffer must be C-contiguous with BUF_CHANNELS channels a node")
    n = x.shape[0]
    inv_dx = 1.0 / dx
    dinv = 4.0 * inv_dx * inv_dx  # APIC D^-1 for quadratic B-splines
    nx, ny, nz = grid.shape[0], grid.shape[1], grid.shape[2]
    i0, i1, j0, j1, k0, k1 = box
    layer = ny * nz
    for b in prange(n_blocks):
        bb = buf[b].reshape(nx * layer * BUF_CHANNELS)  # node (i ny + j) nz + k at 8 (...)
        b1 = buf1[b]
        b1[i0:i1, j0:j1, k0:k1, :] = 0.0
        start, end = _block_bounds(n, n_blocks, b)
        lo = nx
        hi = 0
        for p in range(start, end):
            ix = int((x[p, 0] - origin[0]) * inv_dx - 0.5)  # as _bspline_weights
            lo = min(lo, ix)
            hi = max(hi, ix + 3)
        lo = min(lo, hi)
        rows[b, 0] = lo
        rows[b, 1] = hi
        bb[BUF_CHANNELS * lo * layer:BUF_CHANNELS * hi * layer] = 0.0
        for p in range(start, end):
            ix, fx, wx0, wx1, wx2 = _bspline_weights((x[p, 0] - origin[0]) * inv_dx)
            iy, fy, wy0, wy1, wy2 = _bspline_weights((x[p, 1] - origin[1]) * inv_dx)
            iz, fz, wz0, wz1, wz2 = _bspline_weights((x[p, 2] - origin[2]) * inv_dx)
            mask, kp, pnx, pny, pnz = _point_sides(x[p, 0], x[p, 1], x[p, 2], ix, iy, iz,
                                                   origin, dx, bodies, reach)
            side_mask[p] = mask
            m = mass[p]
            # force on node i: -V sigma . grad w_i, grad w_i = w_i D^-1 (x_i - x_p)
            kf = -dt * vol0[p] * J[p] * dinv
            sxx = kf * stress[p, XX]
            syy = kf * stress[p, YY]
            szz = kf * stress[p, ZZ]
            syz = kf * stress[p, YZ]
            sxz = kf * stress[p, XZ]
            sxy = kf * stress[p, XY]
            # the eight channels at r = 0 and per metre of r (see _scatter)
            lanes = (vec4(m, m * v[p, 0], m * v[p, 1], m * v[p, 2]), vec4(0.0, 0.0, 0.0, 0.0),
                     vec4(0.0, m * C[p, 0, 0], m * C[p, 1, 0], m * C[p, 2, 0]),
                     vec4(sxx, sxy, sxz, 0.0),
                     vec4(0.0, m * C[p, 0, 1], m * C[p, 1, 1], m * C[p, 2, 1]),
                     vec4(sxy, syy, syz, 0.0),
                     vec4(0.0, m * C[p, 0, 2], m * C[p, 1, 2], m * C[p, 2, 2]),
                     vec4(sxz, syz, szz, 0.0))
            node = (ix, iy, iz, ny, nz)
            frac = (fx, fy, fz, dx)
            w = (wx0, wx1, wx2, wy0, wy1, wy2, wz0, wz1, wz2)
            # a point far from every body (most) takes the loop without the side tests
            if kp < 0:
                _scatter(bb, b1, 0, False, -1, (0.0, 0.0, 0.0), node, frac, w, lanes)
            else:
                _scatter(bb, b1, mask, True, kp, (pnx, pny, pnz), node, frac, w, lanes)
    for i in prange(nx):
        for j in range(ny):
            for k in range(nz):
                sm = 0.0
                for b in range(n_blocks):
                    if rows[b, 0] <= i < rows[b, 1]:
                        sm += buf[b, i, j, k, 0]
                grid[i, j, k, 0] = sm
                for a in range(3):
                    sp = 0.0
                    sf = 0.0
                    for b in range(n_blocks):
                        if rows[b, 0] <= i < rows[b, 1]:
                            sp += buf[b, i, j, k, 1 + a]
                            sf += buf[b, i, j, k, 4 + a]
                    grid[i, j, k, 1 + a] = sp + sf
                    grid_v_star[i, j, k, a] = sp / sm if sm > 0.0 else 0.0
    for i in prange(i0, i1):
        for j in range(j0, j1):
            for k in range(k0, k1):
                for c in range(F1_SIZE):
                    acc = 0.0
                    for b in range(n_blocks):
                        acc += buf1[b, i, j, k, c]
                    grid1[i, j, k, c] = acc


# ---------------------------------------------------------------------------- walls
@njit(cache=True)
def _fold_axis(g, lo, hi, is_normal):
    """Mirror walls at node layers ``lo`` and ``hi`` (an index outside the array: no wall) along axis 0 of
    ``g`` (n0, n1, n2, nc): each ghost layer's sums go to its mirror layer with the wall-normal
    components (``is_normal`` (nc,)) reversed, and are emptied; on a wall layer the sums double
    and the normal components vanish. This is what mirror images of the material points would
    put on the real nodes (the 2D :func:`.kernels._fold_walls`)."""
    n0, n1, n2, nc = g.shape
    for a in range(n1):
        for b in range(n2):
            for kk in range(1, 4):
                for side in range(2):
                    w, gh = (lo + kk, lo - kk) if side == 0 else (hi - kk, hi + kk)
                    if 0 <= gh < n0 and 0 <= w < n0:
                        for c in range(nc):
                            g[w, a, b, c] += -g[gh, a, b, c] if is_normal[c] else g[gh, a, b, c]
                            g[gh, a, b, c] = 0.0
            for wall in (lo, hi):
                if 0 <= wall < n0:
                    for c in range(nc):
                        g[wall, a, b, c] = 0.0 if is_normal[c] else 2.0 * g[wall, a, b, c]


@njit(cache=True)
def _mirror_axis(g, lo, hi, is_normal, c0, c1, zero_normal):
    """Ghost layers along axis 0 of ``g`` = mirror images of the real ones for components
    c0:c1 (a velocity: the normal component reversed; zero on the wall layers if
    ``zero_normal``)."""
    n0, n1, n2, _ = g.shape
    for a in range(n1):
        for b in range(n2):
            for wall in (lo, hi):
                if zero_normal and 0 <= wall < n0:
                    for c in range(c0, c1):
                        if is_normal[c]:
                            g[wall, a, b, c] = 0.0
            for kk in range(1, 4):
                for side in range(2):
                    w, gh = (lo + kk, lo - kk) if side == 0 else (hi - kk, hi + kk)
                    if 0 <= gh < n0 and 0 <= w < n0:
                        for c in range(c0, c1):
                            g[gh, a, b, c] = -g[w, a, b, c] if is_normal[c] else g[w, a, b, c]


@njit(cache=True)
def _fold_walls(g, walls, axis_mask):
    """Fold the ghost nodes of ``g`` (nx, ny, nz, nc) at the side walls x, the side walls y and
    the floor, in that order (corner ghosts travel through both folds, as their images
    would). ``walls`` = (i_lo, i_hi, j_lo, j_hi, k_lo); ``axis_mask`` (3, nc): the x, y, z
    vector components."""
    _fold_axis(g, walls[0], walls[1], axis_mask[0])
    _fold_axis(g.transpose(1, 0, 2, 3), walls[2], walls[3], axis_mask[1])
    _fold_axis(g.transpose(2, 1, 0, 3), walls[4], NO_WALL, axis_mask[2])


@njit(cache=True)
def _mirror_ghosts(g, walls, axis_mask, c0, c1, zero_normal=True):
    """Refill the ghost nodes' components c0:c1 of ``g`` from their mirrors (x, y, floor);
    ``zero_normal``: and zero the wall-normal components on the wall planes."""
    _mirror_axis(g, walls[0], walls[1], axis_mask[0], c0, c1, zero_normal)
    _mirror_axis(g.transpose(1, 0, 2, 3), walls[2], walls[3], axis_mask[1], c0, c1, zero_normal)
    _mirror_axis(g.transpose(2, 1, 0, 3), walls[4], NO_WALL, axis_mask[2], c0, c1, zero_normal)


# ---------------------------------------------------------------------------- grid update
@njit(cache=True, inline="always")
def _wall_share(i, j, k, walls):
    """Weight of a node in the force sums: a node on a wall plane shares its force with its
    mirror image (1/2 per wall); -1 for a ghost node."""
    if i < walls[0] or i > walls[1] or j < walls[2] or j > walls[3] or k < walls[4]:
        return -1.0
    return ((0.5 if i == walls[0] or i == walls[1] else 1.0)
            * (0.5 if j == walls[2] or j == walls[3] else 1.0) * (0.5 if k == walls[4] else 1.0))


@njit(cache=True, parallel=True, fastmath=True)
def _grid_update(grid, origin, dx, dt, gravity, damping, walls, bodies, vel, omega, contact,
                 mu_w, part_force, grid1, box, front, reach, field_wall_normal):
    """Momentum to velocity, gravity, damping, bed walls, intruder contact (field contact).

    ``grid[..., 1:4]`` becomes the node velocity in place; ``part_force`` (n_int, 3) is set to
    the force of the grains on each intruder. Walls: smooth symmetry planes at node layers
    ``walls`` = (i_lo, i_hi, j_lo, j_hi, k_lo) (:func:`_fold_walls`, :func:`_mirror_ghosts`).
    Contact: :func:`_field_contact`, with the bodies moving at ``vel`` and turning at ``omega``
    (n_int, 3) about their positions.

    ``field_wall_normal`` False zeroes the wall-normal velocity of the second field on the wall
    planes, as of the first (the symmetry); True keeps it, the 2D solver's rule (its second
    field keeps the step's gravity there), for the plane-strain identity check.
    """
    nx, ny, nz = grid.shape[0], grid.shape[1], grid.shape[2]
    part_force[:, :] = 0.0
    i0, i1, j0, j1, k0, k1 = box
    # the second field lives in the node box alone: fold and mirror it there
    near = grid1[i0:i1, j0:j1, k0:k1]
    near_walls = walls - np.array([i0, i0, j0, j0, k0])
    _fold_walls(grid, walls, MAIN_AXIS)
    _fold_walls(near, near_walls, FIELD1_AXIS)
    for i in prange(nx):
        for j in range(ny):
            for k in range(nz):
                m = grid[i, j, k, 0]
                for a in range(3):
                    grid[i, j, k, 1 + a] = ((grid[i, j, k, 1 + a] / m + dt * gravity[a]) * damping
                                            if m > 0.0 else 0.0)
    _field_contact(grid, grid1, box, front, reach, walls, origin, dx, dt, gravity, damping,
                   bodies, vel, omega, contact, mu_w, part_force)
    _mirror_ghosts(near, near_walls, FIELD1_AXIS, F1_MOM, F1_MOM_STAR + 3, not field_wall_normal)
    _mirror_ghosts(grid, walls, MAIN_AXIS, 1, 4)


@njit(cache=True, inline="always")
def _constrain(g, c0, m, share, nvec, vb, coulomb, mu, inv_dt, part_force, k):
    """Apply the contact velocity to the velocity g[c0:c0+3] of a node of mass m pressing on
    a surface of outward normal nvec, adding the momentum it costs to part k's force."""
    vx, vy, vz = g[c0], g[c0 + 1], g[c0 + 2]
    cvx, cvy, cvz, touching = _contact_velocity3(vx, vy, vz, vb[0], vb[1], vb[2], nvec[0],
                                                 nvec[1], nvec[2], coulomb, mu)
    if touching:
        part_force[k, 0] -= share * m * (cvx - vx) * inv_dt
        part_force[k, 1] -= share * m * (cvy - vy) * inv_dt
        part_force[k, 2] -= share * m * (cvz - vz) * inv_dt
        g[c0] = cvx
        g[c0 + 1] = cvy
        g[c0 + 2] = cvz


@njit(cache=True, fastmath=True)
def _field_contact(grid, grid1, box, front, reach, walls, origin, dx, dt, gravity, damping,
                   bodies, vel, omega, contact, mu_w, part_force):
    """Grid update of the second velocity field, where the grains meet the intruders (the 2D
    :func:`.kernels._field_contact` in 3D): the material that sees a node through a body takes
    the body's velocity there if it approaches the surface along its points' mean outward
    normal; the grains' own field is constrained the same way at nodes less than ``front``
    cells in front of the surface. The momentum that costs is the grains' force on the body.
    """
    pos = bodies[0]
    i0, i1, j0, j1, k0, k1 = box
    inv_dt = 1.0 / dt
    nvec = np.empty(3)
    for i in range(i0, i1):
        xi = origin[0] + i * dx
        for j in range(j0, j1):
            yj = origin[1] + j * dx
            for l in range(k0, k1):
                c = grid1[i, j, l]
                m1 = c[F1_MASS]
                n0 = np.sqrt(c[F1_FRONT] ** 2 + c[F1_FRONT + 1] ** 2 + c[F1_FRONT + 2] ** 2)
                share = _wall_share(i, j, l, walls)
                if (m1 <= 0.0 and n0 <= 0.0) or share < 0.0:
                    continue  # (ghost nodes are refilled from their mirrors afterwards)
                zl = origin[2] + l * dx
                k = _nearest_intruder(xi, yj, zl, pos, reach)
                if k < 0:
                    k = int(c[F1_BODY] / m1 + 0.5) if m1 > 0.0 else 0
                sd, sx, sy, sz, part = _intruder_sdf(xi, yj, zl, k, bodies)
                vb = _body_velocity(xi, yj, zl, k, pos, vel, omega)
                coulomb = contact[k] == CONTACT_COULOMB
                if m1 > 0.0:
                    for a in range(3):
                        c[F1_MOM + a] = (c[F1_MOM + a] / m1 + dt * gravity[a]) * damping
                        c[F1_MOM_STAR + a] /= m1
                    nn = np.sqrt(c[F1_NORMAL] ** 2 + c[F1_NORMAL + 1] ** 2 + c[F1_NORMAL + 2] ** 2)
                    for a in range(3):
                        nvec[a] = c[F1_NORMAL + a] / nn if nn > 0.0 else _pick(a, sx, sy, sz)
                    _constrain(c, F1_MOM, m1, share, nvec, vb, coulomb, mu_w[k], inv_dt,
                               part_force, part)
                m0 = grid[i, j, l, 0]
                if front <= 0.0 or m0 <= 0.0 or n0 <= 0.0 or sd >= front * dx:
                    continue
                for a in range(3):
                    nvec[a] = c[F1_FRONT + a] / n0
                _constrain(grid[i, j, l], 1, m0, share, nvec, vb, coulomb, mu_w[k], inv_dt,
                           part_force, part)


# ---------------------------------------------------------------------------- G2P
# fastmath without "nnan" (and "ninf"): those would let LLVM assume away the NaN check below
@njit(cache=True, parallel=True, fastmath={"nsz", "arcp", "contract", "afn", "reassoc"})
def _g2p(x, v, C, dlogJ, grid, grid_v_star, flip, origin, dx, dt, n_blocks, lo, hi, status,
         side_mask, grid1, bodies, vel, omega, reach):
    """Gather velocity and APIC matrix, advect, and record each point's ln det(I + dt C).

    As the 2D :func:`.kernels._g2p` (no J-bar): v = v_pic + flip (v_old - sum w v_star);
    positions and C follow the updated grid; a point reads the nodes of its ``side_mask``
    from the second field; a point whose step would cross an intruder's surface, relative to
    the body moving in the same step (at ``vel`` (n_int, 3), turning at ``omega``), moves with
    the body instead, and a
    point round-off left a hair inside a body is put back on its surface.
    ``status`` (n_blocks, 4): largest squared speed, points outside the safe box [lo, hi],
    NaN velocities, points carried or put back.
    """
    n = x.shape[0]
    inv_dx = 1.0 / dx
    dinv = 4.0 * inv_dx * inv_dx
    ny, nz = grid.shape[1], grid.shape[2]
    n_nodes = grid.shape[0] * ny * nz
    if (grid.shape[3] != 4 or grid_v_star.shape[3] != 4 or not grid.flags.c_contiguous
            or not grid_v_star.flags.c_contiguous):
        raise ValueError("G2P's grid and grid_v_star must be C-contiguous with 4 channels a node")
    gv = grid.reshape(n_nodes * 4)  # node (i ny + j) nz + k at 4 ((i ny + j) nz + k)
    gs = grid_v_star.reshape(n_nodes * 4)
    for b in prange(n_blocks):
        start, end = _block_bounds(n, n_blocks, b)
        vmax2 = 0.0
        n_out = 0
        n_nan = 0
        n_held = 0
        for p in range(start, end):
            ix, fx, wx0, wx1, wx2 = _bspline_weights((x[p, 0] - origin[0]) * inv_dx)
            iy, fy, wy0, wy1, wy2 = _bspline_weights((x[p, 1] - origin[1]) * inv_dx)
            iz, fz, wz0, wz1, wz2 = _bspline_weights((x[p, 2] - origin[2]) * inv_dx)
            mask = side_mask[p]
            # a point with no node through a body (most) takes the loop without the mask test
            if mask == 0:
                (vx, vy, vz, sx, sy, sz, c00, c01, c02, c10, c11, c12, c20, c21,
                 c22) = _gather(gv, gs, grid1, 0, False, ix, iy, iz, ny, nz, fx, fy, fz, wx0,
                                wx1, wx2, wy0, wy1, wy2, wz0, wz1, wz2, dx)
            else:
                (vx, vy, vz, sx, sy, sz, c00, c01, c02, c10, c11, c12, c20, c21,
                 c22) = _gather(gv, gs, grid1, mask, True, ix, iy, iz, ny, nz, fx, fy, fz, wx0,
                                wx1, wx2, wy0, wy1, wy2, wz0, wz1, wz2, dx)
            v[p, 0] = vx + flip * (v[p, 0] - sx)
            v[p, 1] = vy + flip * (v[p, 1] - sy)
            v[p, 2] = vz + flip * (v[p, 2] - sz)
            C[p, 0, 0] = c00 * dinv
            C[p, 0, 1] = c01 * dinv
            C[p, 0, 2] = c02 * dinv
            C[p, 1, 0] = c10 * dinv
            C[p, 1, 1] = c11 * dinv
            C[p, 1, 2] = c12 * dinv
            C[p, 2, 0] = c20 * dinv
            C[p, 2, 1] = c21 * dinv
            C[p, 2, 2] = c22 * dinv
            hit = False
            vbx = vby = vbz = 0.0
            if mask != 0:
                hit, vbx, vby, vbz = _move_hits_intruder(x[p, 0], x[p, 1], x[p, 2], dt * vx,
                                                         dt * vy, dt * vz, dt, bodies, vel,
                                                         omega, reach)
            if hit:  # carried by the body this step, so it stays on its own side
                x[p, 0] += dt * vbx
                x[p, 1] += dt * vby
                x[p, 2] += dt * vbz
                n_held += 1
            else:
                x[p, 0] += dt * vx
                x[p, 1] += dt * vy
                x[p, 2] += dt * vz
            if mask != 0:
                x[p, 0], x[p, 1], x[p, 2], moved = _out_of_intruder(x[p, 0], x[p, 1], x[p, 2],
                                                                    bodies, reach)
                n_held += moved
            dlogJ[p] = _log_near_one(_det_step(C[p], dt))
            s2 = v[p, 0] * v[p, 0] + v[p, 1] * v[p, 1] + v[p, 2] * v[p, 2]
            if s2 != s2:
                n_nan += 1
            elif s2 > vmax2:
                vmax2 = s2
            if not (lo[0] <= x[p, 0] <= hi[0] and lo[1] <= x[p, 1] <= hi[1]
                    and lo[2] <= x[p, 2] <= hi[2]):
                n_out += 1
        status[b, 0] = vmax2
        status[b, 1] = n_out
        status[b, 2] = n_nan
        status[b, 3] = n_held


@njit(cache=True, inline="always")
def _gather(gv, gs, grid1, mask, masked, ix, iy, iz, ny, nz, fx, fy, fz, wx0, wx1, wx2, wy0,
            wy1, wy2, wz0, wz1, wz2, dx):
    """One point's sums over its 27 stencil nodes: sum w v (3), sum w v_star (3) and
    sum w v (x_node - x_p) (9, row-major), each node read from the main grid (``gv``, ``gs``:
    flat, node (i ny + j) nz + k at 4 ((i ny + j) nz + k), lanes (m, v) and (v_star, 0)) or,
    where its bit of ``mask`` is set and ``masked`` is True, from the second field ``grid1``.
    ``masked`` is a constant at each call, so the unmasked call compiles without the test.
    The sums run in :mod:`.simd` vectors of the node's four lanes (lane 0 of the velocity
    sums holds the unused sum w m)."""
    zero = vec4(0.0, 0.0, 0.0, 0.0)
    sv = ss = cx = cy = cz = zero  # sum w (m, v), w (v_star, 0), w (m, v) dx, dy, dz
    for i in range(3):
        wx = _pick(i, wx0, wx1, wx2)
        dpx = (i - fx) * dx
        for j in range(3):
            wxy = wx * _pick(j, wy0, wy1, wy2)
            dpy = (j - fy) * dx
            row = ((ix + i) * ny + iy + j) * nz + iz
            for k in range(3):
                w = wxy * _pick(k, wz0, wz1, wz2)
                dpz = (k - fz) * dx
                if masked and mask & (1 << (9 * i + 3 * j + k)):
                    c = grid1[ix + i, iy + j, iz + k]
                    g = vec4(0.0, c[F1_MOM], c[F1_MOM + 1], c[F1_MOM + 2])
                    h = vec4(c[F1_MOM_STAR], c[F1_MOM_STAR + 1], c[F1_MOM_STAR + 2], 0.0)
                else:
                    q = 4 * (row + k)
                    g = vec4_load(gv, q)
                    h = vec4_load(gs, q)
                sv = vec4_fma(g, w, sv)
                ss = vec4_fma(h, w, ss)
                wg = vec4_scale(g, w)
                cx = vec4_fma(wg, dpx, cx)
                cy = vec4_fma(wg, dpy, cy)
                cz = vec4_fma(wg, dpz, cz)
    return (vec4_get(sv, 1), vec4_get(sv, 2), vec4_get(sv, 3), vec4_get(ss, 0), vec4_get(ss, 1),
            vec4_get(ss, 2), vec4_get(cx, 1), vec4_get(cy, 1), vec4_get(cz, 1), vec4_get(cx, 2),
            vec4_get(cy, 2), vec4_get(cz, 2), vec4_get(cx, 3), vec4_get(cy, 3), vec4_get(cz, 3))


@njit(cache=True, inline="always")
def _det_step(c, dt):
    """det(I + dt c) of a 3 x 3 velocity gradient ``c``: the step's volume ratio."""
    a00 = 1.0 + dt * c[0, 0]
    a11 = 1.0 + dt * c[1, 1]
    a22 = 1.0 + dt * c[2, 2]
    a01 = dt * c[0, 1]
    a02 = dt * c[0, 2]
    a10 = dt * c[1, 0]
    a12 = dt * c[1, 2]
    a20 = dt * c[2, 0]
    a21 = dt * c[2, 1]
    return (a00 * (a11 * a22 - a12 * a21) - a01 * (a10 * a22 - a12 * a20)
            + a02 * (a10 * a21 - a11 * a20))


@njit(cache=True, inline="always")
def _move_hits_intruder(px, py, pz, ux, uy, uz, dt, bodies, vel, omega, reach):
    """Whether the step u from p meets the nearest intruder's surface, taken relative to the
    intruder, which moves in the same step at its velocity (the 2D
    :func:`.kernels._move_hits_intruder`: a body can overrun a point as well as a point cross a
    body). Returns (hit, vbx, vby, vbz), the last three the body's velocity at p."""
    k = _nearest_intruder(px, py, pz, bodies[0], reach)
    if k < 0:
        return False, 0.0, 0.0, 0.0
    vbx, vby, vbz = _body_velocity(px, py, pz, k, bodies[0], vel, omega)
    hit = _segment_hits_intruder(px, py, pz, px + ux - dt * vbx, py + uy - dt * vby,
                                 pz + uz - dt * vbz, k, bodies)
    return hit, vbx, vby, vbz


@njit(cache=True, inline="always")
def _out_of_intruder(px, py, pz, bodies, reach):
    """(px, py, pz, moved): a point inside the nearest intruder moved onto its surface, a hair
    outside (1e-9 m), along the outward normal; any other point unchanged (the 2D
    :func:`.kernels._out_of_intruder`)."""
    k = _nearest_intruder(px, py, pz, bodies[0], reach)
    if k < 0:
        return px, py, pz, False
    sd, nxo, nyo, nzo, _ = _intruder_sdf(px, py, pz, k, bodies)
    if sd >= 0.0:
        return px, py, pz, False
    push = 1e-9 - sd
    return px + push * nxo, py + push * nyo, pz + push * nzo, True


# ---------------------------------------------------------------------------- constitutive
@njit(cache=True, parallel=True, fastmath=True)
def _constitutive_update(C, J, dlogJ, stress, dt, bulk, shear, mu_c, n_blocks):
    """J *= exp(dlogJ), then the shared :func:`.kernels._stress_update` with the velocity
    gradient C for every point."""
    n = J.shape[0]
    for b in prange(n_blocks):
        start, end = _block_bounds(n, n_blocks, b)
        for p in range(start, end):
            J[p] *= _exp_small(dlogJ[p])
            L = C[p]
            s = stress[p]
            sxx, syy, szz, syz, sxz, sxy, _ = _stress_update(
                s[XX], s[YY], s[ZZ], s[YZ], s[XZ], s[XY], L[0, 0], L[0, 1], L[0, 2], L[1, 0],
                L[1, 1], L[1, 2], L[2, 0], L[2, 1], L[2, 2], J[p], dt, bulk, shear, mu_c)
            s[XX] = sxx
            s[YY] = syy
            s[ZZ] = szz
            s[YZ] = syz
            s[XZ] = sxz
            s[XY] = sxy


@njit(cache=True)
def _points_sdf(x, k, bodies, out):
    """Signed distance of each point ``x`` (n, 3) to intruder k into ``out`` (n,)."""
    for p in range(x.shape[0]):
        d, _, _, _, _ = _intruder_sdf(x[p, 0], x[p, 1], x[p, 2], k, bodies)
        out[p] = d


# ---------------------------------------------------------------------------- numba's cache
def _flush_stale_caches(dispatchers, dependency):
    """Empty the on-disk cache of each of ``dispatchers`` older than the file ``dependency``.

    numba keys a cached kernel by its own source file alone (its documented limit: a change in
    a function defined in another file goes unseen), and these kernels inline helpers of
    ``kernels.py`` (:func:`.kernels._stress_update` ...): after an edit there, they would load
    code compiled from the old helpers. This reads numba's cache index through private
    attributes; if they change, it does nothing (then clear ``__pycache__`` by hand).
    Returns the number of caches emptied.
    """
    import os

    flushed = 0
    try:
        changed = os.path.getmtime(dependency)
        for d in dispatchers:
            cache = getattr(d, "_cache", None)
            index = getattr(getattr(cache, "_cache_file", None), "_index_path", None)
            if index and os.path.exists(index) and os.path.getmtime(index) < changed:
                cache.flush()
                flushed += 1
    except (OSError, AttributeError):
        pass
    return flushed


def _own_dispatchers():
    return [f for f in globals().values() if hasattr(f, "py_func") and hasattr(f, "_cache")]


def _check_caches():
    from . import kernels, simd
    return sum(_flush_stale_caches(_own_dispatchers(), dependency)
               for dependency in (kernels.__file__, simd.__file__))


_check_caches()
