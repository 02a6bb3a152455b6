"""The thesis's robustness analysis (Rodriguez 2012, sections 3.2.2, 3.2.4,
3.3.2, 3.3.4) next to simulation.

With the estimates of ``task_space``, the closed loop on a target moving at
constant velocity alpha is, with K' frozen at the current state,

    e-dot = (I - K' D_c) alpha - K' K_p D_c e - K' K_i D_c sigma,  sigma-dot = e

where K' = J_x(theta) J^_theta(x) (Cartesian) or
K' = J_s(x) J_x(theta) J^_theta(x) J^_s^-1(x) (sensor space, the thesis's
(3.17) with K'' = J_x J^_theta).  Hence:

* P:  stable if K' K_p D_c is positive definite (the thesis; read as
  "symmetric part positive definite", sufficient), exactly when every
  eigenvalue of K' K_p D_c has a positive real part, and at the sampling
  period dt when the spectral radius of I - dt K' K_p D_c is below 1.
  Steady-state error e = (K' K_p D_c)^-1 (I - K' D_c) alpha.
* PI: stable if [[0, I], [-K' K_i D_c, -K' K_p D_c]] is Hurwitz (the
  thesis); sampled: [[I, dt I], [-dt K' K_i D_c, I - dt K' K_p D_c]] Schur.
  Steady-state error 0.

The prediction is a steady state.  Without the target's motion the frozen loop
is e-dot = A e (A = -K' K_p D_c), or (sigma, e)-dot = A (sigma, e) with the PI
block A, so after a time t at most ||exp(A t)|| (spectral norm; for PI the
block that maps the initial e to e(t)) of the initial error is left; ``compare``
reports that share beside the errors.  It covers what eigenvalues alone do not:
repeated eigenvalues (critical damping, as for the documented PI gains,
K_p^2 = 4 K_i) and a non-normal K'.

alpha is x-dot_d in the thesis frame (m/s) or s-dot_d = J_s x-dot_d (px/s).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..checking.runtime import generated_model
from .task_space import (Estimates, TaskCase, TaskGains, TaskResult, TaskSim,
                         sensor_jacobian_thesis)


def k_prime(sim: TaskSim, case: TaskCase, q, x) -> np.ndarray:
    """K' (3, 3) of ``case`` at the true state (q, x)."""
    model, fr = generated_model("delta_model"), sim.frame
    p, p_hat = sim.robot.as_tuple(), (case.est.robot or sim.robot).as_tuple()
    x_enc = model.fk(p_hat, q)
    kk = fr.j_x(model, p, q, x) @ fr.j_theta(model, p_hat, q, x_enc)
    if case.law.endswith("sensor"):
        cam_hat = case.est.camera or sim.camera
        js = sensor_jacobian_thesis(sim.camera, fr, x)
        kk = js @ kk @ np.linalg.inv(sensor_jacobian_thesis(cam_hat, fr, x_enc))
    return kk


def alpha(sim: TaskSim, case: TaskCase, t: float) -> np.ndarray:
    """The target's constant velocity in the task coordinates of ``case``."""
    xd, vd, _ = sim.target.evaluate(np.array(t))
    if case.law.endswith("sensor"):
        return sim.camera.jacobian(xd) @ vd
    return sim.frame.to_thesis(vd)


@dataclass(frozen=True)
class Analysis:
    """Conditions and prediction of one case (see the module docstring)."""

    thesis_condition: bool
    eigen_condition: bool
    sampled_condition: bool
    predicted: np.ndarray
    loop: np.ndarray   # A of the frozen continuous loop (3x3 for P, 6x6 for PI)

    def transient(self, t: float) -> float:
        """||exp(A t)||_2 restricted to the error: the largest share of an initial
        error still present after t seconds without the target's motion."""
        return float(np.linalg.norm(expm(self.loop * t)[-3:, -3:], 2))


def expm(a: np.ndarray) -> np.ndarray:
    """exp(a) by scaling and squaring of a degree-16 Taylor series (numpy only):
    with a / 2^k of norm <= 1/2 the series' remainder is below 1e-22."""
    k = max(0, int(np.ceil(np.log2(max(np.linalg.norm(a, 1), 1e-300) / 0.5))))
    b = a / 2.0 ** k
    term, out = np.eye(a.shape[0]), np.eye(a.shape[0])
    for n in range(1, 17):
        term = term @ b / n
        out = out + term
    for _ in range(k):
        out = out @ out
    return out


def analyse(sim: TaskSim, case: TaskCase, kk: np.ndarray, a: np.ndarray) -> Analysis:
    """Conditions for K' = kk and the predicted steady-state error for alpha = a."""
    kp, d = np.diag(case.gains.kp), np.diag(case.est.d_c)
    a_p = kk @ kp @ d
    eye = np.eye(3)
    if case.law.startswith("pi"):
        a_i = kk @ np.diag(case.gains.ki) @ d
        cont = np.block([[np.zeros((3, 3)), eye], [-a_i, -a_p]])
        disc = np.block([[eye, sim.dt * eye], [-sim.dt * a_i, eye - sim.dt * a_p]])
        hurwitz = bool(np.all(np.linalg.eigvals(cont).real < 0))
        return Analysis(hurwitz, hurwitz, bool(np.max(np.abs(np.linalg.eigvals(disc))) < 1),
                        np.zeros(3), cont)
    sym_pd = bool(np.all(np.linalg.eigvalsh(0.5 * (a_p + a_p.T)) > 0))
    eig_pos = bool(np.all(np.linalg.eigvals(a_p).real > 0))
    sampled = bool(np.max(np.abs(np.linalg.eigvals(eye - sim.dt * a_p))) < 1)
    try:
        pred = np.linalg.solve(a_p, (eye - kk @ d) @ a)
    except np.linalg.LinAlgError:  # K_p or D_c singular: no feedback, no steady state
        pred = np.full(3, np.inf)
    return Analysis(sym_pd, eig_pos, sampled, pred, -a_p)


