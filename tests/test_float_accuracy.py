"""The single-precision contract: a deltaf_ kernel that says OK is within 1e-3 of
the exact result (normwise, relative; float_truth.py defines the error and the
truth), and the usable workspace of every preset stays OK in float.

The thresholds come from the round-off model of docs/accuracy-float.md
(deltagen.emission.c_code.FLOAT_TOLERANCES); these tests bisect towards both singular
boundaries on seeded robots other than the ones the model was fitted on.
"""

from __future__ import annotations

import numpy as np
import pytest

import float_truth as ft
import reference as ref
from conftest import ROBOTS, boundary_states, sample_states
from deltagen.control import experiments, trajectories
from deltagen.control.workspace import usable_disc
from deltagen.description.params import load_preset, preset_names

BOUND = 1e-3
RL5 = dict(ROBOTS)["autonox_rl5"]


def _worst_ok_errors(c_library, p, q, seed):
    rng = np.random.default_rng(seed)
    qd, qdd = rng.uniform(-3, 3, q.shape), rng.uniform(-30, 30, q.shape)
    errors = ft.float_errors(c_library, p, q, qd, qdd)
    worst = {}
    for name, (err, ok_f, ok_d) in errors.items():
        assert np.all(ok_d[ok_f]), (name, "float OK where double is not")
        worst[name] = float(np.max(err[ok_f], initial=0.0))
    return worst, errors


@pytest.mark.parametrize("limit", ["assembly", "reach"])
def test_ok_means_within_1e3_towards_both_singular_boundaries(c_library, model, limit):
    """Every canonical robot, 6 seeded lines each bisected to the boundary (fk's
    assembly limit in q, ik's reach limit in x), 19 states per line from 1e-1
    to 1e-10 of the way from it: OK implies within 1e-3, every float kernel.
    The bisections do reach states that the float kernels must refuse."""
    worst, refused = {}, {}
    for k, (_, p) in enumerate(ROBOTS):
        q = boundary_states(model, p, 6, 100 + k, limit)
        w, errors = _worst_ok_errors(c_library, p, q, k)
        for name, value in w.items():
            worst[name] = max(worst.get(name, 0.0), value)
            refused[name] = refused.get(name, 0) + int(np.sum(~errors[name][1]))
    assert all(v <= BOUND for v in worst.values()), worst
    assert refused["jacobian"] > 0 and refused["forward_dynamics"] > 0, refused


def _workspace_states(robot):
    """The usable disc (12 rings of 36 points) and the pick-and-place cycles at 0.5 and
    0.8 s (400 samples each), as q, qd, qdd."""
    p = robot.as_tuple()
    from deltagen.checking.runtime import generated_model
    numpy_model = generated_model("delta_model")
    z, radius = usable_disc(numpy_model, p)
    r, a = np.meshgrid(np.linspace(0, radius, 12), np.linspace(0, 2 * np.pi, 36, endpoint=False))
    x = np.stack([r * np.cos(a), r * np.sin(a), np.full_like(r, z)], -1).reshape(-1, 3)
    q = numpy_model.ik(p, x)
    rng = np.random.default_rng(0)
    states = [(q, rng.uniform(-3, 3, q.shape), rng.uniform(-30, 30, q.shape))]
    for cycle_time in (0.5, 0.8):
        cfg, _ = experiments.benchmark_cycle(numpy_model, robot, cycle_time)
        ref = trajectories.joint_reference(numpy_model, p, trajectories.pick_and_place(cfg),
                                           np.linspace(0.0, cycle_time, 400))
        states.append((ref.q, ref.qd, ref.qdd))
    return states


@pytest.mark.parametrize("preset", preset_names())
def test_usable_disc_and_pick_and_place_cycles_are_ok_in_float(c_library, preset):
    """On every preset the usable disc and both benchmark cycles: every float kernel
    OK on every state, and within 1e-3 (measured: below 6e-6)."""
    robot = load_preset(preset)
    for q, qd, qdd in _workspace_states(robot):
        for name, (err, ok_f, ok_d) in ft.float_errors(c_library, robot.as_tuple(), q, qd,
                                                         qdd).items():
            assert ok_f.all(), (preset, name, int((~ok_f).sum()))
            assert err.max() <= BOUND, (preset, name, float(err.max()))


REPRODUCERS = [
    # type-2 measure 7.6e-5 at the float q: J came out half the size with OK
    ("near_assembly_limit", np.array([-0.7631384, -2.6380808, 0.16557817])),
    # 1e-2 from both singularities: forward dynamics 2.6 % off with OK (cond M ~ 1e3)
    ("ill_conditioned_mass_matrix", np.array([0.34331405, 2.9168394, -0.47461674])),
]


