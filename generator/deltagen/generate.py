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
from typing import Callable

from . import derivatives, emit_c, emit_numpy, kernels, linear_kernels, lowering, opcount, rod
from .templating import TEMPLATE_DIR

MODELS: dict[str, Callable[[], kernels.ModelSpec]] = {
    "lumped": derivatives.extended(kernels.lumped_model),
    "rod": derivatives.extended(rod.rod_model),
    "linear": derivatives.extended(linear_kernels.linear_model,
                                   (linear_kernels.DTAU_PORT, linear_kernels.DQDD_PORT))}
# Models that also get a single-precision C flavour, and its prefix.
SINGLE_PRECISION: dict[str, str] = {"lumped": "deltaf"}
PACKAGE_DIR = Path(__file__).resolve().parent


@dataclass(frozen=True)
class GenerationConfig:
    """What to generate and where."""

    out_dir: Path
    models: tuple[str, ...] = ("lumped", "rod", "linear")


@dataclass
class GenerationReport:
    """Stage timings (s) and per-kernel operation counts of one generation."""

    stages: list[tuple[str, float]] = field(default_factory=list)
    operations: dict[str, dict[str, int]] = field(default_factory=dict)
    files: list[Path] = field(default_factory=list)
    c_variants: list = field(default_factory=list)


# The modules whose source shapes the emitted files (the input hash covers them).
SHAPING_MODULES: tuple[str, ...] = (
    "params", "symbols", "geometry", "constraints", "program", "kinematics", "dynamics",
    "kernels", "lowering", "emit_c", "emit_numpy", "templating", "generate",
    "lagrange", "rod", "forces", "identification", "derivatives", "constrained", "status",
    "family", "paramset", "linear_params", "linear_chain", "linear_kernels",
)


def input_hash() -> str:
    """SHA-256 over the sources that shape the output: SHAPING_MODULES and the templates."""
    digest = hashlib.sha256()
    paths = ([PACKAGE_DIR / f"{m}.py" for m in sorted(SHAPING_MODULES)]
             + sorted(TEMPLATE_DIR.glob("*.j2")))
    for path in paths:
        digest.update(path.name.encode())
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


def generate(config: GenerationConfig, progress=None,
             fail_after: str | None = None) -> GenerationReport:
    """Run every stage into a temporary folder, then replace ``config.out_dir`` with it.

    ``fail_after`` names a stage after which to raise, to test that a failed
    generation leaves the previous output in place.
    """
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
            if fail_after == f"emit {name}":
                raise RuntimeError(f"generation stopped on purpose after 'emit {name}'")
        (tmp / "fuzz").mkdir()
        # the fuzz target and its truth are written for the rotary family's parameters
        report.files += emit_c.emit_fuzz([(v, ks) for v, ks in report.c_variants
                                          if v.parameters.family == "rotary"], tmp / "fuzz")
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
