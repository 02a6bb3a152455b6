"""The MJCF text of a Delta built from its twelve parameters (no MuJoCo needed).

Two flavours, one per emitted model:

* ``"rod"``: each arm a hinge (armature = i_motor) carrying a uniform rod
  (m_arm) and the elbow point mass; each forearm a uniform slender rod (mass
  m_forearm, inertia m l_b^2 / 12 across) on a universal joint at the elbow;
  the plate (m_plate + m_payload) on three slide joints (it only translates,
  as the parallelograms make it); each loop closed by a ``connect`` equality
  between the forearm's lower end and the plate's joint site;
* ``"lumped"``: Codourey's bodies, arm with I_b - i_motor and m_b at r_Gb, plate
  with m_nt, forearms massless: a spatial tendon between elbow and plate site
  whose length an equality holds at l_b.

Frames and units are the kernels': base plane z = 0, arm i at phi_i = 0, 120,
240 degrees, joint angle q_i from the horizontal, positive downwards; SI units.
Contacts are off; gravity is (0, 0, -g); motor i is actuator i (torque, N m,
no limits).  ``home_keyframe`` closes the loops analytically (plate at fk(q))
and holds the robot with the model's gravity torques, so a file written by
``deltagen export-mjcf`` opens at rest in MuJoCo's viewer.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from ..description.params import RobotParams

ARM_RGBA = (0.25, 0.4, 0.75, 1.0)
FOREARM_RGBA = (0.85, 0.55, 0.2, 1.0)
PLATE_RGBA = (0.3, 0.65, 0.35, 1.0)
BASE_RGBA = (0.6, 0.6, 0.6, 0.6)


@dataclass(frozen=True)
class Keyframe:
    """A ``<key>``: its name, qpos in the joints' MJCF order (rad, m), ctrl (N m)."""

    name: str
    qpos: tuple[float, ...]
    ctrl: tuple[float, float, float]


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


def _rot_z(phi: float) -> np.ndarray:
    return np.array([[np.cos(phi), -np.sin(phi), 0], [np.sin(phi), np.cos(phi), 0], [0, 0, 1]])


def _vec(v) -> str:
    return " ".join(repr(float(a)) for a in v)


def _arm_inertial(mass: float, com: float, inertia_axis: float) -> str:
    """Inertial of a body that turns about its local y axis only: mass at (com, 0, 0),
    inertia about the centre of mass such that the inertia about the axis is
    ``inertia_axis``; the other components never act, they are kept tiny."""
    i_c = max(inertia_axis - mass * com ** 2, 1e-12)
    return (f'<inertial pos="{com!r} 0 0" mass="{max(mass, 1e-9)!r}" '
            f'diaginertia="{1e-9 * i_c!r} {i_c!r} {i_c!r}"/>')


def _arm(r: RobotParams, i: int, kind: str, visual: bool) -> str:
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
    if visual:
        body.append(_capsule(f"arm{i}_shape", (r.l_a, 0.0, 0.0), 0.04 * r.l_a, ARM_RGBA))
    if kind == "rod":
        i_rod = r.m_forearm * r.l_b ** 2 / 12.0
        body += [f'<body name="forearm{i}" pos="{r.l_a!r} 0 0">',
                 f'<joint name="u{i}a" type="hinge" axis="0 1 0"/>',
                 f'<joint name="u{i}b" type="hinge" axis="1 0 0"/>',
                 f'<inertial pos="0 0 {-r.l_b / 2!r}" mass="{r.m_forearm!r}" '
                 f'diaginertia="{i_rod!r} {i_rod!r} {1e-9 * i_rod!r}"/>',
                 f'<site name="end{i}" pos="0 0 {-r.l_b!r}"/>',
                 *([_capsule(f"forearm{i}_shape", (0.0, 0.0, -r.l_b), 0.015 * r.l_b,
                             FOREARM_RGBA)] if visual else []), '</body>']
    return "\n".join(body + ["</body>"])


def _plate(r: RobotParams, kind: str, visual: bool) -> str:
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
        *sites, *([_disc("plate_shape", r.r_b, PLATE_RGBA)] if visual else []), "</body>"])


def _closures(r: RobotParams, kind: str, opt: SimOptions) -> str:
    soft = f'solref="{_vec(opt.solref)}" solimp="{_vec(opt.solimp)}"'
    if kind == "rod":
        return "<equality>\n" + "\n".join(
            f'<connect name="loop{i}" site1="end{i}" site2="plate{i}" {soft}/>'
            for i in range(3)) + "\n</equality>"
    # tendon equality: length - length(qpos0) = a0; at qpos0 the arm is horizontal and
    # the plate at the origin, so length(qpos0) = r_a + l_a - r_b.
    a0 = r.l_b - (r.r_a + r.l_a - r.r_b)
    tendons = "\n".join(f'<spatial name="forearm{i}" width="{0.01 * r.l_b!r}" '
                        f'rgba="{_vec(FOREARM_RGBA)}"><site site="elbow{i}"/>'
                        f'<site site="plate{i}"/></spatial>' for i in range(3))
    eqs = "\n".join(f'<tendon name="loop{i}" tendon1="forearm{i}" polycoef="{a0!r} 0 0 0 0" '
                    f'{soft}/>' for i in range(3))
    return f"<tendon>\n{tendons}\n</tendon>\n<equality>\n{eqs}\n</equality>"


