"""wbc/G1Stand-v0: registration, Gymnasium's checker in the three action modes, determinism,
bad input, push recovery of the zero action, safety of the WBC action space, torque-mode falls.

The 50-episode survival test and the random and adversarial WBC-mode runs share their
episodes out to two processes (the machine has two cores).
"""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from rollouts import Rollout, assert_same_runs, run_in_two_processes
from subprocess_python import check_env_rendered

import wbc_envs
from training.survival import survival
from wbc_envs.tasks.g1_stand import (
    EPISODE_STEPS,
    FRAME_SKIP,
    MAX_PUSH,
    SLIP_TOLERANCE,
    G1StandEnv,
)

ENV_ID = "wbc/G1Stand-v0"
MODES = ["wbc", "joint_pd", "torque"]
#: Survival the issue asks of the zero action at the default max_push (>= 90 % of 50 episodes).
SURVIVAL_GOAL = 0.9
#: A push the example's controller cannot recover from (N, 0.1 s on the pelvis).
FATAL_PUSH = 600.0


def test_registered_with_a_500_step_limit():
    gymnasium.register_envs(wbc_envs)
    spec = gymnasium.spec("wbc/G1Stand-v0")
    assert spec.max_episode_steps == EPISODE_STEPS == 500
    env = gymnasium.make("wbc/G1Stand-v0")
    assert env.unwrapped.dt == pytest.approx(0.02) and FRAME_SKIP == 10
    assert env.unwrapped.max_push == MAX_PUSH
    env.close()


@pytest.mark.parametrize("mode", MODES)
def test_check_env_with_rendering(mode):
    assert check_env_rendered("wbc_envs.tasks.g1_stand", "G1StandEnv", mode) == ["(120,", "160,", "3)", "uint8", "True"]


def test_check_env_without_rendering():
    for mode in MODES:
        check_env(G1StandEnv(action_mode=mode), skip_render_check=True)


@pytest.mark.parametrize("mode", MODES)
def test_same_seed_and_actions_give_identical_runs(mode):
    env = G1StandEnv(action_mode=mode)
    actions = np.random.default_rng(3).uniform(-0.3, 0.3, size=(20, *env.action_space.shape))
    assert_same_runs(env, actions, seed=11, options={"push_force": 100.0})
    env.close()


def test_bad_options_are_clear_errors_at_make():
    with pytest.raises(ValueError, match="max_push must be a finite force >= 0"):
        gymnasium.make("wbc/G1Stand-v0", max_push=-1.0)
    with pytest.raises(ValueError, match="action_mode must be one of"):
        gymnasium.make("wbc/G1Stand-v0", action_mode="position")
    with pytest.raises(TypeError, match="unexpected keyword argument 'max_pushh'"):
        gymnasium.make("wbc/G1Stand-v0", max_pushh=10.0)
    env = G1StandEnv(action_mode="torque")
    with pytest.raises(ValueError, match="unknown reset options"):
        env.reset(options={"push": 1.0})
    with pytest.raises(ValueError, match="push_force must be a finite force >= 0"):
        env.reset(options={"push_force": -5.0})