@pytest.mark.parametrize("label, q", REPRODUCERS, ids=[r[0] for r in REPRODUCERS])
def test_reported_states_are_refused_or_right(c_library, label, q):
    """The two states of the report, q-dot = tau = 0 (q-ddot = 0 for the torque kernels):
    each float kernel refuses or is within 1e-3; J, M and forward dynamics refuse."""
    zero = np.zeros((1, 3))
    errors = ft.float_errors(c_library, RL5, q[None], zero, zero)
    for name, (err, ok_f, ok_d) in errors.items():
        assert not ok_f[0] or err[0] <= BOUND, (label, name, float(err[0]))
    for name in ("jacobian", "mass_matrix", "forward_dynamics"):
        assert not errors[name][1][0], (label, name)


def test_ordinary_states_stay_ok_in_float(c_library, model):
    """The suite's sampled states (1e-3 from both singularities) with mu1 mu2^2 >= 2e-2,
    where the round-off model promises 100 times less than the bound: all OK (gravity
    and inverse dynamics where mu1 mu2^2 size / T >= 2e-2, their cancellation check's
    product)."""
    for _, p in ROBOTS:
        q, x, qd, qdd = sample_states(model, p, 100, 11)
        mu = model.singularity_measures(p, q, x)
        product = mu[:, 0] * mu[:, 1] ** 2
        far = product >= 2e-2
        errors = ft.float_errors(c_library, p, q[far], qd[far], qdd[far])
        ratio = ft.cancellation_ratio(c_library, p, q[far], qd[far], qdd[far])
        for name, (err, ok_f, _) in errors.items():
            promised = (product[far] * ratio[name] >= 2e-2 if name in ratio
                        else np.ones_like(ok_f))
            assert ok_f[promised].all(), (p, name)


def test_float_kernels_use_no_double_arithmetic(tmp_path):
    """For a float-only FPU (Cortex-M4F): deltaf_model.c compiles with
    -Wdouble-promotion as an error (no float silently widened to double), calls
    only the float math functions (sinf, ...), and names no double type."""
    import re
    from conftest import C_DIR, C_FLAGS, c_compiler, compile_c
    source = C_DIR / "deltaf_model.c"
    compile_c([c_compiler(), *C_FLAGS, "-Wdouble-promotion", "-c", str(source), "-o",
               str(tmp_path / "deltaf_model.o")], str(source))
    code = re.sub(r"/\*.*?\*/", "", source.read_text(encoding="utf-8"), flags=re.DOTALL)
    doubles = re.findall(r"\b(?:sin|cos|tan|asin|acos|atan|atan2|sqrt|fabs|fmin|fmax|exp|log|pow)"
                         r"\(|\bdouble\b", code)
    assert not doubles, sorted(set(doubles))
    assert "sinf(" in code and "sqrtf(" in code


def test_the_double_truth_is_accurate_where_float_is_ok(c_library, model):
    """The truth of these tests, the double kernels, against the 50-digit evaluation of
    the same programs (truth.py) at the states nearest the boundaries where the float
    kernels are still OK (3 per boundary, RL5): within 1e-9, a millionth of the bound.
    Every kernel but the two derivative kernels (CasADi's AD of the dynamics)."""
    import truth
    exact = truth.KernelTruth.of("lumped")
    picked = []
    for limit in ("assembly", "reach"):
        q = ft.as_float(boundary_states(model, RL5, 6, 3, limit))
        ok = ft.float_errors(c_library, RL5, q, q * 0, q * 0)["jacobian"][1]
        x = ft.call(c_library, "delta", "fk", RL5, q)[0]
        mu = ft.call(c_library, "delta", "singularity_measures", RL5, q, x)[0]
        product = np.where(ok, mu[:, 0] * mu[:, 1] ** 2, np.inf)
        picked += list(q[np.argsort(product)[:3]])
    assert len(picked) == 6 and np.all(np.isfinite(picked))
    rng = np.random.default_rng(5)
    for q in picked:
        x = ft.call(c_library, "delta", "fk", RL5, q)[0][0]
        qd, qdd = rng.uniform(-3, 3, 3), rng.uniform(-30, 30, 3)
        tau = ft.call(c_library, "delta", "inverse_dynamics", RL5, q, qd, qdd)[0][0]
        pool = dict(q=q, x=x, qd=qd, qdd=qdd, tau=tau)
        for name, names in ft.INPUTS.items():
            if name.endswith("_derivatives"):
                continue
            args = [pool[k] for k in names]
            got, ok = ft.call(c_library, "delta", name, RL5, *args)
            want, status = exact.evaluate(name, RL5, *args)
            if not ok[0]:
                continue
            err = (truth.angle_error(got[0], want) if name == "ik"
                   else truth.relative_error(got[0], want))
            assert err <= 1e-9, (name, q, err)


