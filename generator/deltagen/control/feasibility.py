"""Feasibility of the control experiments' trajectories against the motor limits.

Pick-and-place tracking: the reference itself (q-dot_ref and the torque the true
plant needs to follow it, tau_ref = inverse_dynamics(q_ref, qd_ref, qdd_ref) of
the plant model with the true parameters, Codourey eq. 24), and each
controller's commanded torque and the plant's joint speed.  Task-space laws
(velocity-controlled): the joint speeds and the torque the logged motion needs,
from q-dot and q-ddot by finite differences of q.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from types import ModuleType

import numpy as np

from ..description.limits import MotorLimits, load_limits, violations
from ..description.params import RobotDescriptionError
from ..checking.runtime import generated_model


def file_limits(path: Path, strict: bool) -> tuple[MotorLimits | None, str]:
    """(limits, note): the robot file's [limits]; without them, None and a note that
    names the missing keys (an error under ``strict``)."""
    try:
        return load_limits(path), ""
    except RobotDescriptionError as exc:
        if strict:
            raise
        return None, f"deltagen: note: feasibility not checked: {exc}"


def _lines(what: str, limits: MotorLimits, t, qd, tau) -> list[str]:
    return [f"deltagen: warning: {what}: {e.sentence()}"
            for e in violations(limits, t, qd, tau)]


def reference_excess(plant_model: ModuleType, p_plant, ref, limits: MotorLimits) -> list[str]:
    """The reference's speed and the torque the true plant needs to follow it."""
    tau = plant_model.inverse_dynamics(p_plant, ref.q, ref.qd, ref.qdd)
    return _lines("the reference trajectory exceeds the motor limits", limits, ref.t,
                  ref.qd, tau)


def tracking_excess(res, limits: MotorLimits) -> list[str]:
    """The reference, then each controller's command and the plant's speed, of a
    ``run_tracking`` result."""
    plant = generated_model(res.plant_model)
    robot = res.setup.robot
    p_plant = replace(robot, m_payload=robot.m_payload + res.setup.payload_error).as_tuple()
    lines = reference_excess(plant, p_plant, res.refs.now, limits)
    qd = np.gradient(res.q, res.t, axis=1)
    for b, kind in enumerate(res.setup.kinds):
        lines += _lines(f"controller {kind} (its command, the plant's speed)", limits, res.t, qd[b],
                        res.tau[b])
    return lines


def task_excess(res, limits: MotorLimits, model: ModuleType | None = None) -> list[str]:
    """Each task-space case's joint speed and needed torque (finite differences of q)."""
    model = model or generated_model("delta_model")
    p = res.sim.robot.as_tuple()
    qd = np.gradient(res.q, res.t, axis=1)
    qdd = np.gradient(qd, res.t, axis=1)
    lines = []
    for b, case in enumerate(res.cases):
        ok = np.all(np.isfinite(res.q[b]), axis=1)
        if not np.any(ok):
            continue
        tau = model.inverse_dynamics(p, res.q[b][ok], qd[b][ok], qdd[b][ok])
        lines += _lines(f"task-space case {case.law} (joint speed, needed torque)", limits,
                        res.t[ok], qd[b][ok], tau)
    return lines


def planned_reference_excess(setup, limits: MotorLimits) -> list[str]:
    """The reference check of ``tracking_excess`` before any simulation: the
    benchmark cycle of ``setup`` (a ``TrackingSetup``) as ``run_tracking`` builds it."""
    from .experiments import CONTROLLER_MODEL, benchmark_cycle, default_plant_model
    from .trajectories import joint_reference, pick_and_place

    ctrl = generated_model(CONTROLLER_MODEL)
    pp, _ = benchmark_cycle(ctrl, setup.robot, setup.cycle_time)
    dt = setup.plant.dt
    t = np.arange(int(round(setup.cycles * setup.cycle_time / dt)) + 1) * dt
    ref = joint_reference(ctrl, setup.robot.as_tuple(), pick_and_place(pp), t)
    robot = setup.robot
    p_plant = replace(robot, m_payload=robot.m_payload + setup.payload_error).as_tuple()
    return reference_excess(generated_model(setup.plant_model or default_plant_model()),
                            p_plant, ref, limits)