def test_human_rendering_without_a_display_is_a_clear_error(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setenv("MUJOCO_GL", "glfw")
    with pytest.raises(RuntimeError, match="needs a display"):
        gymnasium.make("wbc/G1Stand-v0", render_mode="human")
    monkeypatch.setenv("MUJOCO_GL", "egl")
    with pytest.raises(RuntimeError, match="offscreen only"):
        gymnasium.make("wbc/G1Stand-v0", render_mode="human")


def test_observation_and_info():
    env = G1StandEnv()
    obs, info = env.reset(seed=0, options={"push_force": 0.0})
    assert obs.shape == (1 + 3 + 3 + 3 + 29 + 29 + 3 + 6 + 10 + 10,)  # (+ the references' filter state)
    assert obs[0] == pytest.approx(env.home_height)
    np.testing.assert_allclose(obs[1:4], [0.0, 0.0, -1.0], atol=1e-9)
    obs, reward, terminated, truncated, info = env.step(np.zeros(10))
    assert set(info) == {
        "is_success",
        "cost",
        "violations",
        "qp_status",
        "fallback",
        "fallback_steps",
        "pushing",
        "push_force",
    }
    assert set(info["violations"]) == {"joint_position", "joint_velocity", "torque", "collision", "slip", "fall"}
    assert info["qp_status"] == "optimal" and not info["fallback"] and info["cost"] == 0.0
    feet = obs[1 + 3 + 3 + 3 + 58 + 3 :][:6].reshape(2, 3)
    weight = env.wbc_model.total_mass * 9.81
    assert feet[:, 2].sum() == pytest.approx(weight, rel=0.02), "the feet carry the robot's weight"
    assert 0.9 < reward <= 1.0 and not terminated and not truncated
    assert SLIP_TOLERANCE == 0.05
    # The references follow a new action through the filter: 2 % per 2 ms physics step.
    obs, *_ = env.step(np.ones(10))
    np.testing.assert_allclose(obs[-10:], 1.0 - 0.98**10, rtol=1e-12)


def test_zero_action_survives_max_push_pushes():
    """>= 90 % of 50 seeded episodes with pushes uniform in [0, max_push] (the default)."""
    rate = survival("wbc/G1Stand-v0", {}, None, push_force=None, seeds=range(50), processes=2)
    print(f"zero action, pushes uniform in [0, {MAX_PUSH:.0f}] N: {rate:.0%} of 50 episodes survived")
    assert rate >= SURVIVAL_GOAL, f"zero action survived {rate:.0%} of 50 episodes"


def test_a_push_beyond_the_recovery_limit_makes_it_fall():
    env = G1StandEnv()
    env.reset(seed=0, options={"push_force": FATAL_PUSH})
    for _ in range(EPISODE_STEPS):
        _, _, terminated, _, info = env.step(np.zeros(10))
        if terminated:
            break
    assert terminated and info["violations"]["fall"] == 1 and not info["is_success"]


def assert_the_torques_hold_and_the_qp_solves(seen: Rollout, physics_steps: int) -> None:
    """No NaN, no torque beyond its limit, and the controller's own solution (not its fallback)
    on at least 99 % of the physics steps (before issue 21's solver changes: 13 % and 39 %
    fallback steps in the random and adversarial tests)."""
    assert seen.non_finite == 0
    assert seen.violations["torque"] == 0
    assert seen.fallbacks <= physics_steps // 100, f"{seen.fallbacks} fallback physics steps of {physics_steps}"


def test_random_wbc_actions_keep_the_limits_and_solve():
    """Also no joint position or velocity beyond its limit in MuJoCo: the references are
    filtered and the controller plans with margins (``REFERENCE_TIME_CONSTANT``,
    ``CONTROLLER_PARAMS``). Without them: 3,048 joint-position and 30 joint-velocity counts
    (joint x physics step, up to 0.02 rad) while the feet rocked."""
    actions = np.random.default_rng(0).uniform(-1.0, 1.0, size=(2000, 10))
    seen = run_in_two_processes(ENV_ID, {}, actions, seed=100)
    print(f"2000 random WBC steps: violations {seen.violations}, fallback physics steps {seen.fallbacks}")
    assert_the_torques_hold_and_the_qp_solves(seen, physics_steps=20_000)
    assert seen.violations["joint_position"] == seen.violations["joint_velocity"] == 0


def adversarial_actions(steps: int, seed: int) -> np.ndarray:
    """Extreme weights, the CoM reference held at its bound, bang-bang switching."""
    rng = np.random.default_rng(seed)
    out = np.zeros((steps, 10))
    for k in range(steps):
        phase = (k // 50) % 4
        if phase == 0:  # CoM at a bound corner, extreme weights
            out[k, :3] = rng.choice([-1.0, 1.0], size=3)
            out[k, 6:] = rng.choice([-1.0, 1.0], size=4)
        elif phase == 1:  # bang-bang every step on every entry
            out[k] = np.where(k % 2 == 0, 1.0, -1.0) * rng.choice([-1.0, 1.0], size=10)
        elif phase == 2:  # CoM held forward, orientation at its bound, stiffest
            out[k, 0], out[k, 3:6], out[k, 9] = 1.0, rng.choice([-1.0, 1.0], size=3), 1.0
        else:  # everything at one corner, weakest CoM and strongest posture
            out[k] = 1.0
            out[k, 6], out[k, 8] = -1.0, 1.0
    return out


def test_adversarial_wbc_actions_keep_the_limits_and_solve():
    """Held extremes (the CoM and pelvis references at a corner of their ranges, the stiffest
    gains, bang-bang switching) keep every joint inside its position and velocity limits too
    since the posture moved into the first level (``CONTROLLER_PARAMS.posture_weight``, one QP):
    with the posture a level below, the waist was driven to its limits and the rocking feet took
    it past them (442 joint-position counts, up to 0.023 rad; 4,362 before the reference
    filter)."""
    seen = run_in_two_processes(ENV_ID, {}, adversarial_actions(1000, 1), seed=200)
    print(f"1000 adversarial WBC steps: violations {seen.violations}, fallback physics steps {seen.fallbacks}")
    assert_the_torques_hold_and_the_qp_solves(seen, physics_steps=10_000)
    assert seen.violations["joint_position"] == seen.violations["joint_velocity"] == 0


def test_random_torque_actions_fall_within_a_second():
    env = G1StandEnv(action_mode="torque")
    env.action_space.seed(0)
    steps_per_second = round(1.0 / env.dt)
    for seed in range(5):
        env.reset(seed=seed, options={"push_force": 0.0})
        fell_at = next(
            (k + 1 for k in range(steps_per_second) if env.step(env.action_space.sample())[2]),
            None,
        )
        assert fell_at is not None, f"seed {seed}: still up after 1 s of random torques"
