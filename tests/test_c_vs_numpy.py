"""The emitted C library against the emitted NumPy module.

* The C sources compile with the contract's strict flags (the ``c_library``
  fixture uses -std=c99 -pedantic -Wall -Wextra -Wconversion -Werror) and the
  header declares exactly the conventions' struct and signatures (checked by
  compiling a probe against it).
* Every kernel agrees on the sampled states of every canonical robot.
  Tolerance: both back ends evaluate the same symbolic expressions, but with
  different elementary functions (glibc's libm vs NumPy's own SIMD sin/cos/...,
  each within a few ulp) and possibly a different order of operations; those
  ~1e-15 relative differences are amplified by the conditioning of each
  kernel at the sampled states (singularity measures ≥ 1e-3, so ≲ 1e3).
  Asserted: normwise relative difference ≤ 1e-12 (≤ 1e-11 for the
  acceleration-level kernels, which solve with S twice and whose values are
  differences of large terms).
* Status codes (and all-NaN outputs) agree on a set of bad, unreachable and
  singular inputs.
* NumPy broadcasting: (..., 3) in, (..., 3) or (..., 3, 3) out, each element
  equal to the one-state C call.
"""

import subprocess

import numpy as np
import pytest

import reference as ref
from conftest import (C_DIR, C_FLAGS, PURE_TYPE2_ROBOT, PURE_TYPE2_STATE, ROBOT_BY_NAME,
                      ROBOTS, TYPE2_ROBOT, TYPE2_STATE, c_compiler, compile_c, no_assembly_q,
                      sample_states, type1_singular_state)

N = 40
SEED = 31
TOL = {name: 1e-12 for name in ref.KERNELS}
TOL.update({name: 1e-11 for name in ("jdot_qdot", "coriolis", "coriolis_matrix",
                                     "inverse_dynamics", "forward_dynamics")})


def args_for(name, q, x, qd, qdd):
    return {
        "ik": (x,), "fk": (q,),
        "jacobian": (q, x), "jacobian_inverse": (q, x), "mass_matrix": (q, x), "gravity": (q, x),
        "jdot_qdot": (q, x, qd), "coriolis": (q, x, qd), "coriolis_matrix": (q, x, qd),
        "inverse_dynamics": (q, qd, qdd), "forward_dynamics": (q, qd, 10.0 * qdd),
    }[name]


PROBE = r"""
#include <stddef.h>
#include "delta_model.h"
/* The struct layout of the conventions: twelve doubles in this order. */
typedef char check_size[(sizeof(delta_params) == 12 * sizeof(double)) ? 1 : -1];
#define AT(f, k) typedef char check_##f[(offsetof(delta_params, f) == (k) * sizeof(double)) ? 1 : -1];
AT(r_a, 0) AT(r_b, 1) AT(l_a, 2) AT(l_b, 3) AT(m_plate, 4) AT(m_payload, 5)
AT(m_forearm, 6) AT(m_arm, 7) AT(m_elbow, 8) AT(i_motor, 9) AT(r_forearm, 10) AT(g, 11)
typedef char check_codes[(DELTA_OK == 0 && DELTA_UNREACHABLE == 1 && DELTA_SINGULAR == 2
                          && DELTA_BAD_INPUT == 3) ? 1 : -1];
/* The signatures of the conventions, exactly (an incompatible pointer is an error). */
typedef int (*k1)(const delta_params *, const double[3], double[3]);
typedef int (*k2)(const delta_params *, const double[3], const double[3], double[9]);
typedef int (*k2v)(const delta_params *, const double[3], const double[3], double[3]);
typedef int (*k3)(const delta_params *, const double[3], const double[3], const double[3], double[3]);
typedef int (*k3m)(const delta_params *, const double[3], const double[3], const double[3], double[9]);
int probe(void);
int probe(void) {
    k1 a = delta_ik, b = delta_fk;
    k2 c = delta_jacobian, d = delta_jacobian_inverse, e = delta_mass_matrix;
    k2v f = delta_gravity;
    k3 g = delta_jdot_qdot, h = delta_coriolis, i = delta_inverse_dynamics, j = delta_forward_dynamics;
    k3m k = delta_coriolis_matrix;
    return (a != 0) + (b != 0) + (c != 0) + (d != 0) + (e != 0) + (f != 0) + (g != 0)
           + (h != 0) + (i != 0) + (j != 0) + (k != 0);
}
"""


def test_header_matches_the_conventions(tmp_path):
    probe = tmp_path / "probe.c"
    probe.write_text(PROBE)
    compile_c([c_compiler(), *C_FLAGS, "-Werror=incompatible-pointer-types", "-I", str(C_DIR),
               "-c", str(probe), "-o", str(tmp_path / "probe.o")], "the header probe")


def test_probe_would_catch_a_wrong_signature(tmp_path):
    """The probe is not vacuous: a wrong pointer type is a compile error."""
    bad = PROBE.replace("typedef int (*k1)(const delta_params *, const double[3], double[3]);",
                        "typedef int (*k1)(const delta_params *, double[3], const double[3], int);")
    probe = tmp_path / "bad.c"
    probe.write_text(bad)
    res = subprocess.run([c_compiler(), *C_FLAGS, "-Werror=incompatible-pointer-types", "-I",
                          str(C_DIR), "-c", str(probe), "-o", str(tmp_path / "bad.o")],
                         capture_output=True, text=True)
    assert res.returncode != 0


def relative(a, b):
    scale = max(np.linalg.norm(b), 1e-300)
    return np.linalg.norm(np.asarray(a) - b) / scale


