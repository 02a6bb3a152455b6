"""Validation of command-line values: every error names the option and the value.

The bounds keep a command from running for hours or exhausting memory on a
typing slip; they lie far above anything the README, the Makefile or the
tests use (the README's runs take 1600 and 2400 control steps, grids of 41
and 26 points).
"""

from __future__ import annotations

import math
from pathlib import Path

#: Most control steps of one simulated run (100 s at 1 kHz, about 5 min of CPU).
MAX_STEPS = 100_000
#: Grid points per axis: ``workspace`` samples GRID^3 points, ``figure mass-matrix`` GRID^2.
WORKSPACE_GRID = (3, 151)
MASS_MATRIX_GRID = (2, 1001)
#: Options that take a path or a name, where an empty string is a slip, not a default.
NONEMPTY = ("robot", "preset", "out", "models", "kernels", "opt")


def count(option: str, value: int, lo: int, hi: int | None = None) -> int:
    """``value`` if lo <= value <= hi (hi None: no upper bound), else ValueError."""
    if value < lo or (hi is not None and value > hi):
        allowed = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
        raise ValueError(f"{option} = {value!r}: must be an integer {allowed}")
    return value


def positive(option: str, value: float, unit: str) -> float:
    """``value`` if finite and > 0, else ValueError."""
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f"{option} = {value!r} {unit}: must be finite and > 0")
    return value


def steps(what: str, n: float) -> int:
    """The number of control steps ``n`` of a run, at most ``MAX_STEPS``."""
    if not n <= MAX_STEPS:
        raise ValueError(f"{what}: {n:.4g} control steps, more than the limit of "
                         f"{MAX_STEPS} (100 s at 1 kHz)")
    return int(round(n))


def nonempty(args) -> None:
    """No option of ``NONEMPTY`` given as an empty string."""
    for name in NONEMPTY:
        if getattr(args, name, None) == "":
            raise ValueError(f"--{name} = '': empty; give a value or leave the option out")


def png_path(out: str | None, default: Path, default_name: str) -> Path:
    """Where a figure goes: ``default`` without --out, inside --out when it is a
    directory, else --out itself, which must end in .png."""
    if out is None:
        return default
    path = Path(out)
    if path.is_dir():
        return path / default_name
    if path.suffix.lower() != ".png":
        raise ValueError(f"--out = {out!r}: must be a .png file or an existing directory")
    return path
