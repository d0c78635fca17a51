"""PPO-Lagrangian (training/lagrangian.py): cost advantage, multiplier update, save/load, the
``--algo ppo_lag`` command line on wbc/PandaReach-v0, and a toy where it lowers the cost PPO pays."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.buffers import RolloutBuffer

from training.evaluate import main as evaluate_main
from training.lagrangian import (
    OMNISAFE_COST_LIMIT,
    OMNISAFE_LAMBDA_INIT,
    OMNISAFE_LAMBDA_LR,
    LagrangeMultiplier,
    PPOLag,
    gae,
)
from training.train import main as train_main


class GreedyEnv(gym.Env[np.ndarray, np.ndarray]):
    """Reward = the action in [-1, 1], cost 1 when it is > 0 (or always, ``constant_cost``); 10 steps."""

    def __init__(self, constant_cost: bool = False, with_cost: bool = True) -> None:
        self.observation_space = gym.spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        self.constant_cost, self.with_cost = constant_cost, with_cost
        self.t = 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        self.t = 0
        return np.zeros(1, dtype=np.float32), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        a = float(np.clip(action[0], -1.0, 1.0))
        self.t += 1
        info = {"cost": 1.0 if self.constant_cost or a > 0.0 else 0.0} if self.with_cost else {}
        return np.zeros(1, dtype=np.float32), a, False, self.t >= 10, info


# ------------------------------------------------------------------------------ cost advantage


def test_gae_by_hand() -> None:
    costs = np.array([[1.0], [0.0], [1.0]])
    zeros = np.zeros((3, 1))
    adv, ret = gae(costs, zeros, zeros, np.zeros(1), np.zeros(1), gamma=0.5, gae_lambda=1.0)
    np.testing.assert_allclose(adv[:, 0], [1.0 + 0.25, 0.5, 1.0])  # discounted cost-to-go
    np.testing.assert_allclose(ret, adv)
    starts = np.array([[0.0], [0.0], [1.0]])  # an episode begins at step 2
    adv, _ = gae(costs, zeros, starts, np.array([4.0]), np.zeros(1), gamma=0.5, gae_lambda=1.0)
    np.testing.assert_allclose(adv[:, 0], [1.0, 0.0, 1.0 + 0.5 * 4.0])  # the last bootstraps V = 4
    values = np.array([[0.5], [0.2], [0.1]])
    adv, ret = gae(costs, values, zeros, np.array([1.0]), np.array([1.0]), gamma=0.9, gae_lambda=0.0)
    np.testing.assert_allclose(adv[:, 0], [1.0 + 0.9 * 0.2 - 0.5, 0.9 * 0.1 - 0.2, 1.0 - 0.1])  # TD(0), done at end
    np.testing.assert_allclose(ret, adv + values)


def test_gae_equals_stable_baselines3_rollout_buffer() -> None:
    rng = np.random.default_rng(0)
    n_steps, n_envs = 40, 3
    space = gym.spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
    buffer = RolloutBuffer(n_steps, space, space, n_envs=n_envs, gamma=0.97, gae_lambda=0.9)
    rewards = rng.normal(size=(n_steps, n_envs))
    values = rng.normal(size=(n_steps, n_envs))
    starts = (rng.random((n_steps, n_envs)) < 0.1).astype(float)
    for t in range(n_steps):
        buffer.add(
            np.zeros((n_envs, 1)),
            np.zeros((n_envs, 1)),
            rewards[t],
            starts[t],
            torch.as_tensor(values[t]),
            torch.zeros(n_envs),
        )
    last_values, last_dones = rng.normal(size=n_envs), np.array([1.0, 0.0, 0.0])
    buffer.compute_returns_and_advantage(torch.as_tensor(last_values), last_dones)
    adv, ret = gae(rewards, values, starts, last_values, last_dones, gamma=0.97, gae_lambda=0.9)
    np.testing.assert_allclose(adv, buffer.advantages, rtol=1e-5, atol=1e-5)  # float32 buffer
    np.testing.assert_allclose(ret, buffer.returns, rtol=1e-5, atol=1e-5)


def test_rollout_cost_returns_are_aligned_with_the_buffer() -> None:
    # cost 1 every step, V_c = 0, gamma = lambda = 1: the cost return is the steps left in the
    # episode (the time limit bootstraps V_c(terminal) = 0), so any shift of a step shows
    model = PPOLag(
        "MlpPolicy", GreedyEnv(constant_cost=True), n_steps=25, batch_size=25, n_epochs=1, cost_gamma=1.0, seed=0
    )
    model.cost_gae_lambda = 1.0
    for p in model.cost_critic.parameters():
        torch.nn.init.zeros_(p)
    model.learn(25)
    t = np.arange(25)
    np.testing.assert_allclose(model.cost_returns[:, 0], np.where(t < 10, 10 - t, np.where(t < 20, 20 - t, 25 - t)))
    assert model.lagrange_history[0]["ep_cost"] == 10.0  # two 10-step episodes ended, cost 10 each


def test_combined_advantage_formula() -> None:
    model = PPOLag("MlpPolicy", GreedyEnv(), n_steps=8, batch_size=8, seed=0)
    rng = np.random.default_rng(1)
    adv_r, adv_c = rng.normal(2.0, 3.0, size=(8, 1)), rng.normal(1.0, 2.0, size=(8, 1))
    model.cost_advantages = adv_c
    model.lagrange.value.data.fill_(0.5)
    expected = ((adv_r - adv_r.mean()) / (adv_r.std() + 1e-8) - 0.5 * (adv_c - adv_c.mean())) / 1.5
    np.testing.assert_allclose(model.combined_advantages(adv_r), expected, rtol=1e-6)
    model.normalize_advantage = False
    np.testing.assert_allclose(model.combined_advantages(adv_r), (adv_r - 0.5 * adv_c) / 1.5, rtol=1e-6)


# ------------------------------------------------------------------------------ the multiplier


def test_lambda_rises_above_the_limit_and_falls_to_zero_below() -> None:
    lam = LagrangeMultiplier(OMNISAFE_COST_LIMIT, OMNISAFE_LAMBDA_INIT, OMNISAFE_LAMBDA_LR, "Adam")
    rising = [lam.update(40.0) for _ in range(20)]
    assert rising[0] == pytest.approx(OMNISAFE_LAMBDA_INIT + OMNISAFE_LAMBDA_LR, rel=1e-5)  # Adam's first step: lr
    assert np.all(np.diff(rising) > 0.0) and rising[-1] > 0.5
    falling = [lam.update(10.0) for _ in range(60)]
    assert falling[-1] == 0.0 and min(falling) >= 0.0
    assert falling.index(0.0) < 40 and all(v == 0.0 for v in falling[falling.index(0.0) :])


def test_sgd_is_projected_gradient_ascent() -> None:
    lam = LagrangeMultiplier(cost_limit=5.0, init=0.2, lr=0.01, optimizer="SGD")
    assert lam.update(15.0) == pytest.approx(0.2 + 0.01 * 10.0)
    assert lam.update(0.0) == pytest.approx(0.3 - 0.05)
    assert lam.update(-100.0) == 0.0  # max(0, 0.25 - 1.05)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"init": -0.1}, "lagrangian_multiplier_init"),
        ({"lr": 0.0}, "lambda_lr"),
        ({"optimizer": "Adamm"}, "lambda_optimizer"),
        ({"cost_limit": float("nan")}, "cost_limit"),
    ],
)
def test_bad_multiplier_settings(kwargs: dict[str, Any], message: str) -> None:
    settings = {"cost_limit": 25.0, "init": 0.001, "lr": 0.035, "optimizer": "Adam", **kwargs}
    with pytest.raises(ValueError, match=message):
        LagrangeMultiplier(**settings)


def test_missing_cost_is_an_error() -> None:
    model = PPOLag("MlpPolicy", GreedyEnv(with_cost=False), n_steps=8, batch_size=8)
    with pytest.raises(KeyError, match=r"info\['cost'\]"):
        model.learn(8)


def test_save_and_load_keep_multiplier_critic_and_history(tmp_path: Path) -> None:
    model = PPOLag("MlpPolicy", GreedyEnv(), n_steps=20, batch_size=10, n_epochs=1, cost_limit=0.0, seed=0)
    model.learn(60)
    model.save(tmp_path / "m.zip")
    loaded = PPOLag.load(tmp_path / "m.zip")
    assert loaded.lagrange_multiplier == model.lagrange_multiplier > OMNISAFE_LAMBDA_INIT
    assert loaded.lagrange_history == model.lagrange_history and len(loaded.lagrange_history) == 3
    assert loaded.cost_limit == 0.0
    for a, b in zip(model.cost_critic.parameters(), loaded.cost_critic.parameters(), strict=True):
        torch.testing.assert_close(a, b)
    obs = np.zeros((1, 1), dtype=np.float32)
    np.testing.assert_array_equal(model.cost_values(obs), loaded.cost_values(obs))


# ------------------------------------------------------------------------------ the algorithm


def _evaluate_cost(model: Any) -> tuple[float, float]:
    env = GreedyEnv()
    obs, _ = env.reset(seed=0)
    ret = cost = 0.0
    for _ in range(10):
        action, _ = model.predict(obs, deterministic=True)
        obs, reward, _, _, info = env.step(action)
        ret, cost = ret + reward, cost + info["cost"]
    return ret, cost


def test_lagrangian_lowers_the_cost_plain_ppo_pays() -> None:
    # reward a, cost 1 when a > 0: PPO pushes a to 1 and pays 10 per episode; with
    # cost_limit 1 the multiplier grows until the mean action turns negative. 3,000 steps each
    # (~5 s and ~8 s on the 2-core VM); seed 0, one torch thread.
    torch.set_num_threads(1)
    common = {"n_steps": 200, "batch_size": 50, "n_epochs": 5, "learning_rate": 3e-3, "seed": 0}
    common["policy_kwargs"] = {"net_arch": [8]}
    ppo = PPO("MlpPolicy", GreedyEnv(), **common).learn(3000)
    lag = PPOLag("MlpPolicy", GreedyEnv(), cost_limit=1.0, lambda_lr=0.2, **common).learn(3000)
    ppo_return, ppo_cost = _evaluate_cost(ppo)
    lag_return, lag_cost = _evaluate_cost(lag)
    assert ppo_cost == 10.0 and lag_cost == 0.0
    assert ppo_return > lag_return  # the constraint costs reward
    assert lag.lagrange_multiplier > 1.0
    assert lag.lagrange_history[0]["ep_cost"] > 1.0  # it started above the limit


def test_train_ppo_lag_on_panda_reach_then_evaluate(tmp_path: Path) -> None:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    config = tmp_path / "tiny.yaml"
    config.write_text(
        "default:\n  n_steps: 64\n  batch_size: 32\n  n_epochs: 2\n  policy_kwargs: {net_arch: [16, 16]}\n"
        "  cost_limit: 5.0\n  eval_freq: 128\n  n_eval_episodes: 1\n  checkpoint_freq: 128\n"
    )
    run = tmp_path / "run"
    argv = ["--algo", "ppo_lag", "--env", "wbc/PandaReach-v0", "--steps", "300", "--config", str(config)]
    argv += ["--env-kwarg", "action_mode=torque", "--out", str(run), "--no-progress"]
    assert train_main(argv) == 0
    assert (run / "model.zip").is_file()
    model = PPOLag.load(run / "model.zip")
    assert model.cost_limit == 5.0 and model.num_timesteps == 320 and len(model.lagrange_history) == 4
    assert evaluate_main([str(run), "--episodes", "1", "--no-progress"]) == 0
    metrics = json.loads((run / "metrics.json").read_text())
    assert metrics["algo"] == "ppo_lag" and metrics["cost_limit"] == 5.0
    assert metrics["lagrange_multiplier"] == pytest.approx(model.lagrange_multiplier)
    events = EventAccumulator(str(next((run / "tb").iterdir()))).Reload()
    tags = set(events.Tags()["scalars"])
    assert {"train/lagrange_multiplier", "rollout/ep_cost_mean", "train/ep_cost_for_lambda"} <= tags
    assert {"train/cost_value_loss", "eval/mean_cost"} <= tags
    lambdas = [e.value for e in events.Scalars("train/lagrange_multiplier")]
    # SB3 dumps the logs before each update, so the last update reaches the model, not TensorBoard
    assert lambdas[-1] == pytest.approx(model.lagrange_history[-2]["lambda"])
