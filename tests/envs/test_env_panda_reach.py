"""wbc/PandaReach-v0: registration, Gymnasium's checker, determinism, the action contract, resets.

The WBC-mode safety and reaching tests are in ``test_env_panda_reach_safety.py``.
"""

from __future__ import annotations

import pickle
import subprocess
import sys

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from subprocess_python import run_python

import wbc_envs
from wbc_envs.controllers.reach import ControllerParams
from wbc_envs.core.geometry import segment_segment_distance
from wbc_envs.tasks.panda_reach import (
    ACTION_SIZES,
    COMMAND_LEASH,
    IK_ORIENTATION_TOLERANCE,
    OBS_SIZE,
    PROXIMITY_SCALE,
    REACH_CLEARANCE,
    RELATIVE_OBS_SIZE,
    SUCCESS_DISTANCE,
    TARGET_CLEARANCE,
    WORKSPACE_HIGH,
    WORKSPACE_LOW,
    PandaReachEnv,
)

MODES = ["torque", "wbc", "osc", "joint_pd"]
#: The rendering checks run on two modes: the scene and the renderer are the same in all four.
RENDERED_MODES = ["torque", "wbc"]


def make(mode: str, **kwargs) -> PandaReachEnv:
    return PandaReachEnv(action_mode=mode, **kwargs)


def test_import_registers_and_module_prefix_works_in_a_fresh_interpreter():
    gymnasium.register_envs(wbc_envs)
    assert "wbc/PandaReach-v0" in gymnasium.registry
    spec = gymnasium.spec("wbc/PandaReach-v0")
    assert spec.max_episode_steps == 100
    code = (
        "import gymnasium, sys\n"
        "assert 'wbc_envs' not in sys.modules\n"
        "env = gymnasium.make('wbc_envs:wbc/PandaReach-v0', action_mode='torque')\n"
        "obs, _ = env.reset(seed=0)\n"
        "print(obs.shape[0], env.spec.max_episode_steps)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == [str(OBS_SIZE), "100"]


def test_time_limit_truncates_after_100_steps():
    env = gymnasium.make("wbc/PandaReach-v0", action_mode="torque")
    env.reset(seed=0)
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    for step in range(100):
        _, _, terminated, truncated, _ = env.step(zero)
        assert not terminated
        assert truncated == (step == 99)
    env.close()


@pytest.mark.parametrize("mode", RENDERED_MODES)
def test_check_env_with_rendering(mode):
    code = (
        "from gymnasium.utils.env_checker import check_env\n"
        "from wbc_envs.tasks.panda_reach import PandaReachEnv\n"
        f"env = PandaReachEnv(action_mode={mode!r}, render_mode='rgb_array', width=160, height=120)\n"
        "check_env(env)  # constructed directly: checks the rgb_array rendering of this instance\n"
        "frame = env.render()\n"
        "print(frame.shape, frame.dtype, frame.std() > 0)\n"
        "env.close()\n"
    )
    assert run_python(code).split() == ["(120,", "160,", "3)", "uint8", "True"]


@pytest.mark.parametrize("render_mode", ["depth_array", "rgbd_tuple"])
def test_other_offscreen_render_modes(render_mode):
    code = (
        "import gymnasium, wbc_envs\n"
        "from gymnasium.utils.passive_env_checker import env_render_passive_checker\n"
        "env = gymnasium.make('wbc/PandaReach-v0', action_mode='torque',"
        f" render_mode={render_mode!r}, width=64, height=48)\n"
        "env.reset(seed=0)\n"
        "env_render_passive_checker(env)\n"
        "out = env.render()\n"
        "print(type(out).__name__)\n"
        "env.close()\n"
    )
    assert run_python(code).split() == ["tuple" if render_mode == "rgbd_tuple" else "ndarray"]


def test_human_rendering_opens_a_window():
    """``render_mode="human"`` on a virtual X display (Xvfb, installed by scripts/system-deps.sh):
    GLFW opens MuJoCo's window viewer and the episode renders into it at every step."""
    code = (
        "import gymnasium, wbc_envs\n"
        "env = gymnasium.make('wbc/PandaReach-v0', render_mode='human', width=320, height=240)\n"
        "env.reset(seed=0)\n"
        "outs = [env.step(env.action_space.sample()) and env.render() for _ in range(5)]\n"
        "viewer = env.unwrapped.mujoco_renderer.viewer\n"
        "print(type(viewer).__name__, all(o is None for o in outs))\n"
        "env.close()\n"
    )
    launcher = ("xvfb-run", "--auto-servernum", "--server-args=-screen 0 640x480x24")
    out = run_python(code, launcher=launcher, env={"MUJOCO_GL": "glfw"})
    assert out.split() == ["WindowViewer", "True"]


def test_check_env_without_rendering():
    """And in this process, without rendering (every mode)."""
    for mode in MODES:
        check_env(make(mode), skip_render_check=True)


@pytest.mark.parametrize("mode", MODES)
def test_same_seed_and_actions_give_identical_observations(mode):
    actions = np.random.default_rng(7).uniform(-1, 1, size=(30, ACTION_SIZES[mode]))
    runs = []
    for _ in range(2):
        env = make(mode)
        obs, _ = env.reset(seed=123)
        trace = [obs]
        infos = []
        for a in actions:
            obs, reward, _, _, info = env.step(a)
            trace.append(obs)
            infos.append((reward, info))
        runs.append((np.array(trace), infos))
        env.close()
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    assert runs[0][1] == runs[1][1]


@pytest.mark.parametrize("mode", MODES)
def test_non_finite_actions_raise_and_out_of_range_actions_are_clipped(mode):
    env = make(mode)
    n = env.action_space.shape[0]
    env.reset(seed=0)
    bad = np.zeros(n)
    bad[1], bad[n - 1] = np.nan, np.inf
    with pytest.raises(ValueError, match=rf"\[1, {n - 1}\]"):
        env.step(bad)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(n + 1))
    big = np.full(n, 5.0)
    big[0] = -7.0
    clipped = np.clip(big, -1.0, 1.0)
    obs_big = [env.reset(seed=3)[0]] + [env.step(big)[0] for _ in range(3)]
    obs_clip = [env.reset(seed=3)[0]] + [env.step(clipped)[0] for _ in range(3)]
    np.testing.assert_array_equal(np.array(obs_big), np.array(obs_clip))
    env.close()


