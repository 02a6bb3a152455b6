"""The MJCF text of a linear Delta built from its nine parameters (no MuJoCo needed).

The bodies of the lumped model (the generated ``delta_linear_model``):
carriage i on a vertical slide joint ``q{i}`` (axis +z, position q_i, m) at
Rz(phi_i)[r_a, 0, 0], phi_i = 0, 120, 240 degrees, carrying
m_carriage + r_forearm m_forearm; the plate (m_nt = m_plate + m_payload +
3 (1 - r_forearm) m_forearm) on three slide joints (it only translates, as
the parallelograms make it), with its joint sites at Rz(phi_i)[r_b, 0, 0];
each forearm a massless spatial tendon from carriage to plate site whose
length an equality holds at l_b.  The ``"rod"`` flavour makes each forearm a
uniform slender rod of m_forearm on a universal joint at its carriage, closed
by a connect equality at the plate (the carriage carries m_carriage, the plate
m_plate + m_payload): the physics the lumped model approximates.  Contacts are off; gravity is (0, 0, -g);
actuator i pushes carriage i along +z (N, no limits).  q_i = 0 puts the
carriage's joint pair in the plane z = 0, as in the model.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Sequence

import numpy as np

from ..description.linear_params import LINEAR_PARAM_NAMES, LinearRobotParams
from ..description.params import RobotDescriptionError
from .mjcf import FOREARM_RGBA, PLATE_RGBA, Keyframe, SimOptions, _rot_z, _vec

CARRIAGE_RGBA = (0.25, 0.4, 0.75, 1.0)
_PHI = (0.0, 2.0 * math.pi / 3.0, 4.0 * math.pi / 3.0)


def linear_robot(robot) -> LinearRobotParams:
    """``robot`` as LinearRobotParams: itself, or its nine values in the model's order
    (RobotDescriptionError, a ValueError, naming a wrong count or a broken rule)."""
    if isinstance(robot, LinearRobotParams):
        return robot
    values = tuple(robot)
    if len(values) != len(LINEAR_PARAM_NAMES):
        raise RobotDescriptionError(
            f"a linear Delta has {len(LINEAR_PARAM_NAMES)} parameters "
            f"({', '.join(LINEAR_PARAM_NAMES)}), got {len(values)}")
    return LinearRobotParams(*values)


def carriage_mass(r: LinearRobotParams) -> float:
    """m_carriage + r_forearm m_forearm (kg): what each slide carries."""
    return r.m_carriage + r.r_forearm * r.m_forearm


def plate_mass(r: LinearRobotParams) -> float:
    """m_nt = m_plate + m_payload + 3 (1 - r_forearm) m_forearm (kg)."""
    return r.m_plate + r.m_payload + 3.0 * (1.0 - r.r_forearm) * r.m_forearm


def _inertial(mass: float) -> str:
    """A point-like inertial: translation only, so the rotational part never acts."""
    m = max(mass, 1e-9)
    return f'<inertial pos="0 0 0" mass="{m!r}" diaginertia="{_vec([1e-3 * m] * 3)}"/>'


def _forearm_rod(r: LinearRobotParams, i: int, visual: bool) -> str:
    """A uniform slender rod (m_forearm, inertia m l_b^2 / 12 across) hanging from the
    carriage's joint on a universal joint (u{i}a about y, then u{i}b about x)."""
    i_rod = r.m_forearm * r.l_b ** 2 / 12.0
    shape = ([f'<geom name="forearm{i}_shape" type="capsule" fromto="0 0 0 0 0 {-r.l_b!r}" '
              f'size="{0.015 * r.l_b!r}" rgba="{_vec(FOREARM_RGBA)}" contype="0" '
              'conaffinity="0" mass="0"/>'] if visual else [])
    return "\n".join([f'<body name="forearm{i}">',
                      f'<joint name="u{i}a" type="hinge" axis="0 1 0"/>',
                      f'<joint name="u{i}b" type="hinge" axis="1 0 0"/>',
                      f'<inertial pos="0 0 {-r.l_b / 2!r}" mass="{r.m_forearm!r}" '
                      f'diaginertia="{i_rod!r} {i_rod!r} {1e-9 * i_rod!r}"/>',
                      f'<site name="end{i}" pos="0 0 {-r.l_b!r}"/>', *shape, "</body>"])


