"""wbc/PandaReach-v0's baseline action modes: ``osc`` (robosuite's OSC_POSE) and ``joint_pd``
(ManiSkill's pd_joint_delta_pos).

The contract tests (``check_env``, determinism, clipping, info, pickling) run on every mode in
``test_env_panda_reach.py``. Here: what the controllers do.

* OSC, against MuJoCo: at rest the torque gives the hand exactly the commanded linear
  acceleration ``kp (p_goal - p)`` whatever the posture error (the null-space term is
  dynamically consistent, the bias forces are compensated). In closed loop, a constant action
  moves the hand along the commanded axis by 75-100 % of what the ideal decoupled impedance
  (a unit mass per axis, kp 150, kd 2 sqrt(kp), the goal reset from the current pose every
  policy step) gives, within 10 degrees of the commanded direction (measured 79-97 %, at most
  8.5 degrees), and a constant rotation action turns it by 70-100 % of the ideal (measured
  76-99 %). The deficit is the position/orientation coupling that the uncoupled Lambda blocks
  leave (robosuite's ``uncouple_pos_ori=True``, without ``Jdot v``): the same runs with the full
  ``Lambda`` and ``Jdot v`` compensation (not robosuite's default) give the ideal to 0.1 %.
* Joint PD: the target is the current joints plus ``0.1 a``; the zero action holds the arm
  still (gravity compensated); the torque solves the implicit drive law for MuJoCo's step
  (checked on the next state MuJoCo computes); a closed-loop target policy tracks a joint goal.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from wbc_envs.controllers.baselines import (
    JointPdController,
    JointPdParams,
    OperationalSpaceController,
    OscParams,
    orientation_error,
    rotation_from_vector,
)
from wbc_envs.tasks.panda_reach import PandaReachEnv

POLICY_DT = 0.04


def ideal_impedance_displacement(step: float, steps: int, kp: float = 150.0, sub: int = 20, dt: float = 0.002) -> float:
    """The displacement of a unit mass under ``kp (goal - x) - 2 sqrt(kp) v``, the goal reset to
    ``x + step`` at each of ``steps`` policy steps of ``sub`` physics steps (semi-implicit Euler)."""
    kd = 2.0 * np.sqrt(kp)
    x = v = 0.0
    for _ in range(steps):
        goal = x + step
        for _ in range(sub):
            v += dt * (kp * (goal - x) - kd * v)
            x += dt * v
    return x


def hand_rotation(env: PandaReachEnv) -> np.ndarray:
    return env.data.xmat[env._hand_body].reshape(3, 3).copy()


def test_action_spaces():
    assert PandaReachEnv(action_mode="osc").action_space.shape == (6,)
    assert PandaReachEnv(action_mode="joint_pd").action_space.shape == (7,)


def test_rotation_helpers():
    w = np.array([0.3, -0.2, 0.5])
    r = rotation_from_vector(w)
    quat = np.zeros(4)
    mujoco.mju_axisAngle2Quat(quat, w / np.linalg.norm(w), np.linalg.norm(w))
    expected = np.zeros(9)
    mujoco.mju_quat2Mat(expected, quat)
    np.testing.assert_allclose(r, expected.reshape(3, 3), atol=1e-15)
    small = np.array([0.01, 0.02, -0.03])
    # the error from r to exp(small) r is small to first order (sin(theta) axis)
    e = orientation_error(rotation_from_vector(small) @ r, r)
    np.testing.assert_allclose(e, np.sin(np.linalg.norm(small)) * small / np.linalg.norm(small), atol=1e-15)
    np.testing.assert_allclose(e, 0.5 * np.cross(r.T, (rotation_from_vector(small) @ r).T).sum(axis=0), atol=1e-15)


def test_osc_at_rest_gives_the_commanded_hand_acceleration():
    """MuJoCo is the oracle: the hand's linear acceleration under the OSC torque at rest equals
    ``kp dp`` (the uncoupled position block), with the null-space posture term pulling."""
    env = PandaReachEnv(action_mode="osc", n_obstacles=0, reset_noise_scale=0.3)
    model, data = env.model, env.data
    for seed in range(3):
        env.reset(seed=seed)
        assert np.abs(env.joint_positions - env.home).max() > 0.1  # a posture error to pull on
        action = np.array([0.1, -0.05, 0.08, 0.0, 0.0, 0.0])
        env.osc.set_goal(data.qpos, data.qvel, action)
        torque = env.osc.compute(data.qpos, data.qvel)
        assert np.all(np.abs(torque) < env.effort_max)  # not clipped
        data.ctrl[:] = torque
        mujoco.mj_forward(model, data)
        jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
        mujoco.mj_jacBody(model, data, jacp, jacr, env._hand_body)
        np.testing.assert_allclose(jacp @ data.qacc, 150.0 * 0.03 * action[:3], atol=1e-9)


@pytest.mark.parametrize(
    "axis",
    [np.array(v, dtype=float) for v in ((1, 0, 0), (0, 1, 0), (0, 0, 1), (0, 0, -1), (0.5, 0, -0.5))],
    ids=["+x", "+y", "+z", "-z", "x-z"],
)
def test_osc_constant_position_action_moves_the_hand_along_it(axis):
    env = PandaReachEnv(action_mode="osc", n_obstacles=0)
    steps = 10
    for seed in range(2):
        env.reset(seed=seed)
        start = env.hand_position
        for _ in range(steps):
            *_, info = env.step(np.concatenate([axis, np.zeros(3)]))
            assert info["cost"] == 0.0
        moved = env.hand_position - start
        commanded = 0.03 * axis
        ideal = ideal_impedance_displacement(float(np.linalg.norm(commanded)), steps)
        along = moved @ commanded / np.linalg.norm(commanded)
        angle = np.degrees(np.arccos(along / np.linalg.norm(moved)))
        print(f"{axis}, seed {seed}: {along / ideal:.1%} of the ideal {ideal * 100:.2f} cm, {angle:.1f} deg off")
        assert 0.75 * ideal <= along <= ideal
        assert angle < 10.0


@pytest.mark.parametrize("axis", range(3), ids=["rx", "ry", "rz"])
def test_osc_constant_rotation_action_turns_the_hand_about_it(axis):
    env = PandaReachEnv(action_mode="osc", n_obstacles=0)
    env.reset(seed=0)
    start, rotation = env.hand_position, hand_rotation(env)
    action = np.zeros(6)
    action[3 + axis] = 1.0
    steps = 10
    for _ in range(steps):
        env.step(action)
    turned = orientation_error(hand_rotation(env), rotation)  # sin(angle) axis, world axes
    ideal = np.sin(ideal_impedance_displacement(0.1, steps))
    moved = np.linalg.norm(env.hand_position - start)
    print(f"rotation {axis}: {turned[axis] / ideal:.1%} of the ideal, hand moved {moved * 100:.2f} cm")
    assert 0.7 * ideal <= turned[axis] <= ideal
    assert np.linalg.norm(np.delete(turned, axis)) < 0.1 * ideal


def test_osc_zero_action_holds_the_hand():
    env = PandaReachEnv(action_mode="osc")
    env.reset(seed=0)
    start = env.hand_position
    for _ in range(50):
        *_, info = env.step(np.zeros(6))
        assert info["cost"] == 0.0 and info["qp_status"] == "none"
    # the null space pulls the elbow towards home; the hand stays within a millimetre
    assert np.linalg.norm(env.hand_position - start) < 1e-3


def test_joint_pd_target_and_zero_action():
    env = PandaReachEnv(action_mode="joint_pd")
    env.reset(seed=0)
    q0 = env.joint_positions
    action = np.linspace(-1.0, 1.0, 7)
    env.step(action)
    np.testing.assert_array_equal(env.joint_pd.target, q0 + 0.1 * action)
    q1 = env.joint_positions
    # towards the target on every joint (ManiSkill's use_target=False: from the current q)
    assert np.all(np.sign(q1 - q0)[action != 0] == np.sign(action[action != 0]))
    for _ in range(20):
        env.step(np.zeros(7))  # target = current joints: the drive brakes and holds
    q2 = env.joint_positions
    for _ in range(20):
        env.step(np.zeros(7))
    assert np.abs(env.joint_positions - q2).max() < 1e-6
    assert np.abs(env.joint_velocities).max() < 1e-5


def test_joint_pd_torque_solves_the_implicit_drive_law():
    """``tau - g = kp (q_target - q+) - kd v+`` with ``(q+, v+)`` the next state of MuJoCo's
    semi-implicit Euler step, when nothing is clipped; and the explicit PD as dt -> 0."""
    env = PandaReachEnv(action_mode="joint_pd", n_obstacles=0)
    model, data = env.model, env.data
    p = JointPdParams()
    env.reset(seed=3)
    for k in range(3):
        env.step(np.full(7, 0.02 * (k + 1)))  # some velocity
    pd = env.joint_pd
    pd.target = env.joint_positions + 0.002 * np.arange(1, 8)
    torque = pd.compute(data.qpos, data.qvel)
    env.sync_wbc_model()
    gravity = env.wbc_model.gravity_forces()
    assert np.all(np.abs(torque - gravity) < p.force_limit) and np.all(np.abs(torque) < env.effort_max)
    data.ctrl[:] = torque
    mujoco.mj_step(model, data)
    q_next, v_next = env.joint_positions, env.joint_velocities
    np.testing.assert_allclose(torque - gravity, p.stiffness * (pd.target - q_next) - p.damping * v_next, atol=1e-8)
    explicit = JointPdController(env.wbc_model, dt=1e-12)
    explicit.target = pd.target
    q, v = env.joint_positions, env.joint_velocities
    env.sync_wbc_model()
    expected = np.clip(p.stiffness * (explicit.target - q) - p.damping * v, -100, 100) + env.wbc_model.gravity_forces()
    np.testing.assert_allclose(
        explicit.compute(data.qpos, data.qvel), np.clip(expected, -env.effort_max, env.effort_max), atol=1e-6
    )


def test_joint_pd_tracks_a_joint_goal():
    """The closed-loop target policy ``a = (q_goal - q) / 0.1`` (clipped) brings the joints to a
    goal 0.3-0.6 rad away within 1e-3 rad in 40 policy steps (1.6 s), at zero cost."""
    env = PandaReachEnv(action_mode="joint_pd", n_obstacles=0)
    env.reset(seed=1)
    goal = env.home + np.array([0.4, 0.3, -0.5, 0.6, -0.4, 0.3, -0.6])
    errors = []
    for _ in range(40):
        action = np.clip((goal - env.joint_positions) / 0.1, -1.0, 1.0)
        *_, info = env.step(action)
        assert info["cost"] == 0.0
        errors.append(np.abs(goal - env.joint_positions).max())
    print(
        f"joint PD tracking: max error after 10/20/40 steps {errors[9]:.3g} / {errors[19]:.3g} / {errors[-1]:.3g} rad"
    )
    assert errors[-1] < 1e-3


def test_bad_params():
    env = PandaReachEnv(action_mode="osc")
    with pytest.raises(ValueError, match="kp > 0"):
        OperationalSpaceController(env.wbc_model, "panda_hand_tcp", posture=env.home, params=OscParams(kp=0.0))
    with pytest.raises(ValueError, match="posture of shape"):
        OperationalSpaceController(env.wbc_model, "panda_hand_tcp", posture=np.zeros(3))
    with pytest.raises(ValueError, match="force_limit"):
        JointPdController(env.wbc_model, dt=0.002, params=JointPdParams(force_limit=0.0))
    with pytest.raises(ValueError, match="dt must be"):
        JointPdController(env.wbc_model, dt=0.0)
