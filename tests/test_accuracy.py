"""The accuracy contract of the double kernels: DELTA_OK implies a normwise relative
error of at most 1e-6 against the 50-digit evaluation of the same program (truth.py).

States are bisected towards both singular boundaries on canonical robots (conftest):
towards the FK limit (the spheres stop meeting: the fold, a type-2 singularity)
along a seeded random direction in joint space, and towards the reach limit (ik
has no root: a type-1 singularity) along a seeded random direction in task space.
Every bisection iterate is a test state, so the states come within ~1e-15 of both
boundaries.  C (delta_, delta_rod_) and NumPy, both models, every kernel.
"""

from __future__ import annotations

import ctypes

import numpy as np
import pytest

from conftest import (ROBOTS, DeltaParams, load_numpy_model, load_rod_model, outputs_side_by_side,
                      sample_states)
from truth import UNDERFLOW_FLOOR, KernelTruth, angle_error, relative_error

BOUND = 1e-6
OK = 0
#: Robots of the sweep: the four presets and two random ones (conftest.ROBOTS).
SWEEP_ROBOTS = [ROBOTS[k] for k in (0, 1, 2, 3, 4, 7)]
#: Kernels taking q and computing x = fk(q) themselves (and fk).
Q_KERNELS = ("fk", "inverse_dynamics", "forward_dynamics", "forearm_force",
             "inverse_dynamics_derivatives", "forward_dynamics_derivatives")
X_KERNELS = ("ik", "jacobian", "jacobian_inverse", "jdot_qdot", "mass_matrix", "coriolis",
             "coriolis_matrix", "gravity", "singularity_measures")
MODULES = {"lumped": ("delta", load_numpy_model), "rod": ("delta_rod", load_rod_model)}


#: Bisection steps after which a state is kept: from 2^-4 to 2^-50 of the first
#: bracket away from the edge of the OK region.
KEEP_AFTER = (4, 12, 20, 28, 36, 44, 50)


def bisect_to_boundary(ok, a, b, keep=KEEP_AFTER):
    """The OK end of the bisection bracket between a (ok) and b (not ok) after each
    number of halvings in ``keep``."""
    pts = []
    for step in range(1, max(keep) + 1):
        mid = 0.5 * (a + b)
        if ok(mid):
            a = mid
        else:
            b = mid
        if step in keep:
            pts.append(a)
    return pts


def _first_failure(ok, start, direction, scale, n=40):
    for t in np.linspace(0.0, scale, n)[1:]:
        if not ok(start + t * direction):
            return start + t * direction
    return None


class Backend:
    """C and NumPy kernels of one model behind one call: (out, status)."""

    def __init__(self, lib, prefix, module):
        self.lib, self.prefix, self.module = lib, prefix, module

    def c(self, name, spec, p, *states):
        fn = self.lib[f"{self.prefix}_{name}"]
        dbl = ctypes.POINTER(ctypes.c_double)
        ins = [np.ascontiguousarray(s, dtype=np.float64).reshape(3) for s in states]
        out = np.full(spec.output_size, 12345.0)   # a fused kernel's outputs side by side
        parts = [out[sl] for sl in spec.output_slices]
        status = fn(ctypes.byref(DeltaParams(*map(float, p))),
                    *[a.ctypes.data_as(dbl) for a in ins], *[a.ctypes.data_as(dbl) for a in parts])
        shape = spec.output.shape if len(spec.outputs) == 1 else out.shape
        return out.reshape(shape), int(status)

    def numpy(self, name, p, *states):
        out, status = getattr(self.module, name + "_with_status")(p, *states)
        if isinstance(out, tuple):                 # a fused kernel: outputs side by side
            out = outputs_side_by_side(out, status)
        return np.asarray(out), int(status)

    def assert_refused_or_right(self, truth, name, spec, p, states, seen, error=None,
                                context=()):
        """C and NumPy each: a status other than OK, or ``error(out, exact)`` (default
        the normwise relative error; exact from the 50-digit ``truth``) within BOUND;
        ``seen`` counts OK and refused."""
        error = error or relative_error
        exact, _ = truth.evaluate(name, p, *states)
        for out, status in (self.c(name, spec, p, *states), self.numpy(name, p, *states)):
            seen["ok" if status == OK else "refused"] += 1
            assert status != OK or error(out, exact) <= BOUND, (
                name, *context, error(out, exact))