def _control_terms(lib, prefix: str, p, q, qd) -> tuple[int, np.ndarray]:
    """PREFIX_control_terms at one state: (status, x J M c g concatenated, 27)."""
    import ctypes
    real = ctypes.c_double if prefix == "delta" else ctypes.c_float
    params = (ft.DoubleParams if prefix == "delta" else ft.FloatParams)(*[float(v) for v in p])
    arrays = [(real * 3)(*q), (real * 3)(*qd)]
    outs = [(real * n)() for n in (3, 9, 9, 3, 3)]
    fn = lib[f"{prefix}_control_terms"]
    fn.restype = ctypes.c_int
    status = fn(ctypes.byref(params), *arrays, *outs)
    return status, np.concatenate([np.array(o[:], dtype=np.float64) for o in outs])


# Found by the fuzz target (the type-2 family, l_b set so that the forearms lie
# horizontal at q_i = a): deltaf_control_terms said OK with J 40 % and M 60 % off.
FUZZ_CONTROL_TERMS = (
    (0.0389187001, 0.105655186, 0.11578311, 0.00141867914, 3.57470155, 0.0, 1.85755074,
     3.11203361, 0.183321223, 0.826978087, 0.390548557, 1.33316302),
    [-0.941414535] * 3, [25.6336308, 89.1081085, -7.8751812])


def test_fused_control_terms_refuses_or_is_right_in_float(c_library):
    """deltaf_control_terms at the fuzz target's state, against delta_control_terms at the
    same float numbers: SINGULAR, or each of x, J, M, c, g within 1e-3 (as the separate
    float kernels are: the fused kernel carries their round-off check mu1 mu2^2 >= 1e-2)."""
    p, q, qd = (ft.as_float(a) for a in FUZZ_CONTROL_TERMS)
    status_f, got = _control_terms(c_library, "deltaf", p, q, qd)
    status_d, want = _control_terms(c_library, "delta", p, q, qd)
    assert status_d == 0
    if status_f == 0:
        blocks = [(0, 3), (3, 12), (12, 21), (21, 24), (24, 27)]
        err = [np.linalg.norm(got[a:b] - want[a:b]) / np.linalg.norm(want[a:b])
               for a, b in blocks[1:]]
        assert max(err) <= BOUND, err
    else:
        assert status_f == 2, status_f


def _fuzz_params(text: str) -> tuple[float, ...]:
    return tuple(float(v) for v in text.split(","))


# States the fuzz target found OK and beyond the contract before the accuracy checks
# were put on the scale of the terms subtracted (docs/accuracy-float.md): ik with
# l_b / l_a = 25 at a target out of reach; fk with l_a / l_b = 136 where the spheres
# miss, and (l_b = 1.87 m, the plane of the centres nearly vertical) in the other
# assembly mode 3.5 m away.
FUZZ_KINEMATICS = (
    ("ik", "0.143996015,0.0514780283,0.0427729003,1.06295419,4.64051294,0,1.93997419,"
     "0.876973093,0.314569861,0.550251484,0.0678568706,2.82776785",
     (0.212685719, 0.261412174, -1.01922452)),
    ("fk", "0.0527410842,0.194748804,0.255735695,0.00187557307,2.97116613,0,1.53630698,"
     "2.08094358,0.416128635,0.266129404,0.066776529,7.9143281", (-0.973238707,) * 3),
    ("fk", "0.273944557,0.0645004585,0.621940315,1.87077165,0.539848566,0,1.43888688,"
     "6.70699215,0.129875764,0.278202862,0.108158998,2.22502208",
     (1.43798804, 1.8470521, -1.97477508)),
)


@pytest.mark.parametrize("name, p, state", FUZZ_KINEMATICS,
                         ids=["ik_forearms_25", "fk_arms_136", "fk_mode"])
def test_fuzz_kinematics_states_are_refused_or_right(c_library, name, p, state):
    """deltaf_ik / deltaf_fk at the fuzz target's states: not OK, or OK with the double
    kernel OK too and within 1e-3 (ik modulo 2 pi relative to max(|q|, 1 rad), fk
    relative to max(|x|, l_b))."""
    p = _fuzz_params(p)
    got, ok_f = ft.call(c_library, "deltaf", name, p, ft.as_float(state))
    want, ok_d = ft.call(c_library, "delta", name, p, ft.as_float(state))
    if ok_f[0]:
        assert ok_d[0], "float OK where the exact problem has no solution"
        diff = got[0] - want[0]
        if name == "ik":
            diff = (diff + np.pi) % (2 * np.pi) - np.pi
        scale = max(np.linalg.norm(want[0]), 1.0 if name == "ik" else p[3])
        assert np.linalg.norm(diff) / scale <= BOUND


