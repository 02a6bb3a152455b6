"""The benchmark harness (bench/) runs end to end on a few states, so it cannot rot.

No speed is asserted here (timings are noisy); what is asserted is that every
contender agrees with the emitted kernels (the harness raises otherwise) and
that the report has its tables.
"""

from __future__ import annotations

import importlib
import re

import pytest

from deltagen.cli.bench import load_bench

KERNELS = ("ik", "fk", "jacobian", "jacobian_inverse", "jdot_qdot", "mass_matrix", "coriolis",
           "coriolis_matrix", "gravity", "inverse_dynamics", "forward_dynamics")


@pytest.fixture(scope="module")
def work_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("bench-work")


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory, work_dir):
    run = load_bench()
    out = tmp_path_factory.mktemp("bench") / "results.md"
    return run.main(run.Config.quick(), out=out, work=work_dir), out.read_text(encoding="utf-8")


def test_every_kernel_is_timed_for_every_c_contender(quick_run):
    res, _ = quick_run
    for kernel in KERNELS:
        for contender in ("emitted", "handwritten", "sympy", "unvalidated"):
            assert len(res.c.ns[(kernel, contender)]) == res.config.c_reps, (kernel, contender)
        assert len(res.c.latency[(kernel, "emitted")]) == res.config.c_reps, kernel
    assert ("coriolis_matrix", "paper") not in res.c.ns
    for part in ("validation", "trig_floor"):  # parts of the time, beside inverse dynamics
        assert len(res.c.ns[("inverse_dynamics", part)]) == res.config.c_reps


def test_contenders_agree_with_the_emitted_kernels(quick_run):
    res, _ = quick_run
    ctiming = load_bench().ctiming
    assert ctiming.check_agreement(res.c) == []
    assert {"emitted", "handwritten", "paper", "sympy"} <= {c for _, c in res.c.agreement}


def test_report_has_the_machine_and_the_tables(quick_run):
    _, text = quick_run
    assert "| CPU |" in text and "| C compiler |" in text
    for kernel in KERNELS:
        assert f"| `{kernel}` |" in text
    assert "emitted ÷ hand-written" in text
    assert "NumPy batch" in text


def test_a_disagreeing_contender_is_reported():
    ctiming = load_bench().ctiming
    fake = ctiming.parse("meta 4 1\nagree fk handwritten 1.0e-3 0 0\n"
                         "agree fk emitted 0 0 0\nagree gravity paper 1e-9 2 2\n")
    problems = ctiming.check_agreement(fake)
    assert len(problems) == 2
    assert "fk/handwritten" in problems[0] and "gravity/paper" in problems[1]


def test_cli_registers_bench():
    from deltagen.cli import app as cli

    args = cli.parser().parse_args(["bench", "--quick", "--preset", "clavel_delta"])
    assert args.func.__name__ == "cmd_bench" and args.quick and args.preset == "clavel_delta"


@pytest.mark.parametrize("preset", ["irb360_like", "clavel_delta", "hobby_delta"])
def test_contenders_agree_on_other_robots(quick_run, work_dir, tmp_path, preset):
    """The harness built by the quick run, on states of another robot (it reads p from
    the states file); run_harness raises if any contender disagrees."""
    from deltagen.description.params import load_preset
    from deltagen.checking.runtime import generated_model

    run = load_bench()
    p = load_preset(preset).as_tuple()
    st = run.states.sample(generated_model("delta_model"), p, 32, seed=7)
    timings = run.ctiming.run_harness(work_dir / "harness", st.write(tmp_path / "s.bin"), 1)
    assert timings.states == 32 and timings.agreement


def test_mujoco_harness_runs(quick_run, work_dir):
    """The MuJoCo part on the quick run's states: per evaluation (which asserts that the
    stiff MuJoCo model agrees with the emitted dynamics at rest) and a short free motion."""
    run = load_bench()
    mb = importlib.import_module(run.__package__ + ".mujoco_bench")
    from deltagen.checking.runtime import generated_model

    res, _ = quick_run
    exe = mb.build_exe(work_dir, "-O0")
    xml = work_dir / "stiff.xml"
    xml.write_text(mb.mjcf_text(res.config.robot, "stiff"), encoding="utf-8")
    mj, em, ratio, agree = mb.evaluation(exe, xml, work_dir / "states.bin", 1)
    assert mj.median > 0 and em.median > 0 and agree["mj_forward_at_rest"] < 1e-3
    records = mb.simulate(exe, xml, work_dir / "states.bin", generated_model("delta_model"),
                          res.config.robot, t_end=0.02)
    assert {r.integrator for r in records} == {"mj_step", "rk4_emitted"}
    assert mb.matching_step(records, next(r.err for r in records if r.integrator == "mj_step"))


@pytest.mark.parametrize("args, message", [
    (["--reps", "-3"], "--reps = -3: must be an integer in [1, 10000]"),
    (["--reps", "0"], "--reps = 0: must be an integer in [1, 10000]"),
    (["--states", "0"], "--states = 0: must be an integer in [1, 1000000]"),
    (["--opt", ""], "--opt = '': empty"),
])
def test_cli_bench_refuses_non_positive_counts(args, message, tmp_path, capsys):
    from deltagen.cli.app import main

    assert main(["bench", "--quick", "--c-only", *args, "--out", str(tmp_path / "r.md")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err
    assert not (tmp_path / "r.md").exists()


def test_cli_bench_reports_a_refused_compiler_flag_in_one_line(tmp_path, capsys):
    import shutil

    from deltagen.cli.app import main

    if not any(shutil.which(c) for c in ("cc", "gcc", "clang")):
        pytest.skip("no C compiler")
    assert main(["bench", "--quick", "--c-only", "--opt=-fbogus-flag",
                 "--out", str(tmp_path / "r.md")]) == 2
    lines = [ln for ln in capsys.readouterr().err.splitlines() if not ln.startswith("[bench ")]
    assert len(lines) == 1, lines
    assert lines[0].startswith("deltagen: error: ") and "failed with --opt=-fbogus-flag" in lines[0]
    assert "-fbogus-flag" in lines[0].split("):", 1)[1]  # the compiler's own complaint


def test_quick_run_is_a_smoke_run_that_judges_no_target(quick_run):
    """64 states at -O0 say nothing about speed: the report says it is a smoke run
    and no kernel or part is called met or not met (it printed "not met" before)."""
    res, text = quick_run
    report = load_bench().report
    assert res.config.smoke and report.SMOKE_NOTE in text
    assert not re.search(r"\bmet\b", text), re.search(r".*\bmet\b.*", text).group(0)
    assert "not judged (smoke run)" in text
    judged = "\n".join(report.targets_section(res.c, res.targets, judged=True))
    assert "## Speed targets in this run" in judged and "hand-written" in judged
