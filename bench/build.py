"""Compiling the contenders: one compiler, one set of flags, one object per source.

Every source is compiled separately (no LTO), so no contender's calls can be
inlined into the timing loop; the harness links the objects.
"""

from __future__ import annotations

import shutil
import subprocess
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

BENCH_DIR = Path(__file__).resolve().parent
CSRC = BENCH_DIR / "csrc"
REPO_DIR = BENCH_DIR.parent
GENERATED_C = REPO_DIR / "generated" / "c"
OPT = "-O2"  # the benchmark's optimisation flags for every contender (the targets are set at it)


def flags(opt: str = OPT) -> tuple[str, ...]:
    """The compiler flags; ``opt`` may hold several, separated by spaces."""
    return ("-std=c99", "-Wall", "-Wextra", *opt.split())


def compiler() -> str:
    cc = next((c for c in ("cc", "gcc", "clang") if shutil.which(c)), None)
    if cc is None:
        raise RuntimeError("no C compiler on PATH (tried cc, gcc, clang)")
    return cc


def run(cmd: list[str], **kwargs) -> subprocess.CompletedProcess:
    """subprocess.run with check=True and captured output; a failure raises
    CalledProcessError carrying the command's stdout and stderr (``deltagen
    bench`` reports them in one line)."""
    return subprocess.run(cmd, check=True, capture_output=True, text=True, **kwargs)


def compiler_version() -> str:
    return run([compiler(), "--version"]).stdout.splitlines()[0].strip()


def text_size(obj: Path) -> int | None:
    """Bytes of code and read-only data (.text + .rodata*) of an object, or None without `size`."""
    if not shutil.which("size"):
        return None
    total = 0
    for line in run(["size", "-A", str(obj)]).stdout.splitlines():
        parts = line.split()
        if len(parts) >= 2 and (parts[0] == ".text" or parts[0].startswith(".rodata")):
            total += int(parts[1])
    return total


def function_sizes(obj: Path) -> dict[str, int]:
    """Bytes of every global function of an object (`nm -S`), empty without `nm`."""
    if not shutil.which("nm"):
        return {}
    sizes = {}
    for line in run(["nm", "-S", "--defined-only", str(obj)]).stdout.splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[2] == "T":
            sizes[parts[3]] = int(parts[1], 16)
    return sizes


@dataclass(frozen=True)
class Objects:
    """Object files by contender name, their code sizes and their functions' sizes."""

    paths: dict[str, Path]
    sizes: dict[str, int | None]
    functions: dict[str, dict[str, int]]
    notes: dict[str, str] = field(default_factory=dict)


def compile_object(src: Path, out: Path, includes: list[Path], opt: str = OPT) -> Path:
    run([compiler(), *flags(opt), *[f"-I{d}" for d in includes], "-c", str(src), "-o", str(out)])
    return out


def build_contenders(build_dir: Path, sympy_source: Path, validation_source: Path,
                     opt: str = OPT, unvalidated_source: Path | None = None) -> Objects:
    """Objects of the emitted model, the hand-written, paper and SymPy contenders, and of
    the two pseudo-kernels (the wrapper's validation alone, the sin/cos floor)."""
    includes = [GENERATED_C, CSRC, build_dir]
    sources = {"emitted": GENERATED_C / "delta_model.c",
               "handwritten": CSRC / "handwritten.c",
               "contract_checks": validation_source,
               "trig_floor": CSRC / "trig_floor.c",
               "paper": CSRC / "paper_numeric.c",
               "sympy": sympy_source}
    if unvalidated_source is not None:
        sources["unvalidated"] = unvalidated_source
    if "HAVE_FLOAT" in features():
        sources["float"] = GENERATED_C / "deltaf_model.c"
    with ThreadPoolExecutor(max_workers=2) as pool:  # two compilers at a time
        jobs = {name: pool.submit(compile_object, src, build_dir / f"{name}.o", includes, opt)
                for name, src in sources.items()}
        paths = {name: job.result() for name, job in jobs.items()}
    return Objects(paths, {name: text_size(path) for name, path in paths.items()},
                   {name: function_sizes(path) for name, path in paths.items()})


def features() -> tuple[str, ...]:
    """Optional parts of the emitted C that the harness times when present."""
    found = []
    header = GENERATED_C / "delta_model.h"
    if "delta_inverse_dynamics_batch(" in header.read_text(encoding="utf-8"):
        found.append("HAVE_BATCH")
    if (GENERATED_C / "deltaf_model.h").is_file() and (GENERATED_C / "deltaf_model.c").is_file():
        found.append("HAVE_FLOAT")
    return tuple(found)


def link(build_dir: Path, main_source: Path, objects: list[Path], name: str,
         extra: tuple[str, ...] = (), opt: str = OPT, defines: tuple[str, ...] = ()) -> Path:
    """Compile ``main_source`` with the same flags and link it with ``objects``."""
    exe = build_dir / name
    run([compiler(), *flags(opt), *[f"-D{f}" for f in (*features(), *defines)],
         f"-I{GENERATED_C}", f"-I{CSRC}", f"-I{build_dir}",
         str(main_source), *map(str, objects), "-o", str(exe), *extra, "-lm"])
    return exe
