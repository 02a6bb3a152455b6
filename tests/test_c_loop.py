"""The real-loop C controller (examples/controller/delta_loop.c) in closed loop with
the Python plant, against the Python controllers.

Tolerance of the C-against-Python comparisons: the two compute the same
expressions in a different order (NumPy's einsum against C's sums), so one tick's
torques differ by round-off, measured at 0.9e-13 to 1.2e-13 of their peak
(5e-13 with the online reference, whose ik, J^-1 and J-dot q-dot are C's against
NumPy's); the loops are stable, so such a difference is damped rather than
amplified, and the joints differ by 2e-16 to 5e-15 rad over 300 ticks.  The
tests allow 1e-12 rad (200x the largest measured difference; 1e-8 of one count of
the 2^16-count encoder, while one count, which a real divergence of the two
loops would produce within a few ticks, is 9.6e-5 rad) and 1e-11 of the peak
torque (20x).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import ctypes

from conftest import ROBOT_BY_NAME, no_assembly_q
from deltagen.control import c_closed_loop as ccl
from deltagen.control import c_loop
from deltagen.control.c_loop import LoopSettings
from deltagen.control.controllers import KINDS, CodoureyConfig, PDGains
from deltagen.control.experiments import TrackingSetup, run_tracking
from deltagen.control.jerk_profile import JerkLimits, jerk_line, plan_profile
from deltagen.control.plant import PlantConfig
from deltagen.control.trajectories import (PickPlaceConfig, joint_reference, pick_and_place,
                                            straight_line)
from deltagen.description.params import RobotParams
from deltagen.checking.runtime import generated_model

RL5 = ROBOT_BY_NAME["autonox_rl5"]
Q_TOL, TAU_TOL = 1e-12, 1e-11
NOISY = PlantConfig(noise_std=5e-6, encoder_counts=2 ** 16, seed=3)
CYCLE = pick_and_place(PickPlaceConfig(centre=(0.0, 0.0, -0.9), cycle_time=0.6))


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    return c_loop.build_library(tmp_path_factory.mktemp("loop") / "libdelta_loop.so")


def tracking(kind: str, traj=CYCLE, plant=NOISY, **kw):
    """0.3 s of ``traj`` (the pick-and-place cycle), lumped plant, +0.5 kg unknown
    payload, one Python controller."""
    setup = TrackingSetup(RobotParams(*RL5), cycle_time=0.3, cycles=1, gains=PDGains(50.0, 0.9),
                          plant=plant, plant_model="delta_model", kinds=(kind,), **kw)
    return run_tracking(setup, traj)


def make_ctrl(lib, settings=LoopSettings(), kind="pd"):
    """A C controller on the RL5 at 1 kHz, I_c = 1 kg m^2."""
    return c_loop.CLoop(lib, RL5, CodoureyConfig(kind=kind), [1.0, 1.0, 1.0], 1e-3, settings)


def still_reference(ctrl, q0):
    """The robot held at q0: (ctrl's dl_reference, x0)."""
    x0 = generated_model("delta_model").fk(RL5, q0)
    return ctrl.reference(q0, np.zeros(3), np.zeros(3), x0, np.zeros(3)), x0


def assert_same_loop(c_run, run):
    scale = np.max(np.abs(run.tau[0]))
    assert scale > 10.0 and np.ptp(run.q[0], axis=0).max() > 0.05  # a real motion
    assert np.all(c_run.status == c_loop.OK)
    dq, dtau = np.max(np.abs(c_run.q - run.q[0])), np.max(np.abs(c_run.tau - run.tau[0])) / scale
    print(f"\n{run.setup.kinds[0]} decouple={run.setup.decouple} gravity={run.setup.gravity}: "
          f"max |q_C - q_py| = {dq:.2e} rad, max |tau_C - tau_py| = {dtau:.2e} of the peak")
    assert dq < Q_TOL and dtau < TAU_TOL


@pytest.mark.parametrize("decouple", [True, False])
@pytest.mark.parametrize("kind", KINDS)
def test_every_law_matches_the_python_closed_loop(lib, kind, decouple):
    run = tracking(kind, decouple=decouple)
    assert_same_loop(ccl.run_c_tracking(lib, run), run)


@pytest.mark.parametrize("kind", ["pd", "ff-const"])
def test_gravity_feedforward_matches_python(lib, kind):
    run = tracking(kind, gravity=True)
    assert_same_loop(ccl.run_c_tracking(lib, run), run)


def test_plain_pd_runs_without_decoupling_like_python(lib):
    """Codourey's arrangement, plain PD beside the decoupled feedforward: a kind in
    TrackingSetup.plain is replayed without the decoupling, as in Python."""
    run = tracking("pd", decouple=True, plain=("pd",))
    assert_same_loop(ccl.run_c_tracking(lib, run), run)
    decoupled = ccl.run_c_tracking(lib, tracking("pd", decouple=True))
    assert np.max(np.abs(decoupled.q - run.q[0])) > 1e3 * Q_TOL


def test_friction_compensation_is_refused_by_the_c_loop(lib):
    """The C laws have no friction model: a setup that asks for it is refused, not
    replayed as if it had none."""
    from deltagen.control.friction import FrictionConfig

    run = tracking("ff-dyn", friction_compensation=FrictionConfig(viscous=3.0))
    with pytest.raises(ValueError, match="friction_compensation"):
        ccl.run_c_tracking(lib, run)


def test_the_laws_differ(lib):
    """The comparison can fail: the C ff-dyn loop is not the Python pd loop."""
    c_run = ccl.run_c_tracking(lib, tracking("ff-dyn"))
    assert np.max(np.abs(c_run.q - tracking("pd").q[0])) > 1e3 * Q_TOL


def test_saturated_commands_match_the_saturating_plant(lib):
    """pd at +-200 N m (its unsaturated peak: 264 N m): the C command is the Python
    command clipped (what the Python plant applies; 61 of the 301 ticks), its
    DL_SAT flags mark exactly the clipped ticks, and the closed loops agree."""
    tau_max = 200.0
    run = tracking("pd", plant=replace(NOISY, tau_max=tau_max))
    c_run = ccl.run_c_tracking(lib, run, LoopSettings(tau_max=tau_max))
    clipped = np.abs(run.tau[0]) > tau_max
    assert clipped.sum() > 20
    assert np.max(np.abs(c_run.tau)) <= tau_max
    sat_bits = np.stack([(c_run.flags >> i) & 1 for i in range(3)], axis=1).astype(bool)
    assert np.array_equal(sat_bits, clipped)
    assert np.max(np.abs(c_run.tau - run.tau_applied[0])) < TAU_TOL * tau_max
    assert np.max(np.abs(c_run.q - run.q[0])) < Q_TOL


WINDUP_LIMITS = JerkLimits(8.0, 200.0, 2e4)   # 300 mm in 88 ms: far beyond +-100 N m
WINDUP_X0, WINDUP_X1 = (0.0, -0.15, -0.9), (0.0, 0.15, -0.9)


@pytest.fixture(scope="module")
def windup_runs(lib):
    """PID (triple pole at -30 rad/s: kp = 3w^2, kd = 3w, ki = w^3) with gravity
    feedforward on a move the +-100 N m motors cannot follow; with and without
    anti-windup, and PD alone (ki = 0)."""
    w, tau_max = 30.0, 100.0
    line = jerk_line(WINDUP_X0, WINDUP_X1, WINDUP_LIMITS)
    setup = TrackingSetup(RobotParams(*RL5), cycle_time=0.8, cycles=1,
                          gains=PDGains(np.sqrt(3.0) * w, np.sqrt(3.0) / 2.0),
                          plant=replace(NOISY, tau_max=tau_max), plant_model="delta_model",
                          kinds=("pd",), gravity=True)
    run = run_tracking(setup, line)
    out = {}
    for name, ki, aw in (("aw", w ** 3, True), ("no_aw", w ** 3, False), ("pd", 0.0, True)):
        out[name] = ccl.run_c_online(lib, run, WINDUP_X0, WINDUP_X1,
                                     LoopSettings(limits=WINDUP_LIMITS, tau_max=tau_max, ki=ki,
                                                  anti_windup=aw))
    return run, tau_max, out


def test_anti_windup_prevents_the_windup(windup_runs):
    run, tau_max, c = windup_runs
    q_end = run.q_ref[-1]
    for r in c.values():
        assert np.max(np.abs(r.tau)) <= tau_max
        assert np.sum(r.flags & (c_loop.SAT_1 | c_loop.SAT_2 | c_loop.SAT_3) != 0) > 150
    aw, no_aw = c["aw"], c["no_aw"]
    for name, r in c.items():
        late = np.flatnonzero(np.max(np.abs(r.q - q_end), axis=1) > 1e-3)
        print(f"\n{name}: saturated ticks {np.sum(r.flags & 7 != 0)}, integrator held "
              f"{np.sum(r.flags & c_loop.WINDUP_HELD != 0)}, peak |z| "
              f"{np.max(np.abs(r.integral)):.2e} rad s, last tick > 1 mrad off {late.max()}, "
              f"final error {np.max(np.abs(r.q[-1] - q_end)):.2e} rad")
    assert np.sum(aw.flags & c_loop.WINDUP_HELD != 0) > 100
    assert not np.any(no_aw.flags & c_loop.WINDUP_HELD)
    # wound up: the integrator grows 30x larger and the loop has not recovered at 0.8 s
    assert np.max(np.abs(no_aw.integral)) > 30 * np.max(np.abs(aw.integral))
    assert np.max(np.abs(no_aw.q[-1] - q_end)) > 0.1
    # with anti-windup it settles within 1 mrad by 0.7 s, closer than PD alone
    assert np.max(np.abs(aw.q[700:] - q_end)) < 1e-3
    assert np.max(np.abs(aw.q[-1] - q_end)) < 0.5 * np.max(np.abs(c["pd"].q[-1] - q_end))


FAULT_AT = 100


def folded(first: int, count: int):
    """Injector: from tick ``first``, ``count`` measurements with arm 2 folded
    (q_2 = pi: no assembly, delta_fk fails with DELTA_UNREACHABLE)."""
    q_bad = no_assembly_q()[1]

    def inject(k, q_m):
        return q_m + np.array([0.0, q_bad[1] - q_m[1], 0.0]) if first <= k < first + count else q_m
    return inject


@pytest.fixture(scope="module")
def fault_run():
    return tracking("ff-dyn")


def test_transient_fault_holds_the_last_good_command(lib, fault_run):
    n = 5
    c = ccl.run_c_tracking(lib, fault_run, LoopSettings(fault_limit=n),
                           folded(FAULT_AT, n - 1))
    bad = slice(FAULT_AT, FAULT_AT + n - 1)
    assert np.all(c.status[bad] == c_loop.UNREACHABLE)
    assert np.all(c.flags[bad] & c_loop.HELD)
    assert np.array_equal(c.tau[bad], np.repeat(c.tau[FAULT_AT - 1:FAULT_AT], n - 1, axis=0))
    after = slice(FAULT_AT + n - 1, None)
    assert np.all(c.status[after] == c_loop.OK)
    assert not np.any(c.flags & c_loop.SAFE_STOP)
    assert np.all(c.q[:FAULT_AT + 1] == ccl.run_c_tracking(lib, fault_run).q[:FAULT_AT + 1])
    # the loop recovers: tracking error back to the fault-free run's order
    assert np.max(np.abs(c.q[-50:] - fault_run.q_ref[-50:])) < 3 * np.max(
        np.abs(fault_run.q[0][-50:] - fault_run.q_ref[-50:]))


def test_persistent_fault_ends_in_the_safe_stop(lib):
    """5 faults: hold 4 ticks, the 5th latches the safe stop; the measurement is
    invalid 20 ticks (gravity of the last good measurement, no damping), then
    valid again: g(q_m) plus damping brings the robot to standstill, and the
    stop stays latched.  The model is exact here (payload known): with a
    gravity error the damping-only stop creeps at (error) / (stop_damping I_c)
    (0.5 kg unknown: about 0.01 rad/s).  2^20 counts and a 20 Hz velocity
    estimate: the backward difference of the counts alone is 6e-3 rad/s per
    count, too coarse to tell a standstill from 0.01 rad/s."""
    n, count = 5, 20
    settings = LoopSettings(fault_limit=n, stop_damping=40.0, velocity_cutoff=20.0)
    run = tracking("ff-dyn", payload_error=0.0, plant=PlantConfig(noise_std=2e-6))
    c = ccl.run_c_tracking(lib, run, settings, folded(FAULT_AT, count))
    held = slice(FAULT_AT, FAULT_AT + n - 1)
    assert np.all(c.flags[held] & c_loop.HELD) and not np.any(c.flags[held] & c_loop.SAFE_STOP)
    stop = FAULT_AT + n - 1
    assert c.status[stop] == c_loop.UNREACHABLE and np.all(c.flags[stop:] & c_loop.SAFE_STOP)
    assert np.all(c.status[stop + 1:] == c_loop.STOPPED)
    model, inertia = generated_model("delta_model"), np.array(c.controller.config.inertia[:])
    grav = model.gravity(RL5, c.q_m, model.fk(RL5, c.q_m))   # NaN where q_m is folded
    # invalid measurements: gravity of the last accepted one, no damping
    np.testing.assert_allclose(c.tau[stop:FAULT_AT + count],
                               np.tile(grav[FAULT_AT - 1], (count - n + 1, 1)), rtol=1e-12)
    valid = slice(FAULT_AT + count, None)
    expected = grav[valid] - settings.stop_damping * inertia * c.qd_hat[valid]
    np.testing.assert_allclose(c.tau[valid], expected, rtol=0,
                               atol=1e-12 * np.max(np.abs(expected)))
    assert np.max(np.abs(c.qd[stop])) > 1.0                       # stopped from a real motion
    assert np.max(np.abs(c.qd[-1])) < settings.standstill_speed   # and it did stop
    assert np.all(c.flags[-50:] & c_loop.STANDSTILL)
    assert not np.any(c.flags[:FAULT_AT + count] & c_loop.STANDSTILL)


@pytest.mark.parametrize("freq", [5.0, 50.0, 200.0])
def test_velocity_estimate_is_the_designed_filter(lib, freq):
    """q_m = q0 + A sin(w t) into dl_tick: after the transient, qd_hat is
    A |H| sin(w t + arg H) with the matched pole-zero design
    H(z) = (1 - a)(1 - z^-1) / (dt (1 - a z^-1)), a = exp(-2 pi f_c dt)."""
    f_c, dt, amp = 50.0, 1e-3, 1e-3
    q0 = np.array([0.3, 0.4, 0.5])
    ctrl = make_ctrl(lib, LoopSettings(velocity_cutoff=f_c))
    ref, _ = still_reference(ctrl, q0)
    w, k = 2 * np.pi * freq, np.arange(600)
    est = []
    for i in k:
        assert ctrl.tick(ref, None, q0 + amp * np.sin(w * dt * i))[1] == c_loop.OK
        est.append(ctrl.qd_hat)
    est = np.array(est)
    a = np.exp(-2 * np.pi * f_c * dt)
    zinv = np.exp(-1j * w * dt)
    h = (1 - a) * (1 - zinv) / (dt * (1 - a * zinv))
    expected = amp * np.abs(h) * np.sin(w * dt * k + np.angle(h))
    steady = k >= 300   # a^300 < 1e-40: the start transient is gone
    np.testing.assert_allclose(est[steady], np.repeat(expected[steady, None], 3, axis=1),
                               rtol=0, atol=1e-9 * amp * w)
    # the design against the continuous prototype w_c s / (s + w_c) (gain 1/sqrt(2),
    # lag 45 deg at f_c): the matched pole cancels the backward difference's half
    # period to first order; left: gain within 4e-4 and lag within 2 deg up to 200 Hz
    w_c = 2 * np.pi * f_c
    proto = w_c * 1j * w / (1j * w + w_c)
    assert abs(np.abs(h) / np.abs(proto) - 1.0) < 4e-4
    assert 0.0 < np.angle(proto) - np.angle(h) < np.radians(2.0)


def test_no_cutoff_is_the_backward_difference(lib):
    q0, dt = np.array([0.3, 0.4, 0.5]), 1e-3
    ctrl = make_ctrl(lib)
    ref, _ = still_reference(ctrl, q0)
    qs = q0 + np.random.default_rng(5).normal(0.0, 1e-3, (20, 3))
    est = []
    for q in qs:
        assert ctrl.tick(ref, None, q)[1] == c_loop.OK
        est.append(ctrl.qd_hat)
    np.testing.assert_array_equal(np.array(est)[1:], np.diff(qs, axis=0) / dt)


def random_limits(rng):
    return JerkLimits(*(10.0 ** rng.uniform(lo, hi) for lo, hi in ((-1, 1), (0, 2), (1, 4))))


def test_jerk_profile_c_matches_python_and_keeps_its_limits(lib):
    rng = np.random.default_rng(20261216)
    cases = [(0.3, JerkLimits(2.0, 20.0, 400.0)), (2.0, JerkLimits(2.0, 20.0, 400.0)),
             (1e-5, JerkLimits(2.0, 20.0, 400.0))]
    cases += [(10.0 ** rng.uniform(-4, 0.5), random_limits(rng)) for _ in range(40)]
    regimes = set()
    for length, lim in cases:
        prof = plan_profile(length, lim)
        regimes.add((prof.t_v > 0, prof.t_a > 2 * prof.t_j * (1 + 1e-12)))
        t = np.linspace(-0.01, prof.duration * 1.05, 4001)
        c, py = c_loop.c_profile(lib, length, lim, t), prof.evaluate(t)
        scale = np.array([length, lim.v_max, lim.a_max, lim.j_max])
        close = np.abs(c - py) <= 1e-12 * scale + 1e-12 * np.abs(py)
        # the jerk steps at the phase boundaries: there either side's value is right
        bounds = np.cumsum(prof.phases()[0])
        at_bound = np.min(np.abs(t[:, None] - bounds[None]), axis=1) < 1e-9
        assert np.all(close[:, :3]) and np.all(close[~at_bound, 3]), (length, lim)
        peaks = np.max(np.abs(c), axis=0)
        assert np.all(peaks[1:] <= scale[1:] * (1 + 1e-12)), (length, lim, peaks)
        # a cruise phase runs at v_max, a constant-acceleration phase at a_max
        if prof.t_v > 0:
            assert peaks[1] > lim.v_max * (1 - 1e-9)
        if prof.t_a > 2 * prof.t_j * (1 + 1e-12):
            assert peaks[2] > lim.a_max * (1 - 1e-9)
        assert c[-1, 0] == length and np.all(c[-1, 1:] == 0.0) and np.all(c[0] == 0.0)
        # s' is the derivative of s (the phases join continuously)
        mid = 0.5 * (c[1:, 1] + c[:-1, 1]) * np.diff(t)
        assert np.max(np.abs(np.cumsum(mid) - c[1:, 0])) < 1e-5 * length
    assert len(regimes) == 4   # v reached or not x a reached or not: every branch ran


def test_online_reference_matches_python_and_reaches_the_set_point(lib):
    """dl_tick_online (jerk-limited line, C ik / jacobian_inverse / jdot_qdot)
    against the Python controller on the same line through the NumPy kernels,
    payload known."""
    lim = JerkLimits(4.0, 40.0, 2000.0)
    x0, x1 = (0.0, -0.15, -0.9), (0.05, 0.15, -0.95)
    line = jerk_line(x0, x1, lim)
    assert line.profile.duration < 0.25
    for kind in ("ff-dyn", "ff-dyn-shift"):
        run = tracking(kind, traj=line, payload_error=0.0)
        c = ccl.run_c_online(lib, run, x0, x1, LoopSettings(limits=lim))
        assert_same_loop(c, run)
        moving = (c.flags & c_loop.MOVING) != 0
        assert moving[0] and not moving[-1] and np.sum(moving) == int(np.ceil(
            line.profile.duration / 1e-3))
        np.testing.assert_array_equal(c.controller.state.x_set[:], x1)
        # settled on the set-point (exact model: to about one count, 9.6e-5 rad)
        assert np.max(np.abs(c.q[-20:] - run.q_ref[-1])) < 1e-4


def test_move_requests_are_checked(lib):
    ctrl = make_ctrl(lib, kind="ff-dyn")
    assert ctrl.move_to((0.0, 0.0, -0.9)) == c_loop.BAD_INPUT      # no set-point yet
    assert ctrl.set_position((0.0, 0.0, -0.9)) == c_loop.OK
    assert ctrl.move_to((0.0, 0.0, -5.0)) == c_loop.UNREACHABLE    # out of reach
    assert ctrl.move_to((0.1, 0.0, -0.9)) == c_loop.OK
    q_m = generated_model("delta_model").ik(RL5, np.array([0.0, 0.0, -0.9]))
    assert ctrl.tick_online(q_m)[1] == c_loop.OK
    assert ctrl.move_to((0.0, 0.1, -0.9)) == c_loop.BUSY
    assert ctrl.set_position((0.0, 0.1, -0.9)) == c_loop.BUSY
    ctrl.reset()                                                  # forgets the set-point
    assert ctrl.move_to((0.0, 0.1, -0.9)) == c_loop.BAD_INPUT
    assert ctrl.tick_online(q_m)[1] == c_loop.BAD_INPUT and ctrl.flags & c_loop.HELD


@pytest.mark.parametrize("field, value", [("fault_limit", 0), ("dt", 0.0), ("tau_max", np.nan),
                                          ("law", 4), ("inertia", 0.0)])
def test_init_refuses_a_bad_configuration(lib, field, value):
    cfg = make_ctrl(lib).config
    if field in ("tau_max", "inertia"):
        getattr(cfg, field)[1] = value
    else:
        setattr(cfg, field, value)
    types = lib.dl_types
    state, tau = types.State(), types.V3(1.0, 1.0, 1.0)
    assert lib.dl_init(ctypes.byref(state), ctypes.byref(cfg)) == c_loop.BAD_INPUT
    assert state.flags & c_loop.SAFE_STOP
    # an unconfigured state ticks to zero torque and says so
    q_m = types.V3(0.3, 0.4, 0.5)
    assert lib.dl_tick_online(ctypes.byref(state), q_m, tau) == c_loop.BAD_INPUT
    assert list(tau) == [0.0, 0.0, 0.0]


@pytest.fixture(scope="module")
def lib_float(tmp_path_factory):
    return c_loop.build_library(tmp_path_factory.mktemp("loopf") / "libdeltaf_loop.so", "float")


@pytest.mark.parametrize("kind", ["pd", "ff-dyn-shift"])
def test_float_build_closes_the_same_loop(lib, lib_float, kind):
    """-DDL_FLOAT on the deltaf_ kernels against the double build, exact measurement
    (no encoder, no noise).  Float resolves q ~ 0.5 rad to 6e-8 rad, so the PD term
    K_p e carries about K_p 3e-8 M = 1e-4 N m of round-off (3e-5 of the peak,
    measured 2.7e-5 to 3.1e-5); the loop turns it into a few 1e-8 rad of joint
    difference (measured 7e-9).  Allowed: 1e-4 of the peak torque, 1e-7 rad."""
    run = tracking(kind, plant=PlantConfig(noise_std=0.0, encoder_counts=0))
    dbl, flt = ccl.run_c_tracking(lib, run), ccl.run_c_tracking(lib_float, run)
    assert np.all(flt.status == c_loop.OK)
    scale = np.max(np.abs(dbl.tau))
    dq, dtau = np.max(np.abs(flt.q - dbl.q)), np.max(np.abs(flt.tau - dbl.tau)) / scale
    print(f"\nfloat {kind}: max |q_f - q_d| = {dq:.2e} rad, "
          f"|tau_f - tau_d| = {dtau:.2e} of the peak")
    assert dq < 1e-7 and dtau < 1e-4
    assert dq > 0.0   # it is the float build


def test_float_build_tracks_as_well_on_the_noisy_plant(lib, lib_float):
    """2^16 counts, 5 urad noise: the float loop's RMS joint error is the double's
    to 1e-4 (measured 1e-6 to 1e-5)."""
    run = tracking("ff-dyn-shift")
    rms = [np.sqrt(np.mean((ccl.run_c_tracking(lb, run).q - run.q_ref) ** 2))
           for lb in (lib, lib_float)]
    assert abs(rms[1] / rms[0] - 1.0) < 1e-4


def test_joint_reference_matches_the_numpy_kernels(lib):
    """dl_joint_reference: q = ik(X), qd = J^-1 Xd, qdd = J^-1 (Xdd - Jdot qd), on
    seeded points of the cycle's region, against trajectories.joint_reference;
    an unreachable X returns ik's status."""
    model, types = generated_model("delta_model"), lib.dl_types
    rng = np.random.default_rng(7)
    params = types.Params(*map(float, RL5))
    for _ in range(20):
        a, b = rng.uniform([-0.2, -0.2, -1.0], [0.2, 0.2, -0.8], (2, 3))
        line = straight_line(a, b, 0.3)
        t = rng.uniform(0.0, 0.3)
        py = joint_reference(model, RL5, line, np.array([t]))
        x, xd, xdd = (v[0] for v in line.evaluate(np.array([t])))
        out = types.Reference()
        st = lib.dl_joint_reference(ctypes.byref(params), types.V3(*x), types.V3(*xd),
                                    types.V3(*xdd), ctypes.byref(out))
        assert st == c_loop.OK
        for name in ("q", "qd", "qdd"):
            want = getattr(py, name)[0]
            np.testing.assert_allclose(getattr(out, name)[:], want, rtol=0,
                                       atol=1e-12 * max(1.0, np.max(np.abs(want))))
    far = types.V3(0.0, 0.0, -5.0)
    assert lib.dl_joint_reference(ctypes.byref(params), far, far, far,
                                  ctypes.byref(types.Reference())) == c_loop.UNREACHABLE


def test_a_reported_fault_holds_then_stops(lib):
    """dl_tick_fault (a drive's encoder error): held like a kernel fault, never OK,
    and the fault_limit-th latches the safe stop."""
    q0 = np.array([0.3, 0.4, 0.5])
    ctrl = make_ctrl(lib, LoopSettings(fault_limit=3))
    ref, _ = still_reference(ctrl, q0)
    good, st = ctrl.tick(ref, None, q0 + 1e-3)
    assert st == c_loop.OK and np.all(good != 0.0)
    q_m, tau = ctrl.types.V3(*q0), ctrl.types.V3()
    for _ in range(2):
        assert lib.dl_tick_fault(ctypes.byref(ctrl.state), 0, q_m, tau) == c_loop.BAD_INPUT
        assert list(tau) == list(good) and ctrl.flags & c_loop.HELD
    assert lib.dl_tick_fault(ctypes.byref(ctrl.state), c_loop.SINGULAR, q_m, tau) == c_loop.SINGULAR
    assert ctrl.flags & c_loop.SAFE_STOP and not ctrl.flags & c_loop.HELD
    assert ctrl.tick(ref, None, q0)[1] == c_loop.STOPPED
