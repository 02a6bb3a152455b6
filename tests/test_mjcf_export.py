"""``deltagen export-mjcf``: the written file loads in MuJoCo, opens closed and at
rest at key "home", and its dynamics are the emitted kernels'.

MuJoCo's loop closures are soft (they give up a share 1 - solimp[0] = 1e-4 of the
constraint force), so single accelerations agree to that order, not to
round-off: measured 2.4e-4 (rod) and 7e-5 (lumped) relative for a torque step
at the home state, and holding accelerations of 5e-5 and 2e-5 of the scale
|g| / lambda_min(M).  Stated tolerance: 1e-3 for both.
"""

from __future__ import annotations

import subprocess
import sys

import mujoco
import numpy as np
import pytest

from conftest import ROOT
from deltagen.cli.app import main
from deltagen.peers.mjcf import KINDS
from deltagen.description.params import load_preset

RL5 = load_preset("autonox_rl5")
SOFT_TOL = 1e-3


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """Both flavours of the RL5 written by the command into a directory: {kind: path}."""
    out = tmp_path_factory.mktemp("mjcf")
    for kind in KINDS:
        assert main(["export-mjcf", "--model", kind, "--out", str(out)]) == 0
    return {kind: out / f"autonox_rl5_{kind}.xml" for kind in KINDS}


def _home(path):
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    mujoco.mj_forward(m, d)
    return m, d


def _arms(m, field):
    return [int(getattr(m.joint(f"q{i}"), field)[0]) for i in range(3)]


@pytest.mark.parametrize("kind", KINDS)
def test_home_key_is_closed_at_fk_and_held_by_the_gravity_kernel(written, kind, model,
                                                                 rod_model):
    kernels = {"rod": rod_model, "lumped": model}[kind]
    m, d = _home(written[kind])
    p = RL5.as_tuple()
    q = d.qpos[_arms(m, "qposadr")]
    plate = [int(m.joint(f"plate_{a}").qposadr[0]) for a in "xyz"]
    eq = d.efc_type[: d.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
    assert eq.sum() == (9 if kind == "rod" else 3)
    assert np.max(np.abs(d.efc_pos[: d.nefc][eq])) < 1e-12
    np.testing.assert_allclose(d.qpos[plate], kernels.fk(p, q), atol=1e-12)
    x = kernels.fk(p, q)
    np.testing.assert_allclose(d.ctrl, kernels.gravity(p, q, x), rtol=1e-12)
    scale = np.abs(d.ctrl).max() / np.linalg.eigvalsh(kernels.mass_matrix(p, q, x)).min()
    assert np.abs(d.qacc[_arms(m, "dofadr")]).max() < SOFT_TOL * scale


@pytest.mark.parametrize("kind", KINDS)
def test_a_torque_step_accelerates_the_arms_as_the_forward_dynamics_kernel(written, kind,
                                                                           model, rod_model):
    kernels = {"rod": rod_model, "lumped": model}[kind]
    m, d = _home(written[kind])
    q = d.qpos[_arms(m, "qposadr")].copy()
    tau = d.ctrl + np.array([30.0, -20.0, 10.0])
    d.ctrl[:] = tau
    mujoco.mj_forward(m, d)
    expected = kernels.forward_dynamics(RL5.as_tuple(), q, np.zeros(3), tau)
    got = d.qacc[_arms(m, "dofadr")]
    assert np.abs(got - expected).max() < SOFT_TOL * np.abs(expected).max(), (got, expected)


def test_the_file_has_visual_shapes_without_mass_or_contact(written):
    m = mujoco.MjModel.from_xml_path(str(written["rod"]))
    assert m.ngeom == 8              # base, plate, three arms, three forearms
    assert not m.geom_contype.any() and not m.geom_conaffinity.any()
    # the bodies' masses are the model's, not the shapes': arm + elbow on each arm
    assert m.body("arm0").mass[0] == pytest.approx(RL5.m_arm + RL5.m_elbow)
    assert m.body("forearm0").mass[0] == pytest.approx(RL5.m_forearm)


def test_output_rules_and_bad_values(tmp_path, capsys):
    """Default: the current directory; --out a file or an existing directory; no
    directory is created; the rod flavour of massless forearms is refused."""
    subprocess.run([sys.executable, "-m", "deltagen", "export-mjcf", "--preset", "hobby_delta"],
                   check=True, cwd=tmp_path, capture_output=True, text=True)
    assert (tmp_path / "hobby_delta_rod.xml").is_file()
    assert main(["export-mjcf", "--out", str(tmp_path / "mine.xml")]) == 0
    assert (tmp_path / "mine.xml").is_file()
    for out, why in ((tmp_path / "new" / "x.xml", "does not exist (it is not created)"),
                     (tmp_path / "x.txt", "must be a .xml file or an existing directory")):
        assert main(["export-mjcf", "--out", str(out)]) == 2
        assert why in capsys.readouterr().err
        assert not out.exists() and not (tmp_path / "new").exists()
    massless = tmp_path / "massless.toml"
    massless.write_text((ROOT / "robots" / "autonox_rl5.toml")
                        .read_text().replace("m_forearm = 1.05", "m_forearm = 0.0"))
    assert main(["export-mjcf", "--robot", str(massless), "--out", str(tmp_path)]) == 2
    assert "m_forearm = 0.0 kg: the rod flavour needs forearms" in capsys.readouterr().err
    assert main(["export-mjcf", "--robot", str(massless), "--model", "lumped",
                 "--out", str(tmp_path)]) == 0


def test_the_mjcf_text_needs_no_mujoco():
    code = ("import sys, deltagen.peers.mjcf as m; from deltagen.description.params import load_preset; "
            "m.mjcf(load_preset('autonox_rl5')); assert 'mujoco' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True)
