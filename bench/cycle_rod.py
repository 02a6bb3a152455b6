"""The rod-model check of docs/cycle.md: each preset's lumped-model optimum (fixed
and free path, payload 0 and 1 kg) driven on the forearms-as-rods model, its peak
|tau| / tau_max there, and the share of tau_max to plan with so that it holds.
Run: .venv/bin/python -m bench.cycle_rod (a few minutes)."""

from __future__ import annotations

import sys
from dataclasses import replace

from deltagen.cycle import solve as S
from deltagen.cycle.verify import fixed_planner, plant_margin
from deltagen.description.limits import load_limits
from deltagen.description.params import load_robot, preset_names, preset_path
from deltagen.checking.runtime import generated_model


def main() -> int:
    model, rod = generated_model("delta_model"), generated_model("delta_rod_model")
    functions = S.casadi_functions("delta_model")
    print("| robot | payload (kg) | path | peak tau/tau_max on the rod plant | plan with "
          "tau_max x | rod peak then | cycle (s) then / before |\n|---|---:|---|---:|---:|---:|---:|")
    for name in preset_names():
        path = preset_path(name)
        limits = load_limits(path)
        for kg in (0.0, 1.0):
            setup = S.CycleSetup(replace(load_robot(path), m_payload=kg), limits)
            res = S.solve_cycle(setup)
            p = setup.robot.as_tuple()
            for label, plan in (("fixed", fixed_planner(model, p, res.legs)),
                                ("free", S.free_planner(res, functions))):
                m = plant_margin(plan, rod, p, limits)
                print(f"| {name} | {kg:g} | {label} | {m.ratio:.4f} | {m.factor:.4f} | "
                      f"{m.ratio_after:.4f} | {m.time_after:.4f} / {m.time:.4f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