def _model(kind, c_library):
    """(Backend, KernelTruth, specs by name) of the model ``kind`` ("lumped", "rod")."""
    prefix, loader = MODULES[kind]
    truth = KernelTruth.of(kind)
    return (Backend(c_library, prefix, loader()), truth,
            {k.name: k for k in truth.model.kernels})


def _robots_that_fold_every_arm():
    """The canonical sweep robots with r_b = r_a and l_b = l_a: the plate at the origin
    puts every arm at a type-1 singularity at once."""
    for _, robot in SWEEP_ROBOTS:
        p = list(robot)
        p[1], p[3] = p[0], p[2]
        yield p


def _states(rng, p, backend, n_dirs):
    """(q, x) pairs bisected towards the FK limit and towards the reach limit."""
    m = backend.module
    q0, x0, _, _ = sample_states(m, p, 4 * n_dirs, 11)
    out = []
    fk_ok = lambda q: int(m.fk_with_status(p, q)[1]) == OK  # noqa: E731
    ik_ok = lambda x: int(m.ik_with_status(p, x)[1]) == OK  # noqa: E731
    for k in range(n_dirs):
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        bad = _first_failure(fk_ok, np.array(q0[k]), d, 2 * np.pi)
        if bad is not None:
            for q in bisect_to_boundary(fk_ok, np.array(q0[k]), bad):
                out.append(("fk-limit", q, m.fk(p, q)))
        x_start = np.array(x0[n_dirs + k])
        bad = _first_failure(ik_ok, x_start, d, 2 * (p[2] + p[3]))
        if bad is not None:
            for x in bisect_to_boundary(ik_ok, x_start, bad):
                out.append(("reach-limit", m.ik(p, x), x))
    return out


def _inputs(name, q, x, qd, w):
    if name == "ik":
        return [x]
    if name == "fk":
        return [q]
    if name == "control_terms":
        return [q, qd]
    if name in Q_KERNELS:
        return [q, qd, w]
    if name in ("jacobian", "jacobian_inverse", "mass_matrix", "gravity",
                "singularity_measures"):
        return [q, x]
    return [q, x, qd]


@pytest.mark.parametrize("kind", ["lumped", "rod"])
def test_ok_implies_within_the_bound_near_both_singularities(kind, c_library):
    backend, truth, specs = _model(kind, c_library)
    rng = np.random.default_rng(20261216)
    worst: dict[str, float] = {}
    failures = []
    for _, p in SWEEP_ROBOTS:
        for family, q, x in _states(rng, p, backend, n_dirs=2):
            qd = rng.uniform(-3, 3, 3) * rng.choice([0.0, 1.0])
            w = rng.uniform(-30, 30, 3)
            for name in Q_KERNELS + X_KERNELS:
                if name not in specs:
                    continue
                args = _inputs(name, q, x, qd, w)
                exact, _ = truth.evaluate(name, p, *args)
                err_of = {"ik": angle_error,
                          "fk": lambda a, e: relative_error(a, e, floor=p[3])}.get(
                              name, relative_error)
                for label, (out, status) in (("C", backend.c(name, specs[name], p, *args)),
                                             ("numpy", backend.numpy(name, p, *args))):
                    if status != OK:
                        continue
                    err = err_of(out, exact)
                    worst[name] = max(worst.get(name, 0.0), err)
                    if not err <= BOUND:
                        failures.append((label, name, family, p, q.tolist(), x.tolist(),
                                         qd.tolist(), err))
    print(f"\nworst relative error with OK ({kind}):",
          ", ".join(f"{k} {v:.1e}" for k, v in sorted(worst.items())))
    assert not failures, (f"{len(failures)} OK results beyond {BOUND} in "
                          f"{sorted({f[1] for f in failures})}: {failures[:3]}")
    assert set(worst) >= {"fk", "ik", "forward_dynamics", "mass_matrix"}, worst


