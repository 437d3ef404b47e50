"""Numba kernels of the plane-strain MPM step (private; drivers live in ``simulation.py``).

Layout of the state arrays (n material points, grid of nx by nz nodes, node (i, k) at
``origin + (i, k) * dx``; coordinates are (x, z), z up):

* ``x``      : (n, 2) float64, positions
* ``v``      : (n, 2) float64, velocities
* ``C``      : (n, 2, 2) float64, APIC affine matrix; it is also the velocity gradient
  ``C[a, b] = d v_a / d x_b`` used by the constitutive update
* ``J``      : (n,) float64, volume ratio det F; density is ``rho_c / J`` because every point
  starts at the critical density rho_c (the seed's assumption)
* ``stress`` : (n, 4) float64, Cauchy stress (sxx, szz, sxz, syy); syy is out of plane
* ``grid_m`` : (nx, nz) float64, ``grid_p`` : (nx, nz, 2) float64 (momentum, then velocity)
* ``grid1``  : (nx, nz, 10) float64, the second velocity field of the field contact near the
  intruders (the material that sees a node through a body; layout in :func:`_p2g`), and
  ``side_mask`` : (n,) int64, each point's stencil nodes that are through a body (9 bits)

Kernels that loop over material points split them into ``n_blocks`` contiguous blocks and run the
blocks under ``prange``; P2G scatters into one grid buffer per block and reduces afterwards, so no
two threads ever write the same memory (no atomics, deterministic sums for a given block count).

The 3D kernels (:mod:`.kernels3d`) use this module's helpers: the constitutive update
(:func:`_stress_update`), the contact velocity (:func:`_contact_velocity3`), the B-spline weights,
the blocks and the log/exp series. numba does not see a change here from there; kernels3d empties
its caches when this file is newer than them.
"""

import numpy as np
from numba import njit, prange

# Stress component indices.
SXX, SZZ, SXZ, SYY = 0, 1, 2, 3

# Contact modes of an intruder.
CONTACT_ROUGH = 0
CONTACT_COULOMB = 1

# Primitive kinds of a signed-distance shape.
PRIM_CIRCLE = 0
PRIM_POLYGON = 1
STENCIL_REACH = 1.5 * np.sqrt(2.0)
"""Longest segment from a point to one of its 9 quadratic-stencil nodes, in cells (a point sits
within half a cell of its middle node)."""
NEAR_POINT = STENCIL_REACH + 1.0
"""A point further than this (cells) from a body reaches no node within ``contact_front`` (at
most a cell) of its surface: P2G treats it as far from every body."""


@njit(cache=True, inline="always")
def _bspline_weights(xi):
    """Quadratic B-spline weights of one coordinate.

    Parameters
    ----------
    xi : float
        Position in grid units, ``(x - origin) / dx``.

    Returns
    -------
    base : int
        First of the three nodes the point touches.
    fx : float
        ``xi - base``, in [0.5, 1.5).
    w0, w1, w2 : float
        Weights of nodes base, base+1, base+2 (sum to one).
    """
    base = int(xi - 0.5)
    fx = xi - base
    w0 = 0.5 * (1.5 - fx) ** 2
    w1 = 0.75 - (fx - 1.0) ** 2
    w2 = 0.5 * (fx - 0.5) ** 2
    return base, fx, w0, w1, w2


@njit(cache=True, inline="always")
def _log_near_one(y):
    """ln(y), by its series about 1 when |y - 1| < 0.01 (error < 2e-12 relative), which is where
    every dense point and every per-step volume ratio lives; libm otherwise."""
    u = y - 1.0
    if abs(u) < 0.01:
        return u * (1.0 - u * (0.5 - u * (1.0 / 3.0 - u * (0.25 - u * (0.2 - u / 6.0)))))
    return np.log(y)


@njit(cache=True, inline="always")
def _exp_small(a):
    """exp(a), by its series when |a| < 0.01 (per-step volume changes are ~1e-5)."""
    if abs(a) < 0.01:
        return 1.0 + a * (1.0 + a * (0.5 + a * (1.0 / 6.0 + a * (1.0 / 24.0 + a / 120.0))))
    return np.exp(a)


@njit(cache=True)
def _block_bounds(n, n_blocks, b):
    size = (n + n_blocks - 1) // n_blocks
    start = b * size
    end = min(n, start + size)
    return start, end


@njit(cache=True, inline="always")
def _node_share(i, j, fx, fz, dx, wx, wz, m, mvx, mvz, a00, a01, a10, a11, sxx, sxz, szz):
    """What a point gives stencil node (i, j) in P2G: (weight, APIC momentum (2), internal
    impulse (2)). For quadratic APIC grad w_i = w_i D^-1 (x_i - x_p), so the impulse is the
    (scaled) stress times the offset; ``sxx, sxz, szz`` carry -dt V D^-1."""
    dpx = (i - fx) * dx
    dpz = (j - fz) * dx
    w = wx * wz
    return (w, w * (mvx + a00 * dpx + a01 * dpz), w * (mvz + a10 * dpx + a11 * dpz),
            w * (sxx * dpx + sxz * dpz), w * (sxz * dpx + szz * dpz))


@njit(cache=True, inline="always")
def _scatter(bb, b1, mask, near, kp, pnx, pnz, ix, iz, fx, fz, dx, wx0, wx1, wx2, wz0, wz1, wz2,
             m, mvx, mvz, a00, a01, a10, a11, sxx, sxz, szz):
    """Add one point's mass, APIC momentum and impulse (:func:`_node_share`) to its 9 stencil
    nodes (base ix, iz): to the block buffer ``bb`` (nx, nz, >= 5) or, for the nodes of
    ``mask``, to the second field ``b1``. ``near`` (a constant at each call, so that the far
    call compiles without the tests, which is what the scatter's speed depends on): the point
    is near intruder ``kp``, whose outward normal at the point is (pnx, pnz); its own-field
    nodes then add that normal to the second field's front normal (``b1[..., 8:10]``)."""
    for i in range(3):
        wx = wx0 if i == 0 else (wx1 if i == 1 else wx2)
        for j in range(3):
            wz = wz0 if j == 0 else (wz1 if j == 1 else wz2)
            w, px_, pz_, fx_, fz_ = _node_share(i, j, fx, fz, dx, wx, wz, m, mvx, mvz, a00, a01,
                                                a10, a11, sxx, sxz, szz)
            if near:
                if mask & (1 << (3 * i + j)):
                    c = b1[ix + i, iz + j]
                    c[0] += w * m
                    c[1] += px_ + fx_
                    c[2] += pz_ + fz_
                    c[3] += px_
                    c[4] += pz_
                    c[5] += w * m * pnx
                    c[6] += w * m * pnz
                    c[7] += w * m * kp
                    continue
                b1[ix + i, iz + j, 8] += w * m * pnx
                b1[ix + i, iz + j, 9] += w * m * pnz
            c = bb[ix + i, iz + j]
            c[0] += w * m
            c[1] += px_
            c[2] += pz_
            c[3] += fx_
            c[4] += fz_