def mjcf(robot: RobotParams | Sequence[float], kind: str = "rod",
         options: SimOptions = SimOptions(), visual: bool = False,
         keyframe: Keyframe | None = None) -> str:
    """The MJCF text of the Delta ``robot`` as model ``kind`` ("rod" or "lumped").

    visual: capsules for arms and forearms, discs for base and plate (no mass, no
    contact: every body's inertia is given explicitly).  keyframe: a ``<key>``.
    ValueError for an unknown kind, or for the rod flavour of massless forearms.
    """
    if kind not in KINDS:
        raise ValueError(f"kind = {kind!r}: must be one of {', '.join(KINDS)}")
    r = _robot(robot)
    if kind == "rod" and not r.m_forearm > 0:
        raise ValueError(f"m_forearm = {r.m_forearm!r} kg: the rod flavour needs forearms with "
                         "mass (MuJoCo bodies); use kind='lumped' for massless forearms")
    motors = "\n".join(f'<motor name="motor{i}" joint="q{i}" gear="1"/>' for i in range(3))
    base = [_disc("base_shape", r.r_a, BASE_RGBA)] if visual else []
    key = [] if keyframe is None else [
        "<keyframe>", f'<key name="{keyframe.name}" qpos="{_vec(keyframe.qpos)}" '
        f'ctrl="{_vec(keyframe.ctrl)}"/>', "</keyframe>"]
    return "\n".join([
        f'<mujoco model="delta_{kind}">',
        f'<option timestep="{options.timestep!r}" integrator="{options.integrator}" '
        f'gravity="0 0 {-r.g!r}"><flag contact="disable"/></option>',
        "<worldbody>", *base, *[_arm(r, i, kind, visual) for i in range(3)],
        _plate(r, kind, visual), "</worldbody>",
        _closures(r, kind, options), f"<actuator>\n{motors}\n</actuator>", *key, "</mujoco>"])


def _capsule(name: str, end: tuple[float, float, float], radius: float, rgba) -> str:
    """A massless, contact-free capsule from the body origin to ``end`` (m)."""
    return (f'<geom name="{name}" type="capsule" fromto="0 0 0 {_vec(end)}" size="{radius!r}" '
            f'rgba="{_vec(rgba)}" contype="0" conaffinity="0" mass="0"/>')


def _disc(name: str, radius: float, rgba) -> str:
    """A massless, contact-free horizontal disc of ``radius`` (m) at the body origin."""
    return (f'<geom name="{name}" type="cylinder" size="{max(radius, 1e-3)!r} '
            f'{0.02 * max(radius, 1e-3)!r}" rgba="{_vec(rgba)}" contype="0" conaffinity="0" '
            'mass="0"/>')


def passive_angles(robot: RobotParams, q, x) -> np.ndarray:
    """The universal-joint angles (3, 2) rad of the rod flavour's forearms that point
    each forearm from its elbow to its plate joint, for arm angles q (rad) and the
    plate position x = fk(q) (m): exact where x closes the loops."""
    r = robot
    out = np.empty((3, 2))
    for i, phi in enumerate(_PHI):
        rot = _rot_z(phi)
        c, s = np.cos(q[i]), np.sin(q[i])
        elbow = rot @ [r.r_a + r.l_a * c, 0, -r.l_a * s]
        arm = rot @ np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
        local = arm.T @ (np.asarray(x, dtype=float) + rot @ [r.r_b, 0, 0] - elbow)
        local /= np.linalg.norm(local)
        out[i] = np.arctan2(-local[0], -local[2]), np.arcsin(np.clip(local[1], -1, 1))
    return out


def keyframe_qpos(robot: RobotParams, kind: str, q, x) -> tuple[float, ...]:
    """qpos in the MJCF joint order (arm i: q_i, then u_ia, u_ib for rods; plate x, y, z)."""
    u = passive_angles(robot, q, x)
    arms = [(q[i], *u[i]) if kind == "rod" else (q[i],) for i in range(3)]
    return tuple(float(v) for v in (*sum(arms, ()), *x))


# ---------------------------------------------------------------- export
#: The emitted module whose dynamics each flavour reproduces.
MODULE_OF_KIND = {"rod": "delta_rod_model", "lumped": "delta_model"}


def home_keyframe(robot: RobotParams, kind: str) -> Keyframe:
    """Key "home": the plate on the axis at the height where the workspace is widest
    (``workspace.best_height``), loops closed (plate at fk(q), forearms along their
    closure), and ctrl the model's gravity torques g(q) (N m), which hold it still."""
    from ..analysis import workspace
    from ..checking.runtime import generated_model

    lumped = generated_model("delta_model")
    p = robot.as_tuple()
    z = workspace.best_height(workspace.workspace_map(lumped, robot,
                                                      workspace.WorkspaceGrid(21, 21)))
    q = lumped.ik(p, [0.0, 0.0, z])
    x = lumped.fk(p, q)
    hold = generated_model(MODULE_OF_KIND[kind]).gravity(p, q, x)
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(hold))):
        raise ValueError(f"no valid home configuration on the axis at z = {z:.4g} m")
    return Keyframe("home", keyframe_qpos(robot, kind, q, x), tuple(float(v) for v in hold))


def export_mjcf(robot: RobotParams, kind: str, path: Path) -> Path:
    """Write the MJCF of ``robot`` (flavour ``kind``) with visual shapes and key "home"."""
    text = mjcf(robot, kind, visual=True, keyframe=home_keyframe(robot, kind))
    path.write_text(text + "\n", encoding="utf-8")
    return path