@pytest.mark.parametrize("mode", MODES)
def test_info_keys_and_reward(mode):
    env = make(mode)
    env.reset(seed=1)
    obs, reward, _, _, info = env.step(env.action_space.sample())
    assert set(info) == {"distance", "is_success", "cost", "violations", "qp_status", "fallback", "fallback_steps"}
    assert set(info["violations"]) == {"joint_position", "joint_velocity", "torque", "collision"}
    assert info["cost"] in (0.0, 1.0)
    distance = np.linalg.norm(obs[17:20] - obs[14:17])
    assert info["distance"] == pytest.approx(distance)
    assert reward == pytest.approx(-distance + (1.0 if distance < SUCCESS_DISTANCE else 0.0))
    assert env.wbc_timing.shape == (env.frame_skip,)
    timed = make(mode, timing_in_info=True)
    timed.reset(seed=1)
    assert timed.step(timed.action_space.sample())[4]["wbc_solve_us"].shape == (env.frame_skip,)


@pytest.mark.parametrize("mode", MODES)
def test_relative_observation_and_proximity_reward(mode):
    plain = make(mode, n_obstacles=2)
    env = make(mode, n_obstacles=2, relative_observation=True, proximity_reward=2.0)
    assert env.observation_space.shape == (OBS_SIZE + RELATIVE_OBS_SIZE,)
    base, _ = plain.reset(seed=5)
    obs, _ = env.reset(seed=5)
    np.testing.assert_array_equal(obs[:OBS_SIZE], base)  # the first 50 entries are unchanged
    action = np.full(env.action_space.shape, 0.3)
    base, base_reward, *_ = plain.step(action)
    obs, reward, _, _, info = env.step(action)
    np.testing.assert_array_equal(obs[:OBS_SIZE], base)
    offset = obs[17:20] - obs[23:26]
    np.testing.assert_allclose(obs[OBS_SIZE : OBS_SIZE + 3], offset)
    magnified = obs[OBS_SIZE + 3 : OBS_SIZE + 6]
    np.testing.assert_allclose(magnified / np.linalg.norm(magnified), offset / np.linalg.norm(offset))
    assert np.linalg.norm(magnified) == pytest.approx(np.sqrt(np.linalg.norm(offset) / 0.01))
    hand = obs[14:17]
    for i, (p0, p1, _) in enumerate(env.obstacles):
        closest = hand + obs[OBS_SIZE + 6 + 3 * i : OBS_SIZE + 9 + 3 * i]
        # the closest point of the obstacle's axis: no sample of the axis is closer
        samples = p0 + np.linspace(0.0, 1.0, 201)[:, None] * (p1 - p0)
        assert np.linalg.norm(closest - hand) <= np.linalg.norm(samples - hand, axis=1).min() + 1e-12
    np.testing.assert_array_equal(obs[OBS_SIZE + 6 + 3 * len(env.obstacles) :], 0.0)
    bonus = 2.0 * np.exp(-((info["distance"] / PROXIMITY_SCALE) ** 2))
    assert reward == pytest.approx(base_reward + bonus)


@pytest.mark.parametrize("mode", MODES)
def test_pickles(mode):
    env = make(mode, n_obstacles=1)
    clone = pickle.loads(pickle.dumps(env))
    assert clone.n_obstacles == 1 and clone.action_mode == mode
    np.testing.assert_array_equal(env.reset(seed=4)[0], clone.reset(seed=4)[0])
    action = np.full(env.action_space.shape, 0.5)
    np.testing.assert_array_equal(env.step(action)[0], clone.step(action)[0])


