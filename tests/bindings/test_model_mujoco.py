"""wbc.Model against MuJoCo on the same URDF: every quantity at random states, to 1e-9.

MuJoCo compiles the URDF with ``wbc.robots.MUJOCO_COMPILER`` (every link a body, URDF inertias
unchanged); a floating base gets a free joint on the root body; locked joints become fixed
joints in the XML (at 0, which is where the model locks them).
"""

from __future__ import annotations

import re

import mujoco
import numpy as np
import pytest

import wbc
from wbc import robots

TOL = 1e-9
STATES = 25
PANDA_LOCKED = {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}
CASES = {"panda": PANDA_LOCKED, "go2": {}, "g1": {}, "ur5": {}, "talos": {}}


def fix_joints(urdf: str, names: dict[str, float]) -> str:
    """Turn the named joints into fixed joints (their position must be 0)."""
    for name in names:
        assert names[name] == 0.0
        pattern = rf'(<joint\b[^>]*\bname="{re.escape(name)}"[^>]*\btype=")\w+(")'
        urdf, count = re.subn(pattern, r"\1fixed\2", urdf)
        assert count == 1, name
    return urdf


def build_pair(name: str, armature: bool = False) -> tuple[wbc.Model, mujoco.MjModel]:
    locked = CASES[name]
    floating = robots.is_floating_base(name)
    model = wbc.Model.from_urdf_string(robots.urdf_text(name), floating_base=floating, locked_joints=locked)
    spec = mujoco.MjSpec.from_string(fix_joints(robots.mujoco_urdf_text(name), locked))
    if floating:
        spec.worldbody.first_body().add_freejoint()
    if armature:
        values = np.linspace(0.01, 0.2, len(model.joint_names))
        model.set_armature(values)
        by_name = dict(zip(model.joint_names, values, strict=True))
        for joint in spec.joints:
            joint.armature = by_name.get(joint.name, 0.0)
    return model, spec.compile()


def random_state(model: wbc.Model, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    lo = np.where(np.isfinite(model.q_min), model.q_min, -np.pi)
    hi = np.where(np.isfinite(model.q_max), model.q_max, np.pi)
    joints = rng.uniform(lo, hi)
    if model.floating_base:
        quat = rng.normal(size=4)
        base = np.concatenate([rng.uniform(-1, 1, 3), quat / np.linalg.norm(quat)])
        q = np.concatenate([base, joints])
    else:
        q = joints
    return q, rng.normal(scale=2.0, size=model.nv)


def sampled_states(model: wbc.Model, mj: mujoco.MjModel, seed: int = 7):
    """``STATES`` random states set in both ``model`` and a ``MjData`` of ``mj`` (forwarded)."""
    data = mujoco.MjData(mj)
    rng = np.random.default_rng(seed)
    for _ in range(STATES):
        q, v = random_state(model, rng)
        data.qpos[:], data.qvel[:] = q, v
        mujoco.mj_forward(mj, data)
        model.set_state(q, v)
        yield data


def states(name: str, armature: bool = False):
    model, mj = build_pair(name, armature)
    for data in sampled_states(model, mj):
        yield model, mj, data


def max_diff(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))))


@pytest.mark.parametrize("name", CASES)
def test_joint_order_matches_mujoco(name: str) -> None:
    model, mj = build_pair(name)
    mj_joints = [mj.joint(i).name for i in range(mj.njnt) if mj.jnt_type[i] != mujoco.mjtJoint.mjJNT_FREE]
    assert model.joint_names == mj_joints
    assert (model.nq, model.nv) == (mj.nq, mj.nv)
    # MuJoCo's importer merges a root link named "world" (ur5) into its own world body.
    frames = [f for f in model.frame_names if f != "world"]
    assert frames == [mj.body(i).name for i in range(1, mj.nbody)]
    assert model.total_mass == pytest.approx(float(np.sum(mj.body_mass)), abs=1e-12)


@pytest.mark.parametrize("armature", [False, True])
@pytest.mark.parametrize("name", CASES)
def test_dynamics_match_mujoco(name: str, armature: bool) -> None:
    worst = {"M": 0.0, "h": 0.0, "id": 0.0}
    for model, mj, data in states(name, armature):
        full = np.zeros((mj.nv, mj.nv))
        mujoco.mj_fullM(mj, data, full)
        worst["M"] = max(worst["M"], max_diff(model.mass_matrix(), full))
        worst["h"] = max(worst["h"], max_diff(model.bias_forces(), data.qfrc_bias))
        qdd = np.linspace(-1.0, 1.0, mj.nv)
        data.qacc[:] = qdd
        rne = np.zeros(mj.nv)
        mujoco.mj_rne(mj, data, 1, rne)
        rne += mj.dof_armature * qdd  # mj_rne leaves the armature out (mj_crb adds it to M)
        worst["id"] = max(worst["id"], max_diff(model.inverse_dynamics(qdd), rne))
    print(name, armature, worst)
    assert max(worst.values()) <= TOL, worst


