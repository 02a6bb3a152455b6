"""A friendly Python layer over the emitted NumPy kernels.

``Delta`` holds validated parameters and the emitted module; its methods take
and return NumPy arrays (broadcast over leading axes like the kernels) and
raise an error that names the state, the kernel and what was wrong, where the
raw kernels would put NaN:

    >>> robot = Delta.from_preset("autonox_rl5")
    >>> q = robot.ik([0.0, 0.0, -0.9])          # rad, elbows out
    >>> robot.ik([0.0, 0.0, -5.0])               # raises UnreachableError
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .description.params import RobotParams, load_preset, load_robot
from .status import BAD_INPUT, SINGULAR, UNREACHABLE
from .checking.native import native_model
from .checking.runtime import check_model_name, family_of, generated_model

#: Arm angles phi_i = 0, 120, 240 degrees (rad): the doubles nearest to
#: symbols.ARM_ANGLES (2 pi/3, 4 pi/3), written out so that this module needs no SymPy.
ARM_ANGLES_RAD = (0.0, 2.0943951023931957, 4.188790204786391)

Array = NDArray[np.float64]


def _plain_states(a: ArrayLike) -> bool:
    """Whether ``a`` can go to the C batch as it is: real numbers, last axis 3, no mask
    (anything else takes the NumPy path, whose checks name what is wrong)."""
    if isinstance(a, np.ma.MaskedArray):
        return False
    v = np.asarray(a)
    return v.dtype.kind in "fiu" and v.ndim >= 1 and v.shape[-1] == 3


class DeltaError(ValueError):
    """A kernel had no valid result for some state."""


class UnreachableError(DeltaError):
    """No plate position for these angles, or no angles for this position."""


class SingularError(DeltaError):
    """The state is at (or numerically at) a singularity."""


class BadInputError(DeltaError):
    """A non-finite value, or a plate position that does not go with the angles."""


_ERRORS = {UNREACHABLE: UnreachableError, SINGULAR: SingularError, BAD_INPUT: BadInputError}


class KernelMethods:
    """The kernels of an emitted NumPy module as methods that raise a DeltaError
    where the raw kernel would put NaN (shared by ``Delta`` and ``LinearDelta``).

    Units are the family's, SI: q in rad (rotary) or m (linear, carriage
    heights), q-dot and q-ddot per s and s^2, tau in N m (rotary) or N along
    the rails (linear), x in m.  Subclasses hold ``params`` and ``module`` and say
    why ik is out of reach (``_reach_message``).
    """

    params: RobotParams
    module: str
    #: What q holds, for the error messages.
    COORDINATES = "angles"
    #: The parameter set a subclass takes, and the family (``family_of``) of the
    #: emitted modules it runs, with the family's name for the error messages.
    PARAMS_TYPE: ClassVar[type] = RobotParams
    FAMILY: ClassVar[str] = "rotary"
    FAMILY_LABEL: ClassVar[str] = "rotary Delta"

    def __post_init__(self) -> None:
        self._check_fields()

    def _check_fields(self) -> None:
        """What every subclass's ``__post_init__`` checks: ``params`` is a
        ``PARAMS_TYPE``, ``module`` names an emitted module, and that module holds
        this family's kernels (a module of another family raises, naming it)."""
        cls = type(self).__name__
        if not isinstance(self.params, self.PARAMS_TYPE):
            raise TypeError(f"{cls}.params = {self.params!r}: must be a "
                            f"{self.PARAMS_TYPE.__name__}")
        try:
            check_model_name(self.module)
        except (ValueError, FileNotFoundError) as exc:
            raise ValueError(f"{cls}.module: {exc}") from None
        if family_of(self.kernels) != self.FAMILY:
            raise ValueError(f"{cls}.module = {self.module!r}: not a {self.FAMILY_LABEL}'s "
                             "kernels (its PARAMS are another family's)")

    @property
    def kernels(self) -> ModuleType:
        """The emitted NumPy module."""
        return generated_model(self.module)

    @property
    def p(self) -> tuple[float, ...]:
        return self.params.as_tuple()

    def _call(self, name: str, *args: ArrayLike):
        return checked_call(self.kernels, self.p, name, args, self._explain)

    def _reach_message(self, x: Array) -> str:
        raise NotImplementedError

    def _explain(self, name: str, code: int, values: list[Array], takes_x: bool) -> str:
        if code == UNREACHABLE and name == "ik":
            return self._reach_message(values[0])
        if code == UNREACHABLE:
            return ("the three forearm spheres do not meet: no assembly for these "
                    f"{self.COORDINATES}")
        if code == SINGULAR:
            return "singular state (see singularity_measures)"
        if not all(np.isfinite(v).all() for v in values):
            return "non-finite input"
        overflow = "the result overflows (inputs, or parameters, far outside the robot's scale)"
        if not takes_x:
            return overflow
        return (f"x does not close the loops with q (pass the x that fk gives for this q), "
                f"or {overflow}")

    def _x(self, q: ArrayLike, x: ArrayLike | None) -> ArrayLike:
        return self.fk(q) if x is None else x

    def ik(self, x: ArrayLike) -> Array:
        """Joint coordinates q (..., 3) for plate positions x (..., 3) m: elbows out
        (rotary), carriages above the plate (linear)."""
        return self._call("ik", x)

    def fk(self, q: ArrayLike) -> Array:
        """Plate positions (..., 3) m, the lower assembly, for q (..., 3)."""
        return self._call("fk", q)

    def jacobian(self, q: ArrayLike, x: ArrayLike | None = None) -> Array:
        """J (..., 3, 3) with X-dot = J q-dot (m/rad, or 1 on rails); x defaults to fk(q)."""
        return self._call("jacobian", q, self._x(q, x))

    def jacobian_inverse(self, q: ArrayLike, x: ArrayLike | None = None) -> Array:
        """J^-1 (..., 3, 3) (rad/m, or 1 on rails); x defaults to fk(q)."""
        return self._call("jacobian_inverse", q, self._x(q, x))

    def singularity_measures(self, q: ArrayLike, x: ArrayLike | None = None) -> Array:
        """(..., 3), dimensionless, 0 at a singularity: the type-1 measure (min over the
        chains), the type-2 measure |det S| / l_b^3 and 1/cond_F(J)."""
        return self._call("singularity_measures", q, self._x(q, x))

    def jdot_qdot(self, q: ArrayLike, qd: ArrayLike, x: ArrayLike | None = None) -> Array:
        """J-dot q-dot (..., 3) m/s^2."""
        return self._call("jdot_qdot", q, self._x(q, x), qd)

    def mass_matrix(self, q: ArrayLike, x: ArrayLike | None = None) -> Array:
        """M (..., 3, 3) (kg m^2, or kg on rails)."""
        return self._call("mass_matrix", q, self._x(q, x))

    def coriolis(self, q: ArrayLike, qd: ArrayLike, x: ArrayLike | None = None) -> Array:
        """c = C(q, qd) qd (..., 3) (N m, or N on rails)."""
        return self._call("coriolis", q, self._x(q, x), qd)

    def coriolis_matrix(self, q: ArrayLike, qd: ArrayLike, x: ArrayLike | None = None) -> Array:
        """Christoffel C(q, qd) (..., 3, 3) (N m s, or N s/m on rails)."""
        return self._call("coriolis_matrix", q, self._x(q, x), qd)

    def gravity(self, q: ArrayLike, x: ArrayLike | None = None) -> Array:
        """Holding torques or forces g = dV/dq (..., 3)."""
        return self._call("gravity", q, self._x(q, x))

    def inverse_dynamics(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> Array:
        """Motor torques or rail forces tau (..., 3); x = fk(q) inside."""
        return self._call("inverse_dynamics", q, qd, qdd)

    def control_terms(self, q: ArrayLike, qd: ArrayLike) -> tuple[Array, ...]:
        """One control tick: (x (..., 3), J (..., 3, 3), M (..., 3, 3), c (..., 3),
        g (..., 3)), x = fk(q) inside, as the separate kernels give them."""
        return self._call("control_terms", q, qd)

    def forward_dynamics(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike) -> Array:
        """Joint accelerations q-ddot (..., 3) for tau; x = fk(q) inside."""
        return self._call("forward_dynamics", q, qd, tau)

    def forearm_force(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> Array:
        """Axial force of each forearm (..., 3) N, tension positive: the closure's
        Lagrange multipliers (thesis eq. 2.12)."""
        return self._call("forearm_force", q, qd, qdd)

    def regressor(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> Array:
        """Identification regressor Y (..., 3, k), tau = Y pi; column j goes with
        ``base_parameter_names[j]``."""
        return self._call("regressor", q, qd, qdd)

    def inverse_dynamics_derivatives(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike
                                     ) -> Array:
        """D (..., 3, 3, 3), D[..., k, i, j] = d tau_i / d s_k,j for s = (q, qd, qdd);
        D[..., 2, :, :] = M (x = fk(q) inside: total derivatives)."""
        return self._call("inverse_dynamics_derivatives", q, qd, qdd)

    def forward_dynamics_derivatives(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike
                                     ) -> Array:
        """D (..., 3, 3, 3), D[..., k, i, j] = d qdd_i / d s_k,j for s = (q, qd, tau);
        D[..., 2, :, :] = M^-1 (x = fk(q) inside)."""
        return self._call("forward_dynamics_derivatives", q, qd, tau)

    def kernel_names(self) -> tuple[str, ...]:
        """The kernels of the emitted module, each a method of the same name."""
        return emitted_kernel_names(self.kernels)


@dataclass(frozen=True)
class Delta(KernelMethods):
    """A rotary Delta robot: validated parameters (SI units) and its emitted kernels.

    params: the twelve parameters (see ``RobotParams`` for fields and units).
    module: the emitted NumPy module in generated/python (``delta_model`` is
    Codourey's lumped model).  Methods: ``KernelMethods``; q in rad, tau in N m.
    native: evaluate through the emitted C batch kernels (ctypes, compiled once per
    process; ``checking.native``) where a C compiler is available: the same results
    to 1e-14, 7-10x faster than NumPy on 1e5 states (docs/performance.md).  NumPy
    stays the fallback: without a compiler, for the fused control_terms, and to name
    the state when one fails.
    """

    params: RobotParams
    module: str = "delta_model"
    native: bool = False

    def __post_init__(self) -> None:
        self._check_fields()
        if not isinstance(self.native, bool):
            raise TypeError(f"Delta.native = {self.native!r}: must be True or False")

    @classmethod
    def from_preset(cls, name: str, module: str = "delta_model") -> "Delta":
        """A preset of robots/ (``deltagen presets`` lists them)."""
        return cls(load_preset(name), module)

    @classmethod
    def from_file(cls, path: str | Path, module: str = "delta_model") -> "Delta":
        """A robot description in TOML (table [params])."""
        return cls(load_robot(path), module)

    def _call(self, name: str, *args: ArrayLike):
        fast = native_model(self.module) if self.native else None
        if fast is not None and name in fast.kernels and all(map(_plain_states, args)):
            out, worst = fast.call(name, self.p, *args)
            if worst == 0:
                return out
        return super()._call(name, *args)

    def _reach_message(self, x: Array) -> str:
        arm, gap = ik_reach_gap(self.params, x)
        by = f"by {gap:.6g} m" if np.isfinite(gap) else "by more than a float holds"
        return f"plate position out of reach of arm {arm + 1} {by}"

    @property
    def base_parameter_names(self) -> tuple[str, ...]:
        """Names of the regressor's base parameters pi, in column order."""
        from .derivation import identification

        return identification.parameter_names(_energy_model(self.module))

    def base_parameters(self) -> Array:
        """pi (k,) of this robot, SI: ``regressor(q, qd, qdd) @ pi`` is ``inverse_dynamics``."""
        from .derivation import identification

        return identification.base_parameters(_energy_model(self.module), self.p)


def checked_call(kernels: ModuleType, p: tuple[float, ...], name: str, args, explain):
    """Kernel ``name`` of the emitted module on (p, *args); its output if every state
    is OK, else the DeltaError of the first failing state's status, naming the kernel,
    the state and ``explain(name, code, values, takes_x)``'s reason."""
    fn = getattr(kernels, f"{name}_with_status")
    out, status = fn(p, *args)
    status = np.asarray(status)
    failed = np.argwhere(status != 0)
    if not failed.shape[0]:
        return out
    index = tuple(int(i) for i in failed[0])
    names = list(inspect.signature(fn).parameters)[1:]
    values = [_at(a, index) for a in args]
    state = ", ".join(f"{n} = {np.array2string(v, precision=6)}"
                      for n, v in zip(names, values))
    where = f" at index {index}" if index else ""
    code = int(status[index])
    reason = explain(name, code, values, "x" in names)
    raise _ERRORS[code](f"{name}{where}: {reason} ({state}); "
                        f"{failed.shape[0]} of {max(status.size, 1)} state(s) failed")


def emitted_kernel_names(module: ModuleType) -> tuple[str, ...]:
    """Names ``k`` for which the emitted module has ``k`` and ``k_with_status``."""
    return tuple(sorted(name.removesuffix("_with_status") for name in vars(module)
                        if name.endswith("_with_status")
                        and callable(getattr(module, name.removesuffix("_with_status"), None))))


def _energy_model(module: str):
    """The energy model whose kernels the emitted ``module`` holds (for pi)."""
    from .derivation import lagrange, rod

    models = {"delta_model": lagrange.lumped_energy_model, "delta_rod_model": lambda: rod.ROD}
    if module not in models:
        raise ValueError(f"Delta.module = {module!r}: base parameters are known for "
                         f"{', '.join(models)} only")
    return models[module]()


def _at(a: ArrayLike, index: tuple[int, ...]) -> Array:
    """The state vector of argument ``a`` at leading index ``index`` (broadcast-aware)."""
    arr = np.asarray(a, dtype=float)
    lead = arr.shape[:-1]
    idx = tuple(i if d > 1 else 0 for i, d in zip(index[len(index) - len(lead):], lead))
    return arr[idx]


def ik_reach_gap(params: RobotParams, x: Array) -> tuple[int, float]:
    """The arm that cannot reach plate position x, and by how much (m).

    In arm i's frame the elbow runs on the circle of radius l_a about (R, 0, 0)
    in the plane y_i = 0 (R = r_a - r_b); the distances from the plate point
    to that circle span [d_min, d_max], and the arm closes iff l_b lies in it.
    Returns the arm with the largest gap max(d_min - l_b, l_b - d_max); the
    gap is inf where it overflows (x near the largest float), never a warning.
    """
    gaps = []
    for phi in ARM_ANGLES_RAD:
        c, s = np.cos(phi), np.sin(phi)
        with np.errstate(all="ignore"):
            xi, yi, zi = c * x[0] + s * x[1], -s * x[0] + c * x[1], x[2]
            rho = np.hypot(xi - (params.r_a - params.r_b), zi)
            d_min = np.hypot(rho - params.l_a, yi)
            d_max = np.hypot(rho + params.l_a, yi)
        gaps.append(max(d_min - params.l_b, params.l_b - d_max))
    arm = int(np.argmax(gaps))
    return arm, float(gaps[arm])