@pytest.mark.parametrize("name", list(ref.KERNELS))
def test_c_equals_numpy_on_sampled_states(model, cmodel, name):
    worst = (0.0, None)
    for robot, p in ROBOTS:
        q, x, qd, qdd = sample_states(model, p, N, SEED)
        batch_args = args_for(name, q, x, qd, qdd)
        out_np, st_np = getattr(model, name + "_with_status")(p, *batch_args)
        assert np.all(np.asarray(st_np) == 0), f"{robot}: numpy {name} not OK on sampled states"
        for k in range(N):
            out_c, st_c = getattr(cmodel, name)(p, *[a[k] for a in batch_args])
            assert st_c == 0, f"{robot} state {k}: C {name} status {st_c}"
            e = relative(out_c, out_np[k])
            if e > worst[0]:
                worst = (e, f"{robot} state {k}")
    print(f"{name}: worst relative C/NumPy difference {worst[0]:.2e} ({worst[1]})")
    assert worst[0] <= TOL[name], f"{name}: C vs NumPy {worst[0]:.3e} at {worst[1]}"


# ------------------------------------------------------------------ statuses
def status_cases(model):
    """(label, kernel, p, args) over bad, unreachable and singular inputs."""
    base = ROBOT_BY_NAME["autonox_rl5"]
    q, x, qd, qdd = (np.array(a[0]) for a in sample_states(model, base, 4, 3))
    cases = []
    for name in ref.KERNELS:
        good = [np.array(a) for a in args_for(name, q, x, qd, qdd)]
        cases.append(("valid", name, base, good))
        for a in range(len(good)):
            for bad in (np.nan, np.inf):
                broken = [v.copy() for v in good]
                broken[a][a % 3] = bad
                cases.append((f"arg {a} = {bad}", name, base, broken))
        for k, bad in ((0, np.nan), (3, np.inf), (11, -np.inf), (2, 0.0), (3, -1.0),
                       (0, -0.1), (7, -1.0), (10, 1.5), (11, -9.81)):
            p = list(base)
            p[k] = bad
            cases.append((f"{ref.PARAM_NAMES[k]} = {bad}", name, tuple(p), good))
        p = list(base)
        p[0] = 2.0 + p[1] + p[2] + p[3]
        cases.append(("l_a + l_b < r_a - r_b", name, tuple(p), good))
        if name in ref.KERNELS_WITH_X:
            extra = good[2:]
            cases.append(("x off", name, base, [q, x + [0, 0, 1e-3]] + extra))
            cases.append(("type-2 example", name, TYPE2_ROBOT, list(TYPE2_STATE) + extra))
            cases.append(("pure type-2", name, PURE_TYPE2_ROBOT, list(PURE_TYPE2_STATE) + extra))
            cases.append(("type-1", name, base, list(type1_singular_state(base)) + extra))
    p_na, q_na = no_assembly_q()
    cases.append(("no assembly", "fk", p_na, [q_na]))
    cases.append(("no assembly", "inverse_dynamics", p_na, [q_na, qd, qdd]))
    cases.append(("no assembly", "forward_dynamics", p_na, [q_na, qd, qdd]))
    cases.append(("far below", "ik", base, [np.array([0.0, 0.0, -10.0])]))
    zero_mass = tuple(base[:4]) + (0.0,) * 6 + tuple(base[10:])
    cases.append(("M = 0", "forward_dynamics", zero_mass, [q, qd, qdd]))
    cases.append(("M = 0", "mass_matrix", zero_mass, [q, x]))
    return cases


def test_status_codes_agree(model, cmodel):
    seen = set()
    for label, name, p, args in status_cases(model):
        out_np, st_np = getattr(model, name + "_with_status")(p, *args)
        out_c, st_c = getattr(cmodel, name)(p, *args)
        st_np = int(np.asarray(st_np))
        seen.add(st_np)
        assert st_c == st_np, f"{name} [{label}]: C status {st_c}, NumPy status {st_np}"
        if st_c != 0:
            assert np.all(np.isnan(out_c)) and np.all(np.isnan(out_np)), f"{name} [{label}]"
        else:
            np.testing.assert_allclose(out_c, out_np, rtol=1e-11, atol=1e-300,
                                       err_msg=f"{name} [{label}]")
    assert seen == {0, 1, 2, 3}, f"the cases exercise only the codes {sorted(seen)}"


# ------------------------------------------------------------------ broadcasting
@pytest.mark.parametrize("name", list(ref.KERNELS))
def test_numpy_broadcasting(model, cmodel, name):
    """Leading shape (2, 3, 2): outputs (2, 3, 2) + shape, statuses (2, 3, 2);
    a state argument of shape (3,) broadcasts against the batch."""
    p = ROBOT_BY_NAME["irb360_like"]
    q, x, qd, qdd = sample_states(model, p, 12, SEED + 1)
    args = args_for(name, q, x, qd, qdd)
    shaped = [a.reshape(2, 3, 2, 3) for a in args]
    out, st = getattr(model, name + "_with_status")(p, *shaped)
    shape = ref.KERNELS[name][1]
    assert np.shape(out) == (2, 3, 2) + shape and np.shape(st) == (2, 3, 2)
    flat = np.asarray(out).reshape((12,) + shape)
    for k in range(12):
        one, status = getattr(cmodel, name)(p, *[a[k] for a in args])
        assert status == 0
        np.testing.assert_allclose(flat[k], one, rtol=TOL[name] * 10, atol=1e-300)
    if len(args) > 1 and args[-1] is not x:
        # the last argument (q̇, q̈ or τ) given once for the whole batch acts like
        # the same vector repeated (x cannot be: it must go with each q)
        last = np.asarray(args[-1][0])
        head = [a.reshape(2, 3, 2, 3) for a in args[:-1]]
        np.testing.assert_array_equal(
            getattr(model, name)(p, *head, last),
            getattr(model, name)(p, *head, np.broadcast_to(last, (2, 3, 2, 3))))