def test_gravity_forces_match_mujoco_at_rest() -> None:
    for model, mj, data in states("go2"):
        q = data.qpos.copy()
        data.qvel[:] = 0
        mujoco.mj_forward(mj, data)
        g = model.gravity_forces()
        model.set_state(q, np.zeros(model.nv))
        assert max_diff(g, data.qfrc_bias) <= TOL
        assert max_diff(model.bias_forces(), data.qfrc_bias) <= TOL


@pytest.mark.parametrize("name", CASES)
def test_kinematics_match_mujoco(name: str) -> None:
    worst = {"pos": 0.0, "rot": 0.0, "jac": 0.0, "jdot_v": 0.0, "vel": 0.0}
    for model, mj, data in states(name):
        jacp, jacr = np.zeros((3, mj.nv)), np.zeros((3, mj.nv))
        jdp, jdr = np.zeros((3, mj.nv)), np.zeros((3, mj.nv))
        for frame in model.frame_names:
            body = mj.body(frame).id
            pos, rot = model.frame_pose(frame)
            worst["pos"] = max(worst["pos"], max_diff(pos, data.xpos[body]))
            worst["rot"] = max(worst["rot"], max_diff(rot, data.xmat[body].reshape(3, 3)))
            mujoco.mj_jacBody(mj, data, jacp, jacr, body)
            jac = model.frame_jacobian(frame)
            worst["jac"] = max(worst["jac"], max_diff(jac, np.vstack([jacp, jacr])))
            worst["vel"] = max(worst["vel"], max_diff(model.frame_velocity(frame), jac @ data.qvel))
            mujoco.mj_jacDot(mj, data, jdp, jdr, data.xpos[body], body)
            expected = np.vstack([jdp, jdr]) @ data.qvel
            worst["jdot_v"] = max(worst["jdot_v"], max_diff(model.frame_jdot_v(frame), expected))
    print(name, worst)
    assert max(worst.values()) <= TOL, worst


@pytest.mark.parametrize("name", CASES)
def test_com_and_momentum_match_mujoco(name: str) -> None:
    worst = {"com": 0.0, "com_jac": 0.0, "momentum": 0.0, "cmm": 0.0}
    for model, mj, data in states(name):
        worst["com"] = max(worst["com"], max_diff(model.com(), data.subtree_com[0]))
        jac = np.zeros((3, mj.nv))
        mujoco.mj_jacSubtreeCom(mj, data, jac, 0)
        worst["com_jac"] = max(worst["com_jac"], max_diff(model.com_jacobian(), jac))
        mujoco.mj_subtreeVel(mj, data)
        mass = model.total_mass
        expected = np.concatenate([mass * data.subtree_linvel[0], data.subtree_angmom[0]])
        h = model.centroidal_momentum()
        worst["momentum"] = max(worst["momentum"], max_diff(h, expected))
        worst["cmm"] = max(worst["cmm"], max_diff(model.centroidal_momentum_matrix() @ data.qvel, h))
    print(name, worst)
    assert max(worst.values()) <= TOL, worst


@pytest.mark.parametrize("name", ["panda", "go2"])
def test_integrate_matches_mj_integrate_pos(name: str) -> None:
    worst = 0.0
    for model, mj, data in states(name):
        q, v = data.qpos.copy(), data.qvel.copy()
        expected = q.copy()
        mujoco.mj_integratePos(mj, expected, v, 0.01)
        worst = max(worst, max_diff(model.integrate(q, v, 0.01), expected))
        np.testing.assert_allclose(model.state()[0], q, atol=1e-15)  # the state is untouched
    assert worst <= 1e-12, worst
    with pytest.raises(wbc.WbcError, match="dt"):
        model.integrate(q, v, float("nan"))
    with pytest.raises(wbc.WbcError, match="v"):
        model.integrate(q, v[:-1], 0.01)


def test_compiler_options_keep_the_urdf_inertias() -> None:
    """A massless link with a collision geometry: MuJoCo's default would give it the inertia of
    its geometry (inertiafromgeom="auto"); MUJOCO_COMPILER keeps it massless, as wbc does."""
    urdf = """<robot name="r">
      <link name="base"><inertial><mass value="1"/>
        <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
      <link name="arm"><inertial><mass value="2"/>
        <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.3"/></inertial></link>
      <link name="sensor"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
      <joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
        <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <joint name="f" type="fixed"><origin xyz="0.3 0 0"/><parent link="arm"/><child link="sensor"/></joint>
    </robot>"""
    model = wbc.Model.from_urdf_string(urdf)
    exact = mujoco.MjModel.from_xml_string(robots.with_mujoco_compiler(urdf))
    default = mujoco.MjModel.from_xml_string(
        robots.with_mujoco_compiler(urdf, '<mujoco><compiler fusestatic="false"/></mujoco>')
    )
    assert float(np.sum(exact.body_mass)) == pytest.approx(model.total_mass, abs=1e-15)
    assert float(np.sum(default.body_mass)) > model.total_mass + 0.1
