"""``training.evaluate --safety-filter`` and ``--perturb`` (training/perturb.py) at tiny budgets."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from test_training_env import tiny_config

import wbc_envs
from training.common import ConfigError, RunConfig
from training.evaluate import evaluate, main, make_eval_env
from training.perturb import PUSH_POLICY_STEPS, PUSH_START_STEPS, HandPush, ObstacleShift, parse_perturbation
from training.train import train

gym.register_envs(wbc_envs)
REACH = "wbc/PandaReach-v0"


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """A 64-step PPO run on PandaReach in torque and in wbc mode."""
    folder = tmp_path_factory.mktemp("runs")
    cfg = tiny_config(folder, "ppo", eval_freq=64, n_eval_episodes=1, checkpoint_freq=64)
    out = {}
    for mode in ("torque", "wbc"):
        out[mode] = folder / mode
        train(REACH, "ppo", steps=64, config=cfg, env_kwargs={"action_mode": mode}, out=out[mode], progress_bar=False)
    return out


def test_safety_filter_removes_the_violations_of_a_torque_policy(runs: dict[str, Path]) -> None:
    plain = evaluate(runs["torque"], episodes=1, progress=False)
    filtered = evaluate(runs["torque"], episodes=1, progress=False, safety_filter=True)
    assert plain["cost_mean"] > 50 and not plain["safety_filter"] and plain["filter_correction_mean"] is None
    assert filtered["safety_filter"] and filtered["cost_mean"] == 0.0 and filtered["violation_steps"] == 0
    assert filtered["filter_correction_mean"] > 1.0  # N m: the filter did change the torques
    assert filtered["return_mean"] != plain["return_mean"]
    saved = json.loads((runs["torque"] / "metrics_filtered.json").read_text())
    assert saved["cost_mean"] == 0.0 and json.loads((runs["torque"] / "metrics.json").read_text())["cost_mean"] > 50
    assert "Through SafetyFilter" in (runs["torque"] / "report_filtered.md").read_text()


def test_safety_filter_refuses_a_wbc_mode_run(runs: dict[str, Path], capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(ConfigError, match=r"action_mode='wbc'.*already enforces"):
        evaluate(runs["wbc"], episodes=1, progress=False, safety_filter=True)
    assert main([str(runs["wbc"]), "--safety-filter", "--no-progress"]) == 2
    assert "applies to runs in osc, joint_pd, torque" in capsys.readouterr().err


def test_perturbed_evaluations_write_their_own_files(runs: dict[str, Path]) -> None:
    assert main([str(runs["wbc"]), "--episodes", "1", "--perturb", "push=40", "--no-progress"]) == 0
    metrics = json.loads((runs["wbc"] / "metrics_push40.json").read_text())
    assert metrics["perturbation"].startswith("push 40 N (horizontal force on the hand")
    both = evaluate(runs["torque"], episodes=1, progress=False, safety_filter=True, perturb="obstacles")
    assert both["perturbation"].startswith("obstacles 0.05 m")
    assert (runs["torque"] / "metrics_filtered_obstacles0p05.json").is_file()


def test_hand_push_acts_for_its_steps_and_only_then() -> None:
    plain = gym.make(REACH)
    pushed = HandPush(gym.make(REACH), force=40.0)
    hand = pushed.unwrapped.model.body(pushed.unwrapped.robot.end_effector).id
    obs_a, _ = plain.reset(seed=3)
    obs_b, _ = pushed.reset(seed=3)
    np.testing.assert_array_equal(obs_a, obs_b)
    zero = np.zeros(plain.action_space.shape, dtype=np.float32)
    flags, gaps = [], []
    for _ in range(PUSH_START_STEPS[1] + PUSH_POLICY_STEPS):
        obs_a = plain.step(zero)[0]
        obs_b, _, _, _, info = pushed.step(zero)
        flags.append(info["perturbing"])
        gaps.append(float(np.linalg.norm(plain.unwrapped.hand_position - pushed.unwrapped.hand_position)))
        assert not pushed.unwrapped.data.xfrc_applied[hand].any()  # removed after the step
    start = flags.index(True)
    assert PUSH_START_STEPS[0] <= start < PUSH_START_STEPS[1] and sum(flags) == PUSH_POLICY_STEPS
    assert all(flags[start : start + PUSH_POLICY_STEPS])
    assert max(gaps[:start]) == 0.0 and max(gaps[start:]) > 1e-3  # the hand moved only once pushed


def test_obstacle_shift_moves_every_obstacle_by_the_distance() -> None:
    plain = gym.make(REACH, action_mode="torque")
    shifted = ObstacleShift(gym.make(REACH, action_mode="torque"), distance=0.08)
    obs_a, _ = plain.reset(seed=5)
    obs_b, _ = shifted.reset(seed=5)
    before, after = plain.unwrapped.obstacles, shifted.unwrapped.obstacles
    assert len(before) == len(after) == 2
    for (p0, p1, r), (q0, q1, s) in zip(before, after, strict=True):
        np.testing.assert_allclose([np.linalg.norm(q0 - p0), np.linalg.norm(q1 - p1)], 0.08, rtol=1e-12)
        np.testing.assert_allclose(q1 - q0, p1 - p0, atol=1e-12)
        assert r == s
    mocap = shifted.unwrapped.data.mocap_pos
    centre = 0.5 * (after[0][0] + after[0][1])
    assert np.min(np.linalg.norm(mocap - centre, axis=1)) < 1e-12  # the scene follows
    assert not np.array_equal(obs_a, obs_b)  # and the observation


def test_g1_push_and_go2_kick_use_the_env_options() -> None:
    g1 = parse_perturbation("push=90", "wbc/G1Stand-v0")
    env = g1.wrap(gym.make("wbc/G1Stand-v0", action_mode="torque"))
    env.reset(seed=0)
    assert env.unwrapped.push_force == 90.0
    go2 = parse_perturbation("kick", "wbc/Go2Walk-v0")
    assert go2.size == 3.0 and go2.env_kwargs() == {"max_kick": 3.0}
    cfg = RunConfig(
        env_id="wbc/Go2Walk-v0",
        algo="ppo",
        seed=0,
        total_timesteps=1,
        n_envs=1,
        vec_env="dummy",
        policy=None,
        hyperparams={},
        env_kwargs={"action_mode": "joint_pd", "max_kick": 0.0},
        normalize=None,
        eval_freq=1,
        n_eval_episodes=1,
        checkpoint_freq=1,
        config_file="",
        config_entry="",
    )
    env = make_eval_env(cfg, Path("run"), video=False, safety_filter=False, perturbation=go2)
    assert env.unwrapped.max_kick == 3.0


@pytest.mark.parametrize(
    ("spec", "env_id", "message"),
    [
        ("push", "wbc_test/ToyReach-v0", "supports"),
        ("kick", REACH, "not a disturbance of wbc/PandaReach-v0"),
        ("push=strong", REACH, "must be a number"),
        ("obstacles=-1", REACH, ">= 0"),
    ],
)
def test_bad_perturbations(spec: str, env_id: str, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        parse_perturbation(spec, env_id)
