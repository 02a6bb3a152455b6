"""The general Lagrange path (generator/deltagen/lagrange.py).

Proof: Codourey's lumped model written as energies (section 4.4) and pushed
through the Lagrange path gives the same M, c, C, g, tau and q-ddot as the
core's virtual-work kernels (section 4.3), to round-off, on every canonical
robot.  The Lagrange kernels are evaluated through CasADi (lowering of their
programs), the core's through the emitted NumPy module: two derivations and
two evaluators share nothing but the closure terms.

Also: the energy model rejects energies that are not what it assumes, the
metric of the rod model has the entries a hand calculation gives, and a model
a user writes from integrated energies (energy_kernels.model_from_energies) is the
emitted rod model.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
import sympy as sp

from conftest import ROBOTS, ROBOT_IDS, sample_states
from deltagen.specs import kernels
from deltagen.derivation import lagrange
from deltagen.lowering import sx as lowering
from deltagen.derivation import rod
from deltagen.specs import energy_kernels
from deltagen.derivation.symbols import PARAMS, QD, XD, Q, X

N = 60
SEED = 4242
#: Round-off bound: the two derivations evaluate the same sums in a different
#: order (e.g. I_b + m_nt (J^T J)_ij against the projection of A G); each entry
#: is a few dozen operations on O(1) numbers, so 1e-15 relative per operation
#: gives ~1e-14.  Measured worst over all robots: 4.5e-15.
ROUND_OFF = 1e-13


@pytest.fixture(scope="module")
def lagrange_lumped():
    """CasADi Functions of the six dynamics kernels of the lumped model through lagrange.py."""
    energy = lagrange.lumped_energy_model()
    core = {k.name: k for k in kernels.LUMPED_KERNELS}
    funs = {}
    for name, builder in lagrange.DYNAMICS_BUILDERS.items():
        kd = core[name]
        spec = kernels.build_kernel(kernels.KernelDef(
            name, kd.inputs, kd.outputs, kd.equation, kd.doc, functools.partial(builder, energy)))
        funs[name] = (kd.inputs, lowering.lower_kernel(spec, f"lagrange_{name}").function)
    return funs


def _evaluate(fun, p, args):
    """Evaluate a lowered kernel on n states: (n, size) of its first output."""
    n = len(args[0])
    mapped = fun.map(n)
    out = mapped(np.array(p, dtype=float), *[np.asarray(a, dtype=float).T for a in args])[0]
    return np.asarray(out).T


@pytest.mark.parametrize("name", list(lagrange.DYNAMICS_BUILDERS))
def test_lumped_model_from_energies_equals_virtual_work(model, lagrange_lumped, name):
    """Worst relative error over all canonical robots and N seeded states, per kernel."""
    inputs, fun = lagrange_lumped[name]
    worst = 0.0
    for robot_name, p in ROBOTS:
        q, x, qd, qdd = sample_states(model, p, N, SEED)
        tau = model.inverse_dynamics(p, q, qd, qdd)
        values = {"q": q, "x": x, "qd": qd, "qdd": qdd, "tau": tau}
        args = [values[n] for n in inputs]
        got = _evaluate(fun, p, args)
        want = getattr(model, name)(p, *args).reshape(len(q), -1)
        scale = np.max(np.abs(want), axis=-1, keepdims=True)
        err = float(np.max(np.abs(got - want) / scale))
        assert err < ROUND_OFF, f"{robot_name}: {name} differs by {err:.2e} of its size"
        worst = max(worst, err)
    print(f"{name}: worst relative difference {worst:.2e} over {len(ROBOTS)} robots")


def test_rod_metric_matches_hand_calculation():
    """A of the rod model: A_qi,qi = I_a + m_f l_a^2 / 3 (|v_C|^2 = l_a^2 q-dot_i^2),
    A_XX = (m_p + m_f) 1 (m_f/3 from each of three forearms), A_qi,X = (m_f/6) dC_i/dq_i,
    no q_i-q_j coupling."""
    a, v = lagrange.metric(rod.ROD)
    p = PARAMS
    for i in range(3):
        assert sp.simplify(a[i, i] - (rod.I_A + rod.M_F * p.l_a ** 2 / 3)) == 0
        dc = sp.diff(rod.geometry.elbow(i, Q[i]), Q[i])
        for k in range(3):
            assert sp.simplify(a[i, 3 + k] - rod.M_F / 6 * dc[k]) == 0
        for j in range(3):
            if j != i:
                assert a[i, j] == 0
            assert sp.simplify(a[3 + i, 3 + j] - (rod.M_P + rod.M_F) * int(i == j)) == 0
    assert sp.simplify(sp.diff(v, X[2]) - (rod.M_P + 3 * rod.M_F / 2) * p.g) == 0


def test_energy_model_rejects_bad_bodies():
    """A kinetic energy with a linear term, a potential with a rate, or an energy
    with a symbol the kernels cannot bind is refused by name."""
    linear = lagrange.Body("pusher", QD[0] * sp.Symbol("k") + QD[1] ** 2, sp.Integer(0))
    with pytest.raises(ValueError, match="pusher.*quadratic"):
        lagrange.check_body(linear)
    moving = lagrange.Body("drag", XD[0] ** 2, XD[1] * X[0])
    with pytest.raises(ValueError, match="drag.*potential.*xd1"):
        lagrange.check_body(moving)
    lagrange.check_body(lagrange.Body("fine", Q[0] * QD[0] * XD[2], X[2] ** 2))
    stray = lagrange.Body("spring", QD[0] ** 2, sp.Symbol("k_spring") * Q[0] ** 2)
    with pytest.raises(ValueError, match="spring.*potential.*unknown symbol.*k_spring"):
        lagrange.metric(lagrange.EnergyModel("custom", (stray,), (), lambda prog: {}))


@pytest.mark.parametrize("robot_id", ROBOT_IDS[:1])
def test_lumped_energy_model_values(robot_id):
    """The lumped placeholders take Codourey's values (eq. 16-18) from the same definitions."""
    from deltagen.derivation import identification
    p = dict(ROBOTS)[robot_id]
    v = dict(zip(("r_a", "r_b", "l_a", "l_b", "m_plate", "m_payload", "m_forearm", "m_arm",
                  "m_elbow", "i_motor", "r_forearm", "g"), p))
    r = v["r_forearm"]
    want = (v["i_motor"] + v["l_a"] ** 2 * (v["m_arm"] / 3 + v["m_elbow"] + r * v["m_forearm"]),
            v["m_plate"] + v["m_payload"] + 3 * (1 - r) * v["m_forearm"],
            v["l_a"] * (v["m_arm"] / 2 + v["m_elbow"] + r * v["m_forearm"]))
    got = identification.base_parameters(lagrange.lumped_energy_model(), p)
    np.testing.assert_allclose(got, want, rtol=1e-15)


