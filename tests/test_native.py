"""The C batch kernels from NumPy (deltagen.checking.native, Delta(native=True)).

They must give what the emitted NumPy module gives: the same values to 1e-12
(relative, per state), NaN in the same states, the same shapes under
broadcasting, and the same named errors through ``Delta``.
"""

from __future__ import annotations

import inspect

import numpy as np
import pytest

from conftest import ROBOT_BY_NAME, load_numpy_model, load_rod_model, no_assembly_q, sample_states

from deltagen.api import Delta, UnreachableError
from deltagen.checking.native import native_model
from deltagen.description.params import RobotParams

P = ROBOT_BY_NAME["autonox_rl5"]


@pytest.mark.parametrize("module", ["delta_model", "delta_rod_model"])
def test_native_kernels_equal_numpy(module):
    numpy_model = load_numpy_model() if module == "delta_model" else load_rod_model()
    native = native_model(module)
    assert native is not None, "a C compiler is on PATH in the test environment"
    q, x, qd, qdd = (np.array(a) for a in sample_states(None, P, 200, 21))
    q[7] = no_assembly_q()[1]                    # refused: NaN in both
    qd[11, 0] = np.nan
    for name, kernel in native.kernels.items():
        args = {"q": q, "x": x, "qd": qd, "qdd": qdd, "tau": qdd}
        ins = [args[n] for n in list(inspect.signature(getattr(numpy_model, name)).parameters)[1:]]
        assert len(ins) == len(kernel.inputs), name
        want = getattr(numpy_model, name)(P, *ins)
        got, worst = native.call(name, P, *ins)
        assert got.shape == want.shape, name
        assert np.array_equal(np.isnan(got), np.isnan(want)), f"{name}: NaN states differ"
        ok = ~np.isnan(want.reshape(len(q), -1)).any(axis=1)
        a, b = got.reshape(len(q), -1)[ok], want.reshape(len(q), -1)[ok]
        err = np.linalg.norm(a - b, axis=1) / np.maximum(np.linalg.norm(b, axis=1), 1e-300)
        assert err.max() <= 1e-12, f"{name}: {err.max():.1e}"
        assert (worst == 0) == bool(ok.all())


def test_native_broadcasts_like_numpy():
    native = native_model("delta_model")
    q = np.zeros((2, 5, 3)) + 0.2
    tau, worst = native.call("inverse_dynamics", P, q, np.zeros(3), np.ones((5, 3)))
    assert tau.shape == (2, 5, 3) and worst == 0
    mass, _ = native.call("mass_matrix", P, q, native.call("fk", P, q)[0])
    assert mass.shape == (2, 5, 3, 3)


def test_delta_native_gives_the_numpy_results_and_errors():
    robot, fast = Delta(RobotParams(*P)), Delta(RobotParams(*P), native=True)
    q, _, qd, qdd = (np.array(a) for a in sample_states(None, P, 50, 22))
    np.testing.assert_allclose(fast.inverse_dynamics(q, qd, qdd),
                               robot.inverse_dynamics(q, qd, qdd), rtol=1e-12, atol=0.0)
    q[3] = no_assembly_q()[1]
    with pytest.raises(UnreachableError, match=r"inverse_dynamics at index \(3,\)"):
        fast.inverse_dynamics(q, qd, qdd)
    with pytest.raises(ValueError, match="masked"):
        fast.fk(np.ma.masked_array(np.zeros((2, 3)), mask=[[True, False, False]] * 2))
    with pytest.raises(TypeError, match="Delta.native = 1"):
        Delta(RobotParams(*P), native=1)
