"""A MuJoCo model of the linear Delta built from its nine parameters: an independent peer.

MuJoCo gets the bodies of ``deltagen.peers.mjcf_linear`` (slide-jointed carriages,
a translating plate, massless tendon forearms held at l_b by equalities) and
does its own dynamics; nothing of the derivation is shared.  Needs the
``mujoco`` package (``pip install 'deltagen[mujoco]'``).  Units: q in m,
q-dot in m/s, actuator forces in N along the rails, positive up.

``LinearDeltaSim(robot, options)`` offers what ``peers.mujoco_model.DeltaSim`` offers
(``set_state``, ``step``, ``simulate``, ``joint_state``, ``joint_accelerations``,
``plate_position``, ``closure_residual``, ``forearm_forces``), for carriages
instead of arms.  MuJoCo's constraints are soft: compare trajectories, not
single accelerations (see peers.mujoco_model).
"""

from __future__ import annotations

import mujoco
import numpy as np

from .mjcf import SimOptions, _rot_z
from .mjcf_linear import _PHI, KINDS, linear_mjcf, linear_robot, rod_angles
from .mujoco_model import DeltaSim, _addresses, _state3

__all__ = ["KINDS", "LinearDeltaSim", "build_linear_model", "SimOptions"]


def build_linear_model(robot, kind: str = "lumped",
                       options: SimOptions = SimOptions()) -> mujoco.MjModel:
    """Compile ``linear_mjcf(robot, kind, options)``."""
    return mujoco.MjModel.from_xml_string(linear_mjcf(robot, kind, options))


class LinearDeltaSim(DeltaSim):
    """A compiled MuJoCo linear Delta (flavour ``kind``, "lumped" or "rod") and its data,
    with the carriages' joint-space view."""

    def __init__(self, robot, kind: str = "lumped", options: SimOptions = SimOptions()):
        self.robot = linear_robot(robot)
        self.kind = kind
        self.options = options
        self.model = build_linear_model(self.robot, kind, options)
        self.data = mujoco.MjData(self.model)
        m = self.model
        names = [f"q{i}" for i in range(3)]
        plate = ["plate_x", "plate_y", "plate_z"]
        self._arm_qpos = _addresses(m, names, "qposadr")
        self._arm_dof = _addresses(m, names, "dofadr")
        self._plate_qpos = _addresses(m, plate, "qposadr")
        self._plate_dof = _addresses(m, plate, "dofadr")
        self._passive = np.setdiff1d(np.arange(m.nv), self._arm_dof)
        assert m.nq == m.nv, "slide joints only: qpos and qvel line up"

    def _guess_passive(self, q: np.ndarray, x: np.ndarray) -> None:
        """Plate at x; rods (flavour "rod") pointing from their carriage to their plate
        joint (``rod_angles``)."""
        d = self.data
        d.qpos[self._plate_qpos] = x
        if self.kind != "rod":
            return
        for i, angles in enumerate(rod_angles(self.robot, q, x)):
            d.qpos[_addresses(self.model, [f"u{i}a", f"u{i}b"], "qposadr")] = angles

    def forearm_forces(self) -> np.ndarray:
        """Tendon forces (N, tension positive) of the lumped flavour."""
        if self.kind != "lumped":
            raise ValueError(f"forearm_forces: kind = {self.kind!r}; only the lumped flavour "
                             "(tendons) has them here")
        return super().forearm_forces()

    def set_state(self, q, qd, x_guess=None, tol: float = 1e-13, iterations: int = 30) -> None:
        """Carriages at (q, q-dot) (m, m/s); the plate put where the loops close, to
        ``tol`` (m), by Newton on MuJoCo's own closure residuals.  The default guess,
        l_b below the centroid of the sphere centres C_i - Rz(phi_i)[r_b, 0, 0],
        finds the plate below the carriages."""
        q = _state3("q", q, "m")
        if x_guess is None:
            r = self.robot
            centres = [_rot_z(f) @ [r.r_a - r.r_b, 0.0, 0.0] + [0.0, 0.0, qi]
                       for f, qi in zip(_PHI, q)]
            x_guess = np.mean(centres, axis=0) - [0.0, 0.0, r.l_b]
        super().set_state(q, _state3("qd", qd, "m/s"), x_guess, tol, iterations)
