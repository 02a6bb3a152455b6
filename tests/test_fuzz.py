"""The emitted C under fuzzing and sanitizers (generated/fuzz/delta_fuzz.c).

The fuzz target calls every kernel of every C flavour, single and batch, on
raw bit patterns and on perturbed plausible robots and states, and aborts if
a call breaks the contract: a status outside the four codes, a non-finite
output with DELTA_OK, a finite output with any other code, a double output
with DELTA_OK off by more than 1e-6 (normwise, relative) from the same kernel
in long double; states include ones bisected towards the FK and reach limits.
A float result with DELTA_OK off by more than 1e-3 from the double kernel in
long double at the same float numbers (x from deltaf_fk for the kernels that
take x), or where that long-double kernel fails its checks; states include ones
bisected towards the edges of the float kernels' OK regions.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

from conftest import C_DIR, compile_and_link

FUZZ = Path(__file__).resolve().parents[1] / "generated" / "fuzz" / "delta_fuzz.c"
SANITIZE = ["-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-g", "-O1"]
STRICT = ["-std=c99", "-pedantic", "-Wall", "-Wextra", "-Wconversion", "-Werror"]


def _sources() -> list[str]:
    """The target and the models it includes (``#include "X_model.h"`` -> X_model.c):
    the other families' C is not fuzzed, and compiling it under the sanitizers
    would double the build."""
    models = re.findall(r'^#include "(\w+_model)\.h"', FUZZ.read_text(), flags=re.M)
    assert models, f"{FUZZ} includes no model header"
    return [str(FUZZ), *(str(C_DIR / f"{m}.c") for m in models)]


def test_seeded_fuzzing_under_asan_and_ubsan_reaches_every_status(tmp_path):
    """gcc, AddressSanitizer + UndefinedBehaviorSanitizer, 20 000 seeded inputs."""
    exe = tmp_path / "fuzz_standalone"
    compile_and_link("gcc", [*STRICT, *SANITIZE, "-DDELTA_FUZZ_MAIN", f"-I{C_DIR}"],
                     _sources(), exe)
    res = subprocess.run([str(exe), "20000"], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-4000:]
    counts = dict(re.findall(r"(\w+)=(\d+)", res.stdout))
    # DELTA_OK double results compared with the long-double cores (within 1e-6)
    assert int(counts.pop("accurate", 0)) > 10000, res.stdout
    # DELTA_OK float results compared with the long-double cores (within 1e-3)
    assert int(counts.pop("accurate_float", 0)) > 10000, res.stdout
    assert set(counts) == {"ok", "unreachable", "singular", "bad_input"}, res.stdout
    assert all(int(v) > 0 for v in counts.values()), counts


def _libfuzzer_available() -> bool:
    clang = shutil.which("clang")
    if clang is None:
        return False
    lib = subprocess.run([clang, "-print-file-name=libclang_rt.fuzzer-x86_64.a"],
                         capture_output=True, text=True).stdout.strip()
    return Path(lib).is_file()


#: Inputs libFuzzer found that aborted the target.  The first two perturb a robot
#: and draw q-dot = (~1e-321, 0, 0): delta_jdot_qdot returned 0, the correctly
#: rounded value of a true J-dot q-dot of norm 3.0e-643 (1.4e-641), which a relative
#: bound refused until outputs below DBL_MIN / 1e-6 were held to an absolute DBL_MIN
#: (delta_fuzz_truth.h, UNDERFLOW_FLOOR).  The third is a raw robot with arm inertia
#: 5e-54 kg m^2 under a 1e7 kg plate: delta_forward_dynamics gave 2.7e39 for a true
#: 7377 with DELTA_OK until the metric check (constrained.py) refused it.  The ones
#: named below say what they broke and what fixed it.
FORMER_CRASHES = {
    "jdot_qdot_3e-643": bytes.fromhex(
        "0a2cd2dc0000000000003232323232323232323232323232323232323232"
        "3232323232000000000a2cd2"),
    "jdot_qdot_1e-641": bytes.fromhex(
        "f23efdbfedededededededededed2530140000000000edededededededededed"
        "ebededededededededed"),
    "forward_dynamics_arm_inertia_5e-54": bytes.fromhex(
        "4141414141414141414141414141413641414141414141414141414141414141"
        "414141414141414141413641414141414141414141414141414141414341e3543254"),
    "inverse_dynamics_masses_3e-202": bytes.fromhex(
        "4141414141414141414141414141414141414141414141414141414141414141"
        "4141414141414141414141414141414141414141414100000000000000004141"
        "4116161616161616161616161616161616161616161616161616161616161616"
        "161616161616161616161616414118"),
    "inverse_dynamics_g_2e-317": bytes.fromhex(
        "5b065b4040404040404040345b40404040404040404242424242424242424242"
        "4240404040402440404040404040404040404066540000200000000000000000"
        "00000014ff0a365b0000000008080808080808080808080800000032"),
    "forward_dynamics_m_plate_5e-305": bytes.fromhex(
        "ffff2c2d5e404040404040404040404040404040404040404040404040404440"
        "40404040c1bfbfbf000054000000000000000000000000000000000000000000"
        "000000000000000000ffff010101010101040101010101010101010101015e5e"
        "37"),
    "ik_reach_limit_small_rho": bytes.fromhex(
        "3423602597979797979797979797979797979797979797979797979797979797"
        "9797979797979797979797979797979797979797979797979797979797974141"
        "414141414141414141413d413497979797979797979797979797979797979797"
        "97979797979797979797979754"),
    # r_a ~ r_b = 32.5 m, l_a = l_b = 4.8e-4 m, plate at the origin: ik's expanded C
    # (r_a^2 + r_b^2 - 2 r_a r_b + ...) lost every digit, q 0.1 rad off with OK, until
    # C was formed as |x_i - R|^2 + y_i^2 + z_i^2 + (l_a - l_b)(l_a + l_b).
    "ik_radii_32m_arms_5e-4m": bytes.fromhex(
        "7f65b63540404040404040404040404040403f3f3f3f3f3f3fe23f3f3f3f3f3f"
        "3f603f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f"
        "3f3f3f3f3f3f3f3f3f3f3f3f1e3f3f3f3f3f3f3f3f3f3f3f3f3f3f4040404040"
        "4040000044cf4444444429"),
    # r_a ~ r_b, l_a ~ l_b, the plate near the origin: every plate point near its motor
    # axis, where s_i . b_i and b_i . b_i + s_i . d^2 s_i/dq_i^2, formed from s_i, cancel
    # terms ~ l_a l_b: J-dot q-dot 2e-5 off and the type-1 measure 4e-3 off with OK, until
    # they were formed from B_i - A_i (kinematics.closure_terms).
    "jdot_qdot_plate_on_motor_axes": bytes.fromhex(
        "2d3f3f3f3f3f3f3f3f3f3f7f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f"
        "3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f"
        "3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f"
        "3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f4646fffe677e"
        "b635ff18464646464646468e204646464646464646464646ff3f3f7f3f3f3f3f"
        "3f3f3f3f3f3f3f3f3f3f3fb8c01e"),
    "singularity_measures_plate_on_motor_axes": bytes.fromhex(
        "23004141414141003b2641000000000000007e41414141414141414138414141"
        "413f84414141414141413d1a0a0a8a41413d41414141414141413d3d3d3d3d3d"
        "3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d"
        "3d3d3d3d3d0100000000000000b20e0e0e0e0e0e0e0e0e0e0e0e0e0e0e0e0ede"
        "dededededededededededededededededededede7f65b60c000000000000000e"
        "0e0e0e580000000e3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d"
        "3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d003d"
        "3d3d3d3d3d3d3d3d3d3d3d3d3d3d3d41414300414141ffffffff414141"),
    # every length 4.8e-4 m, arms near level: the plate from fk near the origin, every arm
    # near type 1 and the plate near the fold at once, where fk's error moved c (7e-5) and
    # tau (6e-5) with OK, until the rank_fold check bounded mu_r mu2.
    "control_terms_c_every_arm_level_at_the_fold": bytes.fromhex(
        "3f3f3f3f3f3f3f3f3f3f7f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f"
        "3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f1e3f3f3f3f3f3f"
        "3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f"
        "3f3f3f3f3fd93f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f1e"),
    "inverse_dynamics_every_arm_level_at_the_fold": bytes.fromhex(
        "3f3f3f3f3f3f3f3f3f3f7f3f3f3f3f3f3f00983f3f3f3f3f3f3f3f3f3f3f3f3f"
        "3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f"
        "3f3f1e3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3fe73f3f3f3f3f3f3f3f3f3f"
        "3f3f3f3f3f3f3f3f3f3f1e3f3f3f3f3f3f3f3f3f3f3f3f3f46b73f3f3f1e"),
    # r_a ~ 0, r_b = l_a, arms level: the sphere centres within 1e-31 m of each other while
    # their coordinates carry ~ eps l_a; the collinearity check passed on noise, x 5e-6 l_b
    # off with OK, until the centres_scaled check.  Then a perturbed robot with nearly
    # collinear centres near the fold: h^2 computed +2.5e-14 l_b^2 for a true -2.3e-15
    # (spheres that miss) passed the fold check, until the fold_centres check.
    "fk_sphere_centres_nearly_coincident": bytes.fromhex(
        "3b00000000000040003f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3ffc3f3f3f3f"
        "3f3f3f3f3f3f3f3f3f3f3f3f1e3f3f3f3f3f3f3f3f3f3f3f3f3f3f7e3f3f3f3f"
        "3f3f3f3f3f3f3f3f3f3f3f3f3f3f1e3f3f3f3f3f3f3f3f3f3f3f3f3f3f1e3f3f"
        "3f3f3f3f3f3f3f3f3a3f3f3f3f3f3fd93f3f3f3f3f3f2f3f3f3f3f3f3f3f3f3f"
        "3f3f3f3f3f3f1e3f3f3f3f3f3f3f3f3f3f3f403f3f1e3fbdbdbdbdbdbdbd8250"),
    "fk_collinear_centres_spheres_miss": bytes.fromhex(
        "a881ff7f65b65c5c5c5c5c35483dfe7f00005ce85c5c5c5ca8215c5c5c5c5c5c"
        "5c5c5c5c5c5c5c5c5c5c5c5c3a5c0000bdbdbdbd7c5c2f5c5c5c5c5cffffffff"
        "5c54315c5c5c5c3c817fa3ffabffffbb0083e748487f65b634fe3d7ffffd3dff"
        "ffffffffffff3d3d3dc2ffff3d238e580100ffffffffffffffffffffffffffff"
        "ffffffffffffffffffffffffffffffffffffffffffffffffffffffffffffffff"
        "ffffffffffffffffffffffffffffffffffffffffffffffffffffffffffffffff"
        "ffffffffffffffffffffffffffffffffffffffffffffffffffffff0000000c00"
        "000000000000000000a85101260012a8a8060606a8503d000054a8e7a8a8"),
    # deltaf_gravity (and deltaf_inverse_dynamics at q-dot = q-ddot = 0, tau = g) OK
    # and 1.2e-3 to 3.4e-3 of |g| off: plate on the axis, arms up (q = -2.2 and
    # -2.75 rad), where the arms' weight and the plate's cancel to 6.6e-4 and 2.2e-3
    # of the sum of the terms' sizes; the cancellation check refuses them now.
    "float_gravity_cancels_on_axis": bytes.fromhex("0a0a0a8a0a010000000000001b0a0a8a"),
    "float_gravity_cancels_arms_up": bytes.fromhex(
        "2c719e9ea59e9e9e9e9e9e9ef3f327f3f37d7d7d7d7d7d7d7dffff7efd8f17fed033"),
    # deltaf_inverse_dynamics 1.2e-3 of |tau| off: tau = 3.7 N m from terms of 60;
    # the cancellation check refuses it now.
    "float_inverse_dynamics_cancels": bytes.fromhex(
        "981a8e8e4646464646464646464646464646adadadadadadadadadadadadadadadadfcad"
        "adadadadadadadad25adadadadadadadadad680c00010020adadadadadadadadadadadad"
        "adadadadadadadadadadadadadadadadadadadadadadadadadad5352adadadadadadadad"
        "adadadadadadadadadadad11adadadadadadadadadadadadadadadadadadadadadadadad"
        "adadadad0025000000d80100d0d050003a04000035"),
    # deltaf_inverse_dynamics 2.4e-3 of |tau| = 2.7e-3 N m off, 5.8e-7 of |M q-ddot| =
    # 11 N m: q-ddot = -100 rad/s^2 commanded against the weight.  Not a kernel fix:
    # inverse dynamics is measured against max(|tau|, |M q-ddot|) (docs/accuracy-float.md).
    "float_inverse_dynamics_commanded_qdd_balances": bytes.fromhex("282b0000000d00000000000000"),
}


@pytest.fixture(scope="module")
def libfuzzer_target(tmp_path_factory) -> Path:
    """The fuzz target built with clang -fsanitize=fuzzer, ASan and UBSan."""
    exe = tmp_path_factory.mktemp("libfuzzer") / "fuzz_libfuzzer"
    compile_and_link("clang", [*STRICT, "-fsanitize=fuzzer", *SANITIZE,
                               "-DDELTA_FUZZ_REPORT_ACCURACY", f"-I{C_DIR}"], _sources(), exe)
    return exe


def accuracy_reports(stderr: str) -> list[str]:
    """The target's 'accuracy: KERNEL beyond the bound' lines (DELTA_FUZZ_REPORT_ACCURACY)."""
    return [line for line in stderr.splitlines() if line.startswith("accuracy: ")]


@pytest.mark.skipif(not _libfuzzer_available(),
                    reason="clang with libFuzzer not installed (.ci/run installs it)")
def test_libfuzzer_finds_no_status_nan_or_memory_violation(libfuzzer_target, tmp_path):
    """clang libFuzzer with ASan + UBSan, seeded, 20 s of coverage-guided search:
    no sanitizer report and no break of the status and NaN contract.  OK results
    beyond the accuracy bound are reported by the target, not fatal here: the
    search still finds some at parameter vectors built from raw bits (docs/
    accuracy.md, "Known gaps"); each one fixed joins FORMER_CRASHES, whose replay
    holds the bound.  Crash files, if any, go to tmp_path, never into the working
    directory."""
    corpus, artifacts = tmp_path / "corpus", tmp_path / "artifacts"
    corpus.mkdir()
    artifacts.mkdir()
    res = subprocess.run([str(libfuzzer_target), "-seed=20261213", "-max_total_time=20",
                          "-max_len=512", f"-artifact_prefix={artifacts}/", str(corpus)],
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-4000:]
    assert "Done" in res.stderr and "cov:" in res.stderr
    assert not list(artifacts.iterdir()), sorted(p.name for p in artifacts.iterdir())


@pytest.mark.skipif(not _libfuzzer_available(),
                    reason="clang with libFuzzer not installed (.ci/run installs it)")
@pytest.mark.parametrize("name", sorted(FORMER_CRASHES))
def test_libfuzzer_former_crashes_pass(libfuzzer_target, tmp_path, name):
    """Each former crash input, replayed once (libFuzzer runs the files it is given)."""
    case = tmp_path / name
    case.write_bytes(FORMER_CRASHES[name])
    res = subprocess.run([str(libfuzzer_target), f"-artifact_prefix={tmp_path}/", str(case)],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr[-4000:]
    assert not accuracy_reports(res.stderr), accuracy_reports(res.stderr)
    assert "Executed" in res.stderr, res.stderr[-2000:]


def test_sanitized_build_is_instrumented(request, c_library):
    """Under --c-sanitize the library the C tests use really carries ASan (else skip)."""
    if not request.config.getoption("--c-sanitize"):
        pytest.skip("only meaningful in the sanitized pass of `make test`")
    assert hasattr(c_library, "__asan_report_load8") or hasattr(c_library, "__asan_init")
