"""wbc.Model from Python: construction, properties, shapes and dtypes, and consistency."""

from __future__ import annotations

import numpy as np
import pytest

import wbc
from wbc import robots

PANDA_LOCKED = {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}


@pytest.fixture(scope="module")
def panda() -> wbc.Model:
    return wbc.Model.from_urdf(robots.urdf_path("panda"), locked_joints=PANDA_LOCKED)


@pytest.fixture(scope="module")
def go2() -> wbc.Model:
    return wbc.Model.from_urdf_string(robots.urdf_text("go2"), floating_base=True)


def test_properties(panda: wbc.Model, go2: wbc.Model) -> None:
    assert (panda.nq, panda.nv) == (7, 7)
    assert panda.joint_names == [f"panda_joint{i}" for i in range(1, 8)]
    assert "panda_hand_tcp" in panda.frame_names and len(panda.frame_names) == 13
    assert (go2.nq, go2.nv) == (19, 18) and go2.floating_base
    assert go2.total_mass == pytest.approx(16.085, abs=1e-9)
    for limits in (panda.q_min, panda.q_max, panda.v_max, panda.effort_max, panda.armature):
        assert limits.dtype == np.float64 and limits.shape == (7,)
    assert np.all(panda.q_min < panda.q_max)
    assert panda.effort_max[0] == 87.0
    assert repr(panda) == "Model(nq=7, nv=7, floating_base=False, joints=7, frames=13)"


def test_output_shapes(go2: wbc.Model) -> None:
    q = go2.neutral_configuration()
    go2.set_state(q, np.zeros(go2.nv))
    nv = go2.nv
    pos, rot = go2.frame_pose("FL_foot")
    assert pos.shape == (3,) and rot.shape == (3, 3)
    assert go2.frame_jacobian("FL_foot").shape == (6, nv)
    assert go2.frame_jdot_v("FL_foot").shape == (6,)
    assert go2.frame_velocity("FL_foot").shape == (6,)
    assert go2.com().shape == (3,)
    assert go2.com_jacobian().shape == (3, nv)
    assert go2.com_jdot_v().shape == (3,)
    assert go2.mass_matrix().shape == (nv, nv)
    assert go2.bias_forces().shape == (nv,)
    assert go2.gravity_forces().shape == (nv,)
    assert go2.inverse_dynamics(np.zeros(nv)).shape == (nv,)
    assert go2.centroidal_momentum().shape == (6,)
    assert go2.centroidal_momentum_matrix().shape == (6, nv)
    for out in (go2.frame_jacobian("base"), go2.mass_matrix(), go2.com_jacobian()):
        assert out.dtype == np.float64 and out.flags.c_contiguous


def test_results_are_consistent(go2: wbc.Model) -> None:
    rng = np.random.default_rng(0)
    q = go2.neutral_configuration()
    q[7:] = rng.uniform(-0.5, 0.5, 12)
    v = rng.normal(size=go2.nv)
    go2.set_state(q, v)
    qdd = rng.normal(size=go2.nv)
    assert np.allclose(go2.inverse_dynamics(qdd), go2.mass_matrix() @ qdd + go2.bias_forces(), atol=1e-10)
    assert np.allclose(go2.frame_jacobian("RR_foot") @ v, go2.frame_velocity("RR_foot"), atol=1e-12)
    assert np.allclose(go2.centroidal_momentum_matrix() @ v, go2.centroidal_momentum(), atol=1e-12)
    m = go2.mass_matrix()
    assert np.array_equal(m, m.T) and np.all(np.linalg.eigvalsh(m) > 0)
    q_state, v_state = go2.state()
    assert np.array_equal(q_state, q) and np.array_equal(v_state, v)


def test_inputs_may_be_lists_or_strided_arrays(panda: wbc.Model) -> None:
    q = [0.1, -0.3, 0.2, -1.5, 0.0, 1.2, 0.4]
    panda.set_state(q, [0.0] * 7)
    first = panda.mass_matrix()
    strided = np.zeros(14)
    strided[::2] = q
    panda.set_state(strided[::2], np.zeros(7))
    assert np.array_equal(panda.mass_matrix(), first)


def test_armature_goes_on_the_diagonal(go2: wbc.Model) -> None:
    model = wbc.Model.from_urdf_string(robots.urdf_text("go2"), floating_base=True)
    model.set_state(model.neutral_configuration(), np.zeros(model.nv))
    before = model.mass_matrix()
    model.set_armature(np.full(12, 0.05))
    assert np.allclose(np.diag(model.mass_matrix() - before), np.r_[np.zeros(6), np.full(12, 0.05)], atol=1e-15)
    assert np.array_equal(model.armature, np.full(12, 0.05))


def test_robot_catalogue() -> None:
    assert {"panda", "go2", "g1"} <= set(robots.names())
    text = robots.urdf_text("go2")
    assert "package://" not in text and str(robots.robots_dir()) in text
    assert robots.urdf_path("panda").name == "panda.urdf"
    mj = robots.mujoco_urdf_text("panda")
    assert '<mujoco><compiler fusestatic="false"' in mj
    assert mj.index("<mujoco>") > mj.index("<robot")
    g1 = wbc.Model.from_urdf_string(robots.urdf_text("g1"), floating_base=True)
    assert g1.nv == 35
    with pytest.raises(ValueError, match=r"unknown robot 'nao'; known robots: .*go2.*panda"):
        robots.urdf_text("nao")
    with pytest.raises(ValueError, match="no <robot> element"):
        robots.with_mujoco_compiler("<link/>")
