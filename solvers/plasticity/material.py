"""Frictional-plasticity material of the seed paper (constant mu_c, critical density rho_c)."""

from dataclasses import dataclass, replace

import numpy as np

from .errors import InputError


@dataclass(frozen=True)
class Material:
    """Drucker-Prager material with constant friction and the opening rule.

    Parameters
    ----------
    mu_c : float
        Internal friction coefficient (tau_bar = mu_c P at yield; sin(phi) = mu_c in plane strain).
    rho_c : float
        Critical (dense) density, kg/m^3. Points with rho < rho_c carry no stress.
    E : float or None
        Young's modulus, Pa: a numerical device. ``None`` lets the scenario choose it from the
        problem's pressure scale (:meth:`with_elasticity_for`).
    nu : float
        Poisson's ratio of the elastic device.
    """

    mu_c: float = 0.38
    rho_c: float = 1638.0
    E: float = None
    nu: float = 0.3

    def __post_init__(self):
        if not (0 < self.mu_c < 1):
            raise InputError(f"mu_c must lie in (0, 1) (plane strain: sin(phi) = mu_c), got {self.mu_c}")
        if not self.rho_c > 0:
            raise InputError(f"rho_c must be > 0, got {self.rho_c}")
        if self.E is not None and not self.E > 0:
            raise InputError(f"E must be > 0, got {self.E}")
        if not (0 <= self.nu < 0.5):
            raise InputError(f"nu must lie in [0, 0.5), got {self.nu}")

    @property
    def bulk(self):
        return self.E / (3.0 * (1.0 - 2.0 * self.nu))

    @property
    def shear(self):
        return self.E / (2.0 * (1.0 + self.nu))

    @property
    def p_wave_speed(self):
        """sqrt((K + 4G/3) / rho_c), m/s: sets the explicit time step."""
        return float(np.sqrt((self.bulk + 4.0 * self.shear / 3.0) / self.rho_c))

    @property
    def K_passive(self):
        """Rankine passive coefficient (1 + sin phi) / (1 - sin phi), sin phi = mu_c."""
        return (1.0 + self.mu_c) / (1.0 - self.mu_c)

    def with_elasticity_for(self, pressure_scale, elastic_strain=0.004):
        """Return a copy whose E makes the volumetric elastic strain ``elastic_strain`` at
        ``pressure_scale`` (Pa): K = pressure_scale / elastic_strain. Kept if E is already set.

        The default 0.4 % at the largest pressure expected keeps elastic strain well under 1 %
        while the time step (proportional to 1 / sqrt(E)) stays as large as that allows.
        """
        if self.E is not None:
            return self
        bulk = pressure_scale / elastic_strain
        return replace(self, E=3.0 * bulk * (1.0 - 2.0 * self.nu))


GLASS_BEADS = Material(mu_c=0.38, rho_c=1638.0)
"""The seed's 3 mm glass beads (Li 2013): repose-angle friction, 0.63 x 2600 kg/m^3."""
