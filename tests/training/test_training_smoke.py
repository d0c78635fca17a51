"""Smoke tests of training/: every algorithm in every action mode, evaluation, resume, reproducibility.

They run on the toy env of ``test_training_env`` (a second of env time per run) and, where
``wbc_envs`` imports, on ``wbc/PandaReach-v0`` for a few hundred steps.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from test_training_env import TOY_ID, tiny_config

from training.common import checkpoints, load_evaluations
from training.evaluate import METRIC_KEYS, evaluate
from training.train import train

ALGOS = ("sac", "td3", "ppo")
MODES = ("wbc", "torque")


@pytest.mark.parametrize("algo", ALGOS)
@pytest.mark.parametrize("mode", MODES)
def test_train_then_evaluate_toy(tmp_path: Path, algo: str, mode: str) -> None:
    run = tmp_path / "run"
    result = train(
        TOY_ID,
        algo,
        steps=200,
        config=tiny_config(tmp_path, algo),
        env_kwargs={"action_mode": mode},
        out=run,
        progress_bar=False,
    )
    assert result.num_timesteps >= 200
    for name in ("config.yaml", "model.zip", "monitor/0.monitor.csv", "eval/evaluations.npz"):
        assert (run / name).is_file(), name
    assert list((run / "tb").iterdir())
    evals = load_evaluations(run)
    assert len(evals["timesteps"]) == 2 and evals["costs"].shape == (2, 2)
    metrics = evaluate(run, episodes=3, progress=False)
    saved = json.loads((run / "metrics.json").read_text())
    assert set(saved) == set(METRIC_KEYS)
    assert (run / "report.md").read_text().startswith(f"# {algo.upper()}")
    assert metrics["episodes"] == 3 and metrics["success_rate"] is not None
    assert set(metrics["violations"]) == {"position", "velocity"}
    if mode == "wbc":
        assert metrics["cost_mean"] == 0.0 and metrics["wbc_solve_time_p50_us"] >= 10.0
    else:
        assert metrics["wbc_solve_time_p50_us"] is None and "n/a" in (run / "report.md").read_text()


def test_normalised_run_with_two_subproc_envs(tmp_path: Path) -> None:
    run = tmp_path / "run"
    cfg = tiny_config(tmp_path, "sac", normalize={"norm_obs": True, "norm_reward": False})
    result = train(
        f"test_training_env:{TOY_ID}",
        "sac",
        steps=200,
        n_envs=2,
        vec_env="subproc",
        config=cfg,
        out=run,
        progress_bar=False,
    )
    assert result.num_timesteps == 200
    assert (run / "vecnormalize.pkl").is_file()
    assert sorted(p.name for p in (run / "monitor").iterdir()) == ["0.monitor.csv", "1.monitor.csv"]
    assert evaluate(run, episodes=2, progress=False)["num_timesteps"] == 200


def test_resume_continues_the_step_counter(tmp_path: Path) -> None:
    run = tmp_path / "run"
    cfg = tiny_config(tmp_path, "sac")
    train(TOY_ID, "sac", steps=200, config=cfg, out=run, progress_bar=False)
    assert checkpoints(run)[-1][0] == 200
    assert (run / "checkpoints" / "rl_model_replay_buffer_200_steps.pkl").is_file()
    result = train(out=run, resume=True, steps=300, progress_bar=False)
    assert result.num_timesteps == 300
    assert list(load_evaluations(run)["timesteps"]) == [100, 200, 300]
    monitor_lines = (run / "monitor" / "0.monitor.csv").read_text().splitlines()
    assert len(monitor_lines) - 2 == 300 // 40  # appended, not overwritten (40-step episodes)
    # only the newest replay buffer is kept
    assert [p.name for p in (run / "checkpoints").glob("*replay_buffer*")] == ["rl_model_replay_buffer_300_steps.pkl"]


def test_same_seed_same_first_evaluation(tmp_path: Path) -> None:
    firsts = []
    for name in ("a", "b"):
        run = tmp_path / name
        train(
            TOY_ID, "sac", steps=100, seed=3, n_envs=1, config=tiny_config(tmp_path, "sac"), out=run, progress_bar=False
        )
        firsts.append(load_evaluations(run)["results"][0])
    np.testing.assert_array_equal(firsts[0], firsts[1])


@pytest.mark.parametrize("algo", ALGOS)
@pytest.mark.parametrize("mode", MODES)
def test_panda_reach_smoke(tmp_path: Path, algo: str, mode: str) -> None:
    import gymnasium as gym

    import wbc_envs

    gym.register_envs(wbc_envs)
    run = tmp_path / "run"
    cfg = tiny_config(tmp_path, algo, eval_freq=150, n_eval_episodes=1, checkpoint_freq=150)
    train(
        "wbc/PandaReach-v0", algo, steps=150, config=cfg, env_kwargs={"action_mode": mode}, out=run, progress_bar=False
    )
    metrics = evaluate(run, episodes=1, progress=False)
    assert set(json.loads((run / "metrics.json").read_text())) == set(METRIC_KEYS)
    assert metrics["length_mean"] == 100
    if mode == "torque":
        assert metrics["wbc_solve_time_p50_us"] is None
