"""The single-precision kernels build for a Cortex-M4F (FPv4-SP: a float-only FPU)
with every warning an error, and call no double-precision routine: no soft-float
double helper (__aeabi_d*, __aeabi_f2d, ...) and no double libm function (sin,
sqrt, ...) is referenced by the object.  docs/embedded.md gives the code sizes."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

from conftest import C_DIR

CC, NM = "arm-none-eabi-gcc", "arm-none-eabi-nm"
CM4F_FLAGS = ["-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard", "-std=c99",
              "-O2", "-Werror", "-Wall", "-Wextra", "-Wdouble-promotion", "-ffunction-sections"]
#: the C99 <math.h> functions in their double form (the float ones end in f)
DOUBLE_LIBM = {"sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh",
               "sqrt", "cbrt", "hypot", "exp", "exp2", "expm1", "log", "log2", "log10", "log1p",
               "pow", "fabs", "fmin", "fmax", "fmod", "floor", "ceil", "round", "trunc",
               "copysign", "nan", "frexp", "ldexp", "modf", "remainder", "fma"}
#: Arm EABI run-time helpers of double arithmetic: __aeabi_dadd, _dmul, _dcmplt, _d2f,
#: _f2d, _i2d, _ui2d, _l2d, ...
AEABI_DOUBLE = re.compile(r"^__aeabi_(d\w+|\w+2d)$")

pytestmark = pytest.mark.skipif(
    shutil.which(CC) is None or shutil.which(NM) is None,
    reason=f"{CC} / {NM} not on PATH (Debian: gcc-arm-none-eabi libnewlib-arm-none-eabi; "
           ".ci/run installs them)")


def cross_compile(src: Path, obj: Path, include: Path = C_DIR) -> Path:
    try:
        subprocess.run([CC, *CM4F_FLAGS, f"-I{include}", "-c", str(src), "-o", str(obj)],
                       check=True, capture_output=True, text=True)
    except subprocess.CalledProcessError as exc:
        pytest.fail(f"{' '.join(exc.cmd)} failed:\n{exc.stderr}")
    return obj


def symbols(obj: Path, which: str) -> set[str]:
    """Names of the undefined (which='-u') or defined ('--defined-only') symbols."""
    out = subprocess.run([NM, which, str(obj)], check=True, capture_output=True, text=True)
    return {line.split()[-1] for line in out.stdout.splitlines() if line.strip()}


def double_routines(names: set[str]) -> set[str]:
    return {n for n in names if n in DOUBLE_LIBM or AEABI_DOUBLE.match(n)}


def test_detector_finds_a_double_routine(tmp_path):
    """The probe's one explicit double operation shows up: the check can fail."""
    src = tmp_path / "probe.c"
    src.write_text("#include <math.h>\n"
                   "float probe(float v) { return (float)(sin((double)v) * (double)v); }\n")
    found = double_routines(symbols(cross_compile(src, tmp_path / "probe.o"), "-u"))
    assert "sin" in found and any(n.startswith("__aeabi_") for n in found), found


def test_float_kernels_link_no_double_precision_routine(tmp_path):
    obj = cross_compile(C_DIR / "deltaf_model.c", tmp_path / "deltaf_model.o")
    undefined = symbols(obj, "-u")
    assert not double_routines(undefined), sorted(double_routines(undefined))
    assert {"sinf", "cosf", "sqrtf"} <= undefined, sorted(undefined)  # the float libm it needs
    header = (C_DIR / "deltaf_model.h").read_text(encoding="utf-8")
    api = set(re.findall(r"^int (deltaf_\w+)\(", header, flags=re.M))
    assert "deltaf_control_terms" in api and api <= symbols(obj, "--defined-only")


CONTROLLER_DIR = C_DIR.parents[1] / "examples" / "controller"
LOOP_SOURCES = ("delta_loop.c", "delta_online.c", "delta_jerk.c")


@pytest.mark.parametrize("source", LOOP_SOURCES)
def test_float_controller_links_no_double_precision_routine(tmp_path, source):
    """The real-loop controller built with -DDL_FLOAT on the deltaf_ kernels: float only."""
    obj = tmp_path / source.replace(".c", ".o")
    try:
        subprocess.run([CC, *CM4F_FLAGS, "-Wconversion", "-pedantic", "-DDL_FLOAT", f"-I{C_DIR}",
                        f"-I{CONTROLLER_DIR}", "-c", str(CONTROLLER_DIR / source), "-o", str(obj)],
                       check=True, capture_output=True, text=True)
    except subprocess.CalledProcessError as exc:
        pytest.fail(f"{' '.join(exc.cmd)} failed:\n{exc.stderr}")
    undefined = symbols(obj, "-u")
    assert not double_routines(undefined), sorted(double_routines(undefined))
    kernels = {n for n in undefined if n.startswith("delta")}
    assert all(n.startswith("deltaf_") for n in kernels), sorted(kernels)
    assert bool(kernels) == (source != "delta_jerk.c"), sorted(undefined)  # jerk: math only
