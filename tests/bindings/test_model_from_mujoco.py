"""wbc.Model.from_mujoco against MuJoCo itself, and against from_urdf on the project's scenes.

Gymnasium's bundled MJCF models (hinge, slide and free joints, several joints per body at their
anchors, armature, damping and springs): M, bias forces (MuJoCo's ``qfrc_bias`` minus the joint
passive forces ``qfrc_passive``, which the model includes), poses and Jacobians of every body and
site, ``Jdot v``, CoM and its Jacobian, and inverse dynamics (``mj_inverse`` with the constraints
disabled, so that no contact or limit force enters) over 25 random states each, to 1e-9. The
robot scenes of ``wbc_envs`` (a URDF compiled by MuJoCo, motors added): ``from_mujoco`` equals
``from_urdf`` to 1e-12.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium
import mujoco
import numpy as np
import pytest
from test_model_mujoco import STATES, TOL, max_diff, random_state, sampled_states

import wbc
from wbc_envs.core.scene import build_model, build_spec
from wbc_envs.robots.g1 import G1
from wbc_envs.robots.panda import PANDA

ASSETS = Path(gymnasium.__file__).parent / "envs" / "mujoco" / "assets"
GYM = ["pusher", "reacher", "ant", "humanoid", "half_cheetah", "hopper", "walker2d"]
SCENES = {"panda": PANDA, "g1": G1}
EXACT = 1e-12


def gym_model(name: str) -> mujoco.MjModel:
    """Gymnasium's model with a site on every body (none of them has sites), offset and turned
    so that site frames differ from body frames, and without constraint forces (no contact or
    limit forces in ``mj_inverse``)."""
    spec = mujoco.MjSpec.from_file(str(ASSETS / f"{name}.xml"))
    for i, body in enumerate(spec.bodies[1:], start=1):
        body.add_site(name=f"{body.name or i}_site", pos=[0.03, -0.02, 0.05], quat=[0.9, 0.1, -0.3, 0.2])
    mj = spec.compile()
    mj.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    return mj


def gym_states(name: str):
    mj = gym_model(name)
    model = wbc.Model.from_mujoco(mj)
    for data in sampled_states(model, mj, seed=11):
        yield model, mj, data


def frame_points(mj: mujoco.MjModel, data: mujoco.MjData):
    """(frame name, body id, world position, world rotation, jacobian function) per frame:
    the bodies but the world, then the sites (unnamed ones are ``body{id}``, ``site{id}``)."""
    for b in range(1, mj.nbody):
        jacobian = lambda p, r, b=b: mujoco.mj_jacBody(mj, data, p, r, b)  # noqa: E731
        yield mj.body(b).name or f"body{b}", b, data.xpos[b], data.xmat[b], jacobian
    for s in range(mj.nsite):
        body = int(mj.site_bodyid[s])
        yield (
            mj.site(s).name or f"site{s}",
            body,
            data.site_xpos[s],
            data.site_xmat[s],
            lambda p, r, s=s: mujoco.mj_jacSite(mj, data, p, r, s),
        )


@pytest.mark.parametrize("name", GYM)
def test_names_and_limits_follow_mujoco(name: str) -> None:
    mj = gym_model(name)
    model = wbc.Model.from_mujoco(mj)
    movable = [j for j in range(mj.njnt) if mj.jnt_type[j] != mujoco.mjtJoint.mjJNT_FREE]
    assert model.joint_names == [mj.joint(j).name for j in movable]
    assert model.frame_names == [name for name, *_ in frame_points(mj, mujoco.MjData(mj))]
    assert (model.nq, model.nv) == (mj.nq, mj.nv)
    assert model.floating_base == (mj.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE)
    limited = mj.jnt_limited[movable].astype(bool)
    np.testing.assert_array_equal(model.q_min[limited], mj.jnt_range[movable, 0][limited])
    np.testing.assert_array_equal(model.q_max[limited], mj.jnt_range[movable, 1][limited])
    assert np.all(np.isinf(model.q_min[~limited])) and np.all(np.isinf(model.v_max))
    np.testing.assert_array_equal(model.armature, mj.dof_armature[mj.jnt_dofadr[movable]])
    np.testing.assert_array_equal(model.damping, mj.dof_damping)
    # Motors: the effort limit is |gear| * max |ctrlrange|; unactuated joints get 0.
    assert model.actuator_names == [mj.actuator(a).name or f"actuator{a}" for a in range(mj.nu)]
    joint_of = {j: i for i, j in enumerate(movable)}
    assert model.actuator_to_joint == [joint_of[int(j)] for j in mj.actuator_trnid[:, 0]]
    np.testing.assert_array_equal(model.actuator_gear, mj.actuator_gear[:, 0])
    expected = np.zeros(len(movable))
    for a, j in enumerate(model.actuator_to_joint):
        expected[j] += abs(mj.actuator_gear[a, 0]) * np.abs(mj.actuator_ctrlrange[a]).max()
    np.testing.assert_allclose(model.effort_max, expected, rtol=1e-15)
    assert model.actuator_dof == [int(mj.jnt_dofadr[movable[j]]) for j in model.actuator_to_joint]


@pytest.mark.parametrize("name", GYM)
def test_dynamics_match_mujoco(name: str) -> None:
    worst = {"M": 0.0, "bias": 0.0, "id": 0.0}
    rng = np.random.default_rng(13)
    for model, mj, data in gym_states(name):
        full = np.zeros((mj.nv, mj.nv))
        mujoco.mj_fullM(mj, data, full)
        worst["M"] = max(worst["M"], max_diff(model.mass_matrix(), full))
        worst["bias"] = max(worst["bias"], max_diff(model.bias_forces(), data.qfrc_bias - data.qfrc_passive))
        data.qacc[:] = rng.normal(scale=3.0, size=mj.nv)
        mujoco.mj_inverse(mj, data)
        worst["id"] = max(worst["id"], max_diff(model.inverse_dynamics(data.qacc), data.qfrc_inverse))
    print(name, worst)
    assert max(worst.values()) <= TOL, worst


@pytest.mark.parametrize("name", GYM)
def test_kinematics_match_mujoco(name: str) -> None:
    worst = {"pos": 0.0, "rot": 0.0, "jac": 0.0, "jdot_v": 0.0, "com": 0.0, "com_jac": 0.0}
    for model, mj, data in gym_states(name):
        jacp, jacr = np.zeros((3, mj.nv)), np.zeros((3, mj.nv))
        jdp, jdr = np.zeros((3, mj.nv)), np.zeros((3, mj.nv))
        for frame, body, pos, rot, jacobian in frame_points(mj, data):
            position, rotation = model.frame_pose(frame)
            worst["pos"] = max(worst["pos"], max_diff(position, pos))
            worst["rot"] = max(worst["rot"], max_diff(rotation, rot.reshape(3, 3)))
            jacobian(jacp, jacr)
            worst["jac"] = max(worst["jac"], max_diff(model.frame_jacobian(frame), np.vstack([jacp, jacr])))
            mujoco.mj_jacDot(mj, data, jdp, jdr, pos, body)
            expected = np.vstack([jdp, jdr]) @ data.qvel
            worst["jdot_v"] = max(worst["jdot_v"], max_diff(model.frame_jdot_v(frame), expected))
        worst["com"] = max(worst["com"], max_diff(model.com(), data.subtree_com[0]))
        jac = np.zeros((3, mj.nv))
        mujoco.mj_jacSubtreeCom(mj, data, jac, 0)
        worst["com_jac"] = max(worst["com_jac"], max_diff(model.com_jacobian(), jac))
    print(name, worst)
    assert max(worst.values()) <= TOL, worst


@pytest.mark.parametrize("name", SCENES)
def test_from_mujoco_equals_from_urdf_on_the_scenes(name: str) -> None:
    robot = SCENES[name]
    urdf = build_model(robot)
    mj = build_spec(robot).compile()
    model = wbc.Model.from_mujoco(mj)
    assert model.joint_names == urdf.joint_names
    assert model.frame_names[: len(urdf.frame_names)] == urdf.frame_names
    assert (model.nq, model.nv, model.floating_base) == (urdf.nq, urdf.nv, urdf.floating_base)
    for limit in ("q_min", "q_max", "effort_max", "armature"):
        np.testing.assert_array_equal(getattr(model, limit), getattr(urdf, limit), err_msg=limit)
    assert model.total_mass == pytest.approx(urdf.total_mass, abs=EXACT)
    rng = np.random.default_rng(3)
    worst = {"M": 0.0, "bias": 0.0, "id": 0.0, "pose": 0.0, "jac": 0.0, "jdot_v": 0.0, "com": 0.0}
    for _ in range(STATES):
        q, v = random_state(urdf, rng)
        qdd = rng.normal(size=urdf.nv)
        for m in (model, urdf):
            m.set_state(q, v)
        worst["M"] = max(worst["M"], max_diff(model.mass_matrix(), urdf.mass_matrix()))
        worst["bias"] = max(worst["bias"], max_diff(model.bias_forces(), urdf.bias_forces()))
        worst["id"] = max(worst["id"], max_diff(model.inverse_dynamics(qdd), urdf.inverse_dynamics(qdd)))
        worst["com"] = max(worst["com"], max_diff(model.com(), urdf.com()))
        for frame in urdf.frame_names:
            (p, r), (pu, ru) = model.frame_pose(frame), urdf.frame_pose(frame)
            worst["pose"] = max(worst["pose"], max_diff(p, pu), max_diff(r, ru))
            worst["jac"] = max(worst["jac"], max_diff(model.frame_jacobian(frame), urdf.frame_jacobian(frame)))
            worst["jdot_v"] = max(worst["jdot_v"], max_diff(model.frame_jdot_v(frame), urdf.frame_jdot_v(frame)))
    print(name, worst)
    assert max(worst.values()) <= EXACT, worst


def _compile(body: str, extra: str = "") -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(f"<mujoco><worldbody>{body}</worldbody>{extra}</mujoco>")


ARM = '<body name="a"><joint name="j" axis="0 0 1"/><geom size="0.1"/>{}</body>'


@pytest.mark.parametrize(
    ("body", "extra", "match"),
    [
        ('<body><joint name="b" type="ball"/><geom size="0.1"/></body>', "", "joint `b`.*ball"),
        (
            ARM.format('<body name="c"><joint name="k"/><geom size="0.1"/></body>'),
            '<equality><joint name="e" joint1="j" joint2="k"/></equality>',
            "equality constraint `e`",
        ),
        (
            ARM.format(""),
            '<tendon><fixed name="t" stiffness="1"><joint joint="j" coef="1"/></fixed></tendon>',
            "tendon `t`",
        ),
        (
            ARM.format('<site name="s"/>'),
            '<actuator><motor name="m" site="s" gear="1 0 0 0 0 0"/></actuator>',
            "actuator `m` with a site transmission",
        ),
        ('<body><joint name="f" frictionloss="1"/><geom size="0.1"/></body>', "", "friction loss on joint `f`"),
        ('<body gravcomp="1"><joint/><geom size="0.1"/></body>', "", "gravity compensation"),
        (ARM.format(""), '<option density="1.2"/>', "fluid forces"),
    ],
)
def test_unsupported_elements_are_refused_by_name(body: str, extra: str, match: str) -> None:
    with pytest.raises(wbc.UnsupportedError, match=match):
        wbc.Model.from_mujoco(_compile(body, extra))


def test_tendons_without_forces_are_ignored() -> None:
    mj = gym_model("humanoid")
    assert mj.ntendon == 2
    assert wbc.Model.from_mujoco(mj).nv == mj.nv


def test_a_subtree_matches_the_full_model_on_its_dofs() -> None:
    """Pusher's arm without the object and goal (their slide joints): the rows and columns of
    the arm's dofs of MuJoCo's full model (the other bodies are not attached to the arm)."""
    mj = gym_model("pusher")
    arm = wbc.Model.from_mujoco(mj, root="r_shoulder_pan_link")
    assert arm.nv == 7 and arm.joint_names == [mj.joint(j).name for j in range(7)]
    assert arm.qpos_indices == arm.dof_indices == list(range(7))
    assert arm.actuator_indices == list(range(mj.nu))
    assert arm.frame_names[0] == "r_shoulder_pan_link"
    dofs = np.asarray(arm.dof_indices)
    data = mujoco.MjData(mj)
    rng = np.random.default_rng(5)
    worst = {"M": 0.0, "bias": 0.0, "jac": 0.0, "pos": 0.0}
    for _ in range(STATES):
        q, v = random_state(arm, rng)
        data.qpos[arm.qpos_indices], data.qvel[dofs] = q, v
        mujoco.mj_forward(mj, data)
        arm.set_state(data.qpos[arm.qpos_indices], data.qvel[dofs])
        full = np.zeros((mj.nv, mj.nv))
        mujoco.mj_fullM(mj, data, full)
        worst["M"] = max(worst["M"], max_diff(arm.mass_matrix(), full[np.ix_(dofs, dofs)]))
        worst["bias"] = max(worst["bias"], max_diff(arm.bias_forces(), (data.qfrc_bias - data.qfrc_passive)[dofs]))
        jacp, jacr = np.zeros((3, mj.nv)), np.zeros((3, mj.nv))
        frames = [f for f in frame_points(mj, data) if f[0] in arm.frame_names]
        assert len(frames) == len(arm.frame_names)
        for frame, _, pos, _, jacobian in frames:
            jacobian(jacp, jacr)
            worst["jac"] = max(worst["jac"], max_diff(arm.frame_jacobian(frame), np.vstack([jacp, jacr])[:, dofs]))
            worst["pos"] = max(worst["pos"], max_diff(arm.frame_pose(frame)[0], pos))
    print("pusher arm", worst)
    assert max(worst.values()) <= TOL, worst
    with pytest.raises(wbc.ModelError, match="welded to the world"):
        wbc.Model.from_mujoco(mj, root="r_upper_arm_link")
    with pytest.raises(wbc.UnknownNameError, match="r_shoulder_pan_link"):
        wbc.Model.from_mujoco(mj, root="r_shoulder_pan")


def test_computed_torques_through_the_actuator_map_produce_the_acceleration() -> None:
    """Pusher's arm (damped joints, motors with a gear): ``ctrl[actuator_indices] =
    tau[actuator_dof] / actuator_gear`` with ``tau = inverse_dynamics(qdd)`` gives MuJoCo's
    ``qacc = qdd`` (mj_forward); its Euler step integrates the damping implicitly, so the
    acceleration that ``mj_step`` realises needs ``dt * damping * qdd`` more."""
    mj = gym_model("pusher")
    mj.actuator_ctrllimited[:] = 0  # no clipping of the computed torques
    arm = wbc.Model.from_mujoco(mj, root="r_shoulder_pan_link")
    assert mj.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER and np.all(arm.damping > 0)
    dofs, ctrl = np.asarray(arm.dof_indices), np.asarray(arm.actuator_indices)
    data = mujoco.MjData(mj)
    rng = np.random.default_rng(17)
    worst = {"forward": 0.0, "step": 0.0}
    for _ in range(STATES):
        q, v = random_state(arm, rng)
        qdd = rng.normal(scale=3.0, size=arm.nv)
        arm.set_state(q, v)
        tau = arm.inverse_dynamics(qdd)
        for kind, torque in (("forward", tau), ("step", tau + mj.opt.timestep * arm.damping * qdd)):
            mujoco.mj_resetData(mj, data)
            data.qpos[arm.qpos_indices], data.qvel[dofs] = q, v
            data.ctrl[ctrl] = torque[arm.actuator_dof] / arm.actuator_gear
            if kind == "forward":
                mujoco.mj_forward(mj, data)
                realised = data.qacc[dofs]
            else:
                mujoco.mj_step(mj, data)
                realised = (data.qvel[dofs] - v) / mj.opt.timestep
            worst[kind] = max(worst[kind], max_diff(realised, qdd))
    print("pusher arm torques", worst)
    assert max(worst.values()) <= TOL, worst


SCENE_WITH_A_BOX = """<mujoco><worldbody>
  <body name="box" pos="1 0 0.2"><freejoint name="box_free"/><geom type="box" size="0.1 0.1 0.1"/></body>
  <body name="robot" pos="0 0 0.5"><freejoint name="robot_free"/><geom size="0.1"/>
    <body name="thigh" pos="0.1 0 0" euler="0 20 0"><joint name="hip" axis="0 1 0" pos="0 0 0.05" damping="0.3"/>
      <geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.03"/>
      <site name="knee_site" pos="0 0 -0.3" euler="10 0 0"/></body></body>
