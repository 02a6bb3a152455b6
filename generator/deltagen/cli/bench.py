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


def cmd_bench(args: argparse.Namespace) -> int:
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
    sp_.add_argument("--preset", help="robot preset (default: autonox_rl5, the Autonox RL5); "
                     "see `deltagen presets`")
    sp_.set_defaults(func=cmd_bench)