@njit(cache=True, parallel=True, fastmath=True)
def _p2g(x, v, C, mass, vol0, J, stress, origin, dx, dt, n_blocks, grid_m, grid_p, grid_v_star,
         buf, bodies, reach, box, side_mask, grid1, buf1):
    """Scatter mass, APIC momentum and internal force (dt * div sigma) to the grid.

    ``buf`` (n_blocks, nx, nz, >= 5) is scratch, one slice per block: (mass, momentum (2),
    internal impulse (2)) per node, together so that a node's sums share a cache line.
    ``grid_m``, ``grid_p`` (momentum plus internal impulse) and ``grid_v_star`` (the
    transferred velocity alone, momentum over mass, 0 at empty nodes: what the FLIP part of
    :func:`_g2p` subtracts) are overwritten.

    Field contact (``bodies``: the intruders' packed geometry, see :func:`_field_contact`): a
    point within ``reach`` (n_int,) of intruder k's centre scatters to a node through the body
    (the segment from the point to the node meets the body, :func:`_segment_hits_intruder`)
    into the second velocity field ``grid1`` (nx, nz, 10: mass, momentum plus impulse (2), the
    transferred momentum alone (2), mass-weighted outward normal of the points (2), mass-weighted
    intruder index; then the mass-weighted outward normal of the near points that scatter into
    the first field (2)), not into ``grid_m``/``grid_p``. ``side_mask`` (n,) gets the point's 9-bit
    set of such nodes (bit 3 i + j of its stencil), which :func:`_g2p` reads back. Only the node
    box ``box`` = (i0, i1, j0, j1) of ``buf1`` (n_blocks, nx, nz, 10) is touched; ``grid1`` is zero
    outside it.
    """
    n = x.shape[0]
    inv_dx = 1.0 / dx
    dinv = 4.0 * inv_dx * inv_dx  # APIC D^-1 for quadratic B-splines
    nx = grid_m.shape[0]
    nz = grid_m.shape[1]
    pos = bodies[0]
    n_int = pos.shape[0]
    i0, i1, j0, j1 = box
    for b in prange(n_blocks):
        bb = buf[b]
        b1 = buf1[b]
        bb[:, :, :5] = 0.0
        b1[i0:i1, j0:j1, :] = 0.0
        start, end = _block_bounds(n, n_blocks, b)
        for p in range(start, end):
            ix, fx, wx0, wx1, wx2 = _bspline_weights((x[p, 0] - origin[0]) * inv_dx)
            iz, fz, wz0, wz1, wz2 = _bspline_weights((x[p, 1] - origin[1]) * inv_dx)
            mask, kp, pnx, pnz = _point_sides(x[p, 0], x[p, 1], ix, iz, origin, dx, bodies,
                                              reach, n_int)
            side_mask[p] = mask
            m = mass[p]
            # Cauchy stress times current volume: the force on node i is -V sigma . grad w_i
            k = -dt * vol0[p] * J[p] * dinv
            sxx = k * stress[p, SXX]
            sxz = k * stress[p, SXZ]
            szz = k * stress[p, SZZ]
            a00 = m * C[p, 0, 0]
            a01 = m * C[p, 0, 1]
            a10 = m * C[p, 1, 0]
            a11 = m * C[p, 1, 1]
            mvx = m * v[p, 0]
            mvz = m * v[p, 1]
            # a point far from every body (most) takes the loop without the side tests
            if kp < 0:
                _scatter(bb, b1, 0, False, -1, 0.0, 0.0, ix, iz, fx, fz, dx, wx0, wx1, wx2, wz0,
                         wz1, wz2, m, mvx, mvz, a00, a01, a10, a11, sxx, sxz, szz)
            else:
                _scatter(bb, b1, mask, True, kp, pnx, pnz, ix, iz, fx, fz, dx, wx0, wx1, wx2, wz0,
                         wz1, wz2, m, mvx, mvz, a00, a01, a10, a11, sxx, sxz, szz)
    for i in prange(nx):
        for j in range(nz):
            sm = 0.0
            s0 = 0.0
            s1 = 0.0
            f0 = 0.0
            f1 = 0.0
            for b in range(n_blocks):
                sm += buf[b, i, j, 0]
                s0 += buf[b, i, j, 1]
                s1 += buf[b, i, j, 2]
                f0 += buf[b, i, j, 3]
                f1 += buf[b, i, j, 4]
            grid_m[i, j] = sm
            grid_p[i, j, 0] = s0 + f0
            grid_p[i, j, 1] = s1 + f1
            grid_v_star[i, j, 0] = s0 / sm if sm > 0.0 else 0.0
            grid_v_star[i, j, 1] = s1 / sm if sm > 0.0 else 0.0
    # the whole second field is cleared, not only the box: the wall folds and ghost mirrors of
    # the grid update reach nodes outside it, and a stale ghost folded back in would add last
    # step's velocities to this step's momentum sums (a runaway at a corner near a wall)
    grid1[:, :, :] = 0.0
    for i in prange(i0, i1):
        for j in range(j0, j1):
            for c in range(10):
                acc = 0.0
                for b in range(n_blocks):
                    acc += buf1[b, i, j, c]
                grid1[i, j, c] = acc


@njit(cache=True, inline="always")
def _nearest_intruder(px, pz, pos, reach):
    """Index of the intruder whose centre is nearest the point within its ``reach``, or -1
    (a negative reach: never, which is how the node contact turns the second field off)."""
    best = -1
    best_r2 = 1e300
    for k in range(pos.shape[0]):
        if reach[k] < 0.0:
            continue
        rx = px - pos[k, 0]
        rz = pz - pos[k, 1]
        r2 = rx * rx + rz * rz
        if r2 <= reach[k] * reach[k] and r2 < best_r2:
            best = k
            best_r2 = r2
    return best


@njit(cache=True, inline="always")
def _point_sides(px, pz, ix, iz, origin, dx, bodies, reach, n_int):
    """Which of a point's 9 stencil nodes (base ix, iz) lie through an intruder from it.

    Returns (mask, k, nx, nz): the 9-bit mask (0 for a point out of every intruder's reach), the
    nearest intruder within reach (-1 if none, or if the point is further than ``NEAR_POINT``
    cells from it) and the outward unit normal of its surface at the
    point (the signed-distance gradient, which for a zero-thickness segment points to the
    point's side).
    """
    pos, angle = bodies[0], bodies[1]
    best = _nearest_intruder(px, pz, pos, reach)
    if best < 0:
        return 0, -1, 0.0, 0.0
    ps, pc, pk, pp, pvs, pvc, pr, pce, vt = bodies[2], bodies[3], bodies[4], bodies[5], \
        bodies[6], bodies[7], bodies[8], bodies[9], bodies[10]
    sd, nxo, nzo, _ = _intruder_sdf(px, pz, best, pos, angle, ps, pc, pk, pp, pvs, pvc, pr, pce,
                                    vt)
    if sd > NEAR_POINT * dx:  # no stencil node or front node of this point is near the body
        return 0, -1, 0.0, 0.0
    mask = 0
    if sd > STENCIL_REACH * dx:  # no segment to a stencil node is long enough to reach the body
        return mask, best, nxo, nzo
    for i in range(3):
        xn = origin[0] + (ix + i) * dx
        for j in range(3):
            zn = origin[1] + (iz + j) * dx
            if _segment_hits_intruder(px, pz, xn, zn, best, pos, angle, ps, pc, pk, pvs, pvc,
                                      pr, pce, vt):
                mask |= 1 << (3 * i + j)
    return mask, best, nxo, nzo