def compare(result: TaskResult, tail: float = 0.1, samples: int = 5) -> list[dict]:
    """Prediction next to simulation for every case of a run, both averaged over
    the last ``tail`` of the run (the prediction at ``samples`` states there,
    with K' and alpha of each state).  Conditions at the last state (the last
    one before divergence).  Errors in mm (Cartesian, thesis frame) or px.
    "transient": ``Analysis.transient`` where the averaging starts, the largest
    share of the start error the loop can still hold there; a prediction
    compares with the simulation only where it is small."""
    sim, rows = result.sim, []
    k0 = int((1.0 - tail) * result.t.size)
    for b, case in enumerate(result.cases):
        good = np.flatnonzero(np.isfinite(result.q[b, :, 0]))
        ks = np.unique(np.linspace(max(k0, good[0]) if result.alive[b] else good[-1],
                                   good[-1], samples).astype(int))
        ans = [analyse(sim, case, k_prime(sim, case, result.q[b, k], result.x[b, k]),
                       alpha(sim, case, result.t[k])) for k in ks]
        last = ans[-1]
        scale = 1.0 if case.law.endswith("sensor") else 1e3
        pred = np.mean([a.predicted for a in ans], axis=0) * scale
        if not (last.eigen_condition and last.sampled_condition):
            pred = np.full(3, np.inf)
        sim_e = np.mean(result.e[b, k0:], axis=0) * scale if result.alive[b] else np.full(3, np.nan)
        transient = last.transient(result.t[k0] - result.t[0]) if last.eigen_condition else 1.0
        rows.append({"law": case.law, "case": case.label, "thesis": last.thesis_condition,
                     "eigen": last.eigen_condition, "sampled": last.sampled_condition,
                     "predicted": pred, "simulated": sim_e,
                     "diverged": not bool(result.alive[b]), "transient": transient,
                     "unit": "px" if case.law.endswith("sensor") else "mm"})
    return rows


def format_rows(rows: list[dict]) -> str:
    """The comparison as a Markdown table."""
    def vec(v, unit):
        if np.any(np.isinf(v)):
            return "unstable"
        if np.any(np.isnan(v)):
            return "diverged"
        return "(" + ", ".join(f"{c:+.3f}" for c in v) + ") " + unit

    def yes(b):
        return "yes" if b else "**no**"

    def left(r):
        if r["diverged"] or not r["eigen"]:
            return "-"
        return f"{100 * r['transient']:.2g} %" + (" **not settled**" if r["transient"] > 0.01 else "")

    out = ["| law | case | thesis cond. | eig. cond. | 1 kHz cond. | predicted e | simulated e | "
           "transient left |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['law']} | {r['case']} | {yes(r['thesis'])} | {yes(r['eigen'])} | "
                   f"{yes(r['sampled'])} | {vec(r['predicted'], r['unit'])} | "
                   f"{vec(r['simulated'], r['unit'])} | {left(r)} |")
    return "\n".join(out)


def sweep_cases(sim: TaskSim, laws=("p-cart", "pi-cart", "p-sensor", "pi-sensor")) -> list[TaskCase]:
    """The documented sweep (docs/control.md): exact estimates, D_c scale errors, parameter errors
    (l_a +8 %, l_b -5 %, r_a +5 %), both, a camera model 10 % off (sensor
    laws), a camera model turned by 35 degrees with an anisotropic D_c (sensor
    laws: breaks the thesis's symmetric-part condition, not the eigenvalue
    one), and cases that break the conditions: a D_c entry of the wrong sign,
    and gains that the 1 kHz loop cannot follow."""
    r = sim.robot
    wrong = replace(r, l_a=1.08 * r.l_a, l_b=0.95 * r.l_b, r_a=1.05 * r.r_a)
    cam = sim.camera
    cam_hat = replace(cam, focal=0.9 * cam.focal, baseline=1.05 * cam.baseline)
    cam_yaw = replace(cam, yaw=cam.yaw + np.radians(35.0))
    cases: list[TaskCase] = []
    for law in laws:
        sensor = law.endswith("sensor")
        gains = TaskGains(kp=(10.0,) * 3, ki=(25.0,) * 3)
        off = (4.0, -3.0, 2.0) if sensor else (0.005, -0.003, 0.002)
        variants = [("exact", Estimates()),
                    ("D_c = (1.2, 0.8, 1.0), offset", Estimates((1.2, 0.8, 1.0), off)),
                    ("D_c = 0.5 I", Estimates((0.5, 0.5, 0.5))),
                    ("wrong l_a, l_b, r_a", Estimates(robot=wrong)),
                    ("D_c = (1.2, 0.8, 1.0) + wrong params", Estimates((1.2, 0.8, 1.0), off, wrong)),
                    ("D_c = (1, 1, -0.3)", Estimates((1.0, 1.0, -0.3)))]
        if sensor:
            variants.insert(4, ("camera f -10 %, b +5 %", Estimates(camera=cam_hat)))
            variants.insert(6, ("camera yaw 35 deg, D_c = (0.25, 4, 0.25)",
                                Estimates((0.25, 4.0, 0.25), camera=cam_yaw)))
        for label, est in variants:
            cases.append(TaskCase(law, gains, est, label))
        fast = TaskGains(kp=(900.0,) * 3, ki=(1.0e4,) * 3)
        cases.append(TaskCase(law, fast, Estimates((2.5, 2.5, 2.5)), "K_p = 900/s, D_c = 2.5 I"))
    return cases
