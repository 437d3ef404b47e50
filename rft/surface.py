"""Free surfaces: flat (a height per pose) or a height field ``h(x, y)``.

Depth is ``h - z``, positive below the surface. A flat surface is exact. For a height field the
engine evaluates ``h`` at each mesh vertex in the world and treats the surface as linear over each
face (interpolating the vertex values): depth is then linear over a face, and the clipping of faces
that cross the surface and the depth integrals are exact *for that linearised surface*. The error
is that of linear interpolation of ``h`` over one face, O(face size^2 * curvature of h); a planar
``h`` (see :func:`plane`) is reproduced exactly.
"""

from __future__ import annotations

import numpy as np

__all__ = ["plane"]


def plane(height: float = 0.0, slope=(0.0, 0.0)):
    """A tilted planar free surface ``h(x, y) = height + slope_x x + slope_y y``.

    Parameters
    ----------
    height : float
        Surface height at x = y = 0 (m).
    slope : (2,) float
        Gradient ``(dh/dx, dh/dy)``.

    Returns
    -------
    h : callable
        Vectorised ``h(x, y)``: ``x, y (n,) float -> (n,) float``, for ``surface=`` of
        :func:`rft.wrench`.
    """
    height = float(height)
    sx, sy = (float(s) for s in slope)

    def h(x, y):
        return height + sx * np.asarray(x) + sy * np.asarray(y)

    return h


def is_height_field(surface) -> bool:
    """Whether ``surface`` is a height-field callable rather than a height."""
    return callable(surface)


def flat_heights(surface) -> np.ndarray:
    """A flat surface height (scalar or per pose) as a finite float array of ndim 0 or 1.

    Raises
    ------
    ValueError
        Non-finite values or more than one batch axis.
    """
    heights = np.asarray(surface, dtype=np.float64)
    if heights.ndim > 1:
        raise ValueError("surface must be a float, a (K,) array of heights or a callable "
                         f"h(x, y), got an array of shape {heights.shape}")
    if not np.all(np.isfinite(heights)):
        raise ValueError("surface heights must be finite")
    return heights


def vertex_heights(height_field, vertices, rotations, positions) -> np.ndarray:
    """Evaluate a height field above every mesh vertex of K poses.

    Parameters
    ----------
    height_field : callable
        Vectorised ``h(x, y)``, ``x, y (n,) float -> (n,) float`` (a scalar is broadcast).
    vertices : (V, 3) float
        Body-frame vertices relative to the reference point.
    rotations : (K, 3, 3) float
    positions : (K, 3) float

    Returns
    -------
    heights : (K, V) float
        ``h`` at the world (x, y) of each vertex.
    """
    xy = positions[:, None, :2] + np.einsum("kij,vj->kvi", rotations[:, :2, :], vertices)
    x = np.ascontiguousarray(xy[..., 0]).ravel()
    y = np.ascontiguousarray(xy[..., 1]).ravel()
    try:
        values = np.asarray(height_field(x, y), dtype=np.float64)
    except Exception as error:
        raise ValueError(f"the surface height field h(x, y) failed on arrays of {x.size} "
                         f"points: {error!r} (it must be vectorised)") from error
    if values.ndim == 0:
        values = np.full(x.shape, float(values))
    if values.shape != x.shape:
        raise ValueError(f"the surface height field h(x, y) must return shape {x.shape} for "
                         f"x, y of shape {x.shape}, got {values.shape}")
    if not np.all(np.isfinite(values)):
        raise ValueError("the surface height field h(x, y) returned non-finite heights")
    return np.ascontiguousarray(values.reshape(xy.shape[:2]))
