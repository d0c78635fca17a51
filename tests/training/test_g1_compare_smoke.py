"""The G1Stand comparison (3 action modes, trained policies, survival against push magnitude) runs
end to end at a tiny budget: one seed, 100 SAC steps per mode, 20-step episodes."""

from __future__ import annotations

import json
from pathlib import Path

from test_training_env import tiny_config

from training.compare import compare

MODES = ("wbc", "joint_pd", "torque")


def test_g1_stand_comparison_with_survival_curve(tmp_path: Path) -> None:
    out = tmp_path / "g1"
    config = tiny_config(tmp_path, "sac", eval_freq=100, n_eval_episodes=1, checkpoint_freq=100)
    summary = compare(
        "wbc/G1Stand-v0",
        "sac",
        seeds=[0],
        out=out,
        steps=100,
        modes=MODES,
        config=str(config),
        env_kwargs={"max_episode_steps": 20},
        episodes=1,
        progress=False,
        survival_points=2,
        survival_episodes=1,
    )
    assert set(summary["modes"]) == set(MODES)
    survival = summary["survival"]
    assert survival["forces"] == [0.0, 2.0 * 150.0]
    assert set(survival["curves"]) == {"zero action (wbc)", *(f"trained {m}" for m in MODES)}
    assert all(0.0 <= r <= 1.0 for rates in survival["curves"].values() for r in rates)
    assert survival["curves"]["zero action (wbc)"][0] == 1.0, "the controller stands without a push"
    assert (out / "survival.png").stat().st_size > 10_000
    text = (out / "compare.md").read_text()
    assert all(f"| {m} | 1 |" in text for m in MODES) and "| zero action (wbc) |" in text
    assert json.loads((out / "compare.json").read_text())["survival"]["episodes"] == 1
