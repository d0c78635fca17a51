"""wbc/Go2Walk-v0: registration, Gymnasium's checker in the three action modes, determinism, bad
input, the zero action's velocity tracking and turning, survival of the default kicks, contact
switches that never fail a QP, safety of the WBC action space, random joint-PD falls.

The 50-episode survival test and the random WBC-mode run share their episodes out to two
processes (the machine has two cores).
"""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from rollouts import assert_same_runs, run_in_two_processes
from subprocess_python import check_env_rendered

import wbc_envs
from training.survival import survival
from wbc_envs.tasks.go2_walk import EPISODE_STEPS, FRAME_SKIP, MAX_KICK, Go2WalkEnv

ENV_ID = "wbc/Go2Walk-v0"
MODES = ["wbc", "joint_pd", "torque"]
#: Survival the issue asks of the zero action under the default kicks (>= 90 % of 50 episodes).
SURVIVAL_GOAL = 0.9
#: The zero action's tracking, stated in docs/environments.md (mean over the second half):
#: |v_xy - c_xy| at v_x = 0.5 m/s (measured 0.05) and |omega_z - c| at omega_z = 0.5 rad/s
#: (measured 0.04).
LINEAR_TRACKING = 0.1
YAW_TRACKING = 0.1


def test_registered_with_a_1000_step_limit():
    gymnasium.register_envs(wbc_envs)
    spec = gymnasium.spec(ENV_ID)
    assert spec.max_episode_steps == EPISODE_STEPS == 1000
    env = gymnasium.make(ENV_ID)
    assert env.unwrapped.dt == pytest.approx(0.02) and FRAME_SKIP == 10
    assert env.unwrapped.max_kick == MAX_KICK
    assert env.action_space.shape == (16,)
    env.close()


@pytest.mark.parametrize("mode", MODES)
def test_check_env_with_rendering(mode):
    assert check_env_rendered("wbc_envs.tasks.go2_walk", "Go2WalkEnv", mode) == ["(120,", "160,", "3)", "uint8", "True"]


def test_check_env_without_rendering():
    for mode in MODES:
        check_env(Go2WalkEnv(action_mode=mode), skip_render_check=True)


@pytest.mark.parametrize("mode", MODES)
def test_same_seed_and_actions_give_identical_runs(mode):
    env = Go2WalkEnv(action_mode=mode)
    actions = np.random.default_rng(3).uniform(-0.3, 0.3, size=(30, *env.action_space.shape))
    assert_same_runs(env, actions, seed=11)
    env.close()


def test_bad_input_is_a_clear_error():
    env = Go2WalkEnv()
    env.reset(seed=0)
    bad = np.zeros(16)
    bad[[2, 5]] = [np.nan, np.inf]
    with pytest.raises(ValueError, match=r"action entries \[2, 5\] are not finite"):
        env.step(bad)
    with pytest.raises(ValueError, match="unknown reset options"):
        env.reset(options={"push_force": 1.0})
    with pytest.raises(ValueError, match="command must be 3 finite numbers"):
        env.reset(options={"command": [0.5, 0.0]})
    with pytest.raises(ValueError, match="action_mode"):
        Go2WalkEnv(action_mode="position")
    with pytest.raises(ValueError, match="max_kick"):
        Go2WalkEnv(max_kick=-1.0)


def test_observation_and_info():
    env = Go2WalkEnv()
    obs, info = env.reset(seed=0, options={"command": [0.4, -0.1, 0.2]})
    assert obs.shape == env.observation_space.shape == (3 + 3 + 3 + 24 + 3 + 4 + 16 + 6,)
    np.testing.assert_array_equal(info["command"], [0.4, -0.1, 0.2])
    np.testing.assert_array_equal(obs[33:36], [0.4, -0.1, 0.2])
    np.testing.assert_array_equal(obs[36:40], 1.0)  # every foot on the floor at the start
    obs, reward, terminated, truncated, info = env.step(np.zeros(16))
    assert reward >= 0.0 and not terminated and not truncated
    assert set(info["violations"]) == {"joint_position", "joint_velocity", "torque", "collision", "slip", "fall"}
    assert info["qp_status"] == "optimal" and info["tracking_error"].shape == (2,)
    # The trot starts at once: FR and RL swing first (phase offset 1/2), FL and RR stand.
    np.testing.assert_array_equal(obs[-4:], [1.0, 0.0, 0.0, 1.0])
    np.testing.assert_array_equal(obs[36:40], [1.0, 0.0, 0.0, 1.0])