@njit(cache=True, inline="always")
def _sdf_polygon(px, pz, verts, start, count):
    """Signed distance (negative inside) and outward unit gradient of a simple polygon.

    ``verts[start:start+count]`` are the vertices, counter-clockwise.
    """
    v0x = verts[start, 0]
    v0z = verts[start, 1]
    best = (px - v0x) ** 2 + (pz - v0z) ** 2
    bx = px - v0x
    bz = pz - v0z
    best_e = 0
    sign = 1.0
    j = start + count - 1
    for i in range(start, start + count):
        vix = verts[i, 0]
        viz = verts[i, 1]
        ex = verts[j, 0] - vix
        ez = verts[j, 1] - viz
        wx = px - vix
        wz = pz - viz
        ee = ex * ex + ez * ez
        t = (wx * ex + wz * ez) / ee
        t = min(max(t, 0.0), 1.0)
        qx = wx - ex * t
        qz = wz - ez * t
        dd = qx * qx + qz * qz
        if dd < best:
            best = dd
            bx = qx
            bz = qz
            best_e = i
        # crossing-number parity (Inigo Quilez's polygon SDF)
        c1 = pz >= viz
        c2 = pz < verts[j, 1]
        c3 = ex * wz > ez * wx
        if (c1 and c2 and c3) or ((not c1) and (not c2) and (not c3)):
            sign = -sign
        j = i
    d = np.sqrt(best)
    if d > 1e-14:
        nxo = sign * bx / d
        nzo = sign * bz / d
    else:
        # on the boundary: outward normal of the closest edge (edge from vertex i-1 to i, CCW)
        jj = best_e - 1 if best_e > start else start + count - 1
        ex = verts[best_e, 0] - verts[jj, 0]
        ez = verts[best_e, 1] - verts[jj, 1]
        le = np.sqrt(ex * ex + ez * ez)
        nxo = ez / le
        nzo = -ex / le
    return sign * d, nxo, nzo


@njit(cache=True)
def _intruder_sdf(px, pz, k, pos, angle, prim_start, prim_count, prim_kind, prim_part,
                  prim_vstart, prim_vcount, prim_radius, prim_centre, verts):
    """Signed distance of world point (px, pz) to intruder k (union of its primitives).

    Returns (distance, outward normal x, outward normal z, global part index of the closest
    primitive).
    """
    c = np.cos(angle[k])
    s = np.sin(angle[k])
    rx = px - pos[k, 0]
    rz = pz - pos[k, 1]
    # body-frame coordinates (rotate by -angle)
    bx = c * rx + s * rz
    bz = -s * rx + c * rz
    best = 1e300
    bnx = 0.0
    bnz = 1.0
    part = -1
    for q in range(prim_start[k], prim_start[k] + prim_count[k]):
        if prim_kind[q] == PRIM_CIRCLE:
            dx_ = bx - prim_centre[q, 0]
            dz_ = bz - prim_centre[q, 1]
            r = np.sqrt(dx_ * dx_ + dz_ * dz_)
            d = r - prim_radius[q]
            if r > 1e-14:
                nbx = dx_ / r
                nbz = dz_ / r
            else:
                nbx = 0.0
                nbz = 1.0
        else:
            d, nbx, nbz = _sdf_polygon(bx, bz, verts, prim_vstart[q], prim_vcount[q])
        if d < best:
            best = d
            bnx = nbx
            bnz = nbz
            part = prim_part[q]
    # normal back to the world frame
    return best, c * bnx - s * bnz, s * bnx + c * bnz, part



@njit(cache=True, inline="always")
def _segments_cross(ax, az, bx, bz, cx, cz, ex, ez):
    """True when segment a-b meets the edge c-e (touching an edge end counts).

    An end b exactly on the edge counts as crossing only when a lies to the right of c -> e
    (outside, for a counter-clockwise polygon): a consistent tie-break, as if b sat an
    infinitesimal distance to the edge's left, so a node on a zero-thickness plate belongs to
    one side, and a node on a body's surface is behind it for the material outside.
    """
    d1 = (ex - cx) * (az - cz) - (ez - cz) * (ax - cx)
    d2 = (ex - cx) * (bz - cz) - (ez - cz) * (bx - cx)
    d3 = (bx - ax) * (cz - az) - (bz - az) * (cx - ax)
    d4 = (bx - ax) * (ez - az) - (bz - az) * (ex - ax)
    if (d1 > 0.0 and d2 < 0.0) or (d1 < 0.0 and d2 > 0.0):
        return (d3 >= 0.0 and d4 <= 0.0) or (d3 <= 0.0 and d4 >= 0.0)
    if d2 == 0.0 and d1 < 0.0:
        t = (bx - cx) * (ex - cx) + (bz - cz) * (ez - cz)
        return 0.0 <= t <= (ex - cx) ** 2 + (ez - cz) ** 2
    return False


@njit(cache=True)
def _segment_hits_intruder(ax, az, bx, bz, k, pos, angle, prim_start, prim_count, prim_kind,
                           prim_vstart, prim_vcount, prim_radius, prim_centre, verts):
    """True when the world segment a-b meets intruder k (its closed set: a body, or a
    zero-thickness segment). This is the field contact's test of whether a material point and a
    node lie on the same side of the body's surface."""
    c = np.cos(angle[k])
    s = np.sin(angle[k])
    rax = ax - pos[k, 0]
    raz = az - pos[k, 1]
    rbx = bx - pos[k, 0]
    rbz = bz - pos[k, 1]
    pax = c * rax + s * raz
    paz = -s * rax + c * raz
    pbx = c * rbx + s * rbz
    pbz = -s * rbx + c * rbz
    for q in range(prim_start[k], prim_start[k] + prim_count[k]):
        if prim_kind[q] == PRIM_CIRCLE:
            # distance from the centre to the segment
            ux = pbx - pax
            uz = pbz - paz
            wx = prim_centre[q, 0] - pax
            wz = prim_centre[q, 1] - paz
            uu = ux * ux + uz * uz
            t = (wx * ux + wz * uz) / uu if uu > 0.0 else 0.0
            t = min(max(t, 0.0), 1.0)
            qx = wx - t * ux
            qz = wz - t * uz
            if qx * qx + qz * qz <= prim_radius[q] * prim_radius[q]:
                return True
            continue
        start = prim_vstart[q]
        count = prim_vcount[q]
        inside_b = False
        # a segment of two vertices is one edge (v0 -> v1), a polygon closes (v[-1] -> v0 ...)
        j = start + count - 1 if count >= 3 else start
        for i in range(start + (0 if count >= 3 else 1), start + count):
            vix = verts[i, 0]
            viz = verts[i, 1]
            vjx = verts[j, 0]
            vjz = verts[j, 1]
            if _segments_cross(pax, paz, pbx, pbz, vjx, vjz, vix, viz):
                return True
            # crossing-number parity of the end b (a segment of two vertices has no inside)
            if ((viz > pbz) != (vjz > pbz)) and \
                    (pbx < (vjx - vix) * (pbz - viz) / (vjz - viz) + vix):
                inside_b = not inside_b
            j = i
        if inside_b and count >= 3:
            return True
    return False


