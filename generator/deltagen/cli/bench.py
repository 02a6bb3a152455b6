"""``deltagen bench``: run the benchmark of bench/ and write its Markdown report.

The harness lives in the repository's bench/ folder, not in the package: it
is loaded from there as the package ``deltagen_bench`` (no sys.path change).
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import subprocess
import sys
from dataclasses import replace
from pathlib import Path
from types import ModuleType

from . import checks as cli_checks
from ..description.params import load_preset
from ..locations import SOURCE_ROOT

BENCH_DIR = SOURCE_ROOT / "bench"
PACKAGE = "deltagen_bench"
#: Bounds of --states and --reps (the full run uses 4000 states x 21 repetitions).
MAX_STATES = 1_000_000
MAX_REPS = 10_000
RESULTS_NAME = "bench-results.md"


def load_bench(bench_dir: Path = BENCH_DIR) -> ModuleType:
    """The bench/ folder as the package ``deltagen_bench``, with its module ``run``."""
    if PACKAGE not in sys.modules:
        init = bench_dir / "__init__.py"
        if not init.is_file():
            raise FileNotFoundError(f"{init} does not exist: bench/ is part of the repository")
        spec = importlib.util.spec_from_file_location(
            PACKAGE, init, submodule_search_locations=[str(bench_dir)])
        assert spec is not None and spec.loader is not None
        package = importlib.util.module_from_spec(spec)
        sys.modules[PACKAGE] = package  # submodules import each other relatively
        spec.loader.exec_module(package)
    return importlib.import_module(f"{PACKAGE}.run")


#: --family values: the rotary benchmark (the default) or the families' (bench/families.py).
FAMILY_CHOICES = ("rotary", "linear", "four_axis", "all")


def _family(args: argparse.Namespace) -> str:
    """--family, else the family of --preset's file, else "rotary"; a preset of another
    family than --family is an error naming both."""
    from ..description.params import PRESETS_DIR, preset_family

    of_preset = None
    if args.preset and (PRESETS_DIR / f"{args.preset}.toml").is_file():
        of_preset = preset_family(PRESETS_DIR / f"{args.preset}.toml")
    if args.family == "all" and args.preset:
        raise ValueError("--family = 'all' runs each family's own preset; drop --preset")
    if args.family and of_preset and args.family != of_preset:
        raise ValueError(f"--preset = {args.preset!r} is a {of_preset} Delta, not a "
                         f"{args.family} one (--family = {args.family!r})")
    return args.family or of_preset or "rotary"


def cmd_family_bench(args: argparse.Namespace, family: str) -> int:
    """The linear and four-axis benchmark (bench/families.py, bench/family_report.py)."""
    load_bench()
    fam_report = importlib.import_module(f"{PACKAGE}.family_report")
    names = ("linear", "four_axis") if family == "all" else (family,)
    cli_checks.exclusive(args, ("c_only", "no_mujoco"), "--c-only skips MuJoCo already")
    quick = args.quick
    states = (cli_checks.count("--states", args.states, 1, MAX_STATES)
              if args.states is not None else 64 if quick else 4000)
    reps = (cli_checks.count("--reps", args.reps, 1, MAX_REPS)
            if args.reps is not None else 3 if quick else 21)
    kernels = tuple(k.strip() for k in (args.kernels or "").split(",") if k.strip())
    out = cli_checks.out_file("--out", args.out, RESULTS_NAME, (".md",))
    try:
        results = fam_report.main(names, out, preset=args.preset, states=states, reps=reps,
                                  opt=args.opt or ("-O0" if quick else "-O2"), kernels=kernels,
                                  mujoco=not (quick or args.no_mujoco or args.c_only))
    except subprocess.CalledProcessError as exc:
        raise ValueError(_failed_command(exc, args.opt)) from None
    for ft in results:
        print("\n".join(fam_report.section(ft)))
    print(f"wrote {out} and {out.with_suffix('.json')}")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    family = _family(args)
    if family != "rotary":
        return cmd_family_bench(args, family)
    run = load_bench()
    cfg = run.Config.quick() if args.quick else run.Config()
    changes = {key: cli_checks.count(option, value, 1, limit)
               for key, option, value, limit in (("c_states", "--states", args.states, MAX_STATES),
                                                 ("c_reps", "--reps", args.reps, MAX_REPS))
               if value is not None}
    cli_checks.exclusive(args, ("c_only", "no_mujoco"), "--c-only skips MuJoCo already")
    if args.no_mujoco:
        changes["mujoco"] = False
    if args.c_only:
        changes.update(python=False, mujoco=False, generate_timing=False)
    if args.opt:
        changes["opt"] = args.opt
    if args.kernels:
        names = tuple(k.strip() for k in args.kernels.split(",") if k.strip())
        known = run.pybench.KERNEL_INPUTS
        unknown = [k for k in names if k not in known]
        if unknown:
            raise ValueError(f"unknown kernel(s) {', '.join(unknown)}; the benchmark times "
                             f"{', '.join(known)}")
        changes["kernels"] = names
    if args.preset:
        changes.update(robot=load_preset(args.preset).as_tuple(), robot_name=args.preset)
    out = cli_checks.out_file("--out", args.out, RESULTS_NAME, (".md",))
    try:
        res = run.main(replace(cfg, **changes), out=out)
    except subprocess.CalledProcessError as exc:
        raise ValueError(_failed_command(exc, args.opt)) from None
    print("\n".join(run.report.targets_section(res.c, res.targets,
                                                judged=not res.config.smoke)))
    print(f"wrote {out} and {out.with_suffix('.json')}")
    return 0


def _failed_command(exc: subprocess.CalledProcessError, opt: str | None) -> str:
    """One line: the program that failed, its exit status and its stderr."""
    cmd = exc.cmd if isinstance(exc.cmd, (list, tuple)) else str(exc.cmd).split()
    err = " | ".join(line.strip() for line in (exc.stderr or "").splitlines() if line.strip())
    flags = f" with --opt={opt}" if opt else ""
    return (f"{Path(str(cmd[0])).name} failed{flags} (exit status {exc.returncode}): "
            f"{err or 'no message on stderr'}")


def add_command(subparsers) -> None:
    sp_ = subparsers.add_parser("bench", help="benchmark the emitted kernels (bench/)",
                                description="benchmark the emitted kernels against "
                                "hand-written C, the paper's numeric method, SymPy's C, "
                                "Python contenders and MuJoCo; write a Markdown report. With "
                                "--quick a smoke run: it checks that every part builds, runs "
                                "and agrees, and judges no speed target",
                                epilog=cli_checks.OUTPUT_RULE)
    sp_.add_argument("--out", help="the report, a .md file (its C part goes beside it as .json) "
                     f"or an existing directory (default ./{cli_checks.DEFAULT_OUT}/"
                     f"{RESULTS_NAME}; `make bench` writes bench/results.md)")
    sp_.add_argument("--quick", action="store_true",
                     help="smoke run: a few states and repetitions at -O0, no MuJoCo run or "
                     "generation timing; no speed target judged")
    sp_.add_argument("--states", type=int, help=f"states of the C loop, 1 to {MAX_STATES}")
    sp_.add_argument("--reps", type=int, help=f"repetitions of the C loop, 1 to {MAX_REPS}")
    sp_.add_argument("--no-mujoco", action="store_true", help="skip the MuJoCo part")
    sp_.add_argument("--c-only", action="store_true",
                     help="only the C kernels (about 30 s: the loop for tuning the emitted code)")
    sp_.add_argument("--opt", help="optimisation flags for every contender instead of -O2, "
                     "e.g. --opt=-O3 or --opt='-O3 -march=native' (the speed targets are "
                     "set at -O2)")
    sp_.add_argument("--kernels", help="comma-separated C kernels to time (default: all)")
    sp_.add_argument("--preset", help="robot preset (default: autonox_rl5, the Autonox RL5; "
                     "for --family linear seemecnc_rostock_max_v2, for four_axis "
                     "irb360_like_4axis); its file's family is the default --family; see "
                     "`deltagen presets`")
    sp_.add_argument("--family", choices=FAMILY_CHOICES,
                     help="rotary (default): the full benchmark above; linear, four_axis or "
                     "all: the emitted C of that family against SymPy's C of the same "
                     "derivation and mj_forward on the family's MuJoCo peer")
    sp_.set_defaults(func=cmd_bench)
