"""The real-loop C controller (``c_loop.CLoop``) driving the Python plant tick by
tick, on the setting of a Python run (``experiments.run_tracking``): the same
plant model, parameters, noise draws and references, so the C and Python
closed loops can be compared sample by sample.
"""

from __future__ import annotations

import ctypes as ct
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from ..checking.runtime import generated_model
from .c_loop import CLoop, LoopSettings
from .controllers import CodoureyConfig, constant_inertia
from .experiments import CONTROLLER_MODEL, TrackingResult
from .plant import Plant

#: (k, q_m (3,)) -> the measurement the controller is given at tick k
Injector = Callable[[int, np.ndarray], np.ndarray]


@dataclass
class CRun:
    """Logs of a C closed loop, N + 1 ticks: q, qd (N+1, 3) plant joints (rad,
    rad/s), q_m (N+1, 3) the measurement the controller was given (rad), tau
    (N+1, 3) the C commands (N m), status (N+1,) return codes, flags (N+1,)
    dl_state.flags, qd_hat (N+1, 3) the C velocity estimate, integral
    (N+1, 3) the integrators (rad s); controller: the CLoop, in its
    state after the last tick."""

    q: np.ndarray
    qd: np.ndarray
    q_m: np.ndarray
    tau: np.ndarray
    status: np.ndarray
    flags: np.ndarray
    qd_hat: np.ndarray
    integral: np.ndarray
    controller: CLoop


def controller_for(lib: ct.CDLL, run: TrackingResult, settings: LoopSettings) -> CLoop:
    """The C controller of the run's only controller (setup.kinds[0]): its law,
    gains, model parameters and constant inertia I_c."""
    setup = run.setup
    if len(setup.kinds) != 1:
        raise ValueError(f"TrackingSetup.kinds = {setup.kinds!r}: the C loop replays one law")
    if setup.friction_compensation.active or setup.gear_compensation:
        raise ValueError("TrackingSetup.friction_compensation / gear_compensation: the C "
                         "laws have no friction or gearbox model; run the C loop without them")
    p_ctrl = (setup.robot if setup.estimate is None else setup.estimate).as_tuple()
    shift = setup.plant.motor_lag if setup.phase_shift is None else setup.phase_shift
    kind = setup.kinds[0]
    law = CodoureyConfig(kind=kind, gains=setup.gains,
                         decouple=setup.decouple and kind not in setup.plain,
                         gravity=setup.gravity, phase_shift=shift)
    inertia = constant_inertia(generated_model(CONTROLLER_MODEL), p_ctrl, run.refs.now)
    return CLoop(lib, p_ctrl, law, inertia, setup.plant.dt, settings)


def plant_for(run: TrackingResult) -> Plant:
    """A fresh plant as the run's: model, true parameters (payload error included),
    configuration, noise seed, start at the reference's first q, motor at the
    holding torque."""
    setup = run.setup
    p_plant = replace(setup.robot, m_payload=setup.robot.m_payload + setup.payload_error)
    plant = Plant(generated_model(run.plant_model), p_plant.as_tuple(),
                  replace(setup.plant, common_noise=True), run.refs.now.q[:1].copy(),
                  np.zeros((1, 3)))
    plant.hold_torque()
    return plant


def drive(plant: Plant, n: int, command: Callable[[int, np.ndarray], np.ndarray],
          ctrl: CLoop, inject: Injector | None = None) -> CRun:
    """Ticks 0..n: measure, (inject), command(k, q_m) -> tau, log, step the plant."""
    logs = {k: np.zeros((n + 1, 3)) for k in ("q", "qd", "q_m", "tau", "qd_hat", "integral")}
    status, flags = np.zeros(n + 1, dtype=int), np.zeros(n + 1, dtype=int)
    for k in range(n + 1):
        logs["q"][k], logs["qd"][k] = plant.q[0], plant.qd[0]
        q_m = plant.measure()[0][0]
        if inject is not None:
            q_m = inject(k, q_m)
        logs["q_m"][k] = q_m
        tau, status[k] = command(k, q_m)
        logs["tau"][k], flags[k] = tau, ctrl.flags
        logs["qd_hat"][k], logs["integral"][k] = ctrl.qd_hat, ctrl.integral
        if k < n:
            plant.step(tau[None])
    return CRun(logs["q"], logs["qd"], logs["q_m"], logs["tau"], status, flags, logs["qd_hat"],
                logs["integral"], ctrl)


def run_c_tracking(lib: ct.CDLL, run: TrackingResult, settings: LoopSettings = LoopSettings(),
                   inject: Injector | None = None) -> CRun:
    """The C controller (``dl_tick``) on the run's references (now and advanced)
    in closed loop with a plant like the run's, over the run's ticks."""
    ctrl, plant = controller_for(lib, run, settings), plant_for(run)
    now, ahead = run.refs.now, run.refs.ahead

    def command(k: int, q_m: np.ndarray):
        rows = [ctrl.reference(r.q[k], r.qd[k], r.qdd[k], r.x[k], r.xdd[k]) for r in (now, ahead)]
        return ctrl.tick(rows[0], rows[1], q_m)

    return drive(plant, run.t.size - 1, command, ctrl, inject)


def run_c_online(lib: ct.CDLL, run: TrackingResult, x0, x1,
                 settings: LoopSettings = LoopSettings(), inject: Injector | None = None) -> CRun:
    """The C controller on its own online reference (``dl_tick_online``): set-point
    x0, then a jerk-limited move to x1 (settings.limits), in closed loop with a
    plant like the run's, over the run's ticks.  The run is the Python reference
    of the same move (``jerk_profile.jerk_line(x0, x1, settings.limits)``)."""
    ctrl, plant = controller_for(lib, run, settings), plant_for(run)
    for name, st in (("dl_set_position", ctrl.set_position(x0)), ("dl_move_to", ctrl.move_to(x1))):
        if st != 0:
            raise ValueError(f"{name} returned {st} for x0 = {list(x0)}, x1 = {list(x1)}")
    return drive(plant, run.t.size - 1, lambda k, q_m: ctrl.tick_online(q_m), ctrl, inject)
