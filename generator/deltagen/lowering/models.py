"""The models the generator knows, each with its derivative kernels (``MODELS``),
and the export of their CasADi Functions for a user's own tools."""

from __future__ import annotations

from pathlib import Path
from typing import Callable, Sequence

from ..specs import delta4, energy_kernels, kernels, linear_kernels
from .derivatives import casadi_functions, extended

MODELS: dict[str, Callable[[], kernels.ModelSpec]] = {
    "lumped": extended(kernels.lumped_model),
    "rod": extended(energy_kernels.rod_model),
    "linear": extended(linear_kernels.linear_model,
                       (linear_kernels.DTAU_PORT, linear_kernels.DQDD_PORT)),
    "delta4": extended(delta4.delta4_model, (delta4.DTAU4_PORT, delta4.DQDD4_PORT))}


def export_casadi(models: Sequence[str], out_dir: Path) -> list[Path]:
    """Save the CasADi Function of every kernel of the named models as
    ``{out_dir}/{prefix}_{kernel}.casadi`` (load with ``casadi.Function.load``)."""
    unknown = [m for m in models if m not in MODELS]
    if unknown:
        raise ValueError(f"unknown model(s) {unknown}; known models: {sorted(MODELS)}")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name in models:
        model = MODELS[name]()
        for kernel, fun in casadi_functions(model).items():
            path = out_dir / f"{model.prefix}_{kernel}.casadi"
            fun.save(str(path))
            paths.append(path)
    return paths
