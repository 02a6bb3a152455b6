"""Round-off of the four-axis kernels: the double NumPy results against their own program
evaluated at 50 digits (truth.py), over every canonical four-axis robot.

``worst_errors`` is also the measurement behind docs/four-axis-delta.md:
``python -m pytest tests/test_delta4_accuracy.py -s`` prints it.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from conftest import DELTA4_KERNELS, FOUR_AXIS_ROBOTS, load_numpy_model, DELTA4_NUMPY_MODEL
from conftest import sample_states4
from truth import KernelTruth, angle_error, relative_error

N = 4
SEED = 515
#: The derivative kernels' programs are ~9000 operations: fewer states.
SLOW = ("inverse_dynamics_derivatives", "forward_dynamics_derivatives")
#: Bound of the kernels' worst error (4.6e-15 measured on these states, 1.4e-13 next to
#: the shaft's singularity, see the docs), far below the 1e-6 of the rotary contract.
BOUND = 1e-12


def _args(kernel, q, x, qd, qdd, tau):
    if kernel == "ik":
        return (x,)
    if kernel == "fk":
        return (q,)
    if kernel in ("inverse_dynamics", "forearm_force", "inverse_dynamics_derivatives"):
        return (q, qd, qdd)
    if kernel in ("forward_dynamics", "forward_dynamics_derivatives"):
        return (q, qd, tau)
    if kernel == "control_terms":
        return (q, qd)
    return (q, x, qd)[:DELTA4_KERNELS[kernel][0]]


@functools.lru_cache(maxsize=None)
def worst_errors() -> dict[str, float]:
    """kernel -> worst normwise relative error over robots and states."""
    model4 = load_numpy_model(DELTA4_NUMPY_MODEL, "delta4_model")
    truth = KernelTruth.of("delta4")
    worst = {}
    for kernel in DELTA4_KERNELS:
        errs = []
        for _, p4 in FOUR_AXIS_ROBOTS[: 3 if kernel in SLOW else None]:
            q, x, qd, qdd = sample_states4(p4, 1 if kernel in SLOW else N, SEED)
            tau = model4.inverse_dynamics(p4, q, qd, qdd)
            args = _args(kernel, q, x, qd, qdd, tau)
            got, status = getattr(model4, kernel + "_with_status")(p4, *args)
            for k in range(len(q)):
                want, st = truth.evaluate(kernel, p4, *(a[k] for a in args))
                assert st == 0 and status[k] == 0, (kernel, k, st, status[k])
                parts = got if isinstance(got, tuple) else (got,)
                approx = np.concatenate([np.ravel(a[k]) for a in parts])
                errs.append(angle_error(approx, want) if kernel == "ik"
                            else relative_error(approx, want))
        worst[kernel] = max(errs)
    return worst


@pytest.mark.parametrize("kernel", list(DELTA4_KERNELS))
def test_round_off_is_small(kernel):
    err = worst_errors()[kernel]
    print(f"{kernel:32s} {err:.2e}")
    assert err < BOUND, f"{kernel}: worst relative error {err:.2e}"


@pytest.mark.parametrize("distance", [1e-2, 1e-4, 2e-6])
def test_round_off_next_to_the_shaft_singularity(model4, distance):
    """The base joint |X - B_s| = distance * l_b from the plate (the SINGULAR threshold is
    1e-6 l_b): the shaft's 1/L^2 and 1/L^3 terms dominate M and its derivatives there."""
    name, p4 = FOUR_AXIS_ROBOTS[0]
    q = np.array([0.6, 0.61, 0.59, 0.3])
    x = model4.fk(p4, q)
    p = list(p4)
    p[18] = float(x[2]) + distance * p4[3]
    qd, tau = np.array([0.5, -0.3, 0.2, 1.0]), np.array([1.0, 2.0, -1.0, 0.1])
    truth = KernelTruth.of("delta4")
    for kernel, args in (("mass_matrix", (q, x)), ("coriolis", (q, x, qd)),
                         ("gravity", (q, x)), ("forward_dynamics", (q, qd, tau))):
        got, status = getattr(model4, kernel + "_with_status")(p, *args)
        want, st = truth.evaluate(kernel, p, *args)
        assert status == 0 and st == 0, kernel
        assert relative_error(got, want) < BOUND, (kernel, relative_error(got, want))
