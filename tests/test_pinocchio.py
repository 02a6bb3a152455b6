"""Pinocchio, an independent rigid-body code, agrees with the emitted rod-model
forward dynamics (deltagen.peers.pinocchio_model: the same bodies as a tree with
three 3-D point constraints, pinocchio.constraintDynamics).

Both compute the exact dynamics of the same bodies, so they may differ only by
round-off amplified by the conditioning of the constrained system: on the
seeded states (both singularity measures > 1e-3) that stays below 1e-9
relative (measured: ~1e-14), while any difference of physics -- a forearm's
inertia across, a mass at the wrong end, a missing J-dot q-dot term -- moves
q-ddot by 1e-3 or more (the test of the forearm inertia below).
"""

from __future__ import annotations

import numpy as np
import pytest

pin = pytest.importorskip(
    "pinocchio", reason="needs the optional `pin` package (`pip install -e '.[bench]'`; "
                        "the `test` extra has it)")

from conftest import ROBOTS, load_rod_model, sample_states  # noqa: E402

from deltagen.peers import pinocchio_model  # noqa: E402

TOL = 1e-9


def _states(p, n, seed):
    q, x, qd, _ = (np.array(a) for a in sample_states(None, p, n, seed))
    tau = np.random.default_rng(seed).uniform(-50.0, 50.0, (n, 3))
    return q, x, qd, tau


def _worst_difference(rod, peer, p, q, x, qd, tau):
    worst = 0.0
    for i in range(len(q)):
        xd = rod.jacobian(p, q[i], x[i]) @ qd[i]
        qpin, v = pinocchio_model.closed_state(peer, p, q[i], qd[i], x[i], xd)
        got = peer.forward_dynamics(qpin, v, tau[i])
        want = rod.forward_dynamics(p, q[i], qd[i], tau[i])
        worst = max(worst, float(np.linalg.norm(got - want) / np.linalg.norm(want)))
    return worst


@pytest.mark.parametrize("robot", ROBOTS, ids=[name for name, _ in ROBOTS])
def test_pinocchio_agrees_with_rod_forward_dynamics(robot):
    _, p = robot
    rod = load_rod_model()
    peer = pinocchio_model.build(p)
    q, x, qd, tau = _states(p, 40, 3)
    x = np.array([rod.fk(p, qi) for qi in q])     # the rod model's own fk (same kinematics)
    worst = _worst_difference(rod, peer, p, q, x, qd, tau)
    assert worst <= TOL, f"Pinocchio differs from delta_rod_forward_dynamics by {worst:.2e}"


def test_a_different_forearm_is_seen():
    """The comparison can fail: forearms without their inertia across (their mass at
    the centre as a point) move q-ddot by far more than TOL."""
    name, p = ROBOTS[0]
    rod = load_rod_model()
    peer = pinocchio_model.build(p)
    for k in range(3):
        j = peer.model.getJointId(f"w{k}")
        inertia = peer.model.inertias[j]
        peer.model.inertias[j] = pin.Inertia(inertia.mass, inertia.lever, np.zeros((3, 3)))
    peer.data = peer.model.createData()
    pin.initConstraintDynamics(peer.model, peer.data, peer.constraints, peer.constraint_data)
    q, x, qd, tau = _states(p, 10, 4)
    assert _worst_difference(rod, peer, p, q, x, qd, tau) > 1e-3
