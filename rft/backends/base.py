"""The interface every RFP backend implements.

A backend is the local force law of RFT: it maps the outward unit normal and the velocity of
leading surface elements to the traction the grains put on them. The engine (``rft.engine``)
does everything else: poses, leading-surface selection, clipping at the free surface, depth
integrals, force and torque sums.

The traction on an element at depth ``d`` below the free surface is

    t = alpha(n, v) * d + sigma0(n, v)            (N/m^2)

``alpha`` (N/m^3) is the usual depth-proportional resistive force plot; ``sigma0`` (N/m^2) is an
optional depth-independent part (for example the inertial term of dynamic RFT,
``-n lambda rho v_n^2``). Both are world-frame vectors.
"""

from __future__ import annotations

import numpy as np


class Backend:
    """Base class of RFP backends.

    Subclasses set the class attribute ``name`` and implement :meth:`alpha`; a backend with a
    depth-independent term also overrides :meth:`surface_traction` and sets
    ``has_surface_traction = True`` so that the engine knows to call it.

    The engine calls the backend only on leading elements: ``n . v >= 0`` (up to the tangential
    tolerance) and ``|v| > 0``, unless the backend sets ``one_face = True``. Inputs are float64,
    C-contiguous.

    Plate laws and one-face laws: a resistive force plot measured on a plate (every law of the
    literature) is the force of both its faces, so the engine gives it to a body's leading
    faces only, and halves it on faces moving exactly along themselves (``tangential_weight``).
    A one-face law (``one_face = True``) is the traction on one face with grains on its side
    only, defined for trailing faces too (a table of this project's solver split by face,
    :mod:`rft.backends.table`): the engine calls it on every wetted, moving face with weight 1,
    so a closed body gets one traction per surface element and a thin plate the sum of its two
    faces.

    Attributes
    ----------
    name : str
        Registry name.
    description : str
        One line for :func:`rft.list_backends` (falls back to the class docstring's first line).
    guidance : str
        A few lines for ``rft backends``: what the law is, where it comes from, when to use it.
    medium : str
        Human-readable description of the granular medium the law describes.
    units : str
        Units of :meth:`alpha` (always ``"N/m^3"`` for the built-ins).
    has_surface_traction : bool
        Whether :meth:`surface_traction` returns a non-zero depth-independent term.
    one_face : bool
        Whether :meth:`alpha` is a one-face law (see above); False for plate laws.
    """

    name = "base"
    description = ""
    guidance = ""
    medium = "unspecified"
    units = "N/m^3"
    has_surface_traction = False
    one_face = False

    def alpha(self, normals: np.ndarray, velocities: np.ndarray) -> np.ndarray:
        """Depth-proportional traction of leading elements.

        Parameters
        ----------
        normals : (m, 3) float
            Outward unit normals, world frame (z up).
        velocities : (m, 3) float
            Element velocities, world frame (m/s), non-zero. Quasi-static laws use only
            their direction.

        Returns
        -------
        alpha : (m, 3) float
            Traction per unit depth (N/m^3), world frame: the force per unit area on the
            element is ``alpha * depth``.
        """
        raise NotImplementedError

    def surface_traction(self, normals: np.ndarray, velocities: np.ndarray) -> np.ndarray:
        """Depth-independent traction (N/m^2) of leading elements; zero unless overridden.

        Same parameters as :meth:`alpha`; returns (m, 3) float.
        """
        return np.zeros_like(normals)

    @staticmethod
    def check_elements(normals, velocities):
        """Validated float64 (m, 3) copies of ``normals`` and ``velocities``, for subclasses.

        Raises ValueError on wrong or different shapes, non-finite entries, zero velocities
        or non-unit normals (``| |n|^2 - 1 | > 1e-6``). Returns ``(normals, velocities)``;
        single vectors of shape (3,) come back as (1, 3).
        """
        from rft.backends._validate import check_elements_numpy

        n, v, _ = check_elements_numpy(normals, velocities)
        return n, v

    @property
    def metadata(self) -> dict:
        """Name, medium, units and parameters, for reports and provenance."""
        return {"name": self.name, "medium": self.medium, "units": self.units,
                "params": self.params()}

    def params(self) -> dict:
        """The parameters this backend was built with (JSON-serialisable)."""
        return {}

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.params().items())
        return f"{type(self).__name__}({args})"
