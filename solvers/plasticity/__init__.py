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
Bed3D, Intruder3D, Simulation3D  the 3D solver (simulation3d.py; box, plate, mesh intruders)
Box, Plate3D, Mesh3D, Union3D    3D intruder shapes (shapes3d.py; rotation_xz, rotation_z;
                                 Mesh3D: a closed trimesh)
rfp3d                            one 3D case (beta, gamma, psi): a rectangular plate, or one
                                 spanning a slab (plane strain)
batch_means                      steady-state mean and standard error
InputError, SimulationError      exceptions
RegimeWarning                    a case outside the checked regime, or a long one (regime.py)
plot_flow, plot_density          pictures (matplotlib, imported lazily)
"""

import os as _os

# numba's OpenMP threads spin at each barrier by default. On a machine shared with other jobs a
# spinning thread takes the core its partner needs: two threads then ran 2-3x slower than one
# (benchmarks/bench_mpm.py --only3d at load 3-4 on two cores: 0.7 M point updates/s against
# 1.9 M with passive waiting). Passive waiting costs microseconds a barrier, a few per step. It
# takes effect only if no OpenMP runtime is loaded yet in the process; a user's own setting wins.
_os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

from .errors import InputError, RegimeWarning, SimulationError  # noqa: E402
from .material import GLASS_BEADS, Material  # noqa: E402
from .shapes import Circle, Plate, Polygon, Segment, Union  # noqa: E402
from .simulation import Bed, Intruder, Simulation, Snapshot  # noqa: E402
from .shapes3d import Box, Mesh3D, Plate3D, Union3D, rotation_xz, rotation_z  # noqa: E402
from .simulation3d import Bed3D, Intruder3D, Simulation3D  # noqa: E402
from .stats import batch_means  # noqa: E402

__all__ = ["Material", "GLASS_BEADS", "Bed", "Intruder", "Simulation", "Snapshot", "Circle",
           "Polygon", "Plate", "Segment", "Union", "rfp", "RFPResult", "batch_means", "InputError",
           "SimulationError", "RegimeWarning", "plot_flow", "plot_density", "Bed3D", "Intruder3D",
           "Simulation3D", "Box", "Mesh3D", "Plate3D", "Union3D", "rotation_xz", "rotation_z",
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