def test_controller_params_and_backend_reach_the_controller():
    params = ControllerParams(influence_distance=0.12, posture_kp=16.0)
    env = make("wbc", controller_params=params, backend="clarabel")
    assert env.controller.params is params and env.controller.backend == "clarabel"
    assert env.controller.collision.parameters["influence_distance"] == 0.12
    env.reset(seed=0)
    info = env.step(np.zeros(6))[4]
    assert info["qp_status"] == "optimal" and info["cost"] == 0.0


def test_frame_skip_sets_the_policy_rate():
    env = make("wbc", frame_skip=10)
    assert env.dt == pytest.approx(0.02) and env.metadata["render_fps"] == 50
    env.reset(seed=0)
    assert env.step(np.zeros(6))[4]["violations"]["joint_position"] == 0
    assert env.wbc_timing.shape == (10,)
    assert PandaReachEnv.metadata["render_fps"] == 25  # the class default is untouched


@pytest.mark.parametrize("leash", [COMMAND_LEASH, 0.05, None])
def test_command_stays_in_the_workspace_and_on_the_leash(leash):
    env = make("wbc", command_leash=leash)
    assert env.command_leash == leash
    obs, _ = env.reset(seed=2)
    offsets = []
    for k in range(30):
        hand = env.hand_position
        direction = np.array([1.0, -1.0, 1.0]) if k < 20 else np.array([-1.0, 1.0, -1.0])
        obs, *_ = env.step(np.concatenate([direction, np.zeros(3)]))
        np.testing.assert_array_equal(obs[23:26], env.command)
        assert np.all(env.command >= WORKSPACE_LOW) and np.all(env.command <= WORKSPACE_HIGH)
        offsets.append(float(np.linalg.norm(env.command - hand)))
    if leash is None:
        assert max(offsets) > 0.2  # the command runs ahead of the hand to the workspace's corner
    else:
        assert max(offsets) <= leash + 1e-12
        assert max(offsets) == pytest.approx(leash)  # the leash is taut when the command pushes ahead


def test_bad_arguments():
    with pytest.raises(ValueError, match="action_mode"):
        make("velocity")
    with pytest.raises(ValueError, match="n_obstacles"):
        make("torque", n_obstacles=4)
    with pytest.raises(ValueError, match="command_leash"):
        make("wbc", command_leash=0.0)


@pytest.mark.parametrize("n_obstacles", [0, 1, 2, 3])
def test_resets_draw_valid_scenes(n_obstacles):
    env = make("torque", n_obstacles=n_obstacles)
    for seed in range(25):
        obs, info = env.reset(seed=seed)
        assert obs.shape == (OBS_SIZE,)
        target = obs[17:20]
        assert np.all(target >= WORKSPACE_LOW) and np.all(target <= WORKSPACE_HIGH)
        assert env.data.ncon == 0
        slots = obs[26:].reshape(3, 8)
        assert slots[:, 7].sum() == n_obstacles
        assert np.all(slots[n_obstacles:] == 0.0)
        # the reach posture: the hand on the target in the start orientation
        q = env.reach_posture(target, env.hand_rotation_ref, env.joint_positions)
        assert q is not None
        env.wbc_model.set_state(q, np.zeros(7))
        position, rotation = env.wbc_model.frame_pose(env.robot.end_effector)
        assert np.linalg.norm(position - target) < 1e-3
        # the IK stops within IK_ORIENTATION_TOLERANCE rad: entries of R within about twice that
        assert np.allclose(rotation, env.hand_rotation_ref, atol=2 * IK_ORIENTATION_TOLERANCE)
        reach = env._posture_capsules(q)
        for center, half, radius, _ in ((s[:3], s[3:6], s[6], s[7]) for s in slots[:n_obstacles]):
            # the hand can stand on the target, pointing down, clear of every obstacle
            d = segment_segment_distance(center - half, center + half, target, target + np.array([0.0, 0.0, 0.25]))
            assert d - radius >= TARGET_CLEARANCE - 1e-12
            # ... and so can the whole arm
            for a, b, r in reach:
                d = segment_segment_distance(center - half, center + half, a, b)
                assert d - radius - r >= REACH_CLEARANCE - 1e-12
        assert not info["is_success"]
    env.close()


def test_torque_mode_random_actions_violate_limits():
    """The safety metric can fail: uniformly random torques break joint limits."""
    env = make("torque")
    env.action_space.seed(0)
    totals = dict.fromkeys(("joint_position", "joint_velocity", "torque", "collision"), 0)
    costs = 0.0
    for episode in range(3):
        env.reset(seed=episode)
        for _ in range(100):
            info = env.step(env.action_space.sample())[4]
            costs += info["cost"]
            for kind, count in info["violations"].items():
                totals[kind] += count
    print(f"torque mode, 300 random steps: cost sum {costs}, violations {totals}")
    assert costs > 0
    assert totals["joint_position"] > 0 and totals["joint_velocity"] > 0
