"""Command line of deltagen: every command of ``deltagen --help``, one module each group.

Start-up imports NumPy only: commands that need an extra (generate: SymPy,
CasADi, Jinja2; figures: matplotlib) import it when they run, and say which
``pip install 'deltagen[EXTRA]'`` is missing.

Exit codes: 0 success, 1 a check failed (or a simulated closed loop
diverged), 2 a user error (bad robot file, unknown preset or model, an option
out of range, a missing extra), reported in one line without a traceback.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from importlib import metadata
from pathlib import Path

from ..checking import check
from ..checking.runtime import family_of
from . import checks as cli_checks
from .checks import DEFAULT_PRESET
from .. import locations
from ..control.plant import DivergedError
from ..description.linear_params import CHECK_LINEAR_ROBOT, load_any_robot
from ..extras import MissingExtraError, import_optional
from ..checking.runtime import family_of
from ..description.params import (PRESETS_DIR, ImplausibleParameterWarning, RobotDescriptionError,
                     RobotParams, load_preset, load_robot, preset_names)

DESCRIPTION = ("deltagen: symbolic kinematics and dynamics of Delta robots, emitted as C99 and "
               "NumPy kernels, and the tools around them. `deltagen COMMAND --help` for "
               "each command.")

#: The models of ``generate.MODELS``, named here so that --help needs no SymPy.
GENERATE_MODELS: tuple[str, ...] = ("lumped", "rod", "linear", "delta4")
SELF_CHECK_LIMIT = 1e-6
#: The robot the four-axis model is checked on when the robot given is not four-axis.
FOUR_AXIS_PRESET = "irb360_like_4axis"


def _robot(args: argparse.Namespace) -> RobotParams:
    return load_robot(args.robot) if args.robot else load_preset(args.preset)


def _progress(stage: str, seconds: float) -> None:
    print(f"  {stage:<24} {seconds:7.2f} s", flush=True)


def _print_operations(report) -> None:
    w = max([len("kernel"), *map(len, report.operations)]) + 2
    print(f"\n{'kernel':<{w}}{'total':>7}{'add':>6}{'mul':>6}{'div':>6}{'sqrt':>6}{'trig':>6}")
    for name, ops in report.operations.items():
        print(f"{name:<{w}}{ops['total']:>7}{ops['add']:>6}{ops['mul']:>6}{ops['div']:>6}"
              f"{ops['sqrt']:>6}{ops['trig']:>6}")


def _kinematics_module(out_dir: Path) -> Path:
    """The emitted module whose kinematics the FD self-check uses: delta_model.py,
    else the first one there (the kinematics of every model are the same)."""
    modules = sorted((out_dir / "python").glob("*.py"))
    if not modules:
        raise FileNotFoundError(f"no emitted NumPy module in {out_dir / 'python'}: "
                                "run `deltagen generate --out` there first")
    lumped = out_dir / "python" / "delta_model.py"
    return lumped if lumped in modules else modules[0]


def _self_check(out_dir: Path, robot: RobotParams, label: str, with_c: bool = False) -> bool:
    """FD self-check of the kinematics and, ``with_c``, every C kernel of every emitted
    model and precision against NumPy; ends with a one-line verdict."""
    path = _kinematics_module(out_dir)
    module = check.load_module(path)
    p, on = _robot_of_family(robot, family_of(module))
    errors = check.fd_self_check(module, p)
    states = int(errors.pop("states"))
    print(f"\nself-check of {path.name} on {label}{on}, {states} seeded states "
          "(worst relative error):")
    failed = [name for name, err in errors.items() if not err < SELF_CHECK_LIMIT]
    for name, err in errors.items():
        print(f"  {name:<22} {err:9.2e}  {'FAIL' if name in failed else 'ok'}")
    what, count = f"{len(errors)} finite-difference checks", len(errors)
    verdict = "check" if with_c else "self-check"
    if with_c:
        if not check.c_compiler():
            print(f"{verdict}: FAILED: C kernels not checked (no C compiler on PATH); {what}"
                  + (f", {len(failed)} failed" if failed else " within tolerance"))
            return False
        models, kernels, c_failed = _c_against_numpy(out_dir, robot)
        failed += c_failed
        what, count = f"{models} models, {kernels} kernels and {what}", count + kernels
    print(f"{verdict}: {what}, all within tolerance" if not failed else
          f"{verdict}: FAILED {len(failed)} of {count} ({what}): {', '.join(failed)}")
    return not failed


def _robot_of_family(robot, family: str) -> tuple[tuple[float, ...], str]:
    """The parameters to check a model of ``family`` with, and a note for the table:
    the robot given if it is of that family, else the family's check robot."""
    if getattr(robot, "family", "rotary") == family:
        return robot.as_tuple(), ""
    if family == "linear":
        return CHECK_LINEAR_ROBOT, " on the check's linear robot (assumed numbers)"
    if family == "four_axis":
        from ..description.four_axis_params import load_four_axis_robot
        return (load_four_axis_robot(PRESETS_DIR / f"{FOUR_AXIS_PRESET}.toml").as_tuple(),
                f" on the preset {FOUR_AXIS_PRESET}")
    return load_preset(DEFAULT_PRESET).as_tuple(), f" on the preset {DEFAULT_PRESET}"


