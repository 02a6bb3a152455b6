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


def lane_body(body: str) -> str:
    """The lane form of a whole core body, statement by statement."""
    return "\n".join(lane_statement(line) for line in body.splitlines())


def lane_helpers(bodies: list[str]) -> list[str]:
    """The lane helpers the lane bodies call (``dv_sin``, ...), sorted."""
    return sorted({f"dv_{name}" for b in bodies for name in re.findall(r"\bdv_(\w+)\(", b)}
                  - {"dv_splat"})
