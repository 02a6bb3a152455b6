"""A MuJoCo model of the Delta built from its twelve parameters: an independent peer.

Nothing here uses the generator's derivation: MuJoCo gets bodies, joints and
closure constraints and does its own dynamics.  Two flavours, one per model:

* ``"rod"``: each arm a hinge (armature = i_motor) carrying a uniform rod
  (m_arm) and the elbow point mass; each forearm a uniform slender rod (mass
  m_forearm, inertia m l_b^2 / 12 across) on a universal joint at the elbow;
  the plate (m_plate + m_payload) on three slide joints (it only translates,
  as the parallelograms make it); each loop closed by a ``connect`` equality
  between the forearm's lower end and the plate's joint site;
* ``"lumped"``: Codourey's bodies, arm with I_b - i_motor and m_b at r_Gb, plate
  with m_nt, forearms massless: a spatial tendon between elbow and plate site
  whose length an equality holds at l_b.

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

from .params import RobotParams

KINDS = ("rod", "lumped")
_PHI = (0.0, 2.0 * np.pi / 3.0, 4.0 * np.pi / 3.0)


@dataclass(frozen=True)
class SimOptions:
    """MuJoCo settings: step (s), integrator, and the constraints' solref / solimp.
    The default time constant 2 timesteps is the stiffest MuJoCo accepts."""

    timestep: float = 1e-4
    integrator: str = "RK4"
    solref: tuple[float, float] = (2e-4, 1.0)
    solimp: tuple[float, ...] = (0.9999, 0.9999, 0.001, 0.5, 2.0)


def _robot(robot: RobotParams | Sequence[float]) -> RobotParams:
    return robot if isinstance(robot, RobotParams) else RobotParams(*robot)


def _vec(v) -> str:
    return " ".join(repr(float(a)) for a in v)


def _arm_inertial(mass: float, com: float, inertia_axis: float) -> str:
    """Inertial of a body that turns about its local y axis only: mass at (com, 0, 0),
    inertia about the centre of mass such that the inertia about the axis is
    ``inertia_axis``; the other components never act, they are kept tiny."""
    i_c = max(inertia_axis - mass * com ** 2, 1e-12)
    return (f'<inertial pos="{com!r} 0 0" mass="{max(mass, 1e-9)!r}" '
            f'diaginertia="{1e-9 * i_c!r} {i_c!r} {i_c!r}"/>')


def _arm(r: RobotParams, i: int, kind: str) -> str:
    phi = _PHI[i]
    pos = (r.r_a * np.cos(phi), r.r_a * np.sin(phi), 0.0)
    quat = (np.cos(phi / 2), 0.0, 0.0, np.sin(phi / 2))
    if kind == "rod":
        mass = r.m_arm + r.m_elbow
        first = r.m_arm / 2 + r.m_elbow
        second = r.m_arm / 3 + r.m_elbow
    else:
        mass = r.m_arm + r.m_elbow + r.r_forearm * r.m_forearm
        first = r.m_arm / 2 + r.m_elbow + r.r_forearm * r.m_forearm
        second = r.m_arm / 3 + r.m_elbow + r.r_forearm * r.m_forearm
    com = r.l_a * first / mass if mass > 0 else r.l_a / 2
    body = [f'<body name="arm{i}" pos="{_vec(pos)}" quat="{_vec(quat)}">',
            f'<joint name="q{i}" type="hinge" axis="0 1 0" armature="{r.i_motor!r}"/>',
            _arm_inertial(mass, com, r.l_a ** 2 * second),
            f'<site name="elbow{i}" pos="{r.l_a!r} 0 0"/>']
    if kind == "rod":
        i_rod = r.m_forearm * r.l_b ** 2 / 12.0
        body += [f'<body name="forearm{i}" pos="{r.l_a!r} 0 0">',
                 f'<joint name="u{i}a" type="hinge" axis="0 1 0"/>',
                 f'<joint name="u{i}b" type="hinge" axis="1 0 0"/>',
                 f'<inertial pos="0 0 {-r.l_b / 2!r}" mass="{r.m_forearm!r}" '
                 f'diaginertia="{i_rod!r} {i_rod!r} {1e-9 * i_rod!r}"/>',
                 f'<site name="end{i}" pos="0 0 {-r.l_b!r}"/>', '</body>']
    return "\n".join(body + ["</body>"])


def _plate(r: RobotParams, kind: str) -> str:
    if kind == "rod":
        mass = r.m_plate + r.m_payload
    else:
        mass = r.m_plate + r.m_payload + 3 * (1 - r.r_forearm) * r.m_forearm
    sites = [f'<site name="plate{i}" pos="{_vec((r.r_b * np.cos(f), r.r_b * np.sin(f), 0))}"/>'
             for i, f in enumerate(_PHI)]
    inertia = max(mass, 1e-9) * 1e-3
    return "\n".join(['<body name="plate">'] + [
        f'<joint name="plate_{a}" type="slide" axis="{ax}"/>'
        for a, ax in (("x", "1 0 0"), ("y", "0 1 0"), ("z", "0 0 1"))] + [
        f'<inertial pos="0 0 0" mass="{max(mass, 1e-9)!r}" diaginertia="{_vec([inertia] * 3)}"/>',
        *sites, "</body>"])


def _closures(r: RobotParams, kind: str, opt: SimOptions) -> str:
    soft = f'solref="{_vec(opt.solref)}" solimp="{_vec(opt.solimp)}"'
    if kind == "rod":
        return "<equality>\n" + "\n".join(
            f'<connect name="loop{i}" site1="end{i}" site2="plate{i}" {soft}/>'
            for i in range(3)) + "\n</equality>"
    # tendon equality: length - length(qpos0) = a0; at qpos0 the arm is horizontal and
    # the plate at the origin, so length(qpos0) = r_a + l_a - r_b.
    a0 = r.l_b - (r.r_a + r.l_a - r.r_b)
    tendons = "\n".join(f'<spatial name="forearm{i}"><site site="elbow{i}"/>'
                        f'<site site="plate{i}"/></spatial>' for i in range(3))
    eqs = "\n".join(f'<tendon name="loop{i}" tendon1="forearm{i}" polycoef="{a0!r} 0 0 0 0" '
                    f'{soft}/>' for i in range(3))
    return f"<tendon>\n{tendons}\n</tendon>\n<equality>\n{eqs}\n</equality>"


def mjcf(robot: RobotParams | Sequence[float], kind: str = "rod",
         options: SimOptions = SimOptions()) -> str:
    """The MJCF text of the Delta ``robot`` as model ``kind`` ("rod" or "lumped").

    ValueError for an unknown kind, or for the rod flavour of massless forearms.
    """
    if kind not in KINDS:
        raise ValueError(f"kind = {kind!r}: must be one of {', '.join(KINDS)}")
    r = _robot(robot)
    if kind == "rod" and not r.m_forearm > 0:
        raise ValueError(f"m_forearm = {r.m_forearm!r} kg: the rod flavour needs forearms with "
                         "mass (MuJoCo bodies); use kind='lumped' for massless forearms")
    motors = "\n".join(f'<motor name="motor{i}" joint="q{i}" gear="1"/>' for i in range(3))
    return "\n".join([
        f'<mujoco model="delta_{kind}">',
        f'<option timestep="{options.timestep!r}" integrator="{options.integrator}" '
        f'gravity="0 0 {-r.g!r}"><flag contact="disable"/></option>',
        "<worldbody>", *[_arm(r, i, kind) for i in range(3)], _plate(r, kind), "</worldbody>",
        _closures(r, kind, options), f"<actuator>\n{motors}\n</actuator>", "</mujoco>"])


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


def _rot_z(phi: float) -> np.ndarray:
    return np.array([[np.cos(phi), -np.sin(phi), 0], [np.sin(phi), np.cos(phi), 0], [0, 0, 1]])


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
        for i, phi in enumerate(_PHI):
            rot = _rot_z(phi)
            elbow = rot @ [r.r_a + r.l_a * np.cos(q[i]), 0, -r.l_a * np.sin(q[i])]
            c, s = np.cos(q[i]), np.sin(q[i])
            arm = rot @ np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
            local = arm.T @ (x + rot @ [r.r_b, 0, 0] - elbow)
            local /= np.linalg.norm(local)
            adr = _addresses(self.model, [f"u{i}a", f"u{i}b"], "qposadr")
            d.qpos[adr] = (np.arctan2(-local[0], -local[2]), np.arcsin(np.clip(local[1], -1, 1)))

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