def _c_against_numpy(out_dir: Path, robot: RobotParams) -> tuple[int, int, list[str]]:
    """Print the C-against-NumPy table of every emitted model and precision;
    (models, kernels, names of the failed kernels)."""
    import tempfile

    models = check.emitted_models(out_dir)
    failed, kernels = [], 0
    with tempfile.TemporaryDirectory() as tmp:
        lib = check.c_library(out_dir / "c", Path(tmp))
        for m in models:
            limit = check.C_LIMITS[m.precision]
            module = check.load_module(m.module)
            p, on = _robot_of_family(robot, family_of(module))
            worst = check.c_vs_numpy(out_dir / "c", module, m.prefix, p,
                                     precision=m.precision, lib=lib)
            print(f"\nC ({m.prefix}_*, {m.precision}) against NumPy ({m.module.name}){on}, "
                  f"worst relative difference (limit {limit:g}):")
            for name, err in worst.items():
                ok = err < limit
                failed += [] if ok else [f"{m.prefix}_{name}"]
                print(f"  {name:<30} {err:9.2e}  {'ok' if ok else 'FAIL'}")
            kernels += len(worst)
    return len(models), kernels, failed


def _generate_out(args: argparse.Namespace) -> Path:
    """--out, or the repository's generated/ in a source checkout (an installed
    package's own copy is never overwritten)."""
    if args.out is not None:
        return Path(args.out)
    if locations.repository_dir() is None:
        raise ValueError("generate needs --out DIR from an installed deltagen (the "
                         "package's own kernels are not overwritten); e.g. --out kernels")
    return locations.generated_dir()


def cmd_generate(args: argparse.Namespace) -> int:
    generate = import_optional("deltagen.emission.pipeline", "deltagen generate")
    robot = _robot(args)
    models = cli_checks.model_names("--models", args.models, generate.MODELS)
    out = _generate_out(args)
    print(f"generating {', '.join(models)} into {out}")
    report = generate.generate(generate.GenerationConfig(out_dir=out, models=models),
                               progress=_progress)
    if check.c_compiler():
        _progress("compile-check C99", _timed_compile(out / "c"))
    else:
        print("  compile-check C99        skipped: no C compiler on PATH")
    _print_operations(report)
    ok = _self_check(out, robot, args.robot or args.preset)
    return 0 if ok else 1


def _timed_compile(c_dir: Path) -> float:
    start = time.perf_counter()
    check.compile_check(c_dir)
    return time.perf_counter() - start


def cmd_check(args: argparse.Namespace) -> int:
    # a robot file of either family: a model of the other family gets its check robot
    robot = load_any_robot(args.robot) if args.robot else load_preset(args.preset)
    return 0 if _self_check(Path(args.out), robot, args.robot or args.preset, with_c=True) else 1


def cmd_presets(args: argparse.Namespace) -> int:
    for path in sorted(PRESETS_DIR.glob("*.toml")):
        robot = load_any_robot(path)
        arm = f"l_a={robot.l_a:.4f} " if hasattr(robot, "l_a") else ""
        kind = getattr(robot, "family", "rotary")
        family = "" if kind == "rotary" else f"  ({kind.replace('_', '-')} Delta)"
        print(f"{path.stem:<24} r_a={robot.r_a:.4f} r_b={robot.r_b:.4f} "
              f"{arm}l_b={robot.l_b:.4f} m{family}")
    return 0


def _robot_args(sp_: argparse.ArgumentParser) -> None:
    """--robot / --preset, shared by every command that needs a robot."""
    sp_.add_argument("--robot", help="robot description (TOML)")
    sp_.add_argument("--preset", default=DEFAULT_PRESET,
                     help=f"robot preset name (default {DEFAULT_PRESET}); see `deltagen presets`")


