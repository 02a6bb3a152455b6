"""The generation pipeline: derive, lower, emit, then swap the output folder in place.

The output is written into a temporary sibling folder and moved into place
only when every stage has succeeded, so a failure leaves the previous
``generated/`` untouched.  The same inputs give the same bytes.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import tempfile
import time
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path

from ..lowering import opcount
from ..lowering import sx as lowering
from ..lowering.models import MODELS
from ..specs import kernels
from . import c_code as emit_c
from . import numpy_code as emit_numpy
from .templating import TEMPLATE_DIR

# Models that also get a single-precision C flavour, and its prefix.
SINGLE_PRECISION: dict[str, str] = {"lumped": "deltaf", "linear": "deltaf_linear"}
PACKAGE_DIR = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class GenerationConfig:
    """What to generate and where."""

    out_dir: Path
    models: tuple[str, ...] = ("lumped", "rod", "linear", "delta4")


@dataclass
class GenerationReport:
    """Stage timings (s) and per-kernel operation counts of one generation."""

    stages: list[tuple[str, float]] = field(default_factory=list)
    operations: dict[str, dict[str, int]] = field(default_factory=dict)
    files: list[Path] = field(default_factory=list)
    c_variants: list = field(default_factory=list)


# The sources that shape the emitted files (the input hash covers them): the
# subpackages of the pipeline up to emission, the status codes, the templates.
SHAPING_PACKAGES: tuple[str, ...] = ("description", "derivation", "specs", "lowering", "emission")
SHAPING_FILES: tuple[str, ...] = ("status.py",)


def shaping_sources() -> list[Path]:
    """Every source file that shapes the output, in a fixed order."""
    paths = [PACKAGE_DIR / f for f in SHAPING_FILES]
    for package in SHAPING_PACKAGES:
        paths += sorted((PACKAGE_DIR / package).glob("*.py"))
    return paths + sorted(TEMPLATE_DIR.glob("*.j2"))


def input_hash() -> str:
    """SHA-256 over ``shaping_sources()``, each named by its path inside the package."""
    digest = hashlib.sha256()
    for path in shaping_sources():
        name = (path.relative_to(PACKAGE_DIR).as_posix() if path.is_relative_to(PACKAGE_DIR)
                else path.name)
        digest.update(name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


#: The packages whose versions shape the emitted bytes (mpmath prints SymPy's
#: floats).  NumPy and the Python version do not: no emitter imports NumPy, and
#: Python 3.10 to 3.13 give the same bytes, so neither is recorded.
SHAPING_TOOLS: tuple[str, ...] = ("sympy", "mpmath", "casadi", "jinja2")


def manifest() -> dict[str, object]:
    """Versions of the tools that shape the output, and the input hash (no dates)."""
    tools = {name: metadata.version(name) for name in SHAPING_TOOLS}
    return {"generator": "deltagen", "input_sha256": input_hash(), "tools": tools}


def _timed(report: GenerationReport, stage: str, fn, *args, progress=None):
    start = time.perf_counter()
    result = fn(*args)
    elapsed = time.perf_counter() - start
    report.stages.append((stage, elapsed))
    if progress:
        progress(stage, elapsed)
    return result


def _emit_c_variant(model: kernels.ModelSpec, variant: emit_c.CVariant, tmp: Path,
                    report: GenerationReport, progress) -> None:
    lowered = _timed(report, f"lower {variant.prefix}", lowering.lower_model, model,
                     variant.prefix, variant.tolerances, progress=progress)
    if variant.real == "double":
        for lk in lowered:
            report.operations[f"{variant.prefix}_{lk.spec.name}"] = opcount.count_operations(
                lk.function)
    files, ckernels = _timed(report, f"emit C {variant.prefix}", emit_c.emit_c, model, lowered,
                             tmp / "c", variant, progress=progress)
    report.files += files
    report.c_variants.append((variant, ckernels))


def _emit_model(name: str, model: kernels.ModelSpec, tmp: Path, report: GenerationReport,
                progress) -> None:
    _emit_c_variant(model, emit_c.CVariant(model.prefix, model.module,
                                           parameters=model.parameters), tmp, report, progress)
    if name in SINGLE_PRECISION:
        prefix = SINGLE_PRECISION[name]
        variant = emit_c.CVariant(prefix, prefix + model.module.removeprefix(model.prefix),
                                  "float", emit_c.FLOAT_TOLERANCES, model.parameters)
        _emit_c_variant(model, variant, tmp, report, progress)
    report.files += _timed(report, f"emit NumPy {model.prefix}", emit_numpy.emit_numpy, model,
                           tmp / "python", progress=progress)


def generate(config: GenerationConfig, progress=None) -> GenerationReport:
    """Run every stage into a temporary folder, then replace ``config.out_dir`` with it;
    an exception in any stage leaves the previous output in place."""
    unknown = [m for m in config.models if m not in MODELS]
    if unknown:
        raise ValueError(f"unknown model(s) {unknown}; known models: {sorted(MODELS)}")
    out = config.out_dir.resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    report = GenerationReport()
    with tempfile.TemporaryDirectory(prefix=f".{out.name}-", dir=out.parent) as tmp_name:
        tmp = Path(tmp_name) / out.name
        (tmp / "c").mkdir(parents=True)
        (tmp / "python").mkdir()
        for name in config.models:
            model = _timed(report, f"derive {name}", MODELS[name], progress=progress)
            _emit_model(name, model, tmp, report, progress)
        (tmp / "fuzz").mkdir()
        # the fuzz target and its truth are written for the rotary family's parameters
        # (and need its single-precision flavour): none without the rotary models
        rotary = [(v, ks) for v, ks in report.c_variants if v.parameters.family == "rotary"]
        if any(v.real == "float" for v, _ in rotary):
            report.files += emit_c.emit_fuzz(rotary, tmp / "fuzz")
        report.files += emit_c.emit_build_files(report.c_variants, tmp / "c")
        (tmp / "manifest.json").write_text(json.dumps(manifest(), indent=2, sort_keys=True)
                                           + "\n", encoding="utf-8")
        _swap_in(tmp, out)
    report.files = [out / f.relative_to(tmp) for f in report.files]
    return report


def _swap_in(new: Path, out: Path) -> None:
    """Replace ``out`` by ``new`` with two renames; the old tree is removed last."""
    old = new.parent / (out.name + ".old")
    if out.exists():
        out.rename(old)
    new.rename(out)
    if old.exists():
        shutil.rmtree(old)