</worldbody><actuator><motor name="hip_motor" joint="hip" gear="2" ctrlrange="-1 1"/></actuator></mujoco>"""


def test_a_free_robot_beside_a_free_object_is_its_root_subtree() -> None:
    mj = mujoco.MjModel.from_xml_string(SCENE_WITH_A_BOX)
    mj.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    with pytest.raises(wbc.UnsupportedError, match="joint `robot_free`"):
        wbc.Model.from_mujoco(mj)
    robot = wbc.Model.from_mujoco(mj, root="robot")
    assert robot.floating_base and robot.joint_names == ["hip"]
    assert robot.qpos_indices == list(range(7, 15)) and robot.dof_indices == list(range(6, 13))
    assert robot.actuator_dof == [6] and robot.actuator_gear.tolist() == [2.0]
    assert robot.effort_max.tolist() == [2.0]
    dofs = np.asarray(robot.dof_indices)
    data = mujoco.MjData(mj)
    rng = np.random.default_rng(19)
    worst = {"M": 0.0, "bias": 0.0, "jac": 0.0}
    for _ in range(STATES):
        q, v = random_state(robot, rng)
        data.qpos[:7] = [1, 0, 0.2, 1, 0, 0, 0]
        data.qpos[robot.qpos_indices], data.qvel[dofs] = q, v
        mujoco.mj_forward(mj, data)
        robot.set_state(q, v)
        full = np.zeros((mj.nv, mj.nv))
        mujoco.mj_fullM(mj, data, full)
        worst["M"] = max(worst["M"], max_diff(robot.mass_matrix(), full[np.ix_(dofs, dofs)]))
        worst["bias"] = max(worst["bias"], max_diff(robot.bias_forces(), (data.qfrc_bias - data.qfrc_passive)[dofs]))
        jacp, jacr = np.zeros((3, mj.nv)), np.zeros((3, mj.nv))
        for frame, _, _, _, jacobian in frame_points(mj, data):
            if frame in robot.frame_names:
                jacobian(jacp, jacr)
                expected = np.vstack([jacp, jacr])[:, dofs]
                worst["jac"] = max(worst["jac"], max_diff(robot.frame_jacobian(frame), expected))
    print("free robot beside a box", worst)
    assert max(worst.values()) <= TOL, worst
