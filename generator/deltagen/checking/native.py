"""The emitted C batch kernels from NumPy, through ctypes, where a C compiler is available.

``native_model(module)`` compiles ``generated/c/<module>.c`` once per process
(the strict flags of ``check.STRICT_FLAGS``: plain ``-O2``, the portable
vector build of the batch kernels) into a temporary folder and returns a
``NativeModel``; without a C compiler it returns None and callers keep the
emitted NumPy module.  ``NativeModel.call(name, p, *arrays)`` takes the NumPy
kernel's arguments (leading axes broadcast, last axis 3), runs
``<prefix>_<name>_batch`` over all states in one call and returns
``(outputs, worst)``: the outputs shaped like the NumPy kernel's, NaN in the
states that failed, and the largest status code met (0 when all are OK).
The kernels' signatures come from the emitted header, so every
single-output kernel of every double model is available.
"""

from __future__ import annotations

import ctypes
import re
import subprocess
import tempfile
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from .check import STRICT_FLAGS, c_compiler
from .runtime import GENERATED_DIR, check_model_name

_DECL = re.compile(r"^int (\w+)_batch\(const \w+_params \*p, size_t n((?:, (?:const )?double "
                   r"\*\w+)+)\);", re.MULTILINE)
_SINGLE = re.compile(r"^int (\w+)\(const \w+_params \*p((?:, (?:const )?double \w+\[\d+\])+)\);",
                     re.MULTILINE)
_PORT = re.compile(r", (const )?double (\w+)\[(\d+)\]")
_DBL = ctypes.POINTER(ctypes.c_double)


@dataclass(frozen=True)
class BatchKernel:
    """One batch kernel: its C function, input sizes and output size per state."""

    function: object
    inputs: tuple[int, ...]
    output: int
    shape: tuple[int, ...]       # of the output per state, as the header documents it


class NativeModel:
    """The batch kernels of one emitted C model, loaded with ctypes."""

    def __init__(self, library: Path, header: Path, prefix: str) -> None:
        self.library = ctypes.CDLL(str(library))
        self.kernels: dict[str, BatchKernel] = {}
        text = header.read_text(encoding="utf-8")
        batched = {m[1] for m in _DECL.finditer(text)}
        for m in _SINGLE.finditer(text):
            ports = [(const, int(size)) for const, _, size in _PORT.findall(m[2])]
            outs = [size for const, size in ports if not const]
            if m[1] not in batched or len(outs) != 1:
                continue
            fn = getattr(self.library, m[1] + "_batch")
            fn.restype = ctypes.c_int
            block = text[text.index(f" * {m[1]}: "): m.start()]
            shape = tuple(int(s) for s in re.search(r"\* +out +\w+ +\[([\dx]+)\]", block)[1]
                          .split("x"))
            self.kernels[m[1][len(prefix) + 1:]] = BatchKernel(
                fn, tuple(size for const, size in ports if const), outs[0], shape)

    def call(self, name: str, p, *arrays) -> tuple[np.ndarray, int]:
        """(outputs (..., *shape), worst status) of kernel ``name`` over every state."""
        kernel = self.kernels[name]
        if len(arrays) != len(kernel.inputs):
            raise TypeError(f"{name} takes p and {len(kernel.inputs)} state arrays")
        ins = np.broadcast_arrays(*[np.asarray(a, dtype=np.float64) for a in arrays])
        lead = ins[0].shape[:-1]
        flat = [np.ascontiguousarray(a.reshape(-1, a.shape[-1])) for a in ins]
        n = flat[0].shape[0]
        out = np.empty((n, kernel.output))
        params = (ctypes.c_double * len(p))(*[float(v) for v in p])
        worst = kernel.function(params, ctypes.c_size_t(n), *[a.ctypes.data_as(_DBL) for a in flat],
                                out.ctypes.data_as(_DBL))
        return out.reshape(lead + kernel.shape), int(worst)


@lru_cache(maxsize=None)
def native_model(module: str = "delta_model", root: Path = GENERATED_DIR) -> NativeModel | None:
    """The compiled batch kernels of ``root/c/<module>.c``, or None without a C compiler
    or without that C file (cached per process; the library lives in a temporary folder)."""
    check_model_name(module, root)
    source, header = root / "c" / f"{module}.c", root / "c" / f"{module}.h"
    cc = c_compiler()
    if cc is None or not source.is_file():
        return None
    folder = Path(tempfile.mkdtemp(prefix="deltagen-native-"))
    library = folder / f"lib{module}.so"
    subprocess.run([cc, *STRICT_FLAGS, "-fPIC", "-shared", str(source), "-o", str(library),
                    "-lm"], check=True, capture_output=True, text=True)
    return NativeModel(library, header, module.removesuffix("_model"))  # delta_rod_model: delta_rod
