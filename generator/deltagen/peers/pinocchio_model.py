"""A Pinocchio model of the rod-model Delta: an independent peer of its dynamics.

Nothing here uses the generator's derivation.  Pinocchio gets a kinematic tree
and three closure constraints and runs its own constrained forward dynamics
(``pinocchio.constraintDynamics``, the KKT system of the tree's mass matrix and
the constraints' Jacobian).  The bodies are those of the rod model
(``deltagen.derivation.rod``), in the frames of the kernels:

* arm i: a revolute joint about the arm frame's y axis at A_i = Rz(phi_i)
  [r_a, 0, 0] (q_i from the horizontal, positive downwards), carrying the
  uniform arm (m_arm), the elbow point mass at l_a and the rotor: its inertia
  about the axis is I_a = i_motor + l_a^2 (m_arm/3 + m_elbow), centre of mass
  at l_a (m_arm/2 + m_elbow) / (m_arm + m_elbow);
* forearm i: a uniform slender rod of mass m_forearm and length l_b on a
  universal joint (y, then x) at the elbow, hanging along -z of its frame at
  zero angles; inertia m l_b^2 / 12 across, 0 along the rod, so its kinetic
  energy is the rod model's m/6 (|v_C|^2 + v_C.v_B + |v_B|^2);
* the plate with the payload: a point mass m_plate + m_payload on a
  translation joint (the parallelograms keep its orientation);
* loop i closed by a 3-D point constraint (CONTACT_3D) between the forearm's
  lower end (0, 0, -l_b) and the plate's joint B_i - X = Rz(phi_i) [r_b, 0, 0].

Gravity is (0, 0, -g).  Pinocchio's configuration is (q_1, u_1, w_1, ..., X):
``closed_state(p, q, qd, x, xd)`` fills the forearm angles and rates from a
closed state of the kernels (x = fk(q), x-dot = J q-dot), and
``PinocchioDelta.forward_dynamics(q, qd, tau, x, xd)`` returns q-ddot.
Needs the ``pin`` package (the ``bench`` extra).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import pinocchio as pin

from ..description.params import RobotParams

_PHI = (0.0, 2.0 * np.pi / 3.0, 4.0 * np.pi / 3.0)


def _rot_z(phi: float) -> np.ndarray:
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rot_y(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _robot(robot: RobotParams | Sequence[float]) -> RobotParams:
    return robot if isinstance(robot, RobotParams) else RobotParams(*robot)


def _arm_inertia(r: RobotParams) -> pin.Inertia:
    """Arm, elbow mass and rotor as one body turning about its y axis (the other
    components never act; they are set equal to the y one)."""
    mass = r.m_arm + r.m_elbow
    com = r.l_a * (r.m_arm / 2 + r.m_elbow) / mass if mass > 0 else 0.0
    about_axis = r.i_motor + r.l_a ** 2 * (r.m_arm / 3 + r.m_elbow)
    i_c = about_axis - mass * com ** 2
    return pin.Inertia(mass, np.array([com, 0.0, 0.0]), np.diag([i_c, i_c, i_c]))


@dataclass
class PinocchioDelta:
    """Pinocchio model, data and constraints of the rod-model Delta."""

    model: pin.Model
    data: pin.Data
    constraints: pin.StdVec_RigidConstraintModel
    constraint_data: pin.StdVec_RigidConstraintData
    arm_v: tuple[int, int, int]          # velocity index of each motor joint
    plate_v: int                          # first velocity index of the plate

    def forward_dynamics(self, qpin: np.ndarray, vpin: np.ndarray, tau: np.ndarray
                         ) -> np.ndarray:
        """q-ddot (3,) rad/s^2 from Pinocchio's configuration and velocity
        (``closed_state``) and the motor torques tau (3,) N m."""
        torque = np.zeros(self.model.nv)
        torque[list(self.arm_v)] = tau
        a = pin.constraintDynamics(self.model, self.data, qpin, vpin, torque,
                                   self.constraints, self.constraint_data)
        return a[list(self.arm_v)]


def build(robot: RobotParams | Sequence[float]) -> PinocchioDelta:
    """The model of the module docstring for robot parameters ``robot``."""
    r = _robot(robot)
    model = pin.Model()
    model.gravity = pin.Motion(np.array([0.0, 0.0, -r.g]), np.zeros(3))
    rod = r.m_forearm * r.l_b ** 2 / 12.0
    ends, arm_v = [], []
    for i, phi in enumerate(_PHI):
        base = pin.SE3(_rot_z(phi), _rot_z(phi) @ np.array([r.r_a, 0.0, 0.0]))
        arm = model.addJoint(0, pin.JointModelRY(), base, f"q{i}")
        model.appendBodyToJoint(arm, _arm_inertia(r), pin.SE3.Identity())
        arm_v.append(model.joints[arm].idx_v)
        u = model.addJoint(arm, pin.JointModelRY(),
                           pin.SE3(np.eye(3), np.array([r.l_a, 0.0, 0.0])), f"u{i}")
        w = model.addJoint(u, pin.JointModelRX(), pin.SE3.Identity(), f"w{i}")
        model.appendBodyToJoint(w, pin.Inertia(r.m_forearm, np.array([0.0, 0.0, -r.l_b / 2]),
                                               np.diag([rod, rod, 0.0])), pin.SE3.Identity())
        ends.append(w)
    plate = model.addJoint(0, pin.JointModelTranslation(), pin.SE3.Identity(), "plate")
    model.appendBodyToJoint(plate, pin.Inertia(r.m_plate + r.m_payload, np.zeros(3),
                                               np.zeros((3, 3))), pin.SE3.Identity())
    constraints = pin.StdVec_RigidConstraintModel()
    for i, phi in enumerate(_PHI):
        end = pin.SE3(np.eye(3), np.array([0.0, 0.0, -r.l_b]))
        joint = pin.SE3(np.eye(3), _rot_z(phi) @ np.array([r.r_b, 0.0, 0.0]))
        constraints.append(pin.RigidConstraintModel(pin.ContactType.CONTACT_3D, model, ends[i],
                                                    end, plate, joint, pin.LOCAL_WORLD_ALIGNED))
    data = model.createData()
    constraint_data = pin.StdVec_RigidConstraintData()
    for c in constraints:
        constraint_data.append(c.createData())
    pin.initConstraintDynamics(model, data, constraints, constraint_data)
    return PinocchioDelta(model, data, constraints, constraint_data, tuple(arm_v),
                          model.joints[plate].idx_v)


def _forearm_state(r: RobotParams, i: int, qi: float, qdi: float, x: np.ndarray,
                   xd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(u, w) of forearm i's universal joint and their rates.  The forearm's direction
    d = Ry(q_i)^T Rz(phi_i)^T (B_i - C_i) / l_b in the arm's frame is Ry(u) Rx(w) (0, 0, -1)
    = (-sin u cos w, sin w, -cos u cos w); its rate (from x-dot and the elbow's velocity)
    gives (u-dot, w-dot) through the 3x2 Jacobian of that map (consistent: |d| = 1)."""
    rz = _rot_z(_PHI[i])
    c, s = np.cos(qi), np.sin(qi)
    elbow = rz @ np.array([r.r_a + r.l_a * c, 0.0, -r.l_a * s])
    elbow_rate = rz @ np.array([-r.l_a * s, 0.0, -r.l_a * c]) * qdi
    rel = x + rz @ np.array([r.r_b, 0.0, 0.0]) - elbow
    d = _rot_y(qi).T @ rz.T @ rel / r.l_b
    d_rot_y = np.array([[-s, 0.0, c], [0.0, 0.0, 0.0], [-c, 0.0, -s]])
    d_rate = (_rot_y(qi).T @ rz.T @ (xd - elbow_rate) + qdi * d_rot_y.T @ rz.T @ rel) / r.l_b
    u, w = float(np.arctan2(-d[0], -d[2])), float(np.arcsin(np.clip(d[1], -1.0, 1.0)))
    jac = np.array([[-np.cos(u) * np.cos(w), np.sin(u) * np.sin(w)],
                    [0.0, np.cos(w)],
                    [np.sin(u) * np.cos(w), np.cos(u) * np.sin(w)]])
    rates, *_ = np.linalg.lstsq(jac, d_rate, rcond=None)
    return np.array([u, w]), rates


def closed_state(peer: PinocchioDelta, robot: RobotParams | Sequence[float], q, qd, x, xd
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Pinocchio's (configuration, velocity) for a closed state of the kernels: the
    forearm angles and rates from q, q-dot, x = fk(q) and x-dot = J q-dot
    (``_forearm_state``), the plate's position and velocity x and x-dot."""
    r = _robot(robot)
    qpin = np.zeros(peer.model.nq)
    v = np.zeros(peer.model.nv)
    for i in range(3):
        k = peer.arm_v[i]
        qpin[k], v[k] = q[i], qd[i]
        qpin[k + 1: k + 3], v[k + 1: k + 3] = _forearm_state(r, i, float(q[i]), float(qd[i]),
                                                             np.asarray(x), np.asarray(xd))
    qpin[peer.plate_v: peer.plate_v + 3] = x
    v[peer.plate_v: peer.plate_v + 3] = xd
    return qpin, v