@pytest.mark.parametrize("preset", ["autonox_rl5", "irb360_like", "hobby_delta", "clavel_delta"])
def test_usable_disc_and_pick_and_place_stay_ok(preset, c_library):
    """The checks refuse no state a controller uses: on every preset, rings of the
    usable disc (control.workspace.usable_disc, default probe) and the benchmark
    pick-and-place cycle on it (control.experiments.benchmark_cycle, 0.4 s), with
    their velocities and accelerations, are OK in every kernel of both models,
    C and NumPy."""
    from deltagen.control.experiments import benchmark_cycle
    from deltagen.control.trajectories import joint_reference, pick_and_place
    from deltagen.control.workspace import usable_disc
    from deltagen.description.params import load_preset

    robot = load_preset(preset)
    p = robot.as_tuple()
    lumped = load_numpy_model()
    cfg, _ = benchmark_cycle(lumped, robot, 0.4)
    ref = joint_reference(lumped, p, pick_and_place(cfg), np.linspace(0.0, 0.4, 41))
    z, radius = usable_disc(lumped, p)
    ang = np.linspace(0.0, 2 * np.pi, 24, endpoint=False)
    ring = np.stack([radius * np.cos(ang), radius * np.sin(ang), np.full(ang.size, z)], -1)
    xs = np.concatenate([ref.x, ring, ring * [0.5, 0.5, 1.0]])
    qs = lumped.ik(p, xs)
    qds = np.concatenate([ref.qd, np.zeros((2 * ang.size, 3))])
    qdds = np.concatenate([ref.qdd, np.zeros((2 * ang.size, 3))])
    for kind in ("lumped", "rod"):
        prefix, loader = MODULES[kind]
        backend = Backend(c_library, prefix, loader())
        for name, spec in {k.name: k for k in KernelTruth.of(kind).model.kernels}.items():
            statuses = np.asarray(getattr(backend.module, name + "_with_status")(
                p, *_inputs(name, qs, xs, qds, qdds))[1])
            assert np.all(statuses == OK), f"numpy {name}: {statuses.tolist()}"
            for k in range(xs.shape[0]):
                _, status = backend.c(name, spec, p, *_inputs(name, qs[k], xs[k], qds[k], qdds[k]))
                assert status == OK, f"C {prefix}_{name} at state {k}: {status}"


def test_batch_with_overlapping_arrays_is_in_place_or_refused(c_library, model):
    """delta_fk_batch(&p, 4, buf, buf + 3) gave OK with wrong plate positions (state
    i + 1 read the output of state i).  Now: exactly in place (output = input, same
    size per state) gives the separate results; any other overlap is BAD_INPUT
    with every output NaN; mass_matrix_batch with M over x (sizes 9 and 3) too."""
    p, dbl = ROBOTS[0][1], ctypes.POINTER(ctypes.c_double)
    q, x, _, _ = sample_states(model, p, 5, 3)
    params = ctypes.byref(DeltaParams(*map(float, p)))
    # lib[name] is a fresh function object: argtypes set here stay out of other tests
    fk_batch, mm_batch = c_library["delta_fk_batch"], c_library["delta_mass_matrix_batch"]
    fk_batch.argtypes = [ctypes.POINTER(DeltaParams), ctypes.c_size_t, dbl, dbl]
    mm_batch.argtypes = [ctypes.POINTER(DeltaParams), ctypes.c_size_t, dbl, dbl, dbl]
    buf = np.concatenate([np.ravel(q), np.zeros(3)])
    ptr = buf.ctypes.data_as(dbl)
    shifted = ctypes.cast(ctypes.addressof(ptr.contents) + 3 * 8, dbl)
    assert fk_batch(params, 4, ptr, shifted) == 3
    assert np.all(np.isnan(buf[3:15]))
    buf, apart = np.ravel(q).copy(), np.zeros(15)
    ptr = buf.ctypes.data_as(dbl)
    assert fk_batch(params, 5, ptr, apart.ctypes.data_as(dbl)) == 0
    assert fk_batch(params, 5, ptr, ptr) == 0
    np.testing.assert_array_equal(buf, apart)
    big = np.zeros(9 * 5)
    big[:15] = np.ravel(x)
    qs = np.ravel(q).copy()
    bptr = big.ctypes.data_as(dbl)
    assert mm_batch(params, 5, qs.ctypes.data_as(dbl), bptr, bptr) == 3
    assert np.all(np.isnan(big))


def _closure_residual(p, q, x):
    r_a, r_b, l_a, l_b = p[:4]
    worst = 0.0
    for i, phi in enumerate(np.radians([0.0, 120.0, 240.0])):
        u = np.array([np.cos(phi), np.sin(phi), 0.0])
        elbow = (r_a + l_a * np.cos(q[i])) * u + np.array([0.0, 0.0, -l_a * np.sin(q[i])])
        worst = max(worst, abs(np.sum((x + r_b * u - elbow) ** 2) - l_b ** 2) / l_b ** 2)
    return worst