def _integrated_rod_model():
    """The rod model written the way a user would: each forearm's energy as the
    integral over its length (s in [0, 1]) of a point's energy, arms and plate
    straight from the twelve parameters, no placeholders."""
    from deltagen.derivation import geometry
    p = PARAMS
    s = sp.Symbol("s", real=True)
    bodies = []
    for i in range(3):
        c, b = geometry.elbow(i, Q[i]), geometry.plate_joint(i, X)
        v = (1 - s) * lagrange.point_velocity(c) + s * lagrange.point_velocity(b)
        z = (1 - s) * c[2] + s * b[2]
        bodies.append(lagrange.Body(f"forearm{i}",
                                    sp.integrate(p.m_forearm / 2 * v.dot(v), (s, 0, 1)),
                                    sp.integrate(p.m_forearm * p.g * z, (s, 0, 1))))
        inertia = p.i_motor + p.l_a ** 2 * (p.m_arm / 3 + p.m_elbow)
        bodies.append(lagrange.Body(f"arm{i}", inertia * QD[i] ** 2 / 2,
                                    p.g * (p.m_arm / 2 + p.m_elbow) * c[2]))
    bodies.append(lagrange.Body("plate", (p.m_plate + p.m_payload) * XD.dot(XD) / 2,
                                (p.m_plate + p.m_payload) * p.g * X[2]))
    return lagrange.EnergyModel("integrated rod", tuple(bodies), (), lambda prog: {})


@pytest.fixture(scope="module")
def user_model():
    return energy_kernels.model_from_energies(_integrated_rod_model(), "user", "user_model", "user")


@pytest.mark.parametrize("name", ["mass_matrix", "coriolis_matrix", "gravity",
                                  "inverse_dynamics", "forward_dynamics", "forearm_force"])
def test_a_user_model_from_energies_is_the_rod_model(model, user_model, name):
    """energy_kernels.model_from_energies on the integrated energies gives the emitted rod
    model's kernels to round-off (1e-13; measured <= 1.7e-15) on every canonical
    robot: the general path does not depend on how the energies are written.  A
    model without placeholders gets no regressor."""
    from conftest import load_rod_model

    spec = user_model
    assert "regressor" not in [k.name for k in spec.kernels]
    kernel = next(k for k in spec.kernels if k.name == name)
    fun = lowering.lower_kernel(kernel, f"user_{name}").function
    emitted = load_rod_model()
    inputs = [port.name for port in kernel.inputs[1:]]
    worst = 0.0
    for robot_name, p in ROBOTS:
        q, x, qd, qdd = sample_states(model, p, 30, SEED + 1)
        values = {"q": q, "x": x, "qd": qd, "qdd": qdd, "tau": 10 * qdd}
        args = [values[n] for n in inputs]
        want = getattr(emitted, name)(p, *args).reshape(len(q), -1)
        got = _evaluate(fun, p, args)
        err = float(np.max(np.abs(got - want) / np.max(np.abs(want), axis=-1, keepdims=True)))
        worst = max(worst, err)
    print(f"{name}: worst {worst:.1e}")
    assert worst < ROUND_OFF, f"{name}: {worst:.2e}"
