"""The lane (SIMD) batch kernels against the single-state kernels.

Every ``NAME_batch`` of the double models runs its core on blocks of DV_LANES
states (templates/c_lanes.c.j2).  Built three ways -- the strict flags alone
(SSE2: 2 lanes on x86-64), with AVX2 and FMA (4 lanes, where the CPU has
them) and with -DDELTA_PORTABLE_C99 (plain C99: the single call state by state) -- each
batch must give every state the single call's result to 1e-14 (normwise,
relative), NaN exactly where the single call's status is not OK, and return the
largest of the single calls' statuses.  The kernels' signatures are read from
the headers, so every kernel of every double model is covered.
"""

from __future__ import annotations

import ctypes
import platform
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from conftest import (C_DIR, C_FLAGS, LINEAR_ROBOTS, ROBOT_BY_NAME, c_compiler, compile_c,
                      no_assembly_q, sample_linear_states, sample_states)

BATCH = re.compile(r"^int (\w+)_batch\(const (\w+)_params \*p, size_t n"
                   r"((?:, (?:const )?double \*\w+)+)\);", re.MULTILINE)
PORT = re.compile(r", (const )?double \*(\w+)")
TOL = 1e-14


def _has_avx2() -> bool:
    cpuinfo = Path("/proc/cpuinfo")
    return cpuinfo.is_file() and {"avx2", "fma"} <= set(cpuinfo.read_text().split())


BUILDS = {"default": [], "scalar": ["-DDELTA_PORTABLE_C99"], "avx2": ["-mavx2", "-mfma"]}


@pytest.fixture(scope="module", params=list(BUILDS))
def build(request, tmp_path_factory):
    """(library, signatures) of the double models built one way."""
    if request.param == "avx2" and not (platform.machine() == "x86_64" and _has_avx2()):
        pytest.skip("the AVX2 build needs an x86-64 CPU with AVX2 and FMA (not this one)")
    headers = [h for h in sorted(C_DIR.glob("delta*_model.h")) if not h.name.startswith("deltaf")]
    signatures = {m[1]: (m[2], [(name, not const) for const, name in PORT.findall(m[3])])
                  for h in headers for m in BATCH.finditer(h.read_text(encoding="utf-8"))}
    if not BUILDS[request.param]:  # the suite's own library is this build (C_FLAGS alone);
        # a CDLL of its own, so that the argtypes cmodel sets are not these functions'
        return ctypes.CDLL(request.getfixturevalue("c_library")._name), signatures
    sources = [h.with_suffix(".c") for h in headers]
    out = tmp_path_factory.mktemp(f"lanes_{request.param}") / "liblanes.so"
    compile_c([c_compiler(), *C_FLAGS, *BUILDS[request.param], "-shared", *map(str, sources),
               "-lm", "-o", str(out)], f"generated/c/delta*_model.c ({request.param})")
    return ctypes.CDLL(str(out)), signatures


def _states(family, p, n):
    """Per port name, n rows: seeded OK states with refused ones (NaN, infinity, a q
    whose loops do not close, an x off q's loops) strewn in, so blocks mix them."""
    sampled = sample_states(None, p, n, 11) if family == "delta" else sample_linear_states(p, n, 11)
    q, x, qd, qdd = (np.array(a) for a in sampled)
    tau = np.random.default_rng(5).uniform(-50.0, 50.0, (n, 3))
    q[3, 1], qd[8, 2], qdd[13, 0], tau[14, 1] = np.nan, np.inf, -np.inf, np.nan
    q[6] = no_assembly_q()[1] if family == "delta" else [0.0, 10.0, 0.0]
    x[10] += [0.0, 0.0, 0.05]
    return {"q": q, "x": x, "qd": qd, "qdd": qdd, "tau": tau}


def _out_sizes(name):
    """Values per state of each output port of kernel ``name``, from its declaration."""
    text = "".join(h.read_text(encoding="utf-8") for h in sorted(C_DIR.glob("delta*_model.h")))
    m = re.search(rf"^int {name}\(const \w+_params \*p((?:, (?:const )?double \w+\[\d+\])+)\);",
                  text, re.MULTILINE)
    return {port: int(size) for const, port, size in
            re.findall(r", (const )?double (\w+)\[(\d+)\]", m[1]) if not const}


def _call(lib, name, ports, p, ins, sizes, n, batch):
    dbl = ctypes.POINTER(ctypes.c_double)
    outs = {o: np.full((n, sizes[o]), 12345.0) for o, is_out in ports if is_out}
    params = (ctypes.c_double * len(p))(*p)
    if batch:
        fn = getattr(lib, name + "_batch")
        fn.restype = ctypes.c_int
        args = [ins[o] if not is_out else outs[o] for o, is_out in ports]
        worst = fn(ctypes.byref(params), ctypes.c_size_t(n),
                   *[a.ctypes.data_as(dbl) for a in args])
        return outs, int(worst), None
    fn = getattr(lib, name)
    fn.restype = ctypes.c_int
    statuses = []
    for i in range(n):
        args = [np.ascontiguousarray(ins[o][i] if not is_out else outs[o][i])
                for o, is_out in ports]
        statuses.append(fn(ctypes.byref(params), *[a.ctypes.data_as(dbl) for a in args]))
        for (o, is_out), a in zip(ports, args):
            if is_out:
                outs[o][i] = a
    return outs, max(statuses), np.array(statuses)