@pytest.mark.parametrize("kind", ["lumped", "rod"])
def test_reported_states_are_refused_or_right(kind, c_library):
    """The states of the report: forward dynamics near type 2 (q-ddot was 5e-4
    instead of 10.5 with OK), fk with a vertical plane of sphere centres (the
    circumcentre, on no sphere), ik at a sine of -0 (-pi), a plate-mass-only robot
    (M with a negative eigenvalue): each is refused or right."""
    from deltagen.description.params import load_preset

    backend, truth, specs = _model(kind, c_library)
    irb = load_preset("irb360_like").as_tuple()
    q = np.array([2.385210367417, -0.006000505297, 0.917183770421])
    zero = np.zeros(3)
    for name in ("forward_dynamics", "forward_dynamics_derivatives"):
        exact, _ = truth.evaluate(name, irb, q, zero, zero)
        for out, status in (backend.c(name, specs[name], irb, q, zero, zero),
                            backend.numpy(name, irb, q, zero, zero)):
            assert status != OK or relative_error(out, exact) <= BOUND, (name, status, out)
    tie = (0.375, 0.125, 1.0, 2.0, 1, 0, 0.1, 0.5, 0.05, 0.01, 2 / 3, 9.81)
    q_tie = np.array([np.arccos(0.75), np.arccos(0.75), -np.arccos(-0.75)])
    for x, status in (backend.c("fk", specs["fk"], tie, q_tie), backend.numpy("fk", tie, q_tie)):
        assert status == OK and _closure_residual(tie, q_tie, x) < 1e-12
        assert backend.c("jacobian", specs["jacobian"], tie, q_tie, x)[1] != 3
    x_pi = np.array([0.75, 0.0, -0.0])
    small = (0.375, 0.125, 0.5, 1, 1, 0, 0.1, 0.5, 0.05, 0.01, 2 / 3, 9.81)
    for out, status in (backend.c("ik", specs["ik"], small, x_pi), backend.numpy("ik", small, x_pi)):
        assert status != OK or np.all((out > -np.pi) & (out <= np.pi)), out
    plate_only = tuple(irb[:4]) + (3.594, 0.0, 0.0, 0.0, 0.0, 0.0, 2 / 3, 9.81)
    q_pd = np.array([-0.983974377387692, -1.311970827729408, -0.685490600406397])
    x_pd = backend.numpy("fk", irb, q_pd)[0]
    for mass, status in (backend.c("mass_matrix", specs["mass_matrix"], plate_only, q_pd, x_pd),
                         backend.numpy("mass_matrix", plate_only, q_pd, x_pd)):
        assert status == 3 and np.all(np.isnan(mass))


@pytest.mark.parametrize("kind", ["lumped", "rod"])
def test_every_arm_at_a_type1_singularity_is_refused_or_right(kind, c_library):
    """With r_b = r_a and l_b = l_a every sphere of fk passes through the origin, and
    the plate there has every arm folded at once (all s_i . b_i = 0): J vanishes and
    was returned OK 60 % (up to 1e34) off.  There every plate point sits on its motor
    axis, and s_i . b_i and the q-dot_i^2 term of v_i, formed from s_i, cancelled terms
    ~ l_a l_b: J-dot q-dot was OK 3e-5 off and the type-1 measure 4e-2 off until they
    were formed from B_i - A_i (kinematics.closure_terms).  On the canonical robots
    made so, with the plate at fk(q) and moved off by up to 1e-6 l_b, every kernel
    built on J, J-dot q-dot and the singularity measures are refused or right."""
    backend, truth, specs = _model(kind, c_library)
    rng = np.random.default_rng(20261217)
    seen = {"ok": 0, "refused": 0}
    for p in _robots_that_fold_every_arm():
        for _ in range(12):
            q = rng.uniform(-1.4, 1.4, 3)
            x0, status = backend.numpy("fk", p, q)
            if status != OK:
                continue
            x = x0 + rng.normal(size=3) * p[3] * rng.choice([0.0, 1e-9, 1e-7, 1e-6])
            qd = rng.uniform(-3, 3, 3)
            for name in ("jacobian", "coriolis", "coriolis_matrix", "gravity", "control_terms",
                         "jdot_qdot", "singularity_measures"):
                args = _inputs(name, q, x0 if name == "control_terms" else x, qd, None)
                backend.assert_refused_or_right(truth, name, specs[name], p, args, seen,
                                                context=(p, q.tolist(), x.tolist()))
    assert seen["ok"] > 0 and seen["refused"] > 0, seen


