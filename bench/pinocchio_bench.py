"""Contender (f): Pinocchio's constrained forward dynamics on the rod-model Delta.

``deltagen.peers.pinocchio_model`` builds the rod model's bodies as a tree with
three 3-D point constraints; ``pinocchio.constraintDynamics`` solves them.  On
the same seeded states (bench/states.py, drawn with the rod model), before
anything is timed, its q-ddot must agree with ``delta_rod_forward_dynamics``
to 1e-9 relative (both are exact for the same bodies: round-off only).

Timed from Python, interleaved over repetitions (the order rotates), each
contender warmed up on every state first: one ``pinocchio.constraintDynamics``
call per state (its arguments prepared beforehand, including the closed
configuration -- forearm angles and rates -- that the emitted kernel computes
itself), one ctypes call of ``delta_rod_forward_dynamics`` per state (the
same kind of Python-to-compiled call), and ``delta_rod_forward_dynamics_batch``
over all states in one call (ns per state).  Without the ``pin`` package the
section says so and the bench goes on.
"""

from __future__ import annotations

import ctypes
import time

import numpy as np

from . import build, states
from .ctiming import Spread

AGREEMENT = 1e-9
STATES = 500


def _library(work, opt: str) -> ctypes.CDLL:
    lib = work / "librod.so"
    build.run([build.compiler(), *build.flags(opt), "-fPIC", "-shared",
               str(build.GENERATED_C / "delta_rod_model.c"), "-o", str(lib), "-lm"])
    return ctypes.CDLL(str(lib))


def _prepared(peer, rod, s: states.States):
    """Per state: Pinocchio's (q, v, torque) and the emitted kernel's own q-ddot."""
    from deltagen.peers import pinocchio_model

    args, want = [], []
    for i in range(s.n):
        xd = rod.jacobian(s.p, s.q[i], s.x[i]) @ s.qd[i]
        qpin, v = pinocchio_model.closed_state(peer, s.p, s.q[i], s.qd[i], s.x[i], xd)
        torque = np.zeros(peer.model.nv)
        torque[list(peer.arm_v)] = s.tau[i]
        args.append((qpin, v, torque))
        want.append(rod.forward_dynamics(s.p, s.q[i], s.qd[i], s.tau[i]))
    return args, np.array(want)


def _timers(pin, peer, lib, s: states.States, args):
    dbl = ctypes.POINTER(ctypes.c_double)
    fd, batch = lib.delta_rod_forward_dynamics, lib.delta_rod_forward_dynamics_batch
    params = (ctypes.c_double * 12)(*s.p)
    q, qd, tau = (np.ascontiguousarray(a) for a in (s.q, s.qd, s.tau))
    out = np.zeros((s.n, 3))
    rows = [tuple(a[i].ctypes.data_as(dbl) for a in (q, qd, tau, out)) for i in range(s.n)]
    whole = [a.ctypes.data_as(dbl) for a in (q, qd, tau, out)]
    model, data, cm, cd = peer.model, peer.data, peer.constraints, peer.constraint_data

    def pinocchio():
        for a in args:
            pin.constraintDynamics(model, data, a[0], a[1], a[2], cm, cd)

    def emitted_calls():
        for r in rows:
            fd(params, *r)

    def emitted_batch():
        batch(params, ctypes.c_size_t(s.n), *whole)

    return {"pinocchio": pinocchio, "emitted, ctypes per state": emitted_calls,
            "emitted _batch, one call": emitted_batch}, out


def measure(cfg, work, reps: int):
    """(ns per state by contender over the repetitions, worst agreement, states)."""
    import pinocchio as pin

    from deltagen.checking.runtime import generated_model
    from deltagen.peers import pinocchio_model

    rod = generated_model("delta_rod_model")
    s = states.sample(rod, cfg.robot, min(STATES, cfg.c_states), cfg.seed)
    peer = pinocchio_model.build(cfg.robot)
    args, want = _prepared(peer, rod, s)
    got = np.array([pin.constraintDynamics(peer.model, peer.data, *a, peer.constraints,
                                           peer.constraint_data)[list(peer.arm_v)] for a in args])
    worst = float(np.max(np.linalg.norm(got - want, axis=1) / np.linalg.norm(want, axis=1)))
    if not worst <= AGREEMENT:
        raise AssertionError(f"Pinocchio differs from delta_rod_forward_dynamics by {worst:.1e}")
    timers, out = _timers(pin, peer, _library(work, cfg.opt), s, args)
    ns = {name: [] for name in timers}
    for fn in timers.values():
        fn()                                   # warm-up on every state
    if not np.allclose(out, want, rtol=1e-12, atol=0.0):
        raise AssertionError("delta_rod_forward_dynamics_batch differs from the NumPy module")
    names = list(timers)
    for rep in range(reps):
        for k in range(len(names)):
            name = names[(k + rep) % len(names)]
            t0 = time.perf_counter()
            timers[name]()
            ns[name].append(1e9 * (time.perf_counter() - t0) / s.n)
    return ns, worst, s.n


def section(cfg, work, model, res) -> list[str]:
    head = ["### Pinocchio (rod model, constrained forward dynamics)", ""]
    try:
        import pinocchio as pin
    except ImportError:
        return head + ["Skipped: the `pin` package is not installed "
                       "(`pip install -e '.[bench]'` brings it)."]
    reps = max(3, cfg.py_reps * 3)
    ns, worst, n = measure(cfg, work, reps)
    base = np.asarray(ns["pinocchio"])
    lines = head + [
        f"Pinocchio {pin.__version__}, {n} states, {reps} repetitions from Python, interleaved. "
        f"Agreement before timing: worst relative q-ddot difference {worst:.1e} "
        f"(limit {AGREEMENT:.0e}). Pinocchio is handed the closed configuration (forearm "
        "angles and rates), which the emitted kernel computes itself.", "",
        "| contender | ns per state | Pinocchio ÷ contender |", "|---|---|---|"]
    for name, values in ns.items():
        ratio = Spread.of(base / np.asarray(values))
        lines.append(f"| {name} | {Spread.of(values).fmt()} | {ratio.fmt(1)} |")
    if res is not None:
        per_call = Spread.of(base / np.asarray(ns["emitted, ctypes per state"]))
        res.targets["Pinocchio constraintDynamics ÷ emitted rod forward dynamics, both "
                    "called per state from Python"] = f"{per_call.fmt(1)}× (informational)"
    return lines
