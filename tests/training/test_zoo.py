"""rl_zoo3 on the environments: the YAML that ``training.export_zoo`` writes, and a 1,000-step
``python -m rl_zoo3.train`` run of SAC on wbc/PandaReach-v0 in a subprocess."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from stable_baselines3 import SAC
from torch import nn

import training
import wbc_envs
from training.common import ConfigError
from training.export_zoo import export_algo, main, zoo_entry


def test_export_translates_the_project_keys(tmp_path: Path) -> None:
    assert main(["--out", str(tmp_path)]) == 0
    sac_text = (tmp_path / "sac.yml").read_text()
    sac, ppo, td3 = (yaml.safe_load((tmp_path / f"{a}.yml").read_text()) for a in ("sac", "ppo", "td3"))
    reach = sac["wbc/PandaReach-v0"]
    assert reach["normalize"] == {"norm_obs": True, "norm_reward": False}
    assert reach["env_kwargs"] == {"relative_observation": True, "proximity_reward": 1.0}
    assert reach["n_envs"] == 2 and reach["learning_rate"] == 1e-3
    assert reach["policy_kwargs"] == {"net_arch": [128, 128]}
    assert not {"vec_env", "eval_freq", "n_eval_episodes", "checkpoint_freq"} & set(reach)
    assert "# wbc/PandaReach-v0: rl_zoo3 options --vec-env subproc --eval-freq 10000" in sac_text
    assert eval(ppo["default"]["policy_kwargs"], {"nn": nn}) == {"net_arch": [64, 64], "activation_fn": nn.Tanh}
    go2 = eval(ppo["wbc/Go2Walk-v0"]["policy_kwargs"], {"nn": nn})
    assert go2 == {"net_arch": [512, 256, 128], "activation_fn": nn.ELU}
    assert ppo["default"]["normalize"] == {"norm_obs": True, "norm_reward": True}
    assert set(sac) == set(yaml.safe_load((Path(training.__file__).parent / "configs" / "sac.yaml").read_text()))
    assert td3["default"]["noise_type"] == "normal" and td3["default"]["noise_std"] == 0.1
    assert "action_noise" not in td3["default"]


def test_export_of_action_noise(tmp_path: Path) -> None:
    config = tmp_path / "td3.yaml"
    config.write_text("default:\n  action_noise: {type: normal, sigma: 0.2}\n  normalize: true\n")
    out = yaml.safe_load(export_algo("td3", tmp_path / "zoo", config).read_text())["default"]
    assert out == {"noise_type": "normal", "noise_std": 0.2, "normalize": {"norm_obs": True, "norm_reward": False}}


def test_export_rejects_a_vec_env_rl_zoo3_does_not_have() -> None:
    with pytest.raises(ConfigError, match="rl_zoo3's --vec-env is dummy or subproc, not 'native'"):
        zoo_entry({"vec_env": "native"})


def test_rl_zoo3_trains_sac_on_panda_reach(tmp_path: Path) -> None:
    export_algo("sac", tmp_path)
    paths = [str(Path(wbc_envs.__file__).resolve().parents[1]), str(Path(training.__file__).resolve().parents[1])]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([*paths, os.environ.get("PYTHONPATH", "")])}
    command = [sys.executable, "-m", "rl_zoo3.train", "--algo", "sac", "--env", "wbc/PandaReach-v0"]
    command += ["--gym-packages", "wbc_envs", "--conf-file", str(tmp_path / "sac.yml"), "-n", "1000"]
    # 250 gradient steps (learning starts at 500 of the 1,000), no periodic evaluation, one torch thread
    command += ["-f", str(tmp_path / "logs"), "--seed", "0", "--eval-freq", "-1", "--num-threads", "1"]
    command += ["--hyperparams", "learning_starts:500"]
    done = subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    run = tmp_path / "logs" / "sac" / "wbc-PandaReach-v0_1"
    model = SAC.load(run / "wbc-PandaReach-v0.zip", device="cpu")
    assert model.num_timesteps == 1000 and model.n_envs == 2
    assert (run / "wbc-PandaReach-v0" / "vecnormalize.pkl").is_file()
    # rl_zoo3 dumps an OrderedDict (a python tag): our own file, read with the unsafe loader
    saved = yaml.load((run / "wbc-PandaReach-v0" / "config.yml").read_text(), Loader=yaml.UnsafeLoader)
    assert saved["env_kwargs"] == {"proximity_reward": 1.0, "relative_observation": True}
    assert saved["normalize"] == {"norm_obs": True, "norm_reward": False, "gamma": 0.95}
