"""Contender (e): MuJoCo on the same robot, loops closed by equality constraints.

Per evaluation, mj_forward against the emitted forward dynamics (C, same
states, interleaved).  Over one simulated second of free motion under a
constant torque (the holding torque of the start pose), CPU time and final
error against a tight reference (RK4 on the emitted dynamics at 1e-5 s), for
mj_step at 10 kHz and for RK4 on the emitted dynamics at the largest step of a
ladder that is at least as accurate.  All of it runs in C (bench/csrc/mujoco_bench.c
linked with the wheel's libmujoco).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import build
from .ctiming import Spread

TIMESTEP = 1e-4                      # mj_step at 10 kHz
Q0 = np.array([0.1, 0.25, 0.35])     # rad, start pose of the free motion
QD0 = np.array([1.0, -0.5, 0.5])     # rad/s
T_END = 1.0                          # s
REST_AGREEMENT = 1e-3                # mj_forward at rest: only the constraints' softness


def mujoco_paths() -> tuple[Path, Path]:
    """(include dir, shared library) of the installed mujoco wheel."""
    import mujoco

    root = Path(mujoco.__file__).resolve().parent
    libs = sorted(root.glob("libmujoco.so*"))
    if not libs or not (root / "include" / "mujoco" / "mujoco.h").is_file():
        raise RuntimeError(f"no libmujoco or headers in {root}")
    return root / "include", libs[-1]


def build_exe(work: Path, opt: str = build.OPT) -> Path:
    include, lib = mujoco_paths()
    emitted = build.compile_object(build.GENERATED_C / "delta_model.c", work / "emitted_mj.o",
                                   [build.GENERATED_C], opt)
    return build.link(work, build.CSRC / "mujoco_bench.c", [emitted], "mujoco_bench",
                      extra=(f"-I{include}", str(lib), f"-Wl,-rpath,{lib.parent}"), opt=opt)


# MuJoCo flavours: (integrator, solref, solimp); stiff = the project peer's defaults.
FLAVOURS = {
    "stiff": ("Euler", (2 * TIMESTEP, 1.0), (0.9999, 0.9999, 0.001, 0.5, 2.0)),
    "stiff_rk4": ("RK4", (2 * TIMESTEP, 1.0), (0.9999, 0.9999, 0.001, 0.5, 2.0)),
    "default": ("Euler", (0.02, 1.0), (0.9, 0.95, 0.001, 0.5, 2.0)),
}
LABELS = {"stiff": "Euler, stiff equalities (solref 2·dt, solimp 0.9999)",
          "stiff_rk4": "RK4, stiff equalities (solref 2·dt, solimp 0.9999)",
          "default": "Euler, MuJoCo's default solref/solimp"}


def mjcf_text(p, flavour: str) -> str:
    """The lumped model of the project's MuJoCo peer (generator/deltagen/mujoco_model.py)."""
    from deltagen.peers import mujoco_model

    integrator, solref, solimp = FLAVOURS[flavour]
    opts = mujoco_model.SimOptions(timestep=TIMESTEP, integrator=integrator, solref=solref,
                                   solimp=solimp)
    return mujoco_model.mjcf(p, "lumped", opts)


@dataclass(frozen=True)
class SimRecord:
    integrator: str
    dt: float
    cpu: float
    err: float
    failed: bool


def parse_sim(text: str) -> list[SimRecord]:
    out = []
    for line in text.splitlines():
        rec = line.split()
        if rec and rec[0] == "sim":
            out.append(SimRecord(rec[1], float(rec[2]), float(rec[3]), float(rec[4]),
                                 len(rec) > 5))
    return out


def evaluation(exe: Path, xml: Path, states_file: Path, reps: int, check: bool = True):
    """mj_forward against the emitted forward dynamics; with ``check``, assert that the
    model agrees with the emitted dynamics at rest (only a stiff model does)."""
    text = build.run([str(exe), "eval", str(xml), str(states_file), str(reps)]).stdout
    ns: dict[str, list[float]] = {"mj_forward": [], "emitted": []}
    agree = {}
    for line in text.splitlines():
        rec = line.split()
        if rec[0] == "time":
            ns[rec[1]].append(float(rec[3]))
        elif rec[0] == "agree":
            agree[rec[1]] = float(rec[2])
    if check and not agree["mj_forward_at_rest"] <= REST_AGREEMENT:
        raise AssertionError(f"MuJoCo model disagrees with the emitted dynamics at rest: "
                             f"{agree['mj_forward_at_rest']:.2e}")
    ratio = Spread.of(np.asarray(ns["mj_forward"]) / np.asarray(ns["emitted"]))
    return Spread.of(ns["mj_forward"]), Spread.of(ns["emitted"]), ratio, agree


def simulate(exe: Path, xml: Path, states_file: Path, model, p, t_end: float = T_END
             ) -> list[SimRecord]:
    x0 = model.fk(p, Q0)
    tau = model.gravity(p, Q0, x0)
    args = [f"{v:.17g}" for v in (*Q0, *QD0, *tau)]
    text = build.run([str(exe), "sim", str(xml), str(states_file), *args, str(t_end)]).stdout
    return parse_sim(text)