@pytest.mark.parametrize("kind", ["lumped", "rod"])
def test_ik_with_both_radii_far_above_the_arms_is_refused_or_right(kind, c_library):
    """ik's C = |x_i - R|^2 + ... expanded holds r_a^2 + r_b^2 - 2 r_a r_b, whose round-off
    ~ eps r_a^2 dwarfs C when r_a ~ r_b >> l_a (libFuzzer: q 0.1 rad off with OK at r_a =
    32.5 m, l_a = 4.8e-4 m).  On the canonical robots with both radii moved out by 1e3 to
    1e7 times l_a (r_a - r_b kept), at targets x = fk(q) of seeded states, ik is refused
    or right."""
    backend, truth, specs = _model(kind, c_library)
    spec = specs["ik"]
    seen = {"ok": 0, "refused": 0}
    for _, robot in SWEEP_ROBOTS:
        q0, _, _, _ = sample_states(backend.module, robot, 4, 29)
        for shift in (1e3, 1e5, 1e7):
            p = list(robot)
            p[0], p[1] = p[0] + shift * p[2], p[1] + shift * p[2]
            for q in q0:
                x, status = backend.numpy("fk", p, q)
                if status != OK:
                    continue
                backend.assert_refused_or_right(truth, "ik", spec, p, (x,), seen, angle_error,
                                                (p, q.tolist(), x.tolist()))
    assert seen["ok"] > 0, seen


@pytest.mark.parametrize("kind", ["lumped", "rod"])
def test_every_arm_near_type1_at_the_fold_is_refused_or_right(kind, c_library):
    """With r_b = r_a and l_b = l_a and every arm near level (q_i ~ theta), the plate from
    fk sits near the origin, every arm near type 1 and the plate near the fold at once:
    fk's error ~ eps l_b / mu2 moved c by up to 50 times its size (and J-dot q-dot by
    4e-3) with OK, until the rank_fold check bounded mu_r mu2.  On the canonical robots
    made so, theta from 1e-5 to 1e-1 rad, every kernel that computes x = fk(q) is
    refused or right."""
    backend, truth, specs = _model(kind, c_library)
    rng = np.random.default_rng(20261218)
    seen = {"ok": 0, "refused": 0}
    for p in _robots_that_fold_every_arm():
        for theta in np.logspace(-5, -1, 9):
            q, qd, w = rng.normal(size=3) * theta, rng.uniform(-3, 3, 3), rng.uniform(-30, 30, 3)
            for name in ("control_terms", "inverse_dynamics", "forearm_force", "forward_dynamics"):
                args = _inputs(name, q, None, qd, w)
                backend.assert_refused_or_right(truth, name, specs[name], p, args, seen,
                                                context=(p, q.tolist(), qd.tolist()))
    assert seen["ok"] > 0 and seen["refused"] > 0, seen


@pytest.mark.parametrize("kind", ["lumped", "rod"])
def test_fk_with_nearly_coincident_sphere_centres_is_refused_or_right(kind, c_library):
    """With r_b = r_a + l_a a level arm puts its sphere centre at the origin: with the arms
    near level (q_i ~ theta) the centres nearly coincide while their coordinates carry
    ~ eps (|r_a - r_b| + l_a), and the collinearity check passed on noise (libFuzzer: x
    2e-5 l_b off with OK) until the centres_scaled check.  On the canonical robots made
    so, theta from 1e-12 to 1e-1 rad, fk and the kernels that call it are refused or right."""
    backend, truth, specs = _model(kind, c_library)
    rng = np.random.default_rng(20261219)
    seen = {"ok": 0, "refused": 0}
    for _, robot in SWEEP_ROBOTS:
        p = list(robot)
        p[1] = p[0] + p[2]
        for theta in np.logspace(-12, -1, 12):
            q = rng.normal(size=3) * theta
            for name in ("fk", "inverse_dynamics"):
                args = _inputs(name, q, None, rng.uniform(-3, 3, 3), rng.uniform(-30, 30, 3))
                floor = p[3] if name == "fk" else 0.0
                backend.assert_refused_or_right(
                    truth, name, specs[name], p, args, seen,
                    lambda out, ref, floor=floor: relative_error(out, ref, floor=floor),
                    (p, q.tolist()))
    assert seen["ok"] > 0 and seen["refused"] > 0, seen


