"""Loading the emitted NumPy modules from ``generated/python`` (or any folder).

``GENERATED_DIR`` is the repository's ``generated/`` in a source checkout and the
copy inside the package in an installed wheel (see ``locations``).
"""

from __future__ import annotations

import importlib.util
from functools import lru_cache
from pathlib import Path
from types import ModuleType

from ..locations import generated_dir

GENERATED_DIR = generated_dir()


def load_module(path: Path) -> ModuleType:
    """Import an emitted NumPy module from its file (no sys.path change)."""
    spec = importlib.util.spec_from_file_location(path.stem, path)
    if spec is None or spec.loader is None:
        raise ImportError(f"cannot load {path}")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def available_models(root: Path = GENERATED_DIR) -> list[str]:
    """Names of the emitted NumPy modules in ``root/python`` (sorted)."""
    return sorted(q.stem for q in (root / "python").glob("*.py") if q.stem.isidentifier())


def check_model_name(module: object, root: Path = GENERATED_DIR) -> str:
    """``module`` if it names an emitted module of ``root/python``; otherwise a
    ValueError (a path or a non-name) or FileNotFoundError listing the modules."""
    known = available_models(root)
    listing = (f"emitted modules in {root / 'python'}: {', '.join(known)}" if known
               else f"no module is emitted in {root / 'python'}: run `make generate`")
    if not isinstance(module, str) or not module.isidentifier():
        raise ValueError(f"model module {module!r}: must be a module name, not a path; "
                         f"{listing}")
    if module not in known:
        raise FileNotFoundError(f"unknown model module {module!r}; {listing}")
    return module


def family_of(module: ModuleType) -> str:
    """The family of an emitted NumPy module, from its PARAMS: "linear" for the
    nine parameters of the linear Delta (m_carriage among them), "four_axis" for the
    nineteen of the four-axis Delta (h_shaft among them), else "rotary"."""
    names = getattr(module, "PARAMS", ())
    return "linear" if "m_carriage" in names else "four_axis" if "h_shaft" in names else "rotary"


@lru_cache(maxsize=None)
def generated_model(module: str = "delta_model", root: Path = GENERATED_DIR) -> ModuleType:
    """The emitted NumPy module ``root/python/<module>.py`` (cached per process)."""
    return load_module(root / "python" / f"{check_model_name(module, root)}.py")
