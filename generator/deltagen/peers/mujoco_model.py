"""A MuJoCo model of the Delta built from its twelve parameters: an independent peer.

Nothing here uses the generator's derivation: MuJoCo gets bodies, joints and
closure constraints and does its own dynamics.  Two flavours, one per model,
``"rod"`` (bodies as in the rod-model kernels) and ``"lumped"`` (Codourey's
bodies, forearms massless); ``deltagen.peers.mjcf`` describes their bodies and joints.

The MJCF text comes from ``deltagen.peers.mjcf`` (which needs no MuJoCo).
Needs the ``mujoco`` package (a test dependency: ``pip install -e '.[test]'``).
Contacts are off; gravity is (0, 0, -g); motor i is actuator i (torque, N m,
no limits).  MuJoCo's constraints are soft (a spring-damper of time constant
``solref[0]`` pulls the loops closed, and a share 1 - solimp[0] of the
constraint force is given up): compare trajectories, not single accelerations.

API: ``mjcf(robot, kind, options)`` (the XML text), ``build_model`` (the
compiled MjModel), and ``DeltaSim(robot, kind, options)``, which holds model
and data and offers ``set_state`` (closes the loops for given q, q-dot by
Newton on MuJoCo's own constraint residuals), ``step``, ``simulate`` (a
``Trajectory``), ``joint_state``, ``joint_accelerations``, ``plate_position``,
``closure_residual`` and ``forearm_forces``.  ``robot`` is a RobotParams or the twelve parameters.

    sim = DeltaSim(load_preset("autonox_rl5"), "rod")
    traj = sim.simulate(q0, qd0, lambda t, q, qd: tau, t_end=0.3)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import mujoco
import numpy as np

from .mjcf import _PHI, KINDS, SimOptions, _robot, _rot_z, mjcf, passive_angles
from ..description.params import RobotParams

__all__ = ["KINDS", "SimOptions", "mjcf", "build_model", "DeltaSim", "Trajectory"]

def build_model(robot: RobotParams | Sequence[float], kind: str = "rod",
                options: SimOptions = SimOptions()) -> mujoco.MjModel:
    """Compile ``mjcf(robot, kind, options)``."""
    return mujoco.MjModel.from_xml_string(mjcf(robot, kind, options))


def _addresses(m: mujoco.MjModel, names: Sequence[str], field: str) -> np.ndarray:
    return np.array([int(getattr(m.joint(n), field)[0]) for n in names])


def _state3(name: str, value, unit: str) -> np.ndarray:
    """A state argument as 3 finite floats; ValueError naming it otherwise."""
    a = np.asarray(value, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} = {value!r}: must be 3 finite numbers ({unit})")
    return a


@dataclass(frozen=True)
class Trajectory:
    """Samples of a simulation: t (n,) s, q and qd (n, 3), x (n, 3) m."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    x: np.ndarray


