"""Frictional-plasticity MPM solver (plane strain, and 3D) for granular resistive force plots.

The material is the seed paper's (constant friction ``mu_c``, critical density ``rho_c``,
hypoelastic Jaumann trial stress, radial return at constant pressure, opening rule); the scheme is
explicit MPM with quadratic B-splines and APIC transfers with a FLIP fraction, numba kernels in
:mod:`.kernels`.

Public API
----------
Material, GLASS_BEADS            material
Bed, Intruder, Simulation        scenario
Circle, Polygon, Plate, Union    intruder shapes (signed distance)
rfp, RFPResult                   one resistive-force-plot case
Bed3D, Intruder3D, Simulation3D  the 3D solver (simulation3d.py; box and plate intruders)
Box, Plate3D, Union3D            3D intruder shapes (shapes3d.py; rotation_xz, rotation_z)
rfp3d                            one 3D case (beta, gamma, psi): a rectangular plate, or one
                                 spanning a slab (plane strain)
batch_means                      steady-state mean and standard error
InputError, SimulationError      exceptions
RegimeWarning                    a case outside the checked regime, or a long one (regime.py)
plot_flow, plot_density          pictures (matplotlib, imported lazily)
"""

from .errors import InputError, RegimeWarning, SimulationError
from .material import GLASS_BEADS, Material
from .shapes import Circle, Plate, Polygon, Segment, Union
from .simulation import Bed, Intruder, Simulation, Snapshot
from .shapes3d import Box, Plate3D, Union3D, rotation_xz, rotation_z
from .simulation3d import Bed3D, Intruder3D, Simulation3D
from .stats import batch_means

__all__ = ["Material", "GLASS_BEADS", "Bed", "Intruder", "Simulation", "Snapshot", "Circle",
           "Polygon", "Plate", "Segment", "Union", "rfp", "RFPResult", "batch_means", "InputError",
           "SimulationError", "RegimeWarning", "plot_flow", "plot_density", "Bed3D", "Intruder3D",
           "Simulation3D", "Box", "Plate3D", "Union3D", "rotation_xz", "rotation_z",
           "rfp3d"]


def __getattr__(name):
    if name in ("rfp", "RFPResult"):
        from . import case
        return getattr(case, name)
    if name == "rfp3d":
        from .case3d import rfp3d
        return rfp3d
    if name in ("plot_flow", "plot_density", "plot_snapshot"):
        from . import plot as _plot
        return getattr(_plot, name)
    raise AttributeError(f"module 'solvers.plasticity' has no attribute {name!r}")
