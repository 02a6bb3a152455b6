"""Derivative kernels (CasADi AD, deltagen.lowering.derivatives) and the CasADi export.

* inverse_dynamics_derivatives against central differences of the emitted
  inverse_dynamics, its d/dq-ddot block against mass_matrix;
* forward_dynamics_derivatives against central differences of the emitted
  forward_dynamics, its d/dtau block against M^-1, and the implicit-function
  relation d q-ddot/d(q, q-dot) = -M^-1 d tau/d(q, q-dot);
* the C library against NumPy; NaN and the base kernel's status where fk fails;
* export_casadi writes Functions that load and evaluate to the kernels;
* the single-precision deltaf_ flavour of the derivative, force and regressor
  kernels stays within the float bound of the other deltaf_ kernels.
"""

from __future__ import annotations

import ctypes

import casadi as ca
import numpy as np
import pytest

import reference as ref
from conftest import ROBOT_BY_NAME, ROBOTS, DeltaParams, sample_states
from deltagen.lowering import derivatives, models
from deltagen.specs import kernels

N = 40
SEED = 8080
H = 1e-4




def fd_blocks(fun, p, args):
    """(3, n, 3, 3): [k][:, i, j] = d fun_i / d args[k]_j by central differences
    with one Richardson step (truncation O(H^4) ~ 1e-16, rounding ~1e-12 relative)."""
    blocks = []
    for k in range(3):
        cols = []
        for j in range(3):
            def shifted(v, k=k):
                a = list(args)
                a[k] = v
                return fun(p, *a)
            cols.append(ref.central_diff(shifted, args[k], np.eye(3)[j], H))
        blocks.append(np.stack(cols, axis=-1))
    return np.stack(blocks)


def rel(a, b):
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def test_inverse_dynamics_derivatives(both_models, robot):
    """Against FD: 1e-8 of the block's size (measured 2e-10); d/dq-ddot = M to 1e-13."""
    prefix, mod = both_models.prefix, both_models.module
    name, p = robot
    q, x, qd, qdd = sample_states(mod, p, N, SEED)
    d = mod.inverse_dynamics_derivatives(p, q, qd, qdd)
    assert d.shape == (N, 3, 3, 3)
    fd = fd_blocks(mod.inverse_dynamics, p, (q, qd, qdd))
    for k in range(3):
        err = rel(d[:, k], fd[k])
        assert err < 1e-8, f"{prefix} {name}: block {k} off by {err:.2e}"
    assert rel(d[:, 2], mod.mass_matrix(p, q, x)) < 1e-13


def test_forward_dynamics_derivatives(both_models, robot):
    """Against FD, 1e-8 (measured 2.1e-10 over all robots); d/dtau = M^-1 and
    d q-ddot/d(q, q-dot) = -M^-1 d tau/d(q, q-dot) at q-ddot = FD(tau), both 1e-10."""
    prefix, mod = both_models.prefix, both_models.module
    name, p = robot
    q, x, qd, qdd = sample_states(mod, p, N, SEED + 1)
    tau = mod.inverse_dynamics(p, q, qd, qdd)
    d = mod.forward_dynamics_derivatives(p, q, qd, tau)
    fd = fd_blocks(mod.forward_dynamics, p, (q, qd, tau))
    for k in range(3):
        err = rel(d[:, k], fd[k])
        assert err < 1e-8, f"{prefix} {name}: block {k} off by {err:.2e}"
    minv = np.linalg.inv(mod.mass_matrix(p, q, x))
    assert rel(d[:, 2], minv) < 1e-10
    dtau = mod.inverse_dynamics_derivatives(p, q, qd, mod.forward_dynamics(p, q, qd, tau))
    for k in range(2):
        assert rel(d[:, k], -minv @ dtau[:, k]) < 1e-10, f"{prefix} {name}: block {k}"


def test_derivatives_fail_like_their_base(both_models):
    """Where fk fails (arm 2 folded in) the derivatives are NaN with UNREACHABLE."""
    mod = both_models.module
    p = ROBOT_BY_NAME["autonox_rl5"]
    q = np.array([0.0, np.pi, 0.0])
    for fn in (mod.inverse_dynamics_derivatives_with_status,
               mod.forward_dynamics_derivatives_with_status):
        out, status = fn(p, q, np.zeros(3), np.zeros(3))
        assert np.all(np.isnan(out)) and int(status) == mod.UNREACHABLE


@pytest.mark.parametrize("kernel", ["inverse_dynamics_derivatives",
                                    "forward_dynamics_derivatives"])