@njit(cache=True)
def _fold_walls(grid_m, grid_p, i_lo, i_hi, j_lo):
    """Mirror (symmetry-plane) walls at node columns i_lo, i_hi and node row j_lo.

    A smooth wall is a symmetry plane: adding mirror images of the material points would put
    on node ``i_lo + k`` what the real points put on ``i_lo - k``, with the normal momentum
    reversed. Folding the ghost nodes' sums onto their mirrors does exactly that, so the nodes
    next to a wall get the full kernel support (no spurious boundary force, no penetration,
    free deformation along the wall). Ghost nodes are then emptied; :func:`_mirror_ghosts`
    refills their velocities after the update.
    """
    nx = grid_m.shape[0]
    nz = grid_m.shape[1]
    for j in range(nz):
        for k in range(1, 4):
            for (w, g, sgn) in ((i_lo + k, i_lo - k, 1), (i_hi - k, i_hi + k, 1)):
                if 0 <= g < nx and 0 <= w < nx:
                    grid_m[w, j] += grid_m[g, j]
                    grid_p[w, j, 0] -= grid_p[g, j, 0]
                    grid_p[w, j, 1] += grid_p[g, j, 1]
                    grid_m[g, j] = 0.0
                    grid_p[g, j, 0] = 0.0
                    grid_p[g, j, 1] = 0.0
        for i0 in (i_lo, i_hi):
            grid_m[i0, j] *= 2.0
            grid_p[i0, j, 0] = 0.0
            grid_p[i0, j, 1] *= 2.0
    for i in range(nx):
        for k in range(1, 4):
            w = j_lo + k
            g = j_lo - k
            if 0 <= g < nz:
                grid_m[i, w] += grid_m[i, g]
                grid_p[i, w, 0] += grid_p[i, g, 0]
                grid_p[i, w, 1] -= grid_p[i, g, 1]
                grid_m[i, g] = 0.0
                grid_p[i, g, 0] = 0.0
                grid_p[i, g, 1] = 0.0
        grid_m[i, j_lo] *= 2.0
        grid_p[i, j_lo, 0] *= 2.0
        grid_p[i, j_lo, 1] = 0.0
    # nodes beyond the side walls (outside the mirrored band) must stay empty
    for i in range(nx):
        if i < i_lo or i > i_hi:
            for j in range(nz):
                grid_m[i, j] = 0.0
    for i in range(nx):
        for j in range(j_lo):
            grid_m[i, j] = 0.0


# Which components of the second field (see _p2g) are x and z components of vectors; the rest
# (mass, intruder index) are scalars.
FIELD1_IS_X = np.array([0, 1, 0, 1, 0, 1, 0, 0, 1, 0], np.bool_)
FIELD1_IS_Z = np.array([0, 0, 1, 0, 1, 0, 1, 0, 0, 1], np.bool_)


@njit(cache=True)
def _fold_walls_field(grid1, i_lo, i_hi, j_lo, is_x, is_z):
    """:func:`_fold_walls` for the second field ``grid1`` (nx, nz, 10): a ghost node's sums go
    to its mirror with the wall-normal vector components reversed; on a wall plane the sums
    double and the normal components vanish."""
    nx = grid1.shape[0]
    nz = grid1.shape[1]
    nc = grid1.shape[2]
    for j in range(nz):
        for k in range(1, 4):
            for (w, g) in ((i_lo + k, i_lo - k), (i_hi - k, i_hi + k)):
                if 0 <= g < nx and 0 <= w < nx:
                    for c in range(nc):
                        grid1[w, j, c] += -grid1[g, j, c] if is_x[c] else grid1[g, j, c]
                        grid1[g, j, c] = 0.0
        for i0 in (i_lo, i_hi):
            for c in range(nc):
                grid1[i0, j, c] = 0.0 if is_x[c] else 2.0 * grid1[i0, j, c]
    for i in range(nx):
        for k in range(1, 4):
            w = j_lo + k
            g = j_lo - k
            if 0 <= g < nz:
                for c in range(nc):
                    grid1[i, w, c] += -grid1[i, g, c] if is_z[c] else grid1[i, g, c]
                    grid1[i, g, c] = 0.0
        for c in range(nc):
            grid1[i, j_lo, c] = 0.0 if is_z[c] else 2.0 * grid1[i, j_lo, c]


@njit(cache=True)
def _mirror_ghosts_field(grid1, i_lo, i_hi, j_lo, is_x, is_z):
    """:func:`_mirror_ghosts` for the second field's velocities (``grid1[..., 1:5]``)."""
    nx = grid1.shape[0]
    nz = grid1.shape[1]
    for j in range(nz):
        for k in range(1, 4):
            for (w, g) in ((i_lo + k, i_lo - k), (i_hi - k, i_hi + k)):
                if 0 <= g < nx and 0 <= w < nx:
                    for c in range(1, 5):
                        grid1[g, j, c] = -grid1[w, j, c] if is_x[c] else grid1[w, j, c]
    for i in range(nx):
        for k in range(1, 4):
            g = j_lo - k
            if 0 <= g < nz:
                for c in range(1, 5):
                    grid1[i, g, c] = -grid1[i, j_lo + k, c] if is_z[c] else grid1[i, j_lo + k, c]


@njit(cache=True)
def _mirror_ghosts(grid_v, i_lo, i_hi, j_lo):
    """Ghost-node velocities = mirror images of the real ones (normal component reversed)."""
    nx = grid_v.shape[0]
    nz = grid_v.shape[1]
    for j in range(nz):
        grid_v[i_lo, j, 0] = 0.0
        grid_v[i_hi, j, 0] = 0.0
        for k in range(1, 4):
            for (w, g) in ((i_lo + k, i_lo - k), (i_hi - k, i_hi + k)):
                if 0 <= g < nx and 0 <= w < nx:
                    grid_v[g, j, 0] = -grid_v[w, j, 0]
                    grid_v[g, j, 1] = grid_v[w, j, 1]
    for i in range(nx):
        grid_v[i, j_lo, 1] = 0.0
        for k in range(1, 4):
            g = j_lo - k
            if 0 <= g < nz:
                grid_v[i, g, 0] = grid_v[i, j_lo + k, 0]
                grid_v[i, g, 1] = -grid_v[i, j_lo + k, 1]