@pytest.mark.parametrize("family, p", [("delta", ROBOT_BY_NAME["autonox_rl5"]),
                                       ("delta", ROBOT_BY_NAME["clavel"]),
                                       ("delta_linear", LINEAR_ROBOTS[0][1])],
                         ids=["autonox_rl5", "clavel", LINEAR_ROBOTS[0][0]])
def test_batch_equals_single_calls(build, family, p):
    lib, signatures = build
    n = 39                                     # not a multiple of 2, 4 or 8: a ragged last block
    ins = {k: np.ascontiguousarray(v) for k, v in _states(family, p, n).items()}
    kernels = {name: ports for name, (params, ports) in signatures.items() if params == family}
    assert kernels, f"no batch kernels of {family}_params in generated/c/delta*_model.h"
    for name, ports in kernels.items():
        sizes = _out_sizes(name)
        got, worst, _ = _call(lib, name, ports, p, ins, sizes, n, batch=True)
        want, want_worst, statuses = _call(lib, name, ports, p, ins, sizes, n, batch=False)
        assert worst == want_worst, (f"{name}: batch status {worst}, "
                                     f"single calls' largest {want_worst}")
        assert (statuses == 0).sum() >= n - 8, f"{name}: too few OK states to compare"
        for o in got:
            nan_rows = np.isnan(got[o]).all(axis=1)
            assert np.array_equal(nan_rows, statuses != 0), f"{name}.{o}: NaN rows differ"
            ok = statuses == 0
            err = (np.linalg.norm(got[o][ok] - want[o][ok], axis=1)
                   / np.maximum(np.linalg.norm(want[o][ok], axis=1), 1e-300))
            assert err.max() <= TOL, f"{name}.{o}: relative difference {err.max():.2e}"


SINCOS_PROBE = r"""
#include <float.h>
#include <stdio.h>
#include "delta_model.c"
/* The lane count, then the largest error of dv_sincos in ulps of the exact value
 * (long double libm as the reference) over the x of stdin, and the count of
 * non-finite x whose results are not NaN. */
static double ulps(double got, long double exact) {
    int e;
    (void)frexpl(exact, &e);
    return (double)(fabsl((long double)got - exact) / ldexpl(1.0L, e - DBL_MANT_DIG));
}
int main(void) {
    double xs[DV_LANES], worst = 0.0;
    int l, k = 0, not_nan = 0;
    printf("%d\n", DV_LANES);
    while (scanf("%lf", &xs[k]) == 1) {
        if (++k < DV_LANES) continue;
        k = 0;
        {
            dv x, s, c;
            memcpy(&x, xs, sizeof x);
            dv_sincos(x, &s, &c);
            for (l = 0; l < DV_LANES; ++l) {
                if (!isfinite(xs[l])) { not_nan += !isnan(s[l]) || !isnan(c[l]); continue; }
                double es = ulps(s[l], sinl((long double)xs[l]));
                double ec = ulps(c[l], cosl((long double)xs[l]));
                if (es > worst) worst = es;
                if (ec > worst) worst = ec;
            }
        }
    }
    printf("%.3f %d\n", worst, not_nan);
    return 0;
}
"""


@pytest.mark.skipif(platform.machine() != "x86_64",
                    reason="the probe's reference is x86's 80-bit long double")
@pytest.mark.parametrize("flags", [[], ["-mavx2", "-mfma"]], ids=["sse2", "avx2"])
def test_vector_sincos_within_one_ulp(tmp_path, flags):
    """dv_sincos, the lanes' own sin and cos (Cody-Waite reduction, fdlibm's kernels),
    within 1 ulp of the exact values: joint angles, points next to multiples of pi/2
    (where the reduction cancels), up to 1e6 rad, and beyond (libm's lanes); NaN for
    non-finite lanes.  Also: the vector path is the one built (2 lanes with SSE2,
    4 with AVX)."""
    if "-mavx2" in flags and not _has_avx2():
        pytest.skip("the AVX2 build needs a CPU with AVX2 and FMA (not this one)")
    rng = np.random.default_rng(7)
    k = np.arange(-40, 41)
    near = (k[:, None] * np.pi / 2 + np.array([-1e-9, -1e-15, 0.0, 1e-15, 1e-9])).ravel()
    xs = np.concatenate([rng.uniform(-4 * np.pi, 4 * np.pi, 20000), near,
                         rng.uniform(-1e6, 1e6, 2000), rng.uniform(1e6, 1e9, 64),
                         np.tile([np.nan, np.inf, -np.inf, 0.0, -0.0, 1e-300], 8)])
    xs = xs[: len(xs) - len(xs) % 8]
    src, exe = tmp_path / "probe.c", tmp_path / "probe"
    src.write_text(SINCOS_PROBE, encoding="utf-8")
    compile_c([c_compiler(), "-std=c99", "-O2", *flags, f"-I{C_DIR}", str(src), "-o", str(exe),
               "-lm"], "the sincos probe")
    out = subprocess.run([str(exe)], input="\n".join(repr(float(x)) for x in xs), check=True,
                         capture_output=True, text=True).stdout.split()
    lanes, worst, not_nan = int(out[0]), float(out[1]), int(out[2])
    assert lanes == (4 if flags else 2)
    assert worst <= 1.0, f"dv_sincos is {worst} ulp off"
    assert not_nan == 0
