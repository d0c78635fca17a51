"""The Go2Walk comparison (PPO, WBC vs joint-PD actions) runs end to end at a tiny budget: one
seed, 128 PPO steps per mode, 20-step episodes; the shipped config entry resolves."""

from __future__ import annotations

import json
from pathlib import Path

from test_training_env import tiny_config

from training.common import resolve_config
from training.compare import compare

ENV_ID = "wbc/Go2Walk-v0"
MODES = ("wbc", "joint_pd")


def test_the_shipped_ppo_entry_is_valid() -> None:
    config = resolve_config(ENV_ID, "ppo")
    assert config.total_timesteps == 1_000_000 and config.n_envs == 2 and config.config_entry == ENV_ID


def test_go2_walk_comparison_runs(tmp_path: Path) -> None:
    out = tmp_path / "go2"
    config = tiny_config(tmp_path, "ppo", eval_freq=128, n_eval_episodes=1, checkpoint_freq=128)
    summary = compare(
        ENV_ID,
        "ppo",
        seeds=[0],
        out=out,
        steps=128,
        modes=MODES,
        config=str(config),
        env_kwargs={"max_episode_steps": 20},
        episodes=1,
        progress=False,
    )
    assert set(summary["modes"]) == set(MODES)
    text = (out / "compare.md").read_text()
    assert all(f"| {m} | 1 |" in text for m in MODES)
    assert json.loads((out / "compare.json").read_text())["env_id"] == ENV_ID
