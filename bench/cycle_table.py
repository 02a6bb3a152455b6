"""The table of docs/cycle.md: cycle time and cycles per minute of every preset at
payloads 0, 0.1 and 1 kg, fixed and free path, with the active limits, and the
time each solve took.  Run: .venv/bin/python -m bench.cycle_table (a few minutes)."""

from __future__ import annotations

import sys
import time
from dataclasses import replace

from deltagen.cycle.solve import CycleSetup, solve_cycle
from deltagen.cycle.summary import active_share
from deltagen.description.limits import load_limits
from deltagen.description.params import load_robot, preset_names, preset_path

PAYLOADS = (0.0, 0.1, 1.0)


def _active(traj, limits) -> str:
    share = active_share(traj, limits)
    return ", ".join(f"{k} {100 * v:.0f} %" for k, v in sorted(share.items(), key=lambda kv: -kv[1]))


def main() -> int:
    print("| robot | payload (kg) | fixed path (s) | cycles/min | free path (s) | cycles/min | "
          "free faster by | active on the fixed path (share of the cycle) | active on the free "
          "path | TOPP (s) | OCP (s) |")
    print("|---|---:|---:|---:|---:|---:|---:|---|---|---:|---:|")
    for name in preset_names():
        path = preset_path(name)
        robot, limits = load_robot(path), load_limits(path)
        for kg in PAYLOADS:
            res = solve_cycle(CycleSetup(replace(robot, m_payload=kg), limits), time.perf_counter)
            fx, fr = res.fixed.time, res.free.time
            status = "" if all(s.status == "Solve_Succeeded" for s in res.solutions) else " (!)"
            print(f"| {name}{' (cycle x %.2f)' % res.scale if res.scale < 1 else ''} | {kg:g} | "
                  f"{fx:.4f} | {60 / fx:.1f} | {fr:.4f}{status} | {60 / fr:.1f} | "
                  f"{100 * (1 - fr / fx):.1f} % | {_active(res.fixed, limits)} | "
                  f"{_active(res.free, limits)} | {res.timings['fixed_path_s']:.2f} | "
                  f"{res.timings['free_path_s']:.1f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