@njit(cache=True, inline="always")
def _contact_velocity3(vx, vy, vz, vbx, vby, vbz, nxo, nyo, nzo, coulomb, mu):
    """Velocity a node takes in contact with a rigid surface of outward normal n moving at vb
    (3D; the plane-strain :func:`_contact_velocity` is its y = 0 case).

    Returns (cvx, cvy, cvz, touching). A node separating from the surface (relative normal
    velocity >= 0) is not touching: the intruder cannot pull grains. Rough: no slip. Coulomb:
    the tangential velocity change is at most ``mu`` times the normal one (impulse form).
    """
    rvx = vx - vbx
    rvy = vy - vby
    rvz = vz - vbz
    vn = rvx * nxo + rvz * nzo + rvy * nyo
    if vn >= 0.0:
        return vx, vy, vz, False
    if not coulomb:
        return vbx, vby, vbz, True
    tx = rvx - vn * nxo
    ty = rvy - vn * nyo
    tz = rvz - vn * nzo
    vt = np.sqrt(tx * tx + tz * tz + ty * ty)
    if vt <= -mu * vn:
        return vbx, vby, vbz, True
    f = 1.0 + mu * vn / vt
    return vbx + tx * f, vby + ty * f, vbz + tz * f, True


@njit(cache=True, inline="always")
def _contact_velocity(vx, vz, vbx, vbz, nxo, nzo, coulomb, mu):
    """:func:`_contact_velocity3` in the plane (x, z). Returns (cvx, cvz, touching)."""
    cvx, _, cvz, touching = _contact_velocity3(vx, 0.0, vz, vbx, 0.0, vbz, nxo, 0.0, nzo,
                                               coulomb, mu)
    return cvx, cvz, touching


@njit(cache=True, fastmath=True)
def _grid_update(grid_m, grid_p, origin, dx, dt, gravity, damping, i_lo, i_hi, j_lo,
                 blend_out, blend_width,
                 pos, angle, vel, omega, contact, mu_w, bound_radius,
                 prim_start, prim_count, prim_kind, prim_part, prim_vstart, prim_vcount,
                 prim_radius, prim_centre, verts, part_force, field_contact, grid1, box, front,
                 reach, node_force, field1_force):
    """Momentum to velocity, gravity, damping, intruder contact, bed walls.

    ``grid_p`` becomes the node velocity in place. ``part_force`` (n_parts, 2) is set to the force
    the grains exert on each intruder part: -sum m dv / dt over the nodes the part constrains;
    ``node_force`` (nx, nz, 2) to each node's share of it (zero elsewhere), and
    ``field1_force`` (nx, nz, 2) to the second field's part of that share (the material on the
    far side of the body from the node; the rest is the node's own side's), which is how a
    plate's force is split between its two faces.

    Walls: smooth symmetry planes at node columns ``i_lo``, ``i_hi`` and row ``j_lo``
    (:func:`_fold_walls`, :func:`_mirror_ghosts`).

    Intruder contact, ``field_contact`` True (the default scheme): only the second velocity field
    ``grid1`` (the material that sees the node through a body, from :func:`_p2g`) touches the
    intruders, through :func:`_field_contact`; the first field is free.

    ``field_contact`` False (the node contact of sessions 1-3): per node near intruder k, blend
    weight ``w = clip((blend_out dx - sd) / (blend_width dx), 0, 1)``, or the step
    ``w = [sd < blend_out dx]`` when ``blend_width`` is 0; the node moves a fraction w of the
    way to :func:`_contact_velocity`. Nodes on a wall plane count half in the force (the other
    half is their mirror image's).
    """
    nx = grid_m.shape[0]
    nz = grid_m.shape[1]
    n_int = pos.shape[0]
    part_force[:, :] = 0.0
    node_force[:, :, :] = 0.0
    field1_force[:, :, :] = 0.0
    inv_dt = 1.0 / dt
    _fold_walls(grid_m, grid_p, i_lo, i_hi, j_lo)
    if field_contact:
        _fold_walls_field(grid1, i_lo, i_hi, j_lo, FIELD1_IS_X, FIELD1_IS_Z)
    for i in range(nx):
        xi = origin[0] + i * dx
        for j in range(nz):
            m = grid_m[i, j]
            if m <= 0.0:
                grid_p[i, j, 0] = 0.0
                grid_p[i, j, 1] = 0.0
                continue
            zj = origin[1] + j * dx
            share = 1.0
            if i == i_lo or i == i_hi:
                share *= 0.5
            if j == j_lo:
                share *= 0.5
            vx = (grid_p[i, j, 0] / m + dt * gravity[0]) * damping
            vz = (grid_p[i, j, 1] / m + dt * gravity[1]) * damping
            for k in range(0 if field_contact else n_int):
                rx = xi - pos[k, 0]
                rz = zj - pos[k, 1]
                if rx * rx + rz * rz > (bound_radius[k] + blend_out * dx) ** 2:
                    continue
                sd, nxo, nzo, part = _intruder_sdf(xi, zj, k, pos, angle, prim_start, prim_count,
                                                   prim_kind, prim_part, prim_vstart, prim_vcount,
                                                   prim_radius, prim_centre, verts)
                if blend_width > 0.0:
                    w = min(max((blend_out * dx - sd) / (blend_width * dx), 0.0), 1.0)
                else:
                    w = 1.0 if sd < blend_out * dx else 0.0
                if w <= 0.0:
                    continue
                cvx, cvz, touching = _contact_velocity(
                    vx, vz, vel[k, 0] - omega[k] * rz, vel[k, 1] + omega[k] * rx, nxo, nzo,
                    contact[k] == CONTACT_COULOMB, mu_w[k])
                if not touching:
                    continue
                nvx = vx + w * (cvx - vx)
                nvz = vz + w * (cvz - vz)
                fx = -share * m * (nvx - vx) * inv_dt
                fz = -share * m * (nvz - vz) * inv_dt
                part_force[part, 0] += fx
                part_force[part, 1] += fz
                node_force[i, j, 0] += fx
                node_force[i, j, 1] += fz
                vx = nvx
                vz = nvz
            grid_p[i, j, 0] = vx
            grid_p[i, j, 1] = vz
    if field_contact:
        _field_contact(grid_m, grid_p, grid1, box, front, reach, i_lo, i_hi, j_lo, origin, dx, dt,
                       gravity, damping, pos, angle, vel, omega, contact, mu_w, prim_start,
                       prim_count, prim_kind, prim_part, prim_vstart, prim_vcount, prim_radius,
                       prim_centre, verts, part_force, node_force, field1_force)
        _mirror_ghosts_field(grid1, i_lo, i_hi, j_lo, FIELD1_IS_X, FIELD1_IS_Z)
    _mirror_ghosts(grid_p, i_lo, i_hi, j_lo)


@njit(cache=True, inline="always")
def _add_force(part_force, node_force, part, i, j, fx, fz):
    part_force[part, 0] += fx
    part_force[part, 1] += fz
    node_force[i, j, 0] += fx
    node_force[i, j, 1] += fz


