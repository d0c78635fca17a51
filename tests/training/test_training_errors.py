"""Bad input to the training scripts fails clearly before training; SIGINT leaves a checkpoint."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from test_training_env import TOY_ID, TOY_MODULE_ID, tiny_config

from training.common import ConfigError, checkpoints, parse_overrides, resolve_config
from training.train import INTERRUPTED_EXIT_CODE, train

REPO = Path(__file__).resolve().parents[2]


def _env() -> dict[str, str]:
    path = os.pathsep.join([str(REPO), str(REPO / "tests" / "training"), os.environ.get("PYTHONPATH", "")])
    return {**os.environ, "PYTHONPATH": path}


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (
            {"env_id": "wbc_test/ToyReech-v0"},
            "unknown env id 'wbc_test/ToyReech-v0'; did you mean wbc_test/ToyReach-v0",
        ),
        ({"env_id": "no_such_module:Foo-v0"}, "cannot import module 'no_such_module'"),
        ({"algo": "a2c"}, "unknown algorithm 'a2c'"),
        (
            {"overrides": {"learning_rat": 1e-3}},
            "unknown hyperparameter 'learning_rat' for SAC; did you mean learning_rate",
        ),
        ({"overrides": {"n_steps_": 8}}, "unknown hyperparameter 'n_steps_'"),
        ({"overrides": {"seed": 1}}, "use --seed"),
        ({"overrides": {"policy_kwargs": {"net_arc": [8]}}}, "unknown policy_kwargs key 'net_arc'"),
        ({"overrides": {"policy": "CnnPolicyy"}}, "unknown policy 'CnnPolicyy'"),
        ({"overrides": {"normalize": {"norm_ob": True}}}, "unknown VecNormalize arguments"),
        ({"overrides": {"action_noise": {"type": "pink"}}}, "action_noise must be"),
        ({"overrides": {"learning_rate": "fast"}}, "learning_rate must be a number"),
        ({"vec_env": "threads"}, "vec_env must be"),
        ({"config": "/nonexistent.yaml"}, "does not exist"),
    ],
)
def test_bad_input_is_a_clear_error(tmp_path: Path, kwargs: dict, message: str) -> None:
    args = {"env_id": TOY_ID, "algo": "sac", **kwargs}
    with pytest.raises(ConfigError) as info:
        train(args.pop("env_id"), args.pop("algo"), out=tmp_path / "run", steps=100, progress_bar=False, **args)
    assert message in str(info.value)
    assert not (tmp_path / "run").exists()  # nothing built, nothing trained


def test_bad_env_kwargs_and_unknown_keys_in_a_file(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="cannot make"):
        train(TOY_ID, "sac", steps=100, env_kwargs={"colour": "red"}, out=tmp_path / "a", progress_bar=False)
    bad = tmp_path / "bad.yaml"
    bad.write_text("default:\n  gama: 0.9\n")
    with pytest.raises(ConfigError, match=r"unknown hyperparameter 'gama'.*did you mean gamma"):
        resolve_config(TOY_ID, "sac", config=bad)
    with pytest.raises(ConfigError, match="key=value"):
        parse_overrides(["learning_rate"])


def test_resume_needs_a_run(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="not a run directory"):
        train(out=tmp_path, resume=True)


def test_cli_reports_bad_input_with_exit_code_2(tmp_path: Path) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "training.train", "--env", "Nope-v9", "--algo", "sac", "--out", str(tmp_path / "r")],
        cwd=REPO,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert "error: unknown env id 'Nope-v9'" in proc.stderr and "Traceback" not in proc.stderr


def test_sigint_leaves_a_loadable_checkpoint(tmp_path: Path) -> None:
    from stable_baselines3 import SAC

    run = tmp_path / "run"
    cmd = [
        sys.executable,
        "training/train.py",
        "--env",
        TOY_MODULE_ID,
        "--algo",
        "sac",
        "--steps",
        "1000000",
        "--config",
        str(tiny_config(tmp_path, "sac", checkpoint_freq=100_000)),
        "--out",
        str(run),
        "--no-progress",
    ]
    proc = subprocess.Popen(cmd, cwd=REPO, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not (run / "eval" / "evaluations.npz").is_file():  # training is under way
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "training did not start"
            time.sleep(0.2)
        proc.send_signal(signal.SIGINT)
        _, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == INTERRUPTED_EXIT_CODE, stderr
    assert "interrupted at" in stderr and "--resume" in stderr
    steps, path = checkpoints(run)[-1]
    assert steps >= 100
    model = SAC.load(path)
    assert model.num_timesteps == steps
    result = train(out=run, resume=True, steps=steps + 50, progress_bar=False)
    assert result.num_timesteps == steps + 50


@pytest.mark.parametrize("algo", ["sac", "td3", "ppo"])
def test_the_shipped_configs_resolve_and_build_their_env(algo: str) -> None:
    """``make demo`` (and every algorithm's PandaReach entry) must not fail on its own config."""
    from training.common import EnvFactory, model_kwargs

    cfg = resolve_config("wbc/PandaReach-v0", algo)
    assert cfg.config_entry == "wbc/PandaReach-v0"
    env = EnvFactory(cfg.env_id, cfg.env_kwargs)()
    try:
        model_kwargs(cfg, env.action_space)
        env.reset(seed=0)
    finally:
        env.close()


def test_the_g1_stand_config_resolves_and_builds_its_env() -> None:
    """The SAC entry of the G1Stand comparison, in each action mode."""
    from training.common import EnvFactory, model_kwargs

    cfg = resolve_config("wbc/G1Stand-v0", "sac")
    assert cfg.config_entry == "wbc/G1Stand-v0"
    for mode in ("wbc", "joint_pd", "torque"):
        env = EnvFactory(cfg.env_id, {**cfg.env_kwargs, "action_mode": mode})()
        try:
            model_kwargs(cfg, env.action_space)
            env.reset(seed=0)
        finally:
            env.close()
