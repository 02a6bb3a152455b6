"""The family benchmark (bench/families.py) runs end to end on a few states.

No speed is asserted (timings are noisy); asserted are that every kernel of the
family's model is timed for the emitted and the SymPy C, that the contenders
agree (the harness run raises otherwise), that mj_forward on the peer is timed
beside the forward dynamics after its at-rest check, and that a disagreeing
SymPy contender is caught.
"""

from __future__ import annotations

import importlib

import pytest

from deltagen.cli.bench import load_bench

REQUIRED = ("ik", "fk", "jacobian", "mass_matrix", "inverse_dynamics", "forward_dynamics",
            "control_terms")


def _families():
    load_bench()
    return importlib.import_module("deltagen_bench.families")


@pytest.fixture(scope="module", params=["linear", "four_axis"])
def family_run(request, tmp_path_factory):
    pytest.importorskip("mujoco")
    fam = _families()
    work = tmp_path_factory.mktemp(f"bench-{request.param}")
    return fam.run(request.param, work, states=40, reps=2, opt="-O0"), work


def test_every_kernel_is_timed_for_emitted_and_sympy(family_run):
    ft, _ = family_run
    spec_names = {k.name for k in _families().model_spec(ft.family).kernels}
    assert set(REQUIRED) <= spec_names == set(ft.c.kernels())
    for kernel in spec_names:
        for contender in ("emitted", "sympy"):
            assert len(ft.c.ns[(kernel, contender)]) == 2, (kernel, contender)
        err, mismatch, not_ok = ft.c.agreement[(kernel, "sympy")]
        assert err <= 1e-9 and mismatch == 0 and not_ok == 0, kernel


def test_mj_forward_is_timed_beside_forward_dynamics_only(family_run):
    ft, _ = family_run
    assert ft.mujoco_rest is not None and ft.mujoco_rest <= 1e-3
    assert len(ft.c.ns[("forward_dynamics", "mj_forward")]) == 2
    assert [k for k, c in ft.c.ns if c == "mj_forward"] == ["forward_dynamics"]
    assert ft.c.ratio("forward_dynamics", "mj_forward", "emitted").median > 0


def test_report_has_a_row_per_kernel_with_the_ratios(family_run):
    ft, _ = family_run
    rep = importlib.import_module("deltagen_bench.family_report")
    text = "\n".join(rep.section(ft))
    for kernel in REQUIRED:
        assert f"| `{kernel}` |" in text
    row = next(ln for ln in text.splitlines() if ln.startswith("| `forward_dynamics` |"))
    assert row.count("[") == 5, row  # emitted, SymPy, ratio, mj_forward, ratio: with spread
    assert f"= {ft.mujoco_rest:.1e}" in text


def test_a_wrong_sympy_kernel_is_caught(family_run, tmp_path):
    """The harness's agreement check on a SymPy C with one output entry altered."""
    ft, work = family_run
    fam = _families()
    build = importlib.import_module("deltagen_bench.build")
    src = (work / "sympy_kernels.c").read_text(encoding="utf-8")
    marker = "int sy_mass_matrix("
    body = src[src.index(marker):]
    store = "out[i] = status == DELTA_OK ? res[i]"
    assert store in body
    broken = src.replace(body, body.replace(store, "out[i] = status == DELTA_OK ? 1.001 * res[i]",
                                            1), 1)
    (tmp_path / "sympy_kernels.c").write_text(broken, encoding="utf-8")
    (tmp_path / "family_table.h").write_text((work / "family_table.h").read_text())
    (tmp_path / "sympy_kernels.h").write_text((work / "sympy_kernels.h").read_text())
    includes = [build.GENERATED_C, build.CSRC, tmp_path]
    objs = [work / "emitted.o",
            build.compile_object(tmp_path / "sympy_kernels.c", tmp_path / "s.o", includes, "-O0")]
    exe = build.link(tmp_path, build.CSRC / "family_harness.c", objs, "h", opt="-O0")
    timings = fam.ctiming.parse(build.run([str(exe), str(work / f"{ft.family}_states.bin"),
                                           "1"]).stdout)
    problems = fam.ctiming.check_agreement(timings)
    assert len(problems) == 1 and problems[0].startswith("mass_matrix/sympy"), problems


def test_unknown_kernel_names_the_family_and_its_kernels(tmp_path):
    with pytest.raises(ValueError, match=r"unknown kernel\(s\) regressor of the four_axis "
                                         r"model; it has ik, fk"):
        _families().run("four_axis", tmp_path, states=8, reps=1, names=("regressor",),
                        mujoco=False)


def test_cli_family_bench_writes_the_report(tmp_path, capsys):
    from deltagen.cli.app import main

    out = tmp_path / "r.md"
    assert main(["bench", "--preset", "seemecnc_rostock_max_v2", "--quick",
                 "--kernels", "ik,forward_dynamics", "--states", "16", "--out", str(out)]) == 0
    text = out.read_text(encoding="utf-8")
    assert "## Linear Delta" in text and "| `ik` |" in text and "| `fk` |" not in text
    assert "MuJoCo not run." in text and "wrote" in capsys.readouterr().out


@pytest.mark.parametrize("args, message", [
    (["--family", "linear", "--preset", "irb360_like"],
     "--preset = 'irb360_like' is a rotary Delta, not a linear one"),
    (["--family", "all", "--preset", "seemecnc_rostock_max_v2"], "drop --preset"),
    (["--family", "linear", "--states", "0"], "--states = 0: must be an integer in"),
])
def test_cli_family_bench_refuses_bad_options(args, message, tmp_path, capsys):
    from deltagen.cli.app import main

    assert main(["bench", "--quick", *args, "--out", str(tmp_path / "r.md")]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "r.md").exists()