@njit(cache=True, fastmath=True)
def _field_contact(grid_m, grid_v, grid1, box, front, reach, i_lo, i_hi, j_lo, origin, dx, dt, gravity, damping, pos, angle,
                   vel, omega, contact, mu_w, prim_start, prim_count, prim_kind, prim_part,
                   prim_vstart, prim_vcount, prim_radius, prim_centre, verts, part_force,
                   node_force, field1_force):
    """Grid update of the second velocity field, where the grains meet the intruders.

    A node's second field holds the material that sees the node through a body (Nairn's
    two-field treatment of cracks, Hu et al.'s compatible particle-in-cell for thin rigid
    bodies): for that material the node lies at or behind the body's surface, so if it approaches
    the surface (along the points' mean outward normal) it takes the body's velocity
    (:func:`_contact_velocity`), and the momentum that costs is the grains' force on the body.
    Nodes in front of the surface are never constrained, so the body acts at its own surface,
    whatever its thickness (zero included: the material on each side keeps its own field).
    ``grid1[..., 1:3]`` becomes the field's velocity and ``grid1[..., 3:5]`` its transferred
    velocity (for FLIP), in place.

    The grains' own field (``grid_v``, already a velocity) is constrained the same way at nodes
    less than ``front`` cells in front of the surface, along the mean outward normal of the near
    points (``grid1[..., 8:10]``): ``front`` = 0 constrains nothing in front of the surface.
    """
    i0, i1, j0, j1 = box
    inv_dt = 1.0 / dt
    for i in range(i0, i1):
        xi = origin[0] + i * dx
        for j in range(j0, j1):
            c = grid1[i, j]
            m1 = c[0]
            n0 = np.sqrt(c[8] * c[8] + c[9] * c[9])
            if m1 <= 0.0 and n0 <= 0.0:
                continue
            zj = origin[1] + j * dx
            if i < i_lo or i > i_hi or j < j_lo:
                continue  # ghost nodes: refilled from their mirrors afterwards
            share = (0.5 if i == i_lo or i == i_hi else 1.0) * (0.5 if j == j_lo else 1.0)
            k = _nearest_intruder(xi, zj, pos, reach)
            if k < 0:
                k = int(c[7] / m1 + 0.5) if m1 > 0.0 else 0
            sd, sx, sz, part = _intruder_sdf(xi, zj, k, pos, angle, prim_start, prim_count,
                                             prim_kind, prim_part, prim_vstart, prim_vcount,
                                             prim_radius, prim_centre, verts)
            rx = xi - pos[k, 0]
            rz = zj - pos[k, 1]
            vbx = vel[k, 0] - omega[k] * rz
            vbz = vel[k, 1] + omega[k] * rx
            coulomb = contact[k] == CONTACT_COULOMB
            if m1 > 0.0:
                vx = (c[1] / m1 + dt * gravity[0]) * damping
                vz = (c[2] / m1 + dt * gravity[1]) * damping
                c[3] /= m1
                c[4] /= m1
                nn = np.sqrt(c[5] * c[5] + c[6] * c[6])
                nxo = c[5] / nn if nn > 0.0 else sx
                nzo = c[6] / nn if nn > 0.0 else sz
                cvx, cvz, touching = _contact_velocity(vx, vz, vbx, vbz, nxo, nzo, coulomb, mu_w[k])
                if touching:
                    fx = -share * m1 * (cvx - vx) * inv_dt
                    fz = -share * m1 * (cvz - vz) * inv_dt
                    _add_force(part_force, node_force, part, i, j, fx, fz)
                    field1_force[i, j, 0] += fx
                    field1_force[i, j, 1] += fz
                c[1] = cvx
                c[2] = cvz
            # the grains' own field, if the node is within `front` cells in front of the surface
            m0 = grid_m[i, j]
            if front <= 0.0 or m0 <= 0.0 or n0 <= 0.0 or sd >= front * dx:
                continue
            vx = grid_v[i, j, 0]
            vz = grid_v[i, j, 1]
            cvx, cvz, touching = _contact_velocity(vx, vz, vbx, vbz, c[8] / n0, c[9] / n0,
                                                   coulomb, mu_w[k])
            if touching:
                _add_force(part_force, node_force, part, i, j, -share * m0 * (cvx - vx) * inv_dt,
                           -share * m0 * (cvz - vz) * inv_dt)
                grid_v[i, j, 0] = cvx
                grid_v[i, j, 1] = cvz


@njit(cache=True, inline="always")
def _move_hits_intruder(px, pz, ux, uz, dt, bodies, reach):
    """Whether the step (ux, uz) from (px, pz) meets the nearest intruder's surface, taken
    relative to the intruder, which moves in the same step at its velocity at the point.

    Returns (hit, vbx, vbz) with (vbx, vbz) that velocity. Relative, because a body can overrun
    a point as well as a point cross a body: along a face sliding past the grains, or beside a
    corner, the grains' velocity normal to the surface can lag the body's.
    """
    k = _nearest_intruder(px, pz, bodies[0], reach)
    if k < 0:
        return False, 0.0, 0.0
    pos, vel, omega = bodies[0], bodies[11], bodies[12]
    vbx = vel[k, 0] - omega[k] * (pz - pos[k, 1])
    vbz = vel[k, 1] + omega[k] * (px - pos[k, 0])
    hit = _segment_hits_intruder(px, pz, px + ux - dt * vbx, pz + uz - dt * vbz, k, pos,
                                 bodies[1], bodies[2], bodies[3], bodies[4], bodies[6],
                                 bodies[7], bodies[8], bodies[9], bodies[10])
    return hit, vbx, vbz


@njit(cache=True, inline="always")
def _out_of_intruder(px, pz, bodies, reach):
    """(px, pz, moved): a point inside the nearest intruder moved onto its surface, a hair
    outside (1e-9 m), along the outward normal; a point outside (or near a zero-thickness plate,
    which has no inside) unchanged.

    The relative step test keeps points out; this catches what round-off leaves a hair inside a
    face, where every stencil node would read as seen through the body.
    """
    k = _nearest_intruder(px, pz, bodies[0], reach)
    if k < 0:
        return px, pz, False
    sd, nxo, nzo, _ = _intruder_sdf(px, pz, k, bodies[0], bodies[1], bodies[2], bodies[3],
                                    bodies[4], bodies[5], bodies[6], bodies[7], bodies[8],
                                    bodies[9], bodies[10])
    if sd >= 0.0:
        return px, pz, False
    return px + (1e-9 - sd) * nxo, pz + (1e-9 - sd) * nzo, True


