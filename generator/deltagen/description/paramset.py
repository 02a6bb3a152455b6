"""Parameter sets of the Delta family: what the emitters need to know about a family's ``p``.

A family (rotary Delta, linear Delta, ...) has its own parameters, in its own
order, and its own rules on them.  ``ParameterSet`` holds them as data: the
names (the order of the C struct and of the NumPy ``p`` sequence), the units,
the C struct name, the bound rules on single fields per floating type and the
relations between fields that the kernels check too (DELTA_BAD_INPUT when one
fails).  ``ROTARY`` is the twelve parameters of params.py.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from . import params

#: A bound rule on one field: (field, operator, bound), operator ">=", "<=", ">" or
#: "0|>=" (is 0 or >= bound).
Rule = tuple[str, str, float]


@dataclass(frozen=True)
class Relation:
    """A rule between fields, checked by the kernels (DELTA_BAD_INPUT when false).

    c_expr: C condition over ``p->field``, ``{f}`` standing for the math suffix
    of the floating type (fabs{f} is fabs or fabsf); py_expr: NumPy condition
    over the bare field names (arrays); c_doc, py_doc: the comment printed next
    to each.
    """

    c_expr: str
    py_expr: str
    c_doc: str
    py_doc: str


@dataclass(frozen=True)
class ParameterSet:
    """The parameters of one family, as the kernels and their callers see them.

    family: "rotary" or "linear"; names: field names in order; units: unit per
    field; comments: the C struct's comment per field; c_struct: C struct name
    per floating type ("double", "float"); rules: bound rules per floating type;
    relations: the rules between fields; problems(p): every rule p breaks, as
    sentences naming field and value (the Python layer's check, plausible unit
    ranges included).
    """

    family: str
    names: tuple[str, ...]
    units: tuple[str, ...]
    comments: tuple[str, ...]
    c_struct: tuple[tuple[str, str], ...]
    rules: Callable[[str], tuple[Rule, ...]]
    relations: tuple[Relation, ...]
    problems: Callable[[tuple[float, ...]], list[str]]

    def __post_init__(self) -> None:
        if not len(self.names) == len(self.units) == len(self.comments):
            raise ValueError(f"{self.family}: names, units and comments differ in length")

    @property
    def size(self) -> int:
        """Number of parameters (the length of ``p``)."""
        return len(self.names)

    def struct(self, real: str = "double") -> str:
        """The C struct of the parameters for floating type ``real``."""
        return dict(self.c_struct)[real]

    def unit(self, name: str) -> str:
        """The unit of field ``name``."""
        return self.units[self.names.index(name)]


ROTARY = ParameterSet(
    family="rotary",
    names=params.PARAM_NAMES,
    units=tuple(params.PARAM_UNITS[n] for n in params.PARAM_NAMES),
    comments=(
        "base radius: origin to each motor axis (m)",
        "plate radius: plate centre to each lower joint pair (m)",
        "arm length: motor axis to elbow joint pair (m)",
        "forearm length: elbow pair to plate pair (m)",
        "travelling plate mass (kg)",
        "payload mass (kg)",
        "mass of one forearm, both rods (kg)",
        "mass of one arm, uniform rod, without elbow (kg)",
        "mass of one elbow assembly, a point at l_a (kg)",
        "rotor and reflected gear inertia (kg m^2)",
        "share of forearm mass lumped at the elbow, in [0, 1]",
        "gravity magnitude (m/s^2), acting along -z",
    ),
    c_struct=(("double", "delta_params"), ("float", "deltaf_params")),
    rules=params.param_rules,
    relations=(
        Relation("p->l_a + p->l_b > fabs{f}(p->r_a - p->r_b)",
                 "l_a + l_b > numpy.abs(r_a - r_b)",
                 f"{params.CLOSING_RULE}: otherwise the loops cannot close anywhere",
                 params.CLOSING_RULE),
        Relation("p->i_motor > 0 || p->m_arm > 0 || p->m_elbow > 0",
                 "(i_motor > 0) | (m_arm > 0) | (m_elbow > 0)",
                 params.INERTIA_RULE, params.INERTIA_RULE),
    ),
    problems=params.parameter_problems,
)
