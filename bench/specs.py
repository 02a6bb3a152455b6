"""The default model's kernel specifications and lowered Functions, built once per process."""

from __future__ import annotations

import functools


@functools.lru_cache(maxsize=None)
def model_spec():
    """The default model's kernel specifications (derived once per process)."""
    from deltagen.specs import kernels

    return kernels.lumped_model()


@functools.lru_cache(maxsize=None)
def lowered():
    """name -> CasADi Function of every kernel (deltagen.lowering.sx, once per process)."""
    from deltagen.lowering import sx as lowering

    return {lk.spec.name: lk.function for lk in lowering.lower_model(model_spec())}
