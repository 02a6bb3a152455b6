"""The MuJoCo contender of the family benchmark: mj_forward on the family's peer.

Per sampled state the peer (``deltagen.peers.mujoco_linear.LinearDeltaSim``,
``deltagen.peers.mujoco_four_axis.FourAxisSim``, their default stiff options)
closes its loops by Newton on its own residuals (``set_state``); its qpos, qvel
and ctrl = tau go to a file the harness copies in before every mj_forward.  The
four-axis peer actuates the three arms only (no tool axis: nu = 3), so its ctrl
is tau[:3] while the emitted forward dynamics solves all four axes.

Before timing, the peer is checked against the emitted forward dynamics at rest
(q-dot = 0, where its equality constraints carry no velocity terms):
max |qacc - q-ddot| / max |q-ddot| over the actuated axes of REST_STATES states.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .families import FAMILIES, REST_AGREEMENT, REST_STATES

NOTES = {
    "linear": "peer: `deltagen.peers.mujoco_linear` (slide-jointed carriages, the plate on "
              "three slides, tendon forearms held at l_b by equalities; nq = nv = 6)",
    "four_axis": "peer: `deltagen.peers.mujoco_four_axis` (the rotary lumped model with the "
                 "telescopic shaft's bodies; the tool axis is not in the peer, so mj_forward "
                 "solves three actuated axes and the emitted kernel four)",
}


def peer(family: str, p):
    """The family's MuJoCo peer object and its MJCF text (default options)."""
    from deltagen.peers import mjcf

    if family == "linear":
        from deltagen.peers import mjcf_linear, mujoco_linear

        robot = mjcf_linear.linear_robot(p)
        return (mujoco_linear.LinearDeltaSim(p),
                mjcf_linear.linear_mjcf(robot, "lumped", mjcf.SimOptions()))
    from deltagen.peers import mujoco_four_axis

    return mujoco_four_axis.FourAxisSim(p), mujoco_four_axis.four_axis_mjcf(p, mjcf.SimOptions())


def rest_agreement(family: str, sim, p, q: np.ndarray, tau: np.ndarray) -> float:
    """max |qacc - emitted q-ddot| / max |emitted q-ddot| at rest, over the actuated axes."""
    from deltagen.checking import runtime

    mod = runtime.generated_model(FAMILIES[family].module)
    nu = sim.model.nu
    diff, scale = 0.0, 0.0
    for qi, ti in zip(q[:REST_STATES], tau[:REST_STATES]):
        sim.set_state(qi[:3], np.zeros(3))
        sim.data.ctrl[:] = ti[:nu]
        mj = sim.joint_accelerations()
        em = mod.forward_dynamics(p, qi, np.zeros_like(qi), ti)[:nu]
        diff, scale = max(diff, float(np.max(np.abs(mj - em)))), max(scale, float(np.max(np.abs(em))))
    return diff / scale


def prepare(family: str, p, arrays, work: Path) -> tuple[Path, Path, float, str]:
    """(MJCF file, the harness's MuJoCo states file, the at-rest agreement, a note);
    raises AssertionError when the peer disagrees at rest by more than REST_AGREEMENT."""
    q, _, qd, _, tau = arrays
    sim, xml_text = peer(family, p)
    rest = rest_agreement(family, sim, p, q, tau)
    if not rest <= REST_AGREEMENT:
        raise AssertionError(f"the {family} MuJoCo peer disagrees with the emitted forward "
                             f"dynamics at rest: {rest:.2e} (limit {REST_AGREEMENT:.0e})")
    m, d = sim.model, sim.data
    rows = []
    for qi, qdi, ti in zip(q, qd, tau):
        sim.set_state(qi[:3], qdi[:3])
        rows.append(np.concatenate([d.qpos, d.qvel, ti[:m.nu]]))
    xml = work / f"{family}_peer.xml"
    xml.write_text(xml_text, encoding="utf-8")
    states_file = work / f"{family}_mujoco_states.bin"
    head = np.array([len(rows), m.nq, m.nv, m.nu], dtype=np.float64)
    np.concatenate([head, np.ravel(rows)]).tofile(states_file)
    return xml, states_file, rest, NOTES[family]