def test_c_library_matches_numpy(both_models, c_library, kernel):
    """delta{,_rod}_*_derivatives in C against NumPy, 1e-12 of the output's size."""
    prefix, mod = both_models.prefix, both_models.module
    fn = getattr(c_library, f"{prefix}_{kernel}")
    dbl = ctypes.POINTER(ctypes.c_double)
    fn.argtypes = [ctypes.POINTER(DeltaParams), dbl, dbl, dbl, dbl]
    fn.restype = ctypes.c_int
    p = ROBOT_BY_NAME["irb360_like"]
    q, _, qd, qdd = sample_states(mod, p, 5, SEED + 2)
    for k in range(5):
        ins = [np.ascontiguousarray(a[k]) for a in (q, qd, qdd)]
        out = np.full(27, 12345.0)
        status = fn(ctypes.byref(DeltaParams(*p)), *[a.ctypes.data_as(dbl) for a in ins],
                    out.ctypes.data_as(dbl))
        want = getattr(mod, kernel)(p, *ins)
        assert status == 0
        np.testing.assert_allclose(out.reshape(3, 3, 3), want, rtol=0,
                                   atol=1e-12 * np.max(np.abs(want)))


def test_exported_casadi_functions_load_and_evaluate(model, tmp_path):
    """export_casadi writes one Function per kernel; a loaded one gives the NumPy
    kernel's values, and CasADi differentiates it into the derivative kernel."""
    paths = models.export_casadi(["lumped"], tmp_path)
    names = {path.stem for path in paths}
    want = {f"delta_{k.name}" for k in kernels.LUMPED_KERNELS}
    assert want <= names and "delta_inverse_dynamics_derivatives" in names
    fun = ca.Function.load(str(tmp_path / "delta_inverse_dynamics.casadi"))
    p = ROBOT_BY_NAME["autonox_rl5"]
    q, _, qd, qdd = sample_states(model, p, 3, SEED + 3)
    for k in range(3):
        tau, _ = fun(p, q[k], qd[k], qdd[k])
        np.testing.assert_allclose(np.array(tau).ravel(), model.inverse_dynamics(p, q[k], qd[k],
                                                                                 qdd[k]),
                                   rtol=1e-13, atol=1e-13)
    sym = [ca.SX.sym(n, m) for n, m in (("p", 12), ("q", 3), ("qd", 3), ("qdd", 3))]
    jac = ca.Function("j", sym, [ca.jacobian(fun(*sym)[0], sym[1])])
    got = np.array(jac(p, q[0], qd[0], qdd[0]))
    want = model.inverse_dynamics_derivatives(p, q[0], qd[0], qdd[0])[0]
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * np.max(np.abs(want)))


def test_export_names_unknown_models(tmp_path):
    with pytest.raises(ValueError, match="unknown model.*'rigid'"):
        models.export_casadi(["rigid"], tmp_path)


def test_cli_export(tmp_path):
    """`deltagen export-casadi` writes the Functions of the named models."""
    import subprocess
    import sys

    res = subprocess.run([sys.executable, "-m", "deltagen", "export-casadi", "--models", "rod",
                          "--out", str(tmp_path)], check=True, capture_output=True, text=True)
    assert "CasADi Functions" in res.stdout
    files = sorted(p.name for p in tmp_path.glob("*.casadi"))
    assert "delta_rod_forearm_force.casadi" in files and len(files) >= 16


class FloatParams(ctypes.Structure):
    """struct deltaf_params: the twelve parameters as float, conventions order."""
    _fields_ = [(name, ctypes.c_float) for name in ref.PARAM_NAMES]


@pytest.mark.parametrize("kernel,size,last", [
    ("inverse_dynamics_derivatives", 27, "qdd"), ("forward_dynamics_derivatives", 27, "tau"),
    ("forearm_force", 3, "qdd"), ("regressor", 9, "qdd")])
def test_single_precision_flavour(model, c_library, kernel, size, last):
    """The deltaf_ flavour of these kernels against the double NumPy kernels on
    every canonical robot, on the sampled states with mu1 mu2^2 >= 2e-2 (twice
    the float kernels' round-off threshold; closer, float refuses by design):
    within 1e-4 of each output's scale (measured <= 1.9e-6)."""
    fn = getattr(c_library, f"deltaf_{kernel}_batch")
    ptr = ctypes.c_void_p
    fn.restype = ctypes.c_int
    worst = 0.0
    for name, p in ROBOTS:
        q, x, qd, qdd = sample_states(model, p, 30, SEED + 4)
        mu = model.singularity_measures(p, q, x)
        far = mu[:, 0] * mu[:, 1] ** 2 >= 2e-2
        assert far.sum() >= 10, (name, int(far.sum()))
        q, qd, qdd = q[far], qd[far], qdd[far]
        third = model.inverse_dynamics(p, q, qd, qdd) if last == "tau" else qdd
        want = getattr(model, kernel)(p, q, qd, third).reshape(len(q), -1)
        ins = [np.ascontiguousarray(a, dtype=np.float32) for a in (q, qd, third)]
        out = np.full((len(q), size), 12345.0, dtype=np.float32)
        status = fn(ctypes.byref(FloatParams(*p)), ctypes.c_size_t(len(q)),
                    *[ptr(a.ctypes.data) for a in ins], ptr(out.ctypes.data))
        assert status == 0, f"{kernel} {name}: status {status}"
        err = np.max(np.abs(out - want) / np.max(np.abs(want), axis=-1, keepdims=True))
        worst = max(worst, float(err))
    print(f"deltaf_{kernel}: worst {worst:.1e}")
    assert worst < 1e-4
