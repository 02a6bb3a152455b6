"""Float kernels against the double kernels: the error of every deltaf_ kernel.

The truth of a float kernel at a float state is the double kernel at the same
state (the float numbers widened exactly), with x = delta_fk(q) wherever the
kernel takes x: the kernels that take (q, x) compute the quantity of the
configuration q, x being fk(q) handed in.  The float kernel gets its x from
deltaf_fk, as a float controller would.  Where the float kernel says OK the
double one is accurate to ~2e-16 K / (mu1 mu2^2) < 1e-11 (the round-off model
of docs/accuracy-float.md with its float thresholds), far below the 1e-3 to
be shown; tests/test_float_accuracy.py checks the double truth against the
50-digit reference on the reproducers.

Errors are normwise (2-norm over the output) relative to the size of the exact
output the user gets, the measure of the fuzz target (generated/fuzz/
delta_fuzz_float.h) and of docs/accuracy-float.md: |truth| for every kernel
(a sum of terms that cancel is no exception: the kernel computes it to 1e-3 of
its own size or refuses), except ik, relative to max(|q|, 1 rad) (an angle near 0
has no relative error), fk, relative to max(|x|, l_b) (a position near the
base's origin has none either), and the two kernels whose output balances the
user's input against the robot's own terms, relative to the larger of the output
and that input's share of it: forward dynamics to max(|q-ddot|, |M^-1 tau|) (at
rest tau = g gives q-ddot = 0, which has no relative error), inverse dynamics to
max(|tau|, |M q-ddot|) (a q-ddot that balances the weight gives tau = 0); per
(3, 3) block for the derivative kernels; an
output below FLOAT_FLOOR = FLT_MIN / 1e-3 is held to an absolute FLT_MIN.
"""

from __future__ import annotations

import ctypes

import numpy as np

import reference as ref

PTR = ctypes.c_void_p
#: state arguments of the kernels of every model (the batch and float tests of test_variants)
CORE_INPUTS = {
    "ik": ("x",), "fk": ("q",), "jacobian": ("q", "x"), "jacobian_inverse": ("q", "x"),
    "singularity_measures": ("q", "x"), "jdot_qdot": ("q", "x", "qd"),
    "mass_matrix": ("q", "x"), "coriolis": ("q", "x", "qd"),
    "coriolis_matrix": ("q", "x", "qd"), "gravity": ("q", "x"),
    "inverse_dynamics": ("q", "qd", "qdd"), "forward_dynamics": ("q", "qd", "tau"),
}
INPUTS = {
    **CORE_INPUTS,
    "forearm_force": ("q", "qd", "qdd"), "regressor": ("q", "qd", "qdd"),
    "inverse_dynamics_derivatives": ("q", "qd", "qdd"),
    "forward_dynamics_derivatives": ("q", "qd", "tau"),
}
SIZE = {"jacobian": 9, "jacobian_inverse": 9, "mass_matrix": 9, "coriolis_matrix": 9,
        "regressor": 9, "inverse_dynamics_derivatives": 27, "forward_dynamics_derivatives": 27}


class FloatParams(ctypes.Structure):
    """struct deltaf_params (float fields, same order as delta_params)."""
    _fields_ = [(name, ctypes.c_float) for name in ref.PARAM_NAMES]


class DoubleParams(ctypes.Structure):
    _fields_ = [(name, ctypes.c_double) for name in ref.PARAM_NAMES]


def as_float(a) -> np.ndarray:
    """a rounded to float32 and widened back (exactly) to float64."""
    return np.asarray(a, dtype=np.float32).astype(np.float64)


def call(lib, prefix: str, name: str, p, *states) -> tuple[np.ndarray, np.ndarray]:
    """PREFIX_NAME_batch over n states: (out (n, size) float64, ok (n,) bool).

    ok is where the outputs are finite: on any status but OK every output is NaN."""
    dtype = np.float64 if prefix == "delta" else np.float32
    arrays = [np.ascontiguousarray(np.asarray(s, dtype=np.float64).reshape(-1, 3), dtype=dtype)
              for s in states]
    out = np.empty((len(arrays[0]), SIZE.get(name, 3)), dtype=dtype)
    fn = lib[f"{prefix}_{name}_batch"]     # a private function object: no argtypes of others
    fn.restype = ctypes.c_int
    params = (DoubleParams if dtype == np.float64 else FloatParams)(*[float(v) for v in p])
    fn(ctypes.byref(params), ctypes.c_size_t(len(out)), *[PTR(a.ctypes.data) for a in arrays],
       PTR(out.ctypes.data))
    out = out.astype(np.float64)
    return out, np.all(np.isfinite(out), axis=1)


