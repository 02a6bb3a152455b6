"""The lane-parallel form of a CasADi kernel body, for the SIMD batch kernels.

A core body from :mod:`deltagen.emit_c` is straight-line code over scalar
temporaries ``aNN``: loads ``arg[k][j]``, arithmetic, a few math functions and
stores ``res[k][j]``.  The same statements over a vector type ``dv`` (one lane
per state, GCC/Clang vector extensions) compute a block of states at once; with
``dv`` a plain scalar they are the single-state core again, which is the
portable C99 build.  The rewrite is purely textual and statement by statement,
so each lane performs the scalar core's operations in the scalar core's order:

- declarations ``double a00, ...;`` become ``dv a00, ...;``;
- ``aNN=arg[k]? arg[k][j] : 0;`` becomes ``aNN=arg[k][j];`` (the batch
  passes every argument, arg[0] the parameters broadcast to every lane);
- ``if (res[k]!=0) res[k][j]=aNN;`` becomes ``res[k][j]=aNN;``;
- a constant ``aNN=1.5;`` becomes ``aNN=dv_splat(1.5);``;
- ``casadi_sq``, ``sin``, ``sqrt``, ... become the lane helpers ``dv_sq``,
  ``dv_sin``, ``dv_sqrt``, ... of ``templates/c_batch.c.j2``.

Any statement of another form raises: a new construct in CasADi's output must
be given a lane form, never passed through unchecked.
"""

from __future__ import annotations

import re

#: Math functions of the bodies with a lane helper (``sin`` -> ``dv_sin``); the
#: casadi_ helpers map the same way (``casadi_sq`` -> ``dv_sq``).
LANE_FUNCTIONS = ("sin", "cos", "atan2", "sqrt", "sq", "fabs", "sign", "fmin", "fmax")

_DECL = re.compile(r"^  (?:double|float|long double) (a\d+(?:, a\d+)*);$")
_LOAD = re.compile(r"^  (a\d+)=arg\[(\d+)\]\? arg\[\2\]\[(\d+)\] : 0;$")
_STORE = re.compile(r"^  if \(res\[(\d+)\]!=0\) res\[\1\]\[(\d+)\]=(a\d+);$")
_NUMBER = r"-?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][+-]?\d+)?[fL]?"
_CONST = re.compile(rf"^  (a\d+)=({_NUMBER});$")
_CALL = re.compile(r"\b(?:casadi_)?(" + "|".join(LANE_FUNCTIONS) + r")[fl]?\(")
# After the rewrite: temporaries, numbers, operators, parentheses, commas and lane helpers.
_ASSIGN = re.compile(rf"^  a\d+=(?:a\d+|{_NUMBER}|dv_\w+\(|[-+*/(), ])+;$")


def lane_statement(line: str) -> str:
    """The lane form of one line of a CasADi core body (see the module docstring)."""
    if m := _DECL.match(line):
        return f"  dv {m[1]};"
    if m := _LOAD.match(line):
        return f"  {m[1]}=arg[{m[2]}][{m[3]}];"
    if m := _STORE.match(line):
        return f"  res[{m[1]}][{m[2]}]={m[3]};"
    if m := _CONST.match(line):
        return f"  {m[1]}=dv_splat({m[2]});"
    if line == "  return 0;":
        return line
    out = _CALL.sub(lambda c: f"dv_{c[1]}(", line)
    if not _ASSIGN.match(out) or re.search(r"dv_(?!(" + "|".join(LANE_FUNCTIONS) + r")\()", out):
        raise ValueError(f"no lane form for the core statement {line.strip()!r}")
    return out


_TRIG = re.compile(r"^  (a\d+)=dv_(sin|cos)\((a\d+)\);$")


def _paired_trig(lines: list[str]) -> list[str]:
    """sin and cos of one temporary from one ``dv_sincos`` call (one reduction, and no
    second polynomial pass): the first of the two becomes the call, which leaves the
    other in a fresh temporary ``tNN`` that the second statement then reads."""
    out, pending, fresh = list(lines), {}, 0
    for i, line in enumerate(lines):
        m = _TRIG.match(line)
        if m and (m[3], m[2]) in pending:
            out[i] = f"  {m[1]}={pending.pop((m[3], m[2]))};"
        elif m and m[1] != m[3]:
            other = "cos" if m[2] == "sin" else "sin"
            rest = next((j for j in range(i + 1, len(lines))
                         if re.match(rf"^  \w+=dv_{other}\({m[3]}\);$", lines[j])), None)
            if rest is not None and not any(re.match(rf"^  {m[3]}=", lines[j])
                                            for j in range(i + 1, rest)):
                tmp = f"t{fresh:02d}"
                fresh += 1
                s, c = (m[1], tmp) if m[2] == "sin" else (tmp, m[1])
                out[i] = f"  dv_sincos({m[3]}, &{s}, &{c});"
                pending[(m[3], other)] = tmp
    if fresh:
        out.insert(next(i for i, s in enumerate(out) if not s.startswith("  dv ")),
                   "  dv " + ", ".join(f"t{j:02d}" for j in range(fresh)) + ";")
    return out


def lane_body(body: str) -> str:
    """The lane form of a whole core body, statement by statement (sin and cos of
    one temporary paired, see _paired_trig)."""
    return "\n".join(_paired_trig([lane_statement(line) for line in body.splitlines()]))


def lane_helpers(bodies: list[str]) -> list[str]:
    """The lane helpers the lane bodies call (``dv_sin``, ...), sorted."""
    return sorted({f"dv_{name}" for b in bodies for name in re.findall(r"\bdv_(\w+)\(", b)}
                  - {"dv_splat"})


_INPUT_TRIG = re.compile(r"^  (a\d+)=(sin|cos)f?\((a\d+)\);$")


def hoisted_trig(body: str, n_inputs: int) -> tuple[str, tuple[tuple[int, int], ...]]:
    """The single-state body with the sines and cosines of its inputs taken out:
    ``aT=sin(aX);`` where aX still holds the input ``arg[k][j]`` (k >= 1, a state
    input) becomes ``aT=arg[S][i];`` with S = n_inputs (the sines) or n_inputs + 1
    (the cosines) and i the input's place in the returned list of (k, j).  The
    caller fills both arrays with one vectorised sincos over those inputs, so the
    three angles of a Delta cost one or two vector evaluations instead of three
    libm sincos calls.  Returns the body unchanged and () when no input is taken
    sin or cos of."""
    held: dict[str, tuple[int, int]] = {}
    hoisted: list[tuple[int, int]] = []
    out = []
    for line in body.splitlines():
        load, trig = _LOAD.match(line), _INPUT_TRIG.match(line)
        if trig and trig[3] in held:
            source = held[trig[3]]
            if source not in hoisted:
                hoisted.append(source)
            line = f"  {trig[1]}=arg[{n_inputs + (trig[2] == 'cos')}][{hoisted.index(source)}];"
        target = re.match(r"^  (a\d+)=", line)
        if target:
            held.pop(target[1], None)
        if load and int(load[2]) >= 1:
            held[load[1]] = (int(load[2]), int(load[3]))
        out.append(line)
    return "\n".join(out), tuple(hoisted)
