"""Table generation: sweep a case function (by default the plasticity solver) over the
(beta, gamma) grid of an RFP table on Dask distributed, resumably.

>>> from solvers.sweep import generate                                 # doctest: +SKIP
>>> generate("glass_beads.h5", mu_c=0.38, rho_c=1638.0, beta_step=15, gamma_step=15,
...          settings={"cells_per_length": 10}, workers=8)

``psi_step=`` (``--psi-step``) makes a 3D table alpha(beta, gamma, psi) with the 3D solver
(:func:`plasticity_case3d`), computing only the cases its symmetries do not give
(:mod:`rft.tables.symmetry3d`).

The command line is ``rft tables generate`` (:mod:`solvers.sweep.cli`); cluster recipes are in
``solvers/sweep/README.md``.
"""

from solvers.sweep.cases import plasticity_case, plasticity_case3d, resolve_settings
from solvers.sweep.job import JobPlan, SettingsMismatch, SweepReport, generate, plan, run_case

__all__ = ["generate", "plan", "run_case", "JobPlan", "SweepReport", "SettingsMismatch",
           "plasticity_case", "plasticity_case3d", "resolve_settings"]
