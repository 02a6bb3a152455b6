"""The benchmark of the linear and four-axis families: emitted C, SymPy's C, mj_forward.

For a family's model (its ModelSpec: kernels, ports, parameter set) this writes
the SymPy contender of every kernel (``sympy_c.write_family_sources``), a table
of direct calls for the generic harness (csrc/family_harness.c), seeded states
(``deltagen.checking.check.sample_states`` of the emitted NumPy model, q-ddot
uniform, tau = inverse_dynamics), and, with MuJoCo, the peer's full state for
every sampled state (loops closed by the peer's Newton).  Agreement is checked
before any timing: SymPy's C against the emitted C to ``ctiming.AGREEMENT``
(1e-9 of the largest output, and the same status on every state); the peer's
mj_forward against the emitted forward dynamics at rest to ``REST_AGREEMENT``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import build, ctiming

REST_AGREEMENT = 1e-3   # relative, at rest: only the peer's soft equality constraints
REST_STATES = 16        # states of the at-rest check
QDD_MAX = {"linear": 10.0, "four_axis": 30.0}   # m/s^2 or rad/s^2
INPUTS = {"q": "IN_Q", "x": "IN_X", "qd": "IN_QD", "qdd": "IN_QDD", "tau": "IN_TAU"}


@dataclass(frozen=True)
class Family:
    """One family's benchmark: its model spec builder, emitted module and MuJoCo peer."""

    name: str
    module: str          # generated/c/<module>.c, generated/python/<module>.py
    title: str
    preset: str          # the default robot (robots/<preset>.toml)


FAMILIES = {
    "linear": Family("linear", "delta_linear_model", "linear Delta (three rails)",
                     "seemecnc_rostock_max_v2"),
    "four_axis": Family("four_axis", "delta4_model", "four-axis Delta", "irb360_like_4axis"),
}


@functools.lru_cache(maxsize=None)
def model_spec(family: str):
    """The family's ModelSpec (derived once per process)."""
    if family == "linear":
        from deltagen.specs.linear_kernels import linear_model
        return linear_model()
    if family == "four_axis":
        from deltagen.specs.delta4 import delta4_model
        return delta4_model()
    raise ValueError(f"family = {family!r}: the family benchmark knows {', '.join(FAMILIES)}")


def robot(family: str, preset: str | None = None) -> tuple[float, ...]:
    """The parameters of ``preset`` (default: the family's) as a tuple."""
    from deltagen.description import four_axis_params, linear_params, params

    name = preset or FAMILIES[family].preset
    if family == "linear":
        return linear_params.load_linear_preset(name).as_tuple()
    return four_axis_params.load_four_axis_robot(params.preset_path(name, family)).as_tuple()


def sample(family: str, p, n: int, seed: int):
    """(q, x, qd, qdd, tau), each (n, dim): check.sample_states, q-ddot uniform, tau from
    the emitted inverse dynamics (so forward dynamics sees realistic forces)."""
    from deltagen.checking import check, runtime

    mod = runtime.generated_model(FAMILIES[family].module)
    q, x, qd = check.sample_states(mod, tuple(p), n, seed)
    if len(q) < n:
        raise RuntimeError(f"found only {len(q)} of {n} valid states of {family} robot {p}")
    rng = np.random.default_rng(seed + 1)
    qdd = rng.uniform(-QDD_MAX[family], QDD_MAX[family], size=q.shape)
    tau = mod.inverse_dynamics(p, q, qd, qdd)
    if not np.isfinite(tau).all():
        raise RuntimeError("inverse dynamics is not finite on a sampled state")
    return q, x, qd, qdd, tau


def write_states(path: Path, p, arrays) -> Path:
    """The harness's file: n, len(p), dim, p, then q, x, qd, qdd, tau (doubles)."""
    q = arrays[0]
    head = np.array([len(q), len(p), q.shape[1], *p], dtype=np.float64)
    body = [np.ascontiguousarray(a, dtype=np.float64).ravel() for a in arrays]
    np.concatenate([head, *body]).tofile(path)
    return path


def _call(prefix: str, spec, state: str) -> str:
    """``<prefix>_<kernel>(p, in[..] + DIM*i, ..., out...)``; outputs sliced from ``out``."""
    args = [f"in[{INPUTS[port.name]}] + DIM * {state}" for port in spec.inputs[1:]]
    offset, outs = 0, []
    for port in spec.outputs:
        outs.append(f"out + {offset}" if offset else "out")
        offset += port.size
    return f"{prefix}_{spec.name}(p, {', '.join(args + outs)})"