# fastmath without "nnan" (and "ninf"): those would let LLVM assume away the NaN check below
@njit(cache=True, parallel=True, fastmath={"nsz", "arcp", "contract", "afn", "reassoc"})
def _g2p(x, v, C, mass, dlogJ, grid_v, grid_v_star, flip, origin, dx, dt, n_blocks, lo, hi,
         status, smooth, grid_mv, buf, side_mask, grid1, bodies, reach):
    """Gather velocity and APIC matrix, advect, and scatter each point's volume change.

    The point velocity is ``v_pic + flip (v_old - sum w v_star)``: flip = 0 is APIC; flip > 0
    keeps that fraction of what the transfer to the grid lost (``grid_v_star``, from
    :func:`_p2g`), so the round trip does not smooth the velocity field every step.
    Positions and C always follow the updated grid.

    ``dlogJ`` (n,) gets the raw ln det(I + dt C) of the step; if ``smooth``, ``grid_mv``
    (nx, nz, 2) gets (sum w m, sum w m dlogJ / sum w m) at the new positions, 0 at empty nodes (``buf``
    (n_blocks, nx, nz, >= 2) is scratch).
    That is the first half of the volumetric smoothing (J-bar, finished in
    :func:`_constitutive_update`): a point's volume change becomes the kernel-weighted average of
    its neighbours', which removes the particle-scale volumetric null modes of MPM (checkerboard
    pressure, spurious opening) without touching the deviatoric (plastic) flow.

    ``status`` (n_blocks, 4) receives per block: the largest finite squared speed, the number of
    points that left the safe box [lo, hi] (where their stencil still fits the grid), the
    number of NaN velocities and the number of points carried by an intruder (see below).

    Field contact: a point reads the nodes of its ``side_mask`` (from :func:`_p2g`) from the
    second field ``grid1`` (velocity in ``[..., 1:3]``, transferred velocity in ``[..., 3:5]``
    after :func:`_field_contact`). A point whose step would cross an intruder's surface (a
    zero-thickness plate, or into a body), relative to the body moving in the same step, moves
    with the body instead: the grid keeps such points rare (their count is reported) and this
    keeps every point on its own side, also where the body would overrun it.
    """
    n = x.shape[0]
    inv_dx = 1.0 / dx
    dinv = 4.0 * inv_dx * inv_dx
    for b in prange(n_blocks):
        start, end = _block_bounds(n, n_blocks, b)
        vmax2 = 0.0
        n_out = 0
        n_nan = 0
        n_held = 0
        bb = buf[b]
        if smooth:  # the scatter buffer is only read for J-bar
            bb[:, :, :] = 0.0
        for p in range(start, end):
            ix, fx, wx0, wx1, wx2 = _bspline_weights((x[p, 0] - origin[0]) * inv_dx)
            iz, fz, wz0, wz1, wz2 = _bspline_weights((x[p, 1] - origin[1]) * inv_dx)
            mask = side_mask[p]
            vx = 0.0
            vz = 0.0
            sx = 0.0
            sz = 0.0
            c00 = 0.0
            c01 = 0.0
            c10 = 0.0
            c11 = 0.0
            for i in range(3):
                wx = wx0 if i == 0 else (wx1 if i == 1 else wx2)
                dpx = (i - fx) * dx
                for j in range(3):
                    wz = wz0 if j == 0 else (wz1 if j == 1 else wz2)
                    dpz = (j - fz) * dx
                    w = wx * wz
                    # mask != 0 first: for the points away from every body (most) one
                    # predictable test; the FLIP sums are taken unconditionally (cheaper)
                    if mask != 0 and mask & (1 << (3 * i + j)):
                        gx = grid1[ix + i, iz + j, 1]
                        gz = grid1[ix + i, iz + j, 2]
                        vsx = grid1[ix + i, iz + j, 3]
                        vsz = grid1[ix + i, iz + j, 4]
                    else:
                        gx = grid_v[ix + i, iz + j, 0]
                        gz = grid_v[ix + i, iz + j, 1]
                        vsx = grid_v_star[ix + i, iz + j, 0]
                        vsz = grid_v_star[ix + i, iz + j, 1]
                    vx += w * gx
                    vz += w * gz
                    sx += w * vsx
                    sz += w * vsz
                    c00 += w * gx * dpx
                    c01 += w * gx * dpz
                    c10 += w * gz * dpx
                    c11 += w * gz * dpz
            c00 *= dinv
            c01 *= dinv
            c10 *= dinv
            c11 *= dinv
            if flip > 0.0:
                v[p, 0] = vx + flip * (v[p, 0] - sx)
                v[p, 1] = vz + flip * (v[p, 1] - sz)
            else:
                v[p, 0] = vx
                v[p, 1] = vz
            C[p, 0, 0] = c00
            C[p, 0, 1] = c01
            C[p, 1, 0] = c10
            C[p, 1, 1] = c11
            hit = False
            vbx = 0.0
            vbz = 0.0
            if mask != 0:
                hit, vbx, vbz = _move_hits_intruder(x[p, 0], x[p, 1], dt * vx, dt * vz, dt,
                                                    bodies, reach)
            if hit:  # carried by the body this step, so it stays on its own side
                x[p, 0] += dt * vbx
                x[p, 1] += dt * vbz
                n_held += 1
            else:
                x[p, 0] += dt * vx
                x[p, 1] += dt * vz
            if mask != 0:
                x[p, 0], x[p, 1], moved = _out_of_intruder(x[p, 0], x[p, 1], bodies, reach)
                n_held += moved
            dlogJ[p] = _log_near_one((1.0 + dt * c00) * (1.0 + dt * c11) - dt * dt * c01 * c10)
            s2 = v[p, 0] * v[p, 0] + v[p, 1] * v[p, 1]
            if s2 != s2:
                n_nan += 1
            elif s2 > vmax2:
                vmax2 = s2
            if not (lo[0] <= x[p, 0] <= hi[0] and lo[1] <= x[p, 1] <= hi[1]):
                n_out += 1  # (NaN positions land here too) no scatter: it would index off-grid
                continue
            if not smooth:
                continue
            jx, gx_, ux0, ux1, ux2 = _bspline_weights((x[p, 0] - origin[0]) * inv_dx)
            jz, gz_, uz0, uz1, uz2 = _bspline_weights((x[p, 1] - origin[1]) * inv_dx)
            m = mass[p]
            mv = m * dlogJ[p]
            for i in range(3):
                ux = ux0 if i == 0 else (ux1 if i == 1 else ux2)
                for j in range(3):
                    uz = uz0 if j == 0 else (uz1 if j == 1 else uz2)
                    w = ux * uz
                    bb[jx + i, jz + j, 0] += w * m
                    bb[jx + i, jz + j, 1] += w * mv
        status[b, 0] = vmax2
        status[b, 1] = n_out
        status[b, 2] = n_nan
        status[b, 3] = n_held
    if not smooth:
        return
    nx = grid_mv.shape[0]
    nz = grid_mv.shape[1]
    for i in prange(nx):
        for j in range(nz):
            s0 = 0.0
            s1 = 0.0
            for b in range(n_blocks):
                s0 += buf[b, i, j, 0]
                s1 += buf[b, i, j, 1]
            grid_mv[i, j, 0] = s0
            # the node's mass-weighted mean volume change, divided here once per node rather
            # than in every point's gather (9 divisions a point in the constitutive update)
            grid_mv[i, j, 1] = s1 / s0 if s0 > 0.0 else 0.0