def _carriage(r: LinearRobotParams, i: int, kind: str, visual: bool) -> str:
    """Carriage i on its rail, its frame turned by phi_i (x outward)."""
    phi = _PHI[i]
    pos = (r.r_a * math.cos(phi), r.r_a * math.sin(phi), 0.0)
    quat = (math.cos(phi / 2), 0.0, 0.0, math.sin(phi / 2))
    mass = carriage_mass(r) if kind == "lumped" else r.m_carriage
    shape = ([f'<geom name="carriage{i}_shape" type="box" size="{_vec([0.03 * r.l_b] * 3)}" '
              f'rgba="{_vec(CARRIAGE_RGBA)}" contype="0" conaffinity="0" mass="0"/>']
             if visual else [])
    rod = [_forearm_rod(r, i, visual)] if kind == "rod" else []
    return "\n".join([f'<body name="carriage{i}" pos="{_vec(pos)}" quat="{_vec(quat)}">',
                      f'<joint name="q{i}" type="slide" axis="0 0 1"/>',
                      _inertial(mass), f'<site name="carriage_joint{i}"/>', *shape, *rod,
                      "</body>"])


def _plate(r: LinearRobotParams, kind: str, visual: bool) -> str:
    sites = [f'<site name="plate{i}" pos="{_vec((r.r_b * math.cos(f), r.r_b * math.sin(f), 0))}"/>'
             for i, f in enumerate(_PHI)]
    size = max(r.r_b, 0.05 * r.l_b)
    shape = ([f'<geom name="plate_shape" type="cylinder" size="{size!r} {0.02 * size!r}" '
              f'rgba="{_vec(PLATE_RGBA)}" contype="0" conaffinity="0" mass="0"/>']
             if visual else [])
    joints = [f'<joint name="plate_{a}" type="slide" axis="{ax}"/>'
              for a, ax in (("x", "1 0 0"), ("y", "0 1 0"), ("z", "0 0 1"))]
    return "\n".join(['<body name="plate">', *joints, _inertial(plate_mass(r) if kind == "lumped" else r.m_plate + r.m_payload), *sites, *shape,
                      "</body>"])


def _closures(r: LinearRobotParams, kind: str, opt: SimOptions) -> str:
    """Rods: a connect equality from each rod's end to its plate site.  Lumped: tendon
    equalities, length - length(qpos0) = l_b - (r_a - r_b); at qpos0 every carriage
    is at q = 0 and the plate at the origin, r_a - r_b from each other."""
    soft = f'solref="{_vec(opt.solref)}" solimp="{_vec(opt.solimp)}"'
    if kind == "rod":
        return "<equality>\n" + "\n".join(
            f'<connect name="loop{i}" site1="end{i}" site2="plate{i}" {soft}/>'
            for i in range(3)) + "\n</equality>"
    if not r.r_a - r.r_b > 0.0:
        raise ValueError(f"r_a - r_b = {r.r_a - r.r_b!r} m: the MuJoCo peer needs the rails "
                         "outside the plate's joints (its tendons' reference length)")
    a0 = r.l_b - (r.r_a - r.r_b)
    tendons = "\n".join(f'<spatial name="forearm{i}" width="{0.01 * r.l_b!r}" '
                        f'rgba="{_vec(FOREARM_RGBA)}"><site site="carriage_joint{i}"/>'
                        f'<site site="plate{i}"/></spatial>' for i in range(3))
    eqs = "\n".join(f'<tendon name="loop{i}" tendon1="forearm{i}" polycoef="{a0!r} 0 0 0 0" '
                    f'{soft}/>' for i in range(3))
    return f"<tendon>\n{tendons}\n</tendon>\n<equality>\n{eqs}\n</equality>"


KINDS = ("lumped", "rod")