class DeltaSim:
    """A compiled MuJoCo Delta and its data, with the robot's joint-space view.

    ``DeltaSim(robot, kind, options)`` builds the model; ``set_state`` puts it
    in a closed configuration; ``step`` and ``simulate`` advance it under motor
    torques; ``joint_state``, ``plate_position`` and ``forearm_forces`` read it.
    """

    def __init__(self, robot: RobotParams | Sequence[float], kind: str = "rod",
                 options: SimOptions = SimOptions()):
        self.robot = _robot(robot)
        self.kind = kind
        self.options = options
        self.model = build_model(self.robot, kind, options)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._arm_qpos = _addresses(m, [f"q{i}" for i in range(3)], "qposadr")
        self._arm_dof = _addresses(m, [f"q{i}" for i in range(3)], "dofadr")
        self._plate_qpos = _addresses(m, ["plate_x", "plate_y", "plate_z"], "qposadr")
        self._plate_dof = _addresses(m, ["plate_x", "plate_y", "plate_z"], "dofadr")
        self._passive = np.setdiff1d(np.arange(m.nv), self._arm_dof)
        assert m.nq == m.nv, "hinge and slide joints only: qpos and qvel line up"

    # ---------------------------------------------------------------- state
    def _guess_passive(self, q: np.ndarray, x: np.ndarray) -> None:
        """Plate at x and forearms pointing from their elbow to their plate joint."""
        r, d = self.robot, self.data
        d.qpos[self._plate_qpos] = x
        if self.kind != "rod":
            return
        for i, angles in enumerate(passive_angles(r, q, x)):
            d.qpos[_addresses(self.model, [f"u{i}a", f"u{i}b"], "qposadr")] = angles

    def _equality(self) -> tuple[np.ndarray, np.ndarray]:
        """(residuals, Jacobian rows (k, nv)) of the loop closures at the current state."""
        d = self.data
        rows = np.flatnonzero(d.efc_type[: d.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY)
        return d.efc_pos[rows], d.efc_J.reshape(d.nefc, self.model.nv)[rows]

    def set_state(self, q, qd, x_guess=None, tol: float = 1e-13, iterations: int = 30) -> None:
        """Arms at (q, q-dot) (rad, rad/s); the loops closed to ``tol`` (m).

        Passive joints (plate, forearms) by Newton on MuJoCo's own closure
        residuals, their rates from efc_J v = 0.  ``x_guess`` (m) starts the
        plate; the default, l_b below the centroid of the sphere centres,
        finds the plate below the elbows.  ValueError for a q or q-dot that is
        not 3 finite numbers; RuntimeError if the loops stay open.
        """
        r, m, d = self.robot, self.model, self.data
        q, qd = _state3("q", q, "rad"), _state3("qd", qd, "rad/s")
        mujoco.mj_resetData(m, d)
        d.qpos[self._arm_qpos] = q
        if x_guess is None:
            centres = [_rot_z(f) @ [r.r_a - r.r_b + r.l_a * np.cos(a), 0, -r.l_a * np.sin(a)]
                       for f, a in zip(_PHI, q)]
            x_guess = np.mean(centres, axis=0) - [0, 0, r.l_b]
        self._guess_passive(q, np.asarray(x_guess, dtype=float))
        pas = self._passive
        for _ in range(iterations):
            mujoco.mj_forward(m, d)
            res, jac = self._equality()
            if np.max(np.abs(res)) < tol:
                break
            d.qpos[pas] -= np.linalg.lstsq(jac[:, pas], res, rcond=None)[0]
        else:
            raise RuntimeError(f"loops do not close at q = {q}: residual {np.max(np.abs(res)):.3g} m")
        d.qvel[:] = 0.0
        d.qvel[self._arm_dof] = qd
        d.qvel[pas] = -np.linalg.lstsq(jac[:, pas], jac[:, self._arm_dof] @ qd, rcond=None)[0]
        mujoco.mj_forward(m, d)

    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        """(q, q-dot) of the arms, rad and rad/s."""
        return self.data.qpos[self._arm_qpos].copy(), self.data.qvel[self._arm_dof].copy()

    def joint_accelerations(self) -> np.ndarray:
        """q-ddot of the arms (rad/s^2) from mj_forward at the current state and ctrl.
        MuJoCo's soft constraints make it differ from the exact one right after
        ``set_state`` (no J-dot q-dot term); along a trajectory it settles."""
        mujoco.mj_forward(self.model, self.data)
        return self.data.qacc[self._arm_dof].copy()

    def plate_position(self) -> np.ndarray:
        """X (m)."""
        return self.data.qpos[self._plate_qpos].copy()

    def closure_residual(self) -> float:
        """Largest loop-closure residual (m) at the current state."""
        mujoco.mj_forward(self.model, self.data)
        return float(np.max(np.abs(self._equality()[0])))

    # ---------------------------------------------------------------- forces
    def forearm_forces(self) -> np.ndarray:
        """Axial force of each forearm from MuJoCo's constraint forces (N, tension positive).

        Lumped: the tendon force.  Rod: the component along the forearm of the
        force the forearm puts on the plate, F_i, plus the forearm's own share
        m_f (a_C/6 + a_B/3 + g z-hat/2) (the end-point split of the rod's
        inertia and weight, see forces.py): by the rod's moment balance about
        the elbow, F_i + share_i lies along the rod, and its component is the
        quantity the multipliers give.  Evaluated by mj_forward at the current
        state (accelerations from mj_rnePostConstraint).
        """
        r, d = self.robot, self.data
        mujoco.mj_forward(self.model, d)
        mujoco.mj_rnePostConstraint(self.model, d)
        rows = np.flatnonzero(d.efc_type[: d.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY)
        force = d.efc_force[rows]
        if self.kind == "lumped":
            return -force
        out = np.empty(3)
        for i in range(3):
            f_plate = -force[3 * i: 3 * i + 3]
            end = d.site(f"end{i}").xpos
            elbow = d.site(f"elbow{i}").xpos
            e = (end - elbow) / np.linalg.norm(end - elbow)
            share = r.m_forearm * (self._site_acc(f"elbow{i}") / 6 + self._site_acc(f"end{i}") / 3)
            out[i] = -(f_plate + share) @ e
        return out

    def _site_acc(self, name: str) -> np.ndarray:
        """Linear acceleration of a site plus g z-hat (MuJoCo's cacc carries gravity), m/s^2."""
        acc = np.zeros(6)
        mujoco.mj_objectAcceleration(self.model, self.data, mujoco.mjtObj.mjOBJ_SITE,
                                     self.model.site(name).id, acc, 0)
        return acc[3:]

    # ---------------------------------------------------------------- motion
    def step(self, tau, n: int = 1) -> None:
        """n steps with motor torques tau (N m) held constant."""
        self.data.ctrl[:] = tau
        mujoco.mj_step(self.model, self.data, n)

    def simulate(self, q0, qd0, torque: Callable[[float, np.ndarray, np.ndarray], np.ndarray],
                 t_end: float, every: int = 10) -> Trajectory:
        """From a closed state at (q0, q-dot0), apply tau = torque(t, q, q-dot) until t_end (s);
        sample every ``every`` steps.  The torque of a step is evaluated at its
        middle, t + dt/2, with the state at its start, and held over the step
        (second order in dt for a torque that depends on t only)."""
        self.set_state(q0, qd0)
        dt = self.model.opt.timestep
        steps = int(round(t_end / dt))
        rec = []
        for k in range(steps + 1):
            q, qd = self.joint_state()
            if k % every == 0:
                rec.append((self.data.time, q, qd, self.plate_position()))
            if k < steps:
                self.step(torque(self.data.time + dt / 2, q, qd))
        t, qs, qds, xs = (np.array(v) for v in zip(*rec))
        return Trajectory(t, qs, qds, xs)
