"""Time-optimal rest-to-rest motion over a free path: an optimal-control problem
solved by CasADi and IPOPT on the models' CasADi Functions.

Between the pick point P and the place point Q (leg length L = |Q - P|, along w)
the plate height above the line PQ is h = n . (X - P), with n the upward unit
normal of w in the vertical plane, and its progress d = w . (X - P).  The
clearance rule of the rating cycle: wherever d lies in [r_c, L - r_c] the plate is
at least H (25 mm) above the line (r_c = H / 2, the corner radius of the fixed
path, so that the fixed path is one of the admissible ones).  The leg is split in
three phases of free durations T_1, T_2, T_3 (d <= r_c; h >= H; d >= L - r_c) with
d = r_c and d = L - r_c at the two phase joints; every node of a phase obeys its
rule (paths that dip back under the clearance after passing it are excluded).

Decision variables per phase: joint states q_k, qd_k at nodes and a joint
acceleration qdd_k constant on each interval (step h_p = T_p / N_p), so
    q_{k+1} = q_k + h qd_k + h^2 qdd_k / 2,  qd_{k+1} = qd_k + h qdd_k
integrate exactly.  tau = inverse_dynamics(q, qd, qdd) (the model's CasADi
Function, derivatives by CasADi's AD) is held to |tau_j| <= tau_max_j at the
start, middle and end of every interval, |qd_j| <= qd_max_j at every node, and
q_0 = ik(P), q_N = ik(Q), qd_0 = qd_N = 0.  Objective: T_1 + T_2 + T_3.
The start is the fixed-path optimum, resampled.  IPOPT runs with exact constraint
Jacobians and a limited-memory (L-BFGS) Hessian (on the RL5 the same optimum, to
1e-6, in half the time of the exact Hessian); where that does not converge within
``max_iter`` iterations, the exact Hessian goes on from its last iterate.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import ModuleType

import casadi as ca
import numpy as np

from ..description.limits import MotorLimits
from .path import PlatePath
from .topp import Profile
from .trajectory import sample_leg

#: Intervals of the three phases of a leg (rise, across, descent).
PHASE_INTERVALS = (16, 48, 16)


@dataclass(frozen=True)
class Clearance:
    """The clearance rule: pick, place (m, 3), height H (m) and corner radius r_c (m)."""

    pick: np.ndarray
    place: np.ndarray
    height: float = 0.025
    corner: float = 0.0125

    def frame(self):
        """(w, n, L): unit direction P -> Q, upward normal in the vertical plane, length."""
        w = np.asarray(self.place, float) - np.asarray(self.pick, float)
        length = float(np.linalg.norm(w))
        w = w / length
        n = np.array([0.0, 0.0, 1.0]) - w[2] * w
        if np.linalg.norm(n) < 1e-6:
            raise ValueError("pick and place lie on one vertical: the clearance rule needs a "
                             "horizontal component of the move")
        return w, n / np.linalg.norm(n), length


def clearance_shortfall(clearance: Clearance, x: np.ndarray) -> tuple[float, float]:
    """(shortfall, d): how far (m) the plate points x (N, 3) come below the clearance
    height where the rule applies, and the progress d (m) where they come lowest;
    (0, nan) when they keep it."""
    w, n, length = clearance.frame()
    rel = np.asarray(x) - clearance.pick
    d, h = rel @ w, rel @ n
    inside = (d >= clearance.corner) & (d <= length - clearance.corner)
    if not np.any(inside) or np.min(h[inside]) >= clearance.height - 1e-9:
        return 0.0, float("nan")
    k = int(np.argmin(np.where(inside, h, np.inf)))
    return float(clearance.height - h[k]), float(d[k])


@dataclass(frozen=True)
class LegSolution:
    """One leg: phase durations (3,), node times t (N+1,), q, qd (N+1, 3), qdd (N, 3),
    IPOPT's return status and iterations."""

    durations: np.ndarray
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    status: str
    iterations: int

    @property
    def time(self) -> float:
        return float(np.sum(self.durations))


