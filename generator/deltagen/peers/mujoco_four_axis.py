"""A MuJoCo peer of the four-axis Delta's shaft: the lumped rotary Delta of mujoco_model
plus the telescopic shaft as bodies and joints, nothing from the generator.

The shaft: the upper tube hangs from its base joint B_s = (0, 0, h_shaft) on two
hinges about x and y (the universal joint), the lower tube slides along it
(the telescope), and a connect equality holds the lower tube's end at the
plate centre (the plate's universal joint: the plate only translates, so a
point contact is the same constraint).  Each tube is a uniform slender rod:
transverse inertia m l^2 / 12 about its centre, none about its axis (1e-9 of
it, MuJoCo needs a positive inertia).  The fourth axis itself is left out: it
decouples (M = diag(M_3, i_4)), so MuJoCo would only integrate q_4-ddot = tau_4 / i_4.

    sim = FourAxisSim(p4)                      # p4: the nineteen parameters
    traj = sim.simulate(q0, qd0, torque, t_end)  # the three arms, as DeltaSim
"""

from __future__ import annotations

from typing import Sequence

import mujoco
import numpy as np

from .mjcf import SimOptions, _vec, mjcf
from .mujoco_model import DeltaSim, _addresses


def _tube(name: str, mass: float, length: float, centre_z: float) -> str:
    """The inertial of a slender tube along the body's z axis, centre at centre_z."""
    i_t = max(mass, 1e-12) * length ** 2 / 12.0
    return (f'<inertial pos="0 0 {centre_z!r}" mass="{max(mass, 1e-12)!r}" '
            f'diaginertia="{i_t!r} {i_t!r} {1e-9 * i_t!r}"/>')


def shaft_bodies(p4: Sequence[float]) -> str:
    """The shaft's bodies: upper tube at B_s (hinges about x and y), lower tube sliding
    along it, the lower tube's end (site ``shaft_end``) l_b below B_s at qpos0."""
    m_u, l_u, m_l, l_l, h = (float(v) for v in p4[14:19])
    reach = float(p4[3])
    return "\n".join([
        f'<body name="shaft_upper" pos="0 0 {h!r}">',
        '<joint name="shaft_ux" type="hinge" axis="1 0 0"/>',
        '<joint name="shaft_uy" type="hinge" axis="0 1 0"/>',
        _tube("shaft_upper", m_u, l_u, -l_u / 2),
        f'<body name="shaft_lower" pos="0 0 {-reach!r}">',
        '<joint name="shaft_slide" type="slide" axis="0 0 -1"/>',
        _tube("shaft_lower", m_l, l_l, l_l / 2),
        '<site name="shaft_end" pos="0 0 0"/>',
        "</body>", "</body>"])


def four_axis_mjcf(p4: Sequence[float], options: SimOptions = SimOptions()) -> str:
    """The MJCF text: mjcf(p4[:12], "lumped") with the shaft and its closure added."""
    text = mjcf(tuple(p4[:12]), "lumped", options)
    soft = f'solref="{_vec(options.solref)}" solimp="{_vec(options.solimp)}"'
    plate = '<body name="plate">'
    if text.count(plate) != 1 or text.count("</worldbody>") != 1:
        raise RuntimeError("the rotary MJCF changed its layout: no single plate body")
    text = text.replace(plate, plate + '\n<site name="plate_centre" pos="0 0 0"/>')
    text = text.replace("</worldbody>", shaft_bodies(p4) + "\n</worldbody>")
    return text.replace("</equality>", f'<connect name="shaft" site1="shaft_end" '
                                       f'site2="plate_centre" {soft}/>\n</equality>')


class FourAxisSim(DeltaSim):
    """DeltaSim of the lumped rotary Delta with the shaft's bodies: the arms' state,
    the loops (and the shaft) closed by Newton on MuJoCo's own residuals."""

    def __init__(self, p4: Sequence[float], options: SimOptions = SimOptions()):
        if len(p4) != 19:
            raise ValueError(f"p4 has {len(p4)} entries, expected the nineteen parameters")
        self.robot = DeltaSim(tuple(p4[:12]), "lumped", options).robot
        self.kind = "lumped"
        self.options = options
        self.model = mujoco.MjModel.from_xml_string(four_axis_mjcf(p4, options))
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._arm_qpos = _addresses(m, [f"q{i}" for i in range(3)], "qposadr")
        self._arm_dof = _addresses(m, [f"q{i}" for i in range(3)], "dofadr")
        self._plate_qpos = _addresses(m, ["plate_x", "plate_y", "plate_z"], "qposadr")
        self._plate_dof = _addresses(m, ["plate_x", "plate_y", "plate_z"], "dofadr")
        self._passive = np.setdiff1d(np.arange(m.nv), self._arm_dof)
        self._h = float(p4[18])
        self._reach = float(p4[3])

    def _guess_passive(self, q: np.ndarray, x: np.ndarray) -> None:
        """Plate at x, the shaft pointing from B_s to x with its end at x."""
        super()._guess_passive(q, x)
        d = x - np.array([0.0, 0.0, self._h])
        ux = np.arctan2(d[1], -d[2])               # about x: tilts -z towards +y
        uy = np.arcsin(np.clip(-d[0] / np.linalg.norm(d), -1.0, 1.0))
        m = self.model
        self.data.qpos[_addresses(m, ["shaft_ux", "shaft_uy", "shaft_slide"], "qposadr")] = (
            ux, uy, np.linalg.norm(d) - self._reach)
