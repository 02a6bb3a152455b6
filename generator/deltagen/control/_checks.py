"""The one validation rule the configuration dataclasses share."""

from __future__ import annotations

import math
from numbers import Real


def check_positive(obj: object, *names: str, unit: str = "") -> None:
    """Raise ValueError naming ``Class.field = value unit`` unless every named
    field of ``obj`` is a finite number > 0."""
    for name in names:
        value = getattr(obj, name)
        number = isinstance(value, Real) and not isinstance(value, bool)
        if not (number and math.isfinite(value) and value > 0):
            shown = f"{value!r} {unit}".rstrip()
            raise ValueError(f"{type(obj).__name__}.{name} = {shown}: must be finite and > 0")
