"""The emitted C under fuzzing and sanitizers (generated/fuzz/delta_fuzz.c).

The fuzz target calls every kernel of every C flavour, single and batch, on
raw bit patterns and on perturbed plausible robots and states, and aborts if
a call breaks the contract: a status outside the four codes, a non-finite
output with DELTA_OK, a finite output with any other code, a double output
with DELTA_OK off by more than 1e-6 (normwise, relative) from the same kernel
in long double; states include ones bisected towards the FK and reach limits.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

from conftest import C_DIR, compile_c

FUZZ = Path(__file__).resolve().parents[1] / "generated" / "fuzz" / "delta_fuzz.c"
SANITIZE = ["-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-g", "-O1"]
STRICT = ["-std=c99", "-pedantic", "-Wall", "-Wextra", "-Wconversion", "-Werror"]


def _sources() -> list[str]:
    return [str(FUZZ), *map(str, sorted(C_DIR.glob("*.c")))]


def test_seeded_fuzzing_under_asan_and_ubsan_reaches_every_status(tmp_path):
    """gcc, AddressSanitizer + UndefinedBehaviorSanitizer, 20 000 seeded inputs."""
    exe = tmp_path / "fuzz_standalone"
    compile_c(["gcc", *STRICT, *SANITIZE, "-DDELTA_FUZZ_MAIN", f"-I{C_DIR}", *_sources(),
               "-lm", "-o", str(exe)], "fuzz target (standalone)")
    res = subprocess.run([str(exe), "20000"], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-4000:]
    counts = dict(re.findall(r"(\w+)=(\d+)", res.stdout))
    # DELTA_OK double results compared with the long-double cores (within 1e-6)
    assert int(counts.pop("accurate", 0)) > 10000, res.stdout
    assert set(counts) == {"ok", "unreachable", "singular", "bad_input"}, res.stdout
    assert all(int(v) > 0 for v in counts.values()), counts


def _libfuzzer_available() -> bool:
    clang = shutil.which("clang")
    if clang is None:
        return False
    lib = subprocess.run([clang, "-print-file-name=libclang_rt.fuzzer-x86_64.a"],
                         capture_output=True, text=True).stdout.strip()
    return Path(lib).is_file()


@pytest.mark.skipif(not _libfuzzer_available(),
                    reason="clang with libFuzzer not installed (.ci/run installs it)")
def test_libfuzzer_finds_no_contract_violation(tmp_path):
    """clang libFuzzer with ASan + UBSan, seeded, 20 s of coverage-guided search."""
    exe = tmp_path / "fuzz_libfuzzer"
    compile_c(["clang", *STRICT, "-fsanitize=fuzzer", *SANITIZE, f"-I{C_DIR}", *_sources(),
               "-lm", "-o", str(exe)], "fuzz target (libFuzzer)")
    corpus = tmp_path / "corpus"
    corpus.mkdir()
    res = subprocess.run([str(exe), "-seed=20261213", "-max_total_time=20", "-max_len=512",
                          str(corpus)], capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-4000:]
    assert "Done" in res.stderr and "cov:" in res.stderr


def test_sanitized_build_is_instrumented(request, c_library):
    """Under --c-sanitize the library the C tests use really carries ASan (else skip)."""
    if not request.config.getoption("--c-sanitize"):
        pytest.skip("only meaningful in the sanitized pass of `make test`")
    assert hasattr(c_library, "__asan_report_load8") or hasattr(c_library, "__asan_init")
