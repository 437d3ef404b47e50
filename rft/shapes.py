"""Closed meshes of bodies that RFT studies use: plates and C-shaped legs.

All shapes are watertight ``trimesh.Trimesh`` objects with outward normals, in metres.
"""

from __future__ import annotations

import numpy as np
import trimesh


def plate(length: float, width: float, thickness: float) -> trimesh.Trimesh:
    """A thin rectangular plate centred on the origin.

    Parameters
    ----------
    length : float
        Extent along x (m).
    width : float
        Extent along y (m).
    thickness : float
        Extent along z (m).

    Returns
    -------
    mesh : trimesh.Trimesh
        12-face box.
    """
    return trimesh.creation.box(extents=(length, width, thickness))


def c_leg(radius: float = 0.035, width: float = 0.01, thickness: float = 0.005,
          sections: int = 32) -> trimesh.Trimesh:
    """A C-shaped (half-ring) leg in the x-z plane, extruded along y, hip at the origin.

    The arc's mid-surface is a half circle of ``radius`` from the hip (0, 0, 0) down to the toe
    (0, 0, -2 radius), bulging towards +x, as the legs of the sand-running robot of Li et al.
    (2013). The leg rotates about the y axis through the hip.

    Parameters
    ----------
    radius : float
        Radius of the arc's mid-surface (m).
    width : float
        Extent along y (m).
    thickness : float
        Radial thickness of the ring (m).
    sections : int
        Segments along the arc.

    Returns
    -------
    mesh : trimesh.Trimesh
        Watertight, ``8 * sections + 4`` faces.
    """
    if not (0 < thickness < 2 * radius) or width <= 0 or sections < 2:
        raise ValueError(f"c_leg: need 0 < thickness < 2 radius, width > 0, sections >= 2; got "
                         f"radius={radius}, width={width}, thickness={thickness}, sections={sections}")
    # Arc angles from the hip (top) to the toe (bottom), centred on (0, 0, -radius).
    theta = np.linspace(np.pi / 2, -np.pi / 2, sections + 1)
    ring = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    outer = ring * (radius + thickness / 2)
    inner = ring * (radius - thickness / 2)
    profile = np.vstack([outer, inner[::-1]])  # closed loop in the (x, z) plane
    n = len(profile)
    centre = np.array([0.0, -radius])
    xz = profile + centre
    front = np.column_stack([xz[:, 0], np.full(n, -width / 2), xz[:, 1]])
    back = front + (0.0, width, 0.0)
    vertices = np.vstack([front, back])

    faces = []
    for i in range(n):  # side walls around the loop
        j = (i + 1) % n
        faces += [[i, j, n + j], [i, n + j, n + i]]
    for i in range(sections):  # the two caps: strips of quads between outer and inner arcs
        o0, o1, i0, i1 = i, i + 1, n - 1 - i, n - 2 - i
        faces += [[o0, i0, i1], [o0, i1, o1]]
        faces += [[n + o0, n + o1, n + i1], [n + o0, n + i1, n + i0]]
    mesh = trimesh.Trimesh(vertices, np.array(faces), process=True)
    trimesh.repair.fix_normals(mesh)  # winding from the construction above is not checked by hand
    return mesh
