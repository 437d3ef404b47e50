"""Test and study geometries for the Stokes solver, as trimesh.Trimesh objects.

Thin plates are open single-sheet meshes (zero thickness), which the single-layer method
treats exactly as a screen. Edges of plates carry the inverse-square-root traction
singularity of Stokes flow, so the plate and disk meshes are graded towards the edge.
"""

from __future__ import annotations

import numpy as np
import scipy.spatial
import trimesh

__all__ = ["sphere", "disk", "rectangle", "square_plate", "v_intruder",
           "wings_both_leading"]


def sphere(radius=1.0, subdivisions=3, center=(0.0, 0.0, 0.0)):
    """Icosphere of ``20 * 4**subdivisions`` faces, vertices on the sphere.

    Parameters
    ----------
    radius : float
    subdivisions : int
    center : (3,) float

    Returns
    -------
    trimesh.Trimesh
    """
    mesh = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    mesh.apply_translation(np.asarray(center, dtype=float))
    return mesh


def _graded_unit(n, grading):
    """(n+1,) float nodes on [-1, 1], clustered at both ends.

    ``grading = 0`` is uniform, ``1`` is Chebyshev-Lobatto (sin) spacing; in between a blend.
    Clustering resolves the 1/sqrt(distance) edge traction of a plate.
    """
    u = np.linspace(-1.0, 1.0, n + 1)
    return (1.0 - grading) * u + grading * np.sin(0.5 * np.pi * u)


def rectangle(width, height, n_width, n_height, grading=1.0):
    """Open flat rectangle in the plane z = 0, centred at the origin, normal +z.

    Each grid cell is split into four triangles about its centre, so the mesh has the
    mirror symmetries of the rectangle.

    Parameters
    ----------
    width, height : float
        Side lengths along x and y, m.
    n_width, n_height : int
        Grid cells along x and y (the mesh has ``4 * n_width * n_height`` faces).
    grading : float
        0 for uniform cells, up to 1 for cells clustered at the edges.

    Returns
    -------
    trimesh.Trimesh
    """
    xs = 0.5 * width * _graded_unit(n_width, grading)
    ys = 0.5 * height * _graded_unit(n_height, grading)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    corners = np.column_stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)])
    cx = 0.5 * (xs[1:] + xs[:-1])
    cy = 0.5 * (ys[1:] + ys[:-1])
    mx, my = np.meshgrid(cx, cy, indexing="ij")
    centres = np.column_stack([mx.ravel(), my.ravel(), np.zeros(mx.size)])
    vertices = np.vstack([corners, centres])
    ny1 = n_height + 1
    i, j = np.meshgrid(np.arange(n_width), np.arange(n_height), indexing="ij")
    i = i.ravel()
    j = j.ravel()
    v00 = i * ny1 + j
    v10 = (i + 1) * ny1 + j
    v11 = (i + 1) * ny1 + j + 1
    v01 = i * ny1 + j + 1
    c = len(corners) + i * n_height + j
    faces = np.concatenate([
        np.column_stack([v00, v10, c]), np.column_stack([v10, v11, c]),
        np.column_stack([v11, v01, c]), np.column_stack([v01, v00, c])])
    return trimesh.Trimesh(vertices, faces, process=False)


def square_plate(side, n, grading=1.0):
    """Open square plate of side ``side`` in z = 0, centred at the origin (4 n^2 faces)."""
    return rectangle(side, side, n, n, grading)


def disk(radius=1.0, n_rings=8, grading=1.0):
    """Open flat circular disk in z = 0, centred at the origin, normal +z.

    Rings of points at radii ``radius * r_k`` with r_k graded towards the rim, about
    ``6 k`` points on ring k, Delaunay-triangulated (the disk is convex).

    Parameters
    ----------
    radius : float
    n_rings : int
    grading : float
        0 for uniform ring spacing, 1 for r_k = sin(pi k / (2 n)) (finest at the rim).

    Returns
    -------
    trimesh.Trimesh
    """
    k = np.arange(n_rings + 1)
    uniform = k / n_rings
    radii = (1.0 - grading) * uniform + grading * np.sin(0.5 * np.pi * uniform)
    points = [np.zeros((1, 2))]
    for ring, r in enumerate(radii[1:], start=1):
        count = 6 * ring
        angle = 2.0 * np.pi * (np.arange(count) + 0.5 * (ring % 2)) / count
        points.append(r * np.column_stack([np.cos(angle), np.sin(angle)]))
    xy = np.vstack(points)
    faces = scipy.spatial.Delaunay(xy).simplices
    vertices = radius * np.column_stack([xy, np.zeros(len(xy))])
    # consistent +z normals
    e1 = vertices[faces[:, 1]] - vertices[faces[:, 0]]
    e2 = vertices[faces[:, 2]] - vertices[faces[:, 0]]
    flip = np.cross(e1, e2)[:, 2] < 0
    faces[flip] = faces[flip][:, ::-1]
    return trimesh.Trimesh(vertices, faces, process=False)


