"""The stable-baselines3 adapter of the native vector env (``training/native_vec_env.py``) and
``training.train --vec-env native``.

The oracle is SB3's ``DummyVecEnv`` of the same monitored env factories and seeds (and, for the
last observation of an episode, a single env): G1Stand in torque mode falls after 3-9 random
actions, and ``max_episode_steps=6`` cuts the others, so both kinds of episode end happen.
"""

from __future__ import annotations

import functools
import threading
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv
from test_training_env import TOY_ID, ToyReachEnv, tiny_config

from training.common import MONITOR_KEYWORDS, EnvFactory, load_run_config
from training.native_vec_env import NativeVecEnv
from training.train import main

FACTORY = EnvFactory("wbc/G1Stand-v0", {"action_mode": "torque", "max_episode_steps": 6, "reset_noise_scale": 0.05})


def make(vec_cls: type[VecEnv], n_envs: int = 3, **vec_env_kwargs: Any) -> VecEnv:
    """The monitored envs of :data:`FACTORY` (seed 5), as ``training.train`` builds them."""
    return make_vec_env(
        FACTORY,
        n_envs=n_envs,
        seed=5,
        vec_env_cls=vec_cls,
        vec_env_kwargs=vec_env_kwargs,
        monitor_kwargs={"info_keywords": MONITOR_KEYWORDS},
    )


def without_wall_time(info: dict[str, Any]) -> dict[str, Any]:
    """``info`` without Monitor's episode wall time ``episode["t"]`` (the one entry that differs)."""
    if "episode" not in info:
        return info
    return {**info, "episode": {k: v for k, v in info["episode"].items() if k != "t"}}


def assert_info_equal(got: dict[str, Any], want: dict[str, Any]) -> None:
    assert list(got) == list(want)
    for key, value in without_wall_time(got).items():
        expected = without_wall_time(want)[key]
        if isinstance(value, np.ndarray):
            assert np.array_equal(value, expected), key
        else:
            assert value == expected, key


def test_steps_equal_dummy_vec_env_and_the_terminal_observation_a_single_env() -> None:
    native, dummy = make(NativeVecEnv, num_threads=2), make(DummyVecEnv)
    single = Monitor(FACTORY())  # env 0 of the vector envs: seed 5, the same action stream
    assert native.num_threads == 2
    obs = native.reset()
    assert isinstance(obs, np.ndarray) and obs.shape == (3, *native.observation_space.shape)
    assert np.array_equal(obs, dummy.reset())
    single_obs, _ = single.reset(seed=5)
    assert np.array_equal(obs[0], single_obs)
    rng = np.random.default_rng(0)
    kinds = set()
    for _ in range(20):
        actions = rng.uniform(-1.0, 1.0, size=(3, *native.action_space.shape)).astype(np.float32)
        got, want = native.step(actions), dummy.step(actions)
        for a, b in zip(got[:3], want[:3], strict=True):
            assert np.array_equal(a, b)
        for got_info, want_info in zip(got[3], want[3], strict=True):
            assert_info_equal(got_info, want_info)
        single_obs, _, terminated, truncated, _ = single.step(actions[0])
        done = got[2]
        if done[0]:
            assert np.array_equal(got[3][0]["terminal_observation"], single_obs)
            assert got[3][0]["TimeLimit.truncated"] == (truncated and not terminated)
            single_obs, _ = single.reset()
        assert np.array_equal(got[0][0], single_obs)
        kinds |= {info["TimeLimit.truncated"] for info, d in zip(got[3], done, strict=True) if d}
    assert kinds == {True, False}  # falls and time limits both happened
    for venv in (native, dummy):
        venv.close()
    single.close()


def test_vec_env_methods_reach_the_envs_and_close_stops_the_threads() -> None:
    before = set(threading.enumerate())
    native = make(NativeVecEnv, n_envs=2)
    workers = set(threading.enumerate()) - before
    assert native.env_is_wrapped(Monitor) == [True, True]
    assert native.get_attr("action_mode") == ["torque", "torque"]
    native.set_attr("tag", "b", indices=[1])
    assert native.env_method("get_wrapper_attr", "tag", indices=[1]) == ["b"]
    native.seed(11)
    dummy = make(DummyVecEnv, n_envs=2)
    dummy.seed(11)
    obs = native.reset()
    assert np.array_equal(obs, dummy.reset()) and not np.array_equal(obs[0], obs[1])
    native.close()
    dummy.close()
    assert len(workers) == native.num_threads - 1 and not any(t.is_alive() for t in workers)


def test_human_rendering_needs_one_thread() -> None:
    envs = [functools.partial(ToyReachEnv, render_mode="human")] * 2
    with pytest.raises(ValueError, match='render_mode="human" draws a window inside step'):
        NativeVecEnv(envs, num_threads=2)


def test_train_with_native_vec_env_and_normalisation(tmp_path: Path) -> None:
    run = tmp_path / "run"
    cfg = tiny_config(tmp_path, "sac", normalize={"norm_obs": True, "norm_reward": False})
    argv = ["--env", TOY_ID, "--algo", "sac", "--steps", "200", "--n-envs", "2", "--vec-env", "native"]
    assert main([*argv, "--config", str(cfg), "--out", str(run), "--no-progress"]) == 0
    assert load_run_config(run).vec_env == "native"
    assert (run / "model.zip").is_file() and (run / "vecnormalize.pkl").is_file()
    assert sorted(p.name for p in (run / "monitor").iterdir()) == ["0.monitor.csv", "1.monitor.csv"]
