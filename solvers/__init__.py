"""Direct simulation: frictional-plasticity MPM (``solvers.plasticity``), viscous reference
(``solvers.stokes``) and table-generation sweeps (``solvers.sweep``)."""
