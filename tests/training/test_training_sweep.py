"""A local Ray Tune sweep of 2 trials, and the comparison of the two action modes."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from test_training_env import TOY_ID, TOY_MODULE_ID, tiny_config

from training.common import ConfigError
from training.compare import compare
from training.sweep import parse_grid, sweep

REPO = Path(__file__).resolve().parents[2]


def test_parse_grid_is_a_cartesian_product() -> None:
    grid = parse_grid(["learning_rate=1e-3,3e-4", "policy_kwargs={net_arch: [8,8]},{net_arch: [16]}"])
    assert len(grid) == 4
    assert grid[0] == {"learning_rate": 1e-3, "policy_kwargs": {"net_arch": [8, 8]}}


def test_local_ray_sweep_of_two_trials(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # Ray workers import the toy env through its module:id and tests/ on PYTHONPATH
    monkeypatch.setenv(
        "PYTHONPATH", os.pathsep.join([str(REPO / "tests" / "training"), os.environ.get("PYTHONPATH", "")])
    )
    rows = sweep(
        TOY_MODULE_ID,
        "sac",
        seeds=[0],
        out=tmp_path / "sweep",
        variants=parse_grid(["gamma=0.9,0.99"]),
        steps=200,
        config=str(tiny_config(tmp_path, "sac")),
        episodes=2,
        num_cpus=2,
    )
    assert [(r["variant"], r["seed"]) for r in rows] == [("gamma=0.9", 0), ("gamma=0.99", 0)]
    table = (tmp_path / "sweep" / "sweep.md").read_text()
    assert "gamma=0.9 | 0 |" in table and "gamma=0.99 | 0 |" in table
    report = json.loads((tmp_path / "sweep" / "sweep.json").read_text())
    assert len(report["trials"]) == 2
    # one local node, which both trials ran on
    assert [n["resources"]["CPU"] for n in report["nodes"]] == [2.0]
    assert {r["node_id"] for r in rows} == {report["nodes"][0]["node_id"]}
    for r in rows:
        assert (Path(r["run_dir"]) / "metrics.json").is_file()


def test_sweep_rejects_a_bad_variant_before_ray_starts(tmp_path: Path) -> None:
    import ray

    with pytest.raises(ConfigError, match="unknown hyperparameter 'gamm'"):
        sweep(TOY_ID, "sac", seeds=[0], out=tmp_path, variants=parse_grid(["gamm=0.9"]), steps=100)
    assert not ray.is_initialized()


def test_compare_two_modes(tmp_path: Path) -> None:
    out = tmp_path / "cmp"
    summary = compare(
        TOY_ID,
        "sac",
        seeds=[0],
        out=out,
        steps=200,
        config=str(tiny_config(tmp_path, "sac")),
        episodes=2,
        progress=False,
    )
    assert set(summary["modes"]) == {"wbc", "torque"}
    assert (out / "learning_curves.png").stat().st_size > 10_000
    text = (out / "compare.md").read_text()
    assert "| wbc | 1 |" in text and "| torque | 1 |" in text
    # a second call reuses the finished runs
    again = compare(
        TOY_ID,
        "sac",
        seeds=[0],
        out=out,
        steps=200,
        config=str(tiny_config(tmp_path, "sac")),
        episodes=2,
        progress=False,
    )
    assert again["runs"]["wbc"][0]["eval_wall_time_s"] == summary["runs"]["wbc"][0]["eval_wall_time_s"]