@njit(cache=True, inline="always")
def _stress_update(sxx, syy, szz, syz, sxz, sxy, lxx, lxy, lxz, lyx, lyy, lyz, lzx, lzy, lzz, J,
                   dt, bulk, shear, mu_c):
    """Seed Eq. S1/S2 for one point, 3 x 3: the constitutive update of the 2D and 3D solvers.

    Stress components (sxx, syy, szz, syz, sxz, sxy) in axes (x, y, z); ``lab`` = d v_a / d x_b
    is the velocity gradient; J the volume ratio after the step.

    Pressure: the volumetric part of Eq. S1, K D_kk^e with D_kk^p = 0, integrates exactly to
    P = -K ln J for a point that starts stress-free at rho_c (J = 1); with J from the smoothed
    volume change this is the J-bar form of the same law, and the opening rule rho < rho_c is
    J >= 1, i.e. P <= 0, the cone apex: open material carries no stress. Deviator: Jaumann rate
    s' + dt (W s' - s' W + 2 G D'), then radial return at constant pressure onto
    tau_bar = mu_c P (Eq. S2).

    Returns (sxx, syy, szz, syz, sxz, sxy, plastic): the new stress, and True when the point
    ended the step on the yield surface.
    """
    if J >= 1.0:
        # rho = rho_c / J <= rho_c: open (disconnected) material carries no stress
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, False
    p_old = -(sxx + szz + syy) / 3.0
    dxx0 = sxx + p_old
    dzz0 = szz + p_old
    dyy0 = syy + p_old
    # deviatoric stretching D' and spin W
    trd = lxx + lzz + lyy
    dpxx = lxx - trd / 3.0
    dpzz = lzz - trd / 3.0
    dpyy = lyy - trd / 3.0
    dxz = 0.5 * (lxz + lzx)
    dxy = 0.5 * (lxy + lyx)
    dyz = 0.5 * (lyz + lzy)
    wxz = 0.5 * (lxz - lzx)
    wxy = 0.5 * (lxy - lyx)
    wyz = 0.5 * (lyz - lzy)
    # Jaumann: (W s - s W) of the old deviator, written out for a symmetric s
    dev_xx = dxx0 + dt * (2.0 * (wxz * sxz + wxy * sxy) + 2.0 * shear * dpxx)
    dev_zz = dzz0 + dt * (-2.0 * (wxz * sxz + wyz * syz) + 2.0 * shear * dpzz)
    dev_yy = dyy0 + dt * (2.0 * (wyz * syz - wxy * sxy) + 2.0 * shear * dpyy)
    nxz = sxz + dt * (wxz * (dzz0 - dxx0) + (wxy * syz - wyz * sxy) + 2.0 * shear * dxz)
    nxy = sxy + dt * (wxy * (dyy0 - dxx0) + (wxz * syz + wyz * sxz) + 2.0 * shear * dxy)
    nyz = syz + dt * (wyz * (dzz0 - dyy0) - (wxy * sxz + wxz * sxy) + 2.0 * shear * dyz)
    # keep the deviator traceless against round-off
    tr = (dev_xx + dev_zz + dev_yy) / 3.0
    dev_xx -= tr
    dev_zz -= tr
    dev_yy -= tr
    p = -bulk * _log_near_one(J)
    tau = np.sqrt(0.5 * (dev_xx * dev_xx + dev_zz * dev_zz + dev_yy * dev_yy) + nxz * nxz
                  + nxy * nxy + nyz * nyz)
    plastic = False
    if tau > mu_c * p:
        # Eq. S2: radial return at constant pressure (plastic flow is isochoric)
        f = mu_c * p / tau
        dev_xx *= f
        dev_zz *= f
        dev_yy *= f
        nxz *= f
        nxy *= f
        nyz *= f
        plastic = True
    return dev_xx - p, dev_yy - p, dev_zz - p, nyz, nxz, nxy, plastic


@njit(cache=True, inline="always")
def _constitutive_point(s, L00, L01, L10, L11, J, dt, bulk, shear, mu_c):
    """:func:`_stress_update` for one plane-strain point (D_yy = 0, no y shear); ``s`` (4,) is
    (sxx, szz, sxz, syy), updated in place; ``L`` the in-plane gradient d v_(x,z) / d (x, z).

    Returns True when the point ended the step on the yield surface (plastic).
    """
    sxx, syy, szz, _, sxz, _, plastic = _stress_update(
        s[SXX], s[SYY], s[SZZ], 0.0, s[SXZ], 0.0, L00, 0.0, L01, 0.0, 0.0, 0.0, L10, 0.0, L11,
        J, dt, bulk, shear, mu_c)
    s[SXX] = sxx
    s[SZZ] = szz
    s[SXZ] = sxz
    s[SYY] = syy
    return plastic


@njit(cache=True, parallel=True, fastmath=True)
def _constitutive_update(x, C, J, dlogJ, stress, grid_mv, origin, dx, dt, bulk, shear, mu_c,
                         n_blocks, smooth):
    """J *= exp(the step's volume change): if ``smooth``, J-bar, the kernel average of the
    changes scattered by :func:`_g2p` (written back to ``dlogJ``); else the point's own
    ``dlogJ``. Then :func:`_constitutive_point` with the velocity gradient C for every point."""
    n = J.shape[0]
    inv_dx = 1.0 / dx
    for b in prange(n_blocks):
        start, end = _block_bounds(n, n_blocks, b)
        for p in range(start, end):
            if smooth:
                ix, fx, wx0, wx1, wx2 = _bspline_weights((x[p, 0] - origin[0]) * inv_dx)
                iz, fz, wz0, wz1, wz2 = _bspline_weights((x[p, 1] - origin[1]) * inv_dx)
                acc = 0.0
                for i in range(3):
                    wx = wx0 if i == 0 else (wx1 if i == 1 else wx2)
                    for j in range(3):
                        wz = wz0 if j == 0 else (wz1 if j == 1 else wz2)
                        acc += wx * wz * grid_mv[ix + i, iz + j, 1]
                dlogJ[p] = acc
            J[p] *= _exp_small(dlogJ[p])
            _constitutive_point(stress[p], C[p, 0, 0], C[p, 0, 1], C[p, 1, 0], C[p, 1, 1],
                                J[p], dt, bulk, shear, mu_c)


@njit(cache=True)
def _points_sdf(x, k, pos, angle, prim_start, prim_count, prim_kind, prim_part, prim_vstart,
                prim_vcount, prim_radius, prim_centre, verts, out):
    """Signed distance of each point ``x`` (n, 2) to intruder k into ``out`` (n,)."""
    for p in range(x.shape[0]):
        d, _, _, _ = _intruder_sdf(x[p, 0], x[p, 1], k, pos, angle, prim_start, prim_count,
                                   prim_kind, prim_part, prim_vstart, prim_vcount, prim_radius,
                                   prim_centre, verts)
        out[p] = d