def table_header(model, names: tuple[str, ...] = ()) -> str:
    """family_table.h: per kernel and contender a chunk and an eval function, and KERNELS."""
    struct = dict(model.parameters.c_struct)["double"]
    specs = [k for k in model.kernels if not names or k.name in names]
    nmax = max(len(k.output_exprs) for k in model.kernels)
    lines = [f'#include "{model.module}.h"', '#include "sympy_kernels.h"',
             f"typedef {struct} params_t;", f"#define N_PARAMS {len(model.parameters.names)}",
             f"#define DIM {model.kernels[0].inputs[1].size}", f"#define MAX_OUT {nmax}",
             "typedef double (*chunk_fn)(const params_t *, double *const *, size_t, size_t);",
             "typedef int (*eval_fn)(const params_t *, double *const *, size_t, double *);",
             "typedef struct kernel { const char *name; int nout; chunk_fn chunk[N_CONTENDERS]; "
             "eval_fn eval[2]; } kernel;"]
    rows = []
    for spec in specs:
        nout = len(spec.output_exprs)
        for tag, prefix in (("emitted", model.prefix), ("sympy", "sy")):
            fn = f"{spec.name}_{tag}"
            lines += [f"static double chunk_{fn}(const params_t *p, double *const *in, size_t i0, "
                      "size_t n) {",
                      f"    double acc = 0.0, out[{nout}]; size_t i; int j;",
                      "    for (i = i0; i < i0 + n; ++i) {",
                      f"        (void){_call(prefix, spec, 'i')};",
                      f"        for (j = 0; j < {nout}; ++j) acc += out[j];", "    }",
                      "    return acc;", "}",
                      f"static int eval_{fn}(const params_t *p, double *const *in, size_t i, "
                      "double *out) {", f"    return {_call(prefix, spec, 'i')};", "}"]
        mj = "MJ_FORWARD" if spec.name == "forward_dynamics" else "NULL"
        rows.append(f'    {{"{spec.name}", {nout}, {{chunk_{spec.name}_emitted, '
                    f"chunk_{spec.name}_sympy, {mj}}}, {{eval_{spec.name}_emitted, "
                    f"eval_{spec.name}_sympy}}}},")
    lines += ["#ifdef HAVE_MUJOCO", "static double chunk_mj_forward(const params_t *p, "
              "double *const *in, size_t i0, size_t n);", "#define MJ_FORWARD chunk_mj_forward",
              "#else",
              "#define MJ_FORWARD NULL", "#endif", "static const kernel KERNELS[] = {", *rows,
              "};", "#define N_KERNELS (sizeof KERNELS / sizeof KERNELS[0])"]
    return "\n".join(lines) + "\n"


@dataclass
class FamilyTimings:
    """One family's run: its robot, the harness's timings and the MuJoCo check."""

    family: str
    robot_name: str
    p: tuple[float, ...]
    c: ctiming.CTimings
    flags: str
    mujoco_rest: float | None = None     # max relative qacc difference at rest
    mujoco_note: str = ""


def build_harness(model, work: Path, opt: str, names: tuple[str, ...] = (),
                  mujoco: bool = False) -> Path:
    """Objects of the emitted and the SymPy C, the table, the harness (with libmujoco when
    ``mujoco``); returns the executable."""
    from . import sympy_c

    emitted_c = build.GENERATED_C / f"{model.module}.c"
    _, sympy_src = sympy_c.write_family_sources(model, emitted_c.read_text(encoding="utf-8"),
                                                work)
    (work / "family_table.h").write_text(table_header(model, names), encoding="utf-8")
    includes = [build.GENERATED_C, build.CSRC, work]
    objs = [build.compile_object(emitted_c, work / "emitted.o", includes, opt),
            build.compile_object(sympy_src, work / "sympy.o", includes, opt)]
    extra: tuple[str, ...] = ()
    defines: tuple[str, ...] = ()
    if mujoco:
        from .mujoco_bench import mujoco_paths

        include, lib = mujoco_paths()
        extra, defines = (f"-I{include}", str(lib), f"-Wl,-rpath,{lib.parent}"), ("HAVE_MUJOCO",)
    return build.link(work, build.CSRC / "family_harness.c", objs, "family_harness",
                      extra=extra, opt=opt, defines=defines)


def run(family: str, work: Path, *, preset: str | None = None, states: int = 4000,
        reps: int = 21, opt: str = build.OPT, seed: int = 20261213,
        names: tuple[str, ...] = (), mujoco: bool = True) -> FamilyTimings:
    """Sample, check agreement, time: emitted C, SymPy's C and (with ``mujoco``) mj_forward
    on the family's peer, side by side in one harness run."""
    model = model_spec(family)
    unknown = [k for k in names if k not in {s.name for s in model.kernels}]
    if unknown:
        raise ValueError(f"unknown kernel(s) {', '.join(unknown)} of the {family} model; it "
                         f"has {', '.join(s.name for s in model.kernels)}")
    work.mkdir(parents=True, exist_ok=True)
    p = robot(family, preset)
    arrays = sample(family, p, states, seed)
    states_file = write_states(work / f"{family}_states.bin", p, arrays)
    exe = build_harness(model, work, opt, names, mujoco)
    cmd = [str(exe), str(states_file), str(reps)]
    rest, note = None, ""
    if mujoco:
        from . import family_mujoco

        xml, mj_file, rest, note = family_mujoco.prepare(family, p, arrays, work)
        cmd += [str(xml), str(mj_file)]
    timings = ctiming.parse(build.run(cmd).stdout)
    problems = ctiming.check_agreement(timings)
    if problems:
        raise AssertionError("contenders disagree with the emitted kernels:\n  "
                             + "\n  ".join(problems))
    return FamilyTimings(family, preset or FAMILIES[family].preset, p, timings,
                         " ".join(build.flags(opt)), rest, note)