#: States libFuzzer found (decoded from its inputs): a perturbed robot, q, x = fk(q)
#: and q-dot = (~1e-321, 0, 0).  J-dot q-dot and c are quadratic in q-dot (true norms
#: 3.0e-643 and 1.4e-641), C(q, q-dot) linear (7.3e-323, 4.6e-319: subnormal).
UNDERFLOW_STATES = (
    ((0.13699871824216067, 0.20586232547493707, 0.041999999999999989, 0.10549999999999997,
      0.36433568322270532, 0.0, 0.47558823529411759, 1.674070588235294, 0.10236470588235293,
      0.28362044117647056, 0.30196078431372542, 4.4433529411764701),
     (-2.6000000000000005,) * 3, (-1.3877787807814457e-17, 0.0, 0.009984350786738809),
     (1.0375378562666177e-321, 0.0, 0.0)),
    ((0.17915472648203254, 0.18118734264133668, 0.74463529411764706, 1.8704529411764705,
      6.3719505882352943, 0.0, 1.8558203250171665, 1.6190493385214006, 0.022599999999999995,
      0.062617499999999993, 0.071006332494087124, 17.392552941176472),
     (1.3903654330104636, 1.2657136879216668, 0.34915018576084272),
     (-0.8898210894941635, -0.8898210894941635, -2.0223232706438532),
     (1.1709355806437543e-321, 0.0, 0.0)),
)


@pytest.mark.parametrize("kind", ["lumped", "rod"])
def test_underflowing_outputs_are_ok_and_within_dbl_min(kind, c_library):
    """At q-dot ~ 1e-321 the rate kernels are OK and within DBL_MIN of the truth
    (their true outputs lie below DBL_MIN / 1e-6, where the bound is absolute);
    the same states at q-dot scaled to 1 are within the relative bound."""
    backend, truth, specs = _model(kind, c_library)
    for p, q, x, qd in UNDERFLOW_STATES:
        q, x, qd = np.array(q), np.array(x), np.array(qd)
        for name in ("jdot_qdot", "coriolis", "coriolis_matrix"):
            for rate in (qd, qd / qd[0]):
                exact, status = truth.evaluate(name, p, q, x, rate)
                assert status == OK
                assert (np.linalg.norm(exact) < UNDERFLOW_FLOOR) == (rate[0] < 1.0)
                for out, status in (backend.c(name, specs[name], p, q, x, rate),
                                    backend.numpy(name, p, q, x, rate)):
                    assert status == OK, (name, rate[0], status)
                    assert relative_error(out, exact) <= BOUND, (name, rate[0], out, exact)


#: A robot libFuzzer found (lengths and masses ~2.3e6, arm inertia I_b = l_a^2 m_arm / 3
#: = 5e-14 kg m^2, i_motor = m_elbow = r_forearm = g = 0; its m_arm here 1e40 times
#: the fuzz's, so that 50 digits resolve it), q_i = -3.2, q-dot_i = tau_i = -100.
TINY_ARM_INERTIA = (2261634.5098039214, 1458497.2549019607, 2261634.5098039214,
                    2261634.5098039214, 2261634.5098039214, 2261634.5098026101,
                    2261634.5098039214, 3.0990735757566239e-26, 0.0, 0.0, 0.0, 0.0)


def test_forward_dynamics_with_tiny_arm_inertia_is_refused_or_right(c_library):
    """Lumped forward dynamics at TINY_ARM_INERTIA was OK with q-ddot 7376.25 for a
    true 7376.67 (5.7e-5; the fuzz's own robot, m_arm 3e-66, gave 2.7e39 with OK):
    the range-space solve loses ~eps tr M tr (A^-1)_qq, which the metric check
    now bounds (SINGULAR here; the rod model, whose forearms add to I_b, is OK)."""
    backend = Backend(c_library, "delta", load_numpy_model())
    truth = KernelTruth.of("lumped")
    specs = {k.name: k for k in truth.model.kernels}
    q, rate = np.full(3, -3.2), np.full(3, -100.0)
    for name in ("forward_dynamics", "forward_dynamics_derivatives"):
        exact, _ = truth.evaluate(name, TINY_ARM_INERTIA, q, rate, rate)
        for out, status in (backend.c(name, specs[name], TINY_ARM_INERTIA, q, rate, rate),
                            backend.numpy(name, TINY_ARM_INERTIA, q, rate, rate)):
            assert status != OK or relative_error(out, exact) <= BOUND, (name, status, out)
