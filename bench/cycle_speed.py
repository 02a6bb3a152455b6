"""Speed figures of docs/cycle.md: the fixed-path optimum on 1000 grid points by
this project's TOPP-RA (kernels + vertex-enumeration LPs) and by the toppra
library on the same path and limits, and the free-path OCP, each repeated, as
median and range of wall-clock and CPU time.
Run: .venv/bin/python -m bench.cycle_speed (about two minutes)."""

from __future__ import annotations

import statistics
import sys
import time
from dataclasses import replace

from deltagen.cycle import solve as S
from deltagen.cycle.crosscheck import toppra_time
from deltagen.cycle.topp import topp
from deltagen.description.limits import load_limits
from deltagen.description.params import load_robot, preset_path
from deltagen.checking.runtime import generated_model


def _timed(fn, repeats: int):
    wall, cpu, value = [], [], None
    for _ in range(repeats):
        w, c = time.perf_counter(), time.process_time()
        value = fn()
        wall.append(time.perf_counter() - w)
        cpu.append(time.process_time() - c)
    return value, wall, cpu


def _fmt(xs) -> str:
    return f"{statistics.median(xs):.3f} ({min(xs):.3f}-{max(xs):.3f})"


def main(preset: str = "autonox_rl5", payload: float = 1.0) -> int:
    path = preset_path(preset)
    setup = S.CycleSetup(replace(load_robot(path), m_payload=payload), load_limits(path))
    model, p = generated_model(setup.model), setup.robot.as_tuple()
    leg = S.cycle_legs(model, setup)[0]
    print(f"{preset}, payload {payload} kg, one leg, 1000 grid segments; seconds, median "
          "(min-max) of 7\n| method | leg time (s) | wall (s) | CPU (s) |\n|---|---:|---:|---:|")
    for name, fn in (("deltagen TOPP-RA (kernels)", lambda: topp(model, p, leg, setup.limits,
                                                                  1000).time),
                     ("toppra 0.6, q(s) spline of 2000 samples",
                      lambda: toppra_time(model, p, leg, setup.limits, 1000, 2000)),
                     ("toppra 0.6, q(s) spline of 8000 samples",
                      lambda: toppra_time(model, p, leg, setup.limits, 1000, 8000))):
        value, wall, cpu = _timed(fn, 7)
        print(f"| {name} | {value:.5f} | {_fmt(wall)} | {_fmt(cpu)} |", flush=True)
    res, wall, cpu = _timed(lambda: S.solve_cycle(setup, time.perf_counter), 3)
    print(f"\nwhole command's solve (both legs, fixed + free), 3 runs: wall {_fmt(wall)} s, "
          f"CPU {_fmt(cpu)} s; of the last: " + ", ".join(f"{k} {v:.2f} s"
                                                        for k, v in res.timings.items())
          + "; IPOPT " + ", ".join(f"{s.status} in {s.iterations} it" for s in res.solutions))
    return 0


if __name__ == "__main__":
    sys.exit(main())
