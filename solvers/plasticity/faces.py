"""The force of each face of a plate: the leading face's and the trailing face's share.

A body's surface element has grains on one side only, while a table plate has grains on both:
the plate's alpha is the sum of what its two faces feel. With the field contact the two sides
stay apart on the grid (each node's own field holds the grains on its side, the second field
those on the far side of the plate), so the contact force can be split by the side of the
material that exerts it (``Simulation.node_force`` minus ``Simulation.field1_force`` is the own
field's part, ``field1_force`` the second field's). The side of each part is read from the
mean outward normal of the points behind it (``grid1[..., 8:10]`` for the own field,
``grid1[..., 5:7]`` for the second), which for a plate points to the material's side.

Each face's static part is the geostatic traction sigma . n of the K0 start at the plate's
centre (sigma_zz = -rho_c g depth, sigma_xx = K0 sigma_zz, K0 = 1 - mu_c) times the face's
length: the two cancel, as the plate's buoyancy (zero for a plate of no thickness) is their sum.

The sensor wraps ``Simulation._grid_update`` on the instance (the solver is not modified) and
keeps one sample per step of the motion.
"""

from __future__ import annotations

import numpy as np

from .stats import batch_means

__all__ = ["FaceSensor", "FACES"]

FACES = ("leading", "trailing")


class FaceSensor:
    """Per-step force of intruder 0's leading and trailing faces (field contact only).

    Parameters
    ----------
    sim : solvers.plasticity.Simulation
        With ``contact_model="field"`` and one intruder, a plate.
    lead : (2,) float
        Outward unit normal of the leading face (x, z).
    length : float
        Plate length (m), for the static part.
    start : (2,) float, optional
        The plate centre at the start; with ``from_travel``, steps before the plate has moved
        that far (m) are not recorded (the steady window is all :meth:`alpha` uses).
    from_travel : float
    """

    def __init__(self, sim, lead, length, start=None, from_travel=0.0):
        if sim.contact_model != "field":
            raise ValueError("the faces of a plate are told apart by the field contact only")
        self.sim = sim
        self.lead = np.asarray(lead, float) / np.linalg.norm(lead)
        self.length = float(length)
        self._time, self._position, self._force = [], [], []
        self._start = None if start is None else np.asarray(start, float)
        self._from_travel = float(from_travel)
        grid_update = sim._grid_update

        def grid_update_with_sensor():
            grid_update()
            if sim.motion_time is not None and self._in_window():
                self._record()

        sim._grid_update = grid_update_with_sensor

    def _in_window(self):
        if self._start is None:
            return True
        return np.hypot(*(self.sim.int_pos[0] - self._start)) >= self._from_travel

    def _record(self):
        sim = self.sim
        i0, i1, j0, j1 = sim._box
        total = sim.node_force[i0:i1, j0:j1]
        far = sim.field1_force[i0:i1, j0:j1]
        c = sim.grid1[i0:i1, j0:j1]
        own_side = c[..., 8] * self.lead[0] + c[..., 9] * self.lead[1]
        far_side = c[..., 5] * self.lead[0] + c[..., 6] * self.lead[1]
        # a node with no normal of its own (none of its side's points near the body) takes its
        # position's side for its own field, the other for the far field
        xi = sim.origin[0] + sim.bed.dx * np.arange(i0, i1)[:, None] - sim.int_pos[0, 0]
        zj = sim.origin[1] + sim.bed.dx * np.arange(j0, j1)[None, :] - sim.int_pos[0, 1]
        position_side = xi * self.lead[0] + zj * self.lead[1]
        own_side = np.where(own_side != 0.0, own_side, position_side)
        far_side = np.where(far_side != 0.0, far_side, -position_side)
        own = total - far
        leading = own[own_side > 0].sum(axis=0) + far[far_side > 0].sum(axis=0)
        trailing = own[own_side <= 0].sum(axis=0) + far[far_side <= 0].sum(axis=0)
        self._time.append(sim.time)
        self._position.append(sim.int_pos[0].copy())
        self._force.append((leading, trailing))

    def static_force(self, depth):
        """(n, 2 faces, 2) the geostatic force on each face at plate-centre ``depth`` (n,)."""
        szz, k0, _ = self.sim._geostatic(np.asarray(depth, float))  # the bed's own K0 start
        sxx = k0 * szz
        traction = np.stack([sxx * self.lead[0], szz * self.lead[1]], axis=-1) * self.length
        return np.stack([traction, -traction], axis=1)

    def history(self):
        """(time (n,), position (n, 2), force (n, 2 faces, 2)): each step's plate centre and face
        forces, static part included, N per metre of thickness."""
        return (np.array(self._time), np.array(self._position).reshape(-1, 2),
                np.array(self._force).reshape(-1, 2, 2))

    def alpha(self, start, area, travel, window_start, n_batches):
        """Each face's alpha over the steady window, as :func:`~.case.alpha_from_history`.

        Returns {face: (alpha_x, alpha_z, stderr_x, stderr_z)} for ``FACES``: the face's force
        less its static part over ``area`` times the depth of the plate centre at each step,
        batch means over the steps with travel >= ``window_start`` ``travel``.
        """
        _, position, force = self.history()
        depth = self.sim.bed.height - position[:, 1]
        moved = np.hypot(*(position - np.asarray(start, float)).T)
        sel = moved >= window_start * travel
        alpha = (force - self.static_force(depth)) / (area * depth)[:, None, None]
        alpha[..., 0] *= -1.0  # alpha_x = -F_x / (A d): the resistance along r_hat = +x
        out = {}
        for k, face in enumerate(FACES):
            mean, err = batch_means(alpha[sel, k], n_batches)
            out[face] = (float(mean[0]), float(mean[1]), float(err[0]), float(err[1]))
        return out