def _phase_guess(model, p, path: PlatePath, prof: Profile, splits, counts):
    """Nodes of the fixed-path optimum, uniform in time within each phase; the
    phases end where the path leaves its first corner and enters its last."""
    t_split = [0.0, *np.interp(splits, prof.s, prof.t), prof.time]
    t = np.concatenate([np.linspace(t_split[k], t_split[k + 1], n + 1)[:-1]
                        for k, n in enumerate(counts)] + [[prof.time]])
    _, q, qd, qdd = sample_leg(model, p, path, prof, t)
    return np.diff(t_split), q, qd, qdd[:-1]


def _dynamics(opti, inv_dyn, pv, states, hh, limits: MotorLimits) -> None:
    """Exact integration of the piecewise-constant q-ddot, |tau| <= tau_max at the start,
    middle and end of every interval, |q-dot| <= qd_max at every node."""
    Q, QD, QDD, QDn = states
    n = QDD.shape[1]
    vref = ca.repmat(ca.DM(limits.qd_max), 1, n)
    opti.subject_to(Q[:, 1:] == Q[:, :-1] + hh * QD[:, :-1] + 0.5 * hh ** 2 * QDD)
    opti.subject_to(QDn[:, 1:] == QDn[:, :-1] + hh * QDD / vref)
    tscale = ca.repmat(ca.DM(1.0 / np.asarray(limits.tau_max)), 1, n)
    mapped = inv_dyn.map(n)
    for qa, qda in ((Q[:, :-1], QD[:, :-1]), (Q[:, 1:], QD[:, 1:]),
                    (Q[:, :-1] + 0.5 * hh * QD[:, :-1] + 0.125 * hh ** 2 * QDD,
                     QD[:, :-1] + 0.5 * hh * QDD)):
        opti.subject_to(opti.bounded(-1.0, tscale * mapped(pv, qa, qda, QDD)[0], 1.0))
    opti.subject_to(opti.bounded(-1.0, QDn, 1.0))


def _clearance_rule(opti, fk, pv, Q, clearance: Clearance, counts) -> None:
    """The three phases' rules on the plate at every node (module doc), and the box
    d in [-L/2, 1.5 L], h in [-H, L] around the line."""
    w, nrm, length = clearance.frame()
    r_c, height = clearance.corner, clearance.height
    n = Q.shape[1]
    x = fk.map(n)(pv, Q)[0] - ca.repmat(ca.DM(clearance.pick), 1, n)
    d, up = ca.mtimes(ca.DM(w).T, x), ca.mtimes(ca.DM(nrm).T, x)
    k1, k2 = counts[0], counts[0] + counts[1]
    opti.subject_to(d[:k1 + 1] <= r_c)
    opti.subject_to(d[k1] == r_c)
    opti.subject_to(up[k1:k2 + 1] >= height)
    opti.subject_to(d[k2] == length - r_c)
    opti.subject_to(d[k2:] >= length - r_c)
    opti.subject_to(opti.bounded(-length / 2, d, 1.5 * length))
    opti.subject_to(opti.bounded(-height, up, length))


