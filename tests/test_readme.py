"""The README's claims that code can check: the C embedding snippet builds and is right."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import numpy as np

from conftest import C_DIR, C_FLAGS, c_compiler, compile_c

README = Path(__file__).resolve().parents[1] / "README.md"


def _snippet(tag: str) -> str:
    text = README.read_text(encoding="utf-8")
    match = re.search(rf"<!-- snippet: {tag}\b.*?-->\n```c\n(.*?)```", text, re.DOTALL)
    assert match, f"README has no C snippet tagged {tag!r}"
    return match.group(1)


def test_embedding_snippet_compiles_strictly_and_prints_the_kernels_values(tmp_path, model):
    src = tmp_path / "my_controller.c"
    src.write_text(_snippet("embed"))
    exe = tmp_path / "my_controller"
    flags = [f for f in C_FLAGS if f != "-fPIC"]
    compile_c([c_compiler(), *flags, f"-I{C_DIR}", str(src),
               *map(str, sorted(C_DIR.glob("*.c"))), "-lm", "-o", str(exe)], "README snippet")
    out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout
    values = {k: np.array(v.split(), dtype=float)
              for k, v in re.findall(r"^(\w+) = (.*)$", out, re.MULTILINE)}
    p = (0.330, 0.125, 0.420, 1.055, 3.594, 0.0, 1.05, 3.696, 0.226, 0.626175, 2.0 / 3.0, 9.81)
    q, qd, qdd = np.array([0.3, 0.2, 0.4]), np.array([1.0, -0.5, 0.2]), np.array([10.0, 0, -5.0])
    x = model.fk(p, q)
    np.testing.assert_allclose(values["x"], x, atol=1e-9)
    np.testing.assert_allclose(values["M00"], model.mass_matrix(p, q, x)[0, 0], atol=1e-9)
    np.testing.assert_allclose(values["tau"], model.inverse_dynamics(p, q, qd, qdd), atol=1e-9)