def linear_mjcf(robot: Sequence[float], kind: str = "lumped",
                options: SimOptions = SimOptions(), visual: bool = False,
                keyframe: Keyframe | None = None) -> str:
    """The MJCF text of the linear Delta ``robot`` (LinearRobotParams or its nine values)
    as ``kind``: "lumped", the bodies of the emitted lumped model, or "rod", each
    forearm a uniform rod (module docstring).  visual: boxes for the carriages, a
    disc for the plate, capsules for rods (no mass, no contact).  keyframe: a
    ``<key>``.  ValueError for an unknown kind, or for rods without mass."""
    if kind not in KINDS:
        raise ValueError(f"kind = {kind!r}: must be one of {', '.join(KINDS)}")
    r = linear_robot(robot)
    if kind == "rod" and not r.m_forearm > 0:
        raise ValueError(f"m_forearm = {r.m_forearm!r} kg: the rod flavour needs forearms "
                         "with mass; use kind='lumped'")
    motors = "\n".join(f'<motor name="motor{i}" joint="q{i}" gear="1"/>' for i in range(3))
    key = [] if keyframe is None else [
        "<keyframe>", f'<key name="{keyframe.name}" qpos="{_vec(keyframe.qpos)}" '
        f'ctrl="{_vec(keyframe.ctrl)}"/>', "</keyframe>"]
    return "\n".join([
        f'<mujoco model="delta_linear_{kind}">',
        f'<option timestep="{options.timestep!r}" integrator="{options.integrator}" '
        f'gravity="0 0 {-r.g!r}"><flag contact="disable"/></option>',
        "<worldbody>", *[_carriage(r, i, kind, visual) for i in range(3)],
        _plate(r, kind, visual), "</worldbody>", _closures(r, kind, options),
        f"<actuator>\n{motors}\n</actuator>", *key, "</mujoco>"])


def rod_angles(robot: LinearRobotParams, q, x) -> np.ndarray:
    """The universal-joint angles (3, 2) rad that point each rod from its carriage
    joint to its plate joint, for carriage heights q (m) and the plate at x = fk(q):
    in carriage i's frame the rod's direction is (-cos b sin a, sin b, -cos b cos a)."""
    r = robot
    out = np.empty((3, 2))
    for i, phi in enumerate(_PHI):
        rot = _rot_z(phi)
        v = rot.T @ (np.asarray(x, dtype=float) + rot @ [r.r_b, 0.0, 0.0]
                     - (rot @ [r.r_a, 0.0, 0.0] + [0.0, 0.0, q[i]]))
        v /= np.linalg.norm(v)
        out[i] = np.arctan2(-v[0], -v[2]), np.arcsin(np.clip(v[1], -1.0, 1.0))
    return out


def linear_home_keyframe(robot: LinearRobotParams, kind: str) -> Keyframe:
    """Key "home": the plate at the origin (the plane z = 0 of the model, on the axis),
    the carriages at ik of it, the loops closed, and ctrl the emitted gravity forces
    (N) that hold it still: the lumped model's own for "lumped", the lumped model's
    with r_forearm = 1/2 for "rod" (a uniform rod's weight acts at its middle, so
    those forces hold rods exactly)."""
    from ..checking.runtime import generated_model

    lin = generated_model("delta_linear_model")
    p = robot.as_tuple()
    x = np.zeros(3)
    q = lin.ik(p, x)
    hold = lin.gravity(p if kind == "lumped" else p[:7] + (0.5,) + p[8:], q, x)
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(hold))):
        raise ValueError("no valid home configuration with the plate at the origin")
    u = rod_angles(robot, q, x)
    joints = [(q[i], *u[i]) if kind == "rod" else (q[i],) for i in range(3)]
    return Keyframe("home", tuple(float(v) for v in (*sum(joints, ()), *x)),
                    tuple(float(v) for v in hold))


def export_linear_mjcf(robot: LinearRobotParams, kind: str, path: Path) -> Path:
    """Write the MJCF of the linear ``robot`` (flavour ``kind``) with visual shapes and
    key "home"."""
    text = linear_mjcf(robot, kind, visual=True, keyframe=linear_home_keyframe(robot, kind))
    path.write_text(text + "\n", encoding="utf-8")
    return path