def zero_action_run(command: list[float], seconds: float) -> tuple[np.ndarray, dict[str, int], int, bool]:
    """The zero action for ``seconds`` at ``command`` without kicks: per step tracking errors,
    violations, fallback physics steps, whether it stayed up."""
    env = Go2WalkEnv(max_kick=0.0)
    env.reset(seed=0, options={"command": command})
    errors, totals, fallbacks = [], {}, 0
    for _ in range(round(seconds / env.dt)):
        _, _, terminated, _, info = env.step(np.zeros(16))
        errors.append(info["tracking_error"])
        fallbacks += info["fallback_steps"]
        for kind, n in info["violations"].items():
            totals[kind] = totals.get(kind, 0) + n
        if terminated:
            return np.array(errors), totals, fallbacks, False
    return np.array(errors), totals, fallbacks, True


def test_zero_action_tracks_half_a_metre_per_second_and_its_contact_switches_never_fail_a_qp():
    """20 s at v_x = 0.5 m/s: up, tracking within LINEAR_TRACKING over the last 10 s, every
    physics step's QP solved by the controller itself (no fallback through 100 contact
    switches per foot), no joint or torque limit exceeded."""
    errors, totals, fallbacks, up = zero_action_run([0.5, 0.0, 0.0], 20.0)
    late = errors[len(errors) // 2 :]
    print(f"v_x 0.5: mean |v - c| {late[:, 0].mean():.3f} m/s, violations {totals}")
    assert up
    assert late[:, 0].mean() <= LINEAR_TRACKING
    assert fallbacks == 0
    assert totals["joint_position"] == totals["joint_velocity"] == totals["torque"] == 0


def test_zero_action_turns_at_half_a_radian_per_second():
    errors, totals, fallbacks, up = zero_action_run([0.0, 0.0, 0.5], 10.0)
    late = errors[len(errors) // 2 :]
    print(f"omega_z 0.5: mean |omega - c| {late[:, 1].mean():.3f} rad/s, violations {totals}")
    assert up and fallbacks == 0
    assert late[:, 1].mean() <= YAW_TRACKING


def test_zero_action_survives_the_default_kicks():
    """>= 90 % of 50 seeded 20 s episodes, random commands, kicks up to MAX_KICK."""
    rate = survival(ENV_ID, {}, None, push_force=None, seeds=range(50), processes=2)
    print(f"zero action, kicks up to {MAX_KICK} m/s: {rate:.0%} of 50 episodes survived")
    assert rate >= SURVIVAL_GOAL, f"zero action survived {rate:.0%} of 50 episodes"


def test_random_wbc_actions_keep_the_limits_and_solve():
    """2,000 random WBC actions (with kicks and random commands): no joint position, velocity or
    torque limit exceeded in MuJoCo, no NaN, the controller's own solution (not a fallback)
    on at least 99 % of the physics steps."""
    actions = np.random.default_rng(0).uniform(-1.0, 1.0, size=(2000, 16))
    seen = run_in_two_processes(ENV_ID, {}, actions, seed=100)
    print(f"2000 random WBC steps: violations {seen.violations}, fallbacks {seen.fallbacks}, falls {seen.falls}")
    assert seen.non_finite == 0
    assert seen.violations == {"joint_position": 0, "joint_velocity": 0, "torque": 0}
    assert seen.fallbacks <= 20_000 // 100


def test_random_joint_pd_actions_fall():
    """The fall metric can fail: random joint-PD targets tip the robot over within 20 s."""
    env = Go2WalkEnv(action_mode="joint_pd", max_kick=0.0)
    env.action_space.seed(0)
    falls = 0
    for seed in range(3):
        env.reset(seed=seed, options={"command": [0.0, 0.0, 0.0]})
        falls += any(env.step(env.action_space.sample())[2] for _ in range(EPISODE_STEPS))
    assert falls == 3
