"""Loading the emitted NumPy modules from ``generated/python`` (or any folder)."""

from __future__ import annotations

import importlib.util
from functools import lru_cache
from pathlib import Path
from types import ModuleType

GENERATED_DIR = Path(__file__).resolve().parents[2] / "generated"


def load_module(path: Path) -> ModuleType:
    """Import an emitted NumPy module from its file (no sys.path change)."""
    spec = importlib.util.spec_from_file_location(path.stem, path)
    if spec is None or spec.loader is None:
        raise ImportError(f"cannot load {path}")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@lru_cache(maxsize=None)
def generated_model(module: str = "delta_model", root: Path = GENERATED_DIR) -> ModuleType:
    """The emitted NumPy module ``root/python/<module>.py`` (cached per process)."""
    path = root / "python" / f"{module}.py"
    if not path.is_file():
        raise FileNotFoundError(f"{path} does not exist: run `make generate`")
    return load_module(path)