def _add_core_commands(sub) -> None:
    for name, fn, help_ in (("generate", cmd_generate, "derive and emit the kernels"),
                            ("check", cmd_check, "verify every emitted kernel on a robot; one-line verdict"),
                            ("presets", cmd_presets, "list the robot presets")):
        sp_ = sub.add_parser(name, help=help_, description=help_)
        sp_.set_defaults(func=fn)
        if name != "presets":
            _robot_args(sp_)
        if name == "check":
            sp_.add_argument("--out", default=str(locations.generated_dir()),
                             help="folder of emitted code to check, read only (default: the "
                             "kernels of this deltagen: the repository's generated/ in a "
                             "source checkout)")
        if name == "generate":
            sp_.add_argument("--out", help="output folder (default in a source checkout: "
                             "the repository's generated/; required for an installed deltagen)")
            sp_.add_argument("--models", default=",".join(GENERATE_MODELS),
                             help=f"comma-separated models of {', '.join(GENERATE_MODELS)} "
                             f"(default {','.join(GENERATE_MODELS)})")


# Further commands live in their own modules, each with ``add_command(subparsers)``.
_COMMAND_MODULES: tuple[str, ...] = ("cli.bench", "cli.control", "cli.figure", "cli.cycle",
                                     "cli.export",
                                     "cli.loop", "cli.tools", "cli.klipper", "cli.lumping",
                                     "cli.mjcf")
#: Command modules that need an extra to be imported at all, and their commands:
#: without the extra each command is listed and answers with the pip command.
_OPTIONAL_COMMANDS: dict[str, tuple[str, ...]] = {"cli.cycle": ("cycle",)}


def _add_unavailable(sub, command: str, error: MissingExtraError) -> None:
    def unavailable(args: argparse.Namespace) -> int:
        raise error
    # No option prefix: every argument lands in `rest`, so any options get this answer.
    sp_ = sub.add_parser(command, help=f"(unavailable: {error})", add_help=False,
                         prefix_chars="\0")
    sp_.add_argument("rest", nargs="*", help=argparse.SUPPRESS)
    sp_.set_defaults(func=unavailable)


def _version() -> str:
    try:
        return metadata.version("deltagen")
    except metadata.PackageNotFoundError:  # run from a checkout that was never installed
        return "unknown (not installed)"


def _build() -> tuple[argparse.ArgumentParser, dict[str, argparse.ArgumentParser]]:
    """The parser and its subcommands' parsers by name."""
    ap = argparse.ArgumentParser(prog="deltagen", description=DESCRIPTION,
                                 epilog=cli_checks.OUTPUT_RULE)
    ap.add_argument("--version", action="version", version=f"deltagen {_version()}")
    sub = ap.add_subparsers(dest="command", required=True)
    _add_core_commands(sub)
    for name in _COMMAND_MODULES:
        commands = _OPTIONAL_COMMANDS.get(name)
        try:
            module = import_optional(f"deltagen.{name}",
                                     "deltagen " + " / ".join(commands or (name,)))
        except MissingExtraError as exc:
            if commands is None:
                raise
            for command in commands:
                _add_unavailable(sub, command, exc)
            continue
        module.add_command(sub)
    return ap, sub.choices


def parser() -> argparse.ArgumentParser:
    return _build()[0]


def given_options(argv: list[str], args: argparse.Namespace) -> frozenset[str]:
    """The destinations of the options on the command line ``argv`` (parsed into
    ``args``): parsed once more with every default of the command suppressed."""
    ap, commands = _build()
    for action in commands[args.command]._actions:  # argparse lists them nowhere public
        action.default = argparse.SUPPRESS
    return frozenset(vars(ap.parse_args(argv))) - {"command", "func"}


def _print_implausible(message, category, filename, lineno, file=None, line=None):
    """warnings.showwarning for the CLI: an ImplausibleParameterWarning as one
    line "deltagen: warning: ..." on stderr; any other warning as Python shows it."""
    if issubclass(category, ImplausibleParameterWarning):
        print(f"deltagen: warning: {message}", file=sys.stderr, flush=True)
    else:
        _SHOW_WARNING(message, category, filename, lineno, file, line)


_SHOW_WARNING = warnings.showwarning


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parser().parse_args(argv)
    args.given = given_options(argv, args)
    try:
        cli_checks.nonempty(args)
        cli_checks.exclusive(args, ("robot", "preset"), "a robot comes from a file or a preset")
        cli_checks.magnitudes(args)
        with warnings.catch_warnings():  # every command that loads a robot prints them
            warnings.simplefilter("always", ImplausibleParameterWarning)
            warnings.showwarning = _print_implausible
            return args.func(args)
    except DivergedError as exc:  # a result of the run, not a bad option: exit 1
        print(f"deltagen: {exc}", file=sys.stderr)
        return 1
    except (RobotDescriptionError, MissingExtraError, ValueError, OSError) as exc:
        print(f"deltagen: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