def solve_leg(functions: dict, model: ModuleType, p, clearance: Clearance,
              path: PlatePath, prof: Profile, limits: MotorLimits,
              counts=PHASE_INTERVALS, max_iter: int = 200) -> LegSolution:
    """The OCP of the module doc for one leg, started from the fixed-path optimum
    ``prof`` along ``path`` (which must run from clearance.pick to clearance.place)."""
    splits = (path.breaks[2], path.breaks[-3]) if len(path.pieces) == 5 else \
        _clearance_splits(model, p, path, clearance)
    dur0, q0, qd0, qdd0 = _phase_guess(model, p, path, prof, splits, counts)
    n = int(sum(counts))
    opti = ca.Opti()
    # scaled unknowns: T = t_ref Tn, qd = qd_max QDn, qdd = a_ref QDDn
    t_ref, vref = prof.time, np.asarray(limits.qd_max)
    aref = np.maximum(np.max(np.abs(qdd0), axis=0), 1e-6)
    Tn = opti.variable(3)
    QDn, QDDn = opti.variable(3, n + 1), opti.variable(3, n)
    Q = opti.variable(3, n + 1)
    T = t_ref * Tn
    QD, QDD = ca.repmat(ca.DM(vref), 1, n + 1) * QDn, ca.repmat(ca.DM(aref), 1, n) * QDDn
    h = ca.vertcat(*[T[k] / counts[k] * ca.DM.ones(counts[k]) for k in range(3)]).T
    hh = ca.repmat(h, 3, 1)
    pv = ca.DM(p)
    _dynamics(opti, functions["inverse_dynamics"], pv, (Q, QD, QDD, QDn), hh, limits)
    spread = np.ptp(q0, axis=0) + 0.5
    opti.subject_to(opti.bounded(np.min(q0, 0)[:, None] - spread[:, None], Q,
                                 np.max(q0, 0)[:, None] + spread[:, None]))
    _clearance_rule(opti, functions["fk"], pv, Q, clearance, counts)
    opti.subject_to(Q[:, 0] == q0[0])
    opti.subject_to(Q[:, n] == q0[-1])
    opti.subject_to(QDn[:, 0] == 0)
    opti.subject_to(QDn[:, n] == 0)
    opti.subject_to(Tn >= 1e-3)
    opti.minimize(ca.sum1(Tn))
    for var, val in ((Tn, dur0 / t_ref), (Q, q0.T), (QDn, (qd0 / vref).T),
                     (QDDn, (qdd0 / aref).T)):
        opti.set_initial(var, val)
    iterations = 0
    for hessian in ("limited-memory", "exact"):
        opti.solver("ipopt", {"print_time": False, "expand": False, "show_eval_warnings": False},
                    {"print_level": 0, "sb": "yes", "max_iter": max_iter, "tol": 1e-8,
                     "hessian_approximation": hessian})
        get, stats = _solve(opti)
        iterations += int(stats["iter_count"])
        if stats["return_status"] == "Solve_Succeeded":
            break
        for var in (Tn, Q, QDn, QDDn):   # go on from there with the exact Hessian
            opti.set_initial(var, get(var))
    durations = t_ref * np.asarray(get(Tn)).reshape(3)
    hs = np.concatenate([np.full(c, durations[k] / c) for k, c in enumerate(counts)])
    return LegSolution(durations, np.concatenate([[0.0], np.cumsum(hs)]),
                       np.asarray(get(Q)).T, vref * np.asarray(get(QDn)).T,
                       aref * np.asarray(get(QDDn)).T, str(stats["return_status"]), iterations)


def _solve(opti):
    """(value getter, stats) of IPOPT's result; a run that ends without converging
    raises in CasADi, and its last iterate and status are returned instead."""
    try:
        sol = opti.solve()
        return sol.value, sol.stats()
    except RuntimeError:
        return opti.debug.value, opti.debug.stats()


def _clearance_splits(model, p, path: PlatePath, clearance: Clearance):
    """Path coordinates where a user path first reaches d = r_c and last leaves
    d = L - r_c (the phase joints of its guess)."""
    w, _, length = clearance.frame()
    s = np.linspace(0.0, path.length, 2001)
    d = (path.evaluate(s)[0] - clearance.pick) @ w
    first = int(np.argmax(d >= clearance.corner))
    last = int(s.size - 1 - np.argmax(d[::-1] <= length - clearance.corner))
    return s[first], s[max(last, first)]


def sample_solution(model: ModuleType, p, sol: LegSolution, t: np.ndarray):
    """(x, q, qd, qdd) at times t of the piecewise-constant-acceleration solution."""
    t = np.clip(t, 0.0, sol.t[-1])
    i = np.clip(np.searchsorted(sol.t, t, side="right") - 1, 0, sol.qdd.shape[0] - 1)
    tau = (t - sol.t[i])[:, None]
    qdd = sol.qdd[i]
    qd = sol.qd[i] + tau * qdd
    q = sol.q[i] + tau * sol.qd[i] + 0.5 * tau ** 2 * qdd
    return model.fk(p, q), q, qd, qdd
