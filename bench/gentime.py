"""The time of `deltagen generate` (what `make generate` runs once the venv exists)."""

from __future__ import annotations

import sys
import time

from .build import run


def section(cfg, work, model, res) -> list[str]:
    from deltagen.emission.pipeline import MODELS

    models = ",".join(MODELS)
    times = []
    for k in range(2):
        out = work / f"generated-{k}"
        t0 = time.perf_counter()
        run([sys.executable, "-m", "deltagen", "generate", "--models", models, "--out", str(out)])
        times.append(time.perf_counter() - t0)
    res.targets["`deltagen generate` for all models < 30 s"] = (
        f"{min(times):.1f} s {'met' if min(times) < 30 else '**not met**'}")
    return ["## Generation", "",
            f"`deltagen generate --models {models}` (derivation, lowering, C and NumPy "
            "emission, strict C99 compile check, self-check), into a scratch folder, wall "
            f"clock: {min(times):.1f} s best of 2 ({', '.join(f'{t:.1f}' for t in times)} s); "
            "target: all models under 30 s."]