def matching_step(records: list[SimRecord], target_err: float) -> SimRecord | None:
    """The RK4 run at the largest step whose error is at most target_err."""
    ok = [r for r in records if r.integrator == "rk4_emitted" and not r.failed
          and r.err <= target_err]
    return max(ok, key=lambda r: r.dt) if ok else None


def section(cfg, work, model, res) -> list[str]:
    exe = build_exe(work, cfg.opt)
    states_file = work / "states.bin"
    evals, sims = {}, {}
    for name in FLAVOURS:
        xml = work / f"delta_{name}.xml"
        xml.write_text(mjcf_text(cfg.robot, name), encoding="utf-8")
        if name != "stiff_rk4":  # mj_forward does not depend on the integrator
            evals[name] = evaluation(exe, xml, states_file, cfg.c_reps, check=name == "stiff")
        sims[name] = simulate(exe, xml, states_file, model, cfg.robot)
    record_targets(res, evals, sims)
    return render(evals, sims)


def record_targets(res, evals, sims) -> None:
    """The two MuJoCo targets, against the stiff (accurate) MuJoCo model."""
    if res is None:
        return
    ratio = evals["stiff"][2].median
    res.targets["≥ 20× faster than mj_forward per evaluation"] = (
        f"{ratio:.1f}× {'met' if ratio >= 20 else '**not met**'}")
    records = sims["stiff"]
    mj = next(r for r in records if r.integrator == "mj_step")
    rk = matching_step(records, mj.err)
    cpu = mj.cpu / rk.cpu if rk else 0.0
    res.targets["≥ 50× less CPU than MuJoCo (mj_step, 10 kHz) for the same accuracy"] = (
        f"{cpu:.0f}× {'met' if cpu >= 50 else '**not met**'}")


def _sim_rows(sims) -> list[str]:
    rows = []
    for name, records in sims.items():
        mj = next(r for r in records if r.integrator == "mj_step")
        rk = matching_step(records, mj.err)
        if rk is None:
            rows.append(f"| {LABELS[name]} | {mj.cpu * 1e3:.1f} | {mj.err:.1e} | none of the "
                        "ladder | — | — | — |")
            continue
        top = rk.dt == max(r.dt for r in records if r.integrator == "rk4_emitted")
        rows.append(f"| {LABELS[name]} | {mj.cpu * 1e3:.1f} | {mj.err:.1e} | "
                    f"{rk.dt:g}{' (top of the ladder)' if top else ''} | "
                    f"{rk.cpu * 1e3:.3f} | {rk.err:.1e} | {mj.cpu / rk.cpu:.0f}× |")
    return rows


def _eval_rows(evals) -> list[str]:
    rows = []
    for name, (mj, em, ratio, agree) in evals.items():
        rows.append(f"| {LABELS[name]} | {mj.fmt()} | {em.fmt()} | {ratio.fmt(1)} | "
                    f"{agree['mj_forward_at_rest']:.1e} | {agree['mj_forward']:.1e} |")
    return rows


def render(evals, sims) -> list[str]:
    return [
        "## MuJoCo on the same robot", "",
        "MJCF: the lumped model of the project's MuJoCo peer (`deltagen.peers.mujoco_model`): "
        "three hinged arms, the plate on three slide joints, each loop closed by a tendon "
        "equality (forearm length). Timed in C against libmujoco, the "
        "two contenders alternating over chunks of 100 states, median over the chunks per "
        "repetition. mj_forward includes setting qpos, qvel and qfrc_applied.", "",
        "| MuJoCo model | mj_forward ns | emitted forward dynamics ns | mj_forward ÷ emitted "
        "(target ≥ 20) | qacc difference at rest | at the states' speeds |",
        "|---|---|---|---|---|---|", *_eval_rows(evals), "",
        "Differences: max |qacc − emitted q-ddot| / max |emitted q-ddot|. At rest they are "
        "the constraints' softness; at the states' speeds (up to 3 rad/s) MuJoCo's equality "
        "constraints carry no velocity-product (J-dot q-dot) term, and its constraint "
        "stabilisation pulls the motion back onto the loops afterwards.", "",
        f"One simulated second of free motion from q = {tuple(map(float, Q0))} rad, "
        f"q-dot = {tuple(map(float, QD0))} "
        "rad/s under the constant holding torque of the start pose. Error: max |q(1 s) − "
        "q_ref(1 s)| (rad), reference RK4 on the emitted dynamics at 1e-5 s. CPU time: best "
        "of 3 runs (MuJoCo), best of the runs that fit in 50 ms (RK4).", "",
        "| MuJoCo model | mj_step 10 kHz CPU ms | its error | largest RK4 step as accurate (s) "
        "| RK4 CPU ms | RK4 error | CPU ratio (target ≥ 50) |", "|---|---|---|---|---|---|---|",
        *_sim_rows(sims)]
