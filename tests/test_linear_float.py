"""The single-precision linear kernels (deltaf_linear_, deltaf_linear_model.h).

As for the rotary deltaf_ kernels (docs/accuracy-float.md): a result with
DELTA_OK is within 1e-3 (normwise, relative; fk and ik against max(|.|, l_b)) of
the double kernel at the same float state, the (q, x) kernels getting their x from
deltaf_linear_fk as a float controller would, and the double truth from the double
fk.  States: bisected towards the fold and the reach limit, and the ordinary
sampled states, every one of which must stay OK in float.
"""

from __future__ import annotations

import ctypes
import inspect
import re

import numpy as np
import pytest

from conftest import (C_DIR, C_FLAGS, LINEAR_ROBOTS, c_compiler, compile_c,
                      linear_boundary_states, outputs_side_by_side, sample_linear_states)
from truth import KernelTruth

OK = 0
BOUND = 1e-3
NAMES = ("r_a", "r_b", "l_b", "m_plate", "m_payload", "m_forearm", "m_carriage", "r_forearm",
         "g")


class FloatLinearParams(ctypes.Structure):
    """struct deltaf_linear_params (float fields, the order of delta_linear_params)."""
    _fields_ = [(name, ctypes.c_float) for name in NAMES]


def as_float(a):
    """a rounded to float32 and widened back (exactly) to float64."""
    return np.asarray(a, dtype=np.float32).astype(np.float64)


def _specs():
    return {k.name: k for k in KernelTruth.of("linear").model.kernels}


def _float_call(lib, spec, p, *states):
    """(outputs side by side as float64, status) of deltaf_linear_NAME at one state."""
    ins = [np.ascontiguousarray(s, dtype=np.float32).reshape(-1) for s in states]
    out = np.full(spec.output_size, np.nan, dtype=np.float32)
    parts = [out[sl] for sl in spec.output_slices]
    status = lib[f"deltaf_linear_{spec.name}"](
        ctypes.byref(FloatLinearParams(*p)), *[a.ctypes.data_as(ctypes.c_void_p) for a in ins],
        *[a.ctypes.data_as(ctypes.c_void_p) for a in parts])
    return out.astype(np.float64), int(status)


def _errors(lib, model, p, qs, seed):
    """name -> list of errors of the float kernels that said OK; and how many states were
    OK in fk."""
    rng = np.random.default_rng(seed)
    specs, errors = _specs(), {}
    for q in qs:
        q = as_float(q)
        qd, w = as_float(rng.uniform(-0.5, 0.5, 3)), as_float(rng.uniform(-10, 10, 3))
        x_true = model.fk(p, q)
        x_float, fk_status = _float_call(lib, specs["fk"], p, q)
        if fk_status != OK:
            continue
        for name, spec in specs.items():
            args = list(inspect.signature(getattr(model, name)).parameters)[1:]
            given = {"q": q, "x": as_float(x_true) if name == "ik" else x_float,
                     "qd": qd, "qdd": w, "tau": 5 * w}
            truth = {**given, "x": as_float(x_true) if name == "ik" else x_true}
            out, status = _float_call(lib, spec, p, *[given[a] for a in args])
            ref, ref_status = getattr(model, name + "_with_status")(p, *[truth[a] for a in args])
            if status != OK:
                continue
            assert ref_status == OK, (name, q)
            ref = outputs_side_by_side(ref, ref_status).reshape(-1)
            scale = max(np.linalg.norm(ref), p[2] if name in ("fk", "ik") else 0.0)
            errors.setdefault(name, []).append(float(np.linalg.norm(out - ref) / scale))
    return errors


@pytest.mark.parametrize("robot", LINEAR_ROBOTS, ids=[n for n, _ in LINEAR_ROBOTS])
def test_ok_means_within_1e3_towards_both_singular_boundaries(c_library, linear_model, robot):
    _, p = robot
    p = tuple(float(v) for v in as_float(p))
    qs = np.concatenate([linear_boundary_states(linear_model, p, 3, 5, limit)
                         for limit in ("assembly", "reach")])
    errors = _errors(c_library, linear_model, p, qs, 3)
    worst = {k: max(v) for k, v in errors.items()}
    print(f"\nworst float error with OK ({robot[0]}):",
          ", ".join(f"{k} {v:.1e}" for k, v in sorted(worst.items())))
    assert set(worst) == set(_specs()), "every kernel said OK somewhere"
    assert max(worst.values()) <= BOUND, worst


def test_ordinary_states_stay_ok_in_float(c_library, linear_model):
    """Every sampled state (both singularity measures above 1e-3) is OK in every float
    kernel, and within the bound."""
    for _, p in LINEAR_ROBOTS:
        p = tuple(float(v) for v in as_float(p))
        q, _, _, _ = sample_linear_states(p, 20, 8)
        errors = _errors(c_library, linear_model, p, q, 4)
        assert all(len(v) == len(q) for v in errors.values()), {k: len(v) for k, v in
                                                                errors.items()}
        assert len(errors) == len(_specs())
        assert max(max(v) for v in errors.values()) <= BOUND


def test_c_float_matches_numpy_on_the_same_rounded_inputs(c_library, linear_model):
    from deltagen.checking import check

    for _, p in LINEAR_ROBOTS[:3]:
        worst = check.c_vs_numpy(None, linear_model, "deltaf_linear", p, precision="float",
                                 lib=c_library)
        assert set(worst) == set(_specs()) and max(worst.values()) < check.C_LIMITS["float"]


def test_float_linear_kernels_use_no_double_arithmetic(tmp_path):
    """deltaf_linear_model.c compiles with -Wdouble-promotion as an error, calls only
    the float math functions and names no double type."""
    source = C_DIR / "deltaf_linear_model.c"
    compile_c([c_compiler(), *C_FLAGS, "-Wdouble-promotion", "-c", str(source), "-o",
               str(tmp_path / "deltaf_linear_model.o")], str(source))
    code = re.sub(r"/\*.*?\*/", "", source.read_text(encoding="utf-8"), flags=re.DOTALL)
    doubles = re.findall(r"\b(?:sin|cos|tan|asin|acos|atan|atan2|sqrt|fabs|fmin|fmax|exp|log|pow)"
                         r"\(|\bdouble\b", code)
    assert not doubles, sorted(set(doubles))
    assert "sqrtf(" in code
