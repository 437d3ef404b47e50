"""Viscous (Stokes-flow) reference solver for rigid bodies made of triangle meshes.

The contrast case of the seed paper: the same superposition tests as the granular solver,
in a Stokes fluid, unbounded or under a flat free-slip surface. Regularised-Stokeslet
boundary elements (see :mod:`solvers.stokes.solver` for the method and its parameters).

Public API::

    StokesProblem(parts, eta, free_surface_z=None, eps_rel=1e-3, ...)
        .solve(velocity, angular_velocity=None, origin=None) -> RigidMotionResult
        .resistance_matrix(origin=None) -> (6, 6)
        .velocity_at(points, density) -> (p, 3)
    solve_rigid_motion(parts, velocity, angular_velocity=None, *, eta, origin=None,
                       free_surface_z=None, **options) -> RigidMotionResult
    resistance_matrix(parts, *, eta, origin=None, free_surface_z=None, **options) -> (6, 6)
    superposition_test(parts, velocity, angular_velocity=None, *, eta, origin=None,
                       free_surface_z=None, **options) -> SuperpositionResult

Geometries for tests and studies are in :mod:`solvers.stokes.meshes`.
"""

from .solver import (
    StokesError,
    StokesProblem,
    RigidMotionResult,
    SuperpositionResult,
    solve_rigid_motion,
    resistance_matrix,
    superposition_test,
)

__all__ = [
    "StokesError",
    "StokesProblem",
    "RigidMotionResult",
    "SuperpositionResult",
    "solve_rigid_motion",
    "resistance_matrix",
    "superposition_test",
]