def _norm(a):
    return np.linalg.norm(a, axis=-1)


#: an output whose exact size is below this is held to an absolute error of FLT_MIN
FLOAT_FLOOR = float(np.finfo(np.float32).tiny) / 1e-3


def _relative(a, b, scale):
    """|a - b| / max(scale, FLOAT_FLOOR) per row."""
    return _norm(a - b) / np.maximum(scale, FLOAT_FLOOR)


def input_share(lib, name: str, p, q, u) -> np.ndarray:
    """|M^-1 tau| (forward dynamics, u = tau) or |M q-ddot| (inverse dynamics, u =
    q-ddot) per state: the double kernel with g = 0 at q-dot = 0."""
    share, _ = call(lib, "delta", name, tuple(p[:11]) + (0.0,), q, 0 * q, u)
    return _norm(share)


def error_scale(name: str, p, want: np.ndarray, share=None) -> np.ndarray:
    """The size an error of kernel ``name`` is measured against, per row of ``want``
    (``share``: ``input_share`` for forward and inverse dynamics)."""
    if share is not None:
        return np.maximum(_norm(want), share)
    if name == "ik":
        return np.maximum(_norm(want), 1.0)
    if name == "fk":
        return np.maximum(_norm(want), p[3])
    return _norm(want)


def float_errors(lib, p, q, qd, qdd) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """kernel -> (error (n,), float OK (n,), double OK (n,)) at the float-rounded states;
    tau = delta_inverse_dynamics(q, qd, qdd) rounded to float."""
    p = tuple(float(v) for v in as_float(p))
    q, qd, qdd = as_float(q), as_float(qd), as_float(qdd)
    x, _ = call(lib, "delta", "fk", p, q)
    tau = as_float(call(lib, "delta", "inverse_dynamics", p, q, qd, qdd)[0])
    xf, xf_ok = call(lib, "deltaf", "fk", p, q)
    result = {}
    for name, names in INPUTS.items():
        pool_d = dict(q=q, x=as_float(x) if name == "ik" else x, qd=qd, qdd=qdd, tau=tau)
        pool_f = dict(pool_d, x=as_float(x) if name == "ik" else xf)
        want, ok_d = call(lib, "delta", name, p, *[pool_d[k] for k in names])
        got, ok_f = call(lib, "deltaf", name, p, *[pool_f[k] for k in names])
        if name.endswith("_derivatives"):
            err = np.max([_relative(got[:, b:b + 9], want[:, b:b + 9], _norm(want[:, b:b + 9]))
                          for b in (0, 9, 18)], axis=0)
        else:
            share = (input_share(lib, name, p, q, pool_d[names[2]])
                     if name in ("forward_dynamics", "inverse_dynamics") else None)
            err = _relative(got, want, error_scale(name, p, want, share))
        if "x" in names and name != "ik":
            ok_f = ok_f & xf_ok
        result[name] = (err, ok_f, ok_d)
    return result


def cancellation_ratio(lib, p, q, qd, qdd) -> dict[str, np.ndarray]:
    """size / T of the cancellation check (docs/accuracy-float.md), 1-norms, per state:
    gravity |g| / (|dV/dq| + |J^T dV/dX|), inverse dynamics max(|tau|, |M q-ddot|) /
    (|M q-ddot| + |c| + |dV/dq| + |J^T dV/dX|), from the double kernels."""
    def n1(a):
        return np.abs(a).sum(-1)

    x, _ = call(lib, "delta", "fk", p, q)
    jac = call(lib, "delta", "jacobian", p, q, x)[0].reshape(-1, 3, 3)
    g = call(lib, "delta", "gravity", p, q, x)[0]
    c = call(lib, "delta", "coriolis", p, q, x, qd)[0]
    tau = call(lib, "delta", "inverse_dynamics", p, q, qd, qdd)[0]
    m_qdd = call(lib, "delta", "inverse_dynamics", tuple(p[:11]) + (0.0,), q, 0 * q, qdd)[0]
    m_nt, m_b, r_gb, _ = ref.lumped(p)
    dv_dq = n1(m_b * r_gb * p[11] * np.cos(q))
    jt_dv_dx = n1(m_nt * p[11] * jac[:, 2])
    return {"gravity": n1(g) / (dv_dq + jt_dv_dx),
            "inverse_dynamics": np.maximum(n1(tau), n1(m_qdd))
            / (n1(m_qdd) + n1(c) + dv_dq + jt_dv_dx)}