def _wing_directions(v_angle_deg, phi_deg):
    """Unit in-plane directions (2, 2) of the two wings, from the crease, in the (a, b) plane.

    The apex (crease) points along (cos phi, sin phi); the wings go back from it at
    +-v_angle/2 from the reversed apex direction.
    """
    phi = np.radians(phi_deg)
    half = 0.5 * np.radians(v_angle_deg)
    back = np.pi + phi
    angles = np.array([back - half, back + half])
    return np.column_stack([np.cos(angles), np.sin(angles)])


def v_intruder(side=0.2, v_angle_deg=135.0, phi_deg=0.0, alignment="vertical", n=6,
               grading=1.0, center=(0.0, 0.0, 0.0)):
    """Two square plates joined along a common edge (the crease): the seed's V intruder.

    Geometry (motion is along +x in the seed's tests):

    * ``alignment="vertical"``: the V is seen in the vertical x-z plane, the crease is
      horizontal along y, and ``phi`` is a pitch about y.
    * ``alignment="horizontal"``: the V is seen in the horizontal x-y plane, the crease is
      vertical along z, and ``phi`` is a yaw about z.

    In that plane the crease (apex) points along (cos phi, sin phi) from the V's opening
    (towards +z for vertical, +y for horizontal); phi = 0 has the apex leading in +x with
    both wings swept back symmetrically. ``v_angle_deg = 180`` is the flat pair (a 2 side x
    side plate split in two; phi = 0 broadside to x).

    Parameters
    ----------
    side : float
        Plate side, m.
    v_angle_deg : float
        Angle between the wings, degrees (0 < angle <= 180).
    phi_deg : float
        Orientation, degrees.
    alignment : {"vertical", "horizontal"}
    n : int
        Grid cells per plate side (``4 n^2`` faces per plate).
    grading : float
        Edge clustering of the plate grids (see :func:`rectangle`).
    center : (3,) float
        Where the area centroid of the V is placed.

    Returns
    -------
    list of trimesh.Trimesh
        The two wings.
    """
    if alignment not in ("vertical", "horizontal"):
        raise ValueError(f"alignment must be 'vertical' or 'horizontal', got {alignment!r}")
    if not 0.0 < v_angle_deg <= 180.0:
        raise ValueError(f"v_angle_deg must be in (0, 180], got {v_angle_deg}")
    directions = _wing_directions(v_angle_deg, phi_deg)
    template = rectangle(side, side, n, n, grading)
    # template: wing along local u in [0, side], crease along local w in [-side/2, side/2]
    u = template.vertices[:, 0] + 0.5 * side
    w = template.vertices[:, 1]
    wings = []
    for d in directions:
        if alignment == "vertical":   # in-plane axes (x, z), crease along y
            xyz = np.column_stack([u * d[0], w, u * d[1]])
        else:                         # in-plane axes (x, y), crease along z
            xyz = np.column_stack([u * d[0], u * d[1], w])
        wings.append(trimesh.Trimesh(xyz, template.faces.copy(), process=False))
    centroid = np.mean([wing.triangles_center.mean(axis=0) for wing in wings], axis=0)
    shift = np.asarray(center, dtype=float) - centroid
    for wing in wings:
        wing.apply_translation(shift)
    return wings


def wings_both_leading(v_angle_deg, phi_deg, motion_angle_deg=0.0):
    """Whether both wings are on the leading surface (neither shadows the other).

    A wing A is shadowed by wing B when rays from A along the motion direction hit B; in
    the V's plane (apex at the origin, wings s d_A and u d_B) that happens iff
    d_A x m and d_B x m have the same sign and A lies behind B along m. An edge-on wing
    (parallel to the motion) counts as not leading.

    Parameters
    ----------
    v_angle_deg, phi_deg : float
    motion_angle_deg : float
        Motion direction in the V's plane, degrees from the first in-plane axis (x).

    Returns
    -------
    bool
    """
    d = _wing_directions(v_angle_deg, phi_deg - motion_angle_deg)  # motion along +a
    if np.any(np.abs(d[:, 1]) < 1e-9):
        return False
    for a, b in ((d[0], d[1]), (d[1], d[0])):
        ratio = a[1] / b[1]
        if ratio > 0 and ratio * b[0] - a[0] > 1e-12:
            return False
    return True
