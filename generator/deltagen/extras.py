"""The optional parts of deltagen and the one-line answer when one is missing.

The installed tool needs only NumPy.  Commands that draw need the extra
``figures`` (matplotlib); regeneration needs ``generate`` (SymPy, CasADi,
Jinja2); the MuJoCo peer needs ``mujoco``.  Those commands import their
modules through ``import_optional``, so a missing package is reported as the
pip command that installs it, not as a traceback.
"""

from __future__ import annotations

import importlib
from types import ModuleType

#: Top-level package -> the extra of pyproject.toml that installs it.
EXTRA_OF_PACKAGE: dict[str, str] = {
    "sympy": "generate", "casadi": "generate", "jinja2": "generate",
    "matplotlib": "figures", "mujoco": "mujoco", "toppra": "cycle",
}


class MissingExtraError(RuntimeError):
    """A command needs a package of an extra that is not installed."""


def missing_extra_message(package: str, purpose: str) -> str:
    """``purpose needs PACKAGE, which is not installed: pip install 'deltagen[EXTRA]'``."""
    extra = EXTRA_OF_PACKAGE[package]
    return (f"{purpose} needs {package}, which is not installed: "
            f"pip install 'deltagen[{extra}]'")


def import_optional(module: str, purpose: str) -> ModuleType:
    """Import ``module``; if a package of an extra is missing, raise MissingExtraError
    naming the extra.  Any other import error propagates unchanged."""
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:
        package = (exc.name or "").partition(".")[0]
        if package not in EXTRA_OF_PACKAGE:
            raise
        raise MissingExtraError(missing_extra_message(package, purpose)) from None