# (q, q-dot, q-double-dot) the fuzz target found OK and 1.2e-3 to 3.3e-3 off: the
# kernels that compute x = fk(q) inside carry fk's error as well (K up to 55).
FUZZ_DYNAMICS = (
    ("inverse_dynamics", "0.192723319,0.0888801813,0.595869362,0.520700097,2.62112737,0,"
     "1.2084012,3.69300532,0.124071881,0.97832644,0.37829861,11.2942314",
     (-0.815128505, -0.995560884, -0.602065146), (82.2903824, -93.197525, 83.6911545),
     (-50.9971771, -69.8390198, -50.1304665)),
    ("inverse_dynamics", "0.213588327,0.122958913,0.170116827,0.251584411,1.69697011,0,"
     "0.332399875,3.92192221,0.197145045,0.149952352,0.49446249,13.8477507",
     (0.906868875, -0.977962136, -2.35040283), (71.0078583, 91.9371338, -42.6504936),
     (-84.9912262, 27.3975735, -84.8661041)),
    ("inverse_dynamics_derivatives", "0.417769879,0.214651525,0.462999761,0.577289224,"
     "5.93741322,0,0.194085374,6.41706467,0.0832460076,0.865365565,0.492521554,6.9933691",
     (-0.246684253, -0.459886044, -1.18568444), (45.0431061, 13.6400394, 31.3496609),
     (26.6376743, -19.6917686, 63.8147545)),
    ("inverse_dynamics_derivatives", "0.625721991,0.175175667,0.0624414757,0.473172486,"
     "6.68339205,0,1.65353966,4.40757084,0.18804504,0.0626175031,0.0666666701,0.981000006",
     (1.53093255, 1.33435071, 0.672644734), (-100.0,) * 3, (-100.0,) * 3),
)


@pytest.mark.parametrize("name, p, q, qd, qdd", FUZZ_DYNAMICS)
def test_fuzz_dynamics_states_are_refused_or_right(c_library, name, p, q, qd, qdd):
    """The fuzz target's dynamics states: the float kernel not OK, or OK and within 1e-3
    on float_truth's measure (double OK there, as every state here is)."""
    errors = ft.float_errors(c_library, _fuzz_params(p), np.array([q]), np.array([qd]),
                             np.array([qdd]))
    err, ok_f, ok_d = errors[name]
    assert ok_d[0]
    assert not ok_f[0] or err[0] <= BOUND, err[0]


def _payload_balancing_weight(c_library, p, a):
    """p with the payload that makes g vanish at q = (a, a, a), or None where no
    payload >= 0 does: the plate's weight through J_z balances the arms'
    (g_i = -m_b r_Gb g cos a + m_nt g J_zi, the same for every arm on this line)."""
    q = np.full((1, 3), a)
    x, ok = ft.call(c_library, "delta", "fk", p, q)
    jac, ok_j = ft.call(c_library, "delta", "jacobian", p, q, x)
    m_nt, m_b, r_gb, _ = ref.lumped(p)
    payload = m_b * r_gb * np.cos(a) / jac[0, 6] - (m_nt - p[5])
    if not (ok[0] and ok_j[0] and payload > 0):
        return None
    return tuple(float(v) for v in ft.as_float(p[:5] + (payload,) + p[6:]))


def test_gravity_that_cancels_is_refused_or_right(c_library):
    """Every canonical robot with a payload that balances the arms' weight at a seeded
    q = (a, a, a), states 1e-8 to 0.3 rad from it, q-dot = q-ddot = 0: gravity and
    inverse dynamics (tau = g there) OK only within 1e-3 of their own size.  Before
    the cancellation check gravity was OK 25 times its size off (the fuzz target's
    plate-on-axis states); the check refuses near the balance, not 0.3 rad away."""
    rng = np.random.default_rng(20261216)
    off = np.concatenate([[0.0], -np.logspace(-0.5, -8, 16), np.logspace(-8, -0.5, 16)])
    counts = {"gravity": [0, 0], "inverse_dynamics": [0, 0]}
    for _, p in ROBOTS:
        p = tuple(float(v) for v in ft.as_float(p))
        for a in rng.uniform(-1.5, 1.5, 40):
            pb = _payload_balancing_weight(c_library, p, a)
            if pb is None:
                continue
            q = np.repeat((a + off)[:, None], 3, 1)
            errors = ft.float_errors(c_library, pb, q, 0 * q, 0 * q)
            for name, n in counts.items():
                err, ok_f, ok_d = errors[name]
                assert np.all(ok_d[ok_f]) and np.all(err[ok_f] <= BOUND), (
                    name, pb, a, float(np.max(err[ok_f])))
                n[0] += int(ok_f.sum())
                n[1] += int((~ok_f).sum())
    assert all(ok > 0 and refused > 0 for ok, refused in counts.values()), counts
