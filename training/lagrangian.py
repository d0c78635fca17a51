"""PPO-Lagrangian (Ray, Achiam, Amodei 2019) on stable-baselines3's PPO.

The constrained problem ``max_pi J_r(pi)  s.t.  J_c(pi) <= d`` (``J_c``: expected episodic cost,
the sum of ``info["cost"]`` over an episode; ``d``: ``cost_limit``) is solved on its Lagrangian
``min_{lambda >= 0} max_pi J_r - lambda (J_c - d)``:

* a second critic ``V_c`` (its own MLP and Adam optimiser, the value net's architecture) learns
  the discounted cost-to-go; the cost advantage ``A_c`` is GAE over the per-step costs
  (:func:`gae`, discount ``cost_gamma`` and ``cost_gae_lambda``, both defaulting to PPO's),
  with the same time-limit bootstrap SB3 applies to rewards;
* every rollout, before the policy update, ``lambda`` takes one optimiser step of gradient
  ascent on ``lambda (J_c - d)`` (loss ``-lambda (J_c - d)``, Adam at ``lambda_lr`` by
  default) and is then clamped to ``lambda >= 0`` (:class:`LagrangeMultiplier`); ``J_c`` is the
  mean cost of the episodes that ended during the rollout (of the last 100 episodes when none
  ended in it; no update before the first episode ends);
* the PPO surrogate uses ``A = (A_r - lambda A_c) / (1 + lambda)`` in place of ``A_r``, i.e.
  the policy loss is ``-mean(min(rho A, clip(rho, 1 - eps, 1 + eps) A))`` with
  ``rho = pi(a|s) / pi_old(a|s)``. With ``normalize_advantage`` (SB3's default) ``A_r`` is
  standardised and ``A_c`` centred over the whole rollout first, as OmniSafe does
  (``standardized_rew_adv``, ``standardized_cost_adv``); SB3's per-minibatch normalisation is
  then off, so the ``1 / (1 + lambda)`` scale reaches the gradient.

Defaults follow OmniSafe's ``PPOLag`` (``omnisafe/configs/on-policy/PPOLag.yaml``,
``lagrange_cfgs``): ``cost_limit=25.0``, ``lagrangian_multiplier_init=0.001``,
``lambda_lr=0.035``, ``lambda_optimizer="Adam"``. Not taken over from OmniSafe: its cost
normalisation and critic-norm penalty, its KL early stop (SB3's ``target_kl`` is available),
its 40 update iterations. ``lambda_optimizer="SGD"`` gives Ray et al.'s plain gradient ascent
``lambda <- max(0, lambda + lambda_lr (J_c - d))``.

The cost comes from ``info["cost"]`` of every step (a ``KeyError`` names the env when it is
missing). TensorBoard gets ``rollout/ep_cost_mean`` (last 100 episodes), ``train/lagrange_multiplier``,
``train/ep_cost_for_lambda`` (the ``J_c`` of the update), ``train/cost_value_loss``; the model
keeps ``lagrange_history`` (one row per update: timesteps, ``J_c``, ``lambda``).
"""

from __future__ import annotations

import inspect
from collections import deque
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.preprocessing import preprocess_obs
from stable_baselines3.common.torch_layers import create_mlp
from stable_baselines3.common.vec_env import VecEnv
from torch import nn

#: OmniSafe PPOLag's ``lagrange_cfgs``.
OMNISAFE_COST_LIMIT = 25.0
OMNISAFE_LAMBDA_INIT = 0.001
OMNISAFE_LAMBDA_LR = 0.035
OMNISAFE_LAMBDA_OPTIMIZER = "Adam"
#: Episodes whose costs give ``J_c`` when no episode ended during the rollout (SB3's window).
EPISODE_WINDOW = 100


def gae(
    rewards: np.ndarray,
    values: np.ndarray,
    episode_starts: np.ndarray,
    last_values: np.ndarray,
    last_dones: np.ndarray,
    gamma: float,
    gae_lambda: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Generalised advantage estimation over a rollout of shape ``(n_steps, n_envs)``.

    ``A_t = delta_t + gamma lambda (1 - done_{t+1}) A_{t+1}``,
    ``delta_t = r_t + gamma (1 - done_{t+1}) V_{t+1} - V_t``, where ``done_{t+1}`` is
    ``episode_starts[t + 1]`` (``last_dones`` after the last step) and ``V_{n_steps}`` is
    ``last_values``. Returns ``(advantages, returns = advantages + values)``; the layout is
    stable-baselines3's ``RolloutBuffer``'s (``episode_starts[t]``: step ``t`` begins an episode).
    """
    rewards = np.asarray(rewards, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    n_steps = rewards.shape[0]
    advantages = np.zeros_like(rewards)
    running = np.zeros_like(rewards[0])
    for t in reversed(range(n_steps)):
        if t == n_steps - 1:
            next_values, next_alive = np.asarray(last_values, float), 1.0 - np.asarray(last_dones, float)
        else:
            next_values, next_alive = values[t + 1], 1.0 - np.asarray(episode_starts[t + 1], float)
        delta = rewards[t] + gamma * next_alive * next_values - values[t]
        running = delta + gamma * gae_lambda * next_alive * running
        advantages[t] = running
    return advantages, advantages + values


class LagrangeMultiplier(nn.Module):
    """``lambda >= 0`` with its own optimiser: one step of ascent on ``lambda (J_c - d)`` per update.

    Args:
        cost_limit: ``d``, the episodic cost the constraint allows.
        init: The initial ``lambda`` (>= 0; OmniSafe's floor of 1e-5 is not applied).
        lr: The optimiser's learning rate.
        optimizer: The name of a ``torch.optim`` optimiser (``"Adam"``, ``"SGD"``, ...).
    """

    def __init__(self, cost_limit: float, init: float, lr: float, optimizer: str = "Adam") -> None:
        super().__init__()
        if not np.isfinite(init) or init < 0.0:
            raise ValueError(f"lagrangian_multiplier_init must be a finite number >= 0, got {init!r}")
        if not np.isfinite(lr) or lr <= 0.0:
            raise ValueError(f"lambda_lr must be a finite number > 0, got {lr!r}")
        if not np.isfinite(cost_limit):
            raise ValueError(f"cost_limit must be finite, got {cost_limit!r}")
        opt_cls = getattr(th.optim, optimizer, None)
        if not (isinstance(opt_cls, type) and issubclass(opt_cls, th.optim.Optimizer)):
            raise ValueError(f"lambda_optimizer {optimizer!r} is not a torch.optim optimiser (e.g. 'Adam', 'SGD')")
        self.cost_limit = float(cost_limit)
        self.value = nn.Parameter(th.tensor(float(init)))
        self.optimizer = opt_cls([self.value], lr=lr)

    def update(self, episode_cost: float) -> float:
        """One ascent step with ``J_c = episode_cost``, then the projection on ``lambda >= 0``; the new ``lambda``."""
        self.optimizer.zero_grad()
        loss = -self.value * (float(episode_cost) - self.cost_limit)
        loss.backward()
        self.optimizer.step()
        with th.no_grad():
            self.value.clamp_(min=0.0)
        return self.value.item()


class CostCritic(nn.Module):
    """``V_c(s)``: an MLP on the flattened, preprocessed observation."""

    def __init__(self, observation_space: spaces.Space, net_arch: list[int], activation_fn: type[nn.Module]) -> None:
        super().__init__()
        if isinstance(observation_space, spaces.Dict):
            raise ValueError("PPO-Lagrangian's cost critic supports Box and Discrete observations, not Dict")
        self.observation_space = observation_space
        obs_dim = int(np.prod(preprocess_obs(th.as_tensor(observation_space.sample())[None], observation_space).shape))
        self.net = nn.Sequential(nn.Flatten(), *create_mlp(obs_dim, 1, net_arch, activation_fn))

    def forward(self, obs: th.Tensor) -> th.Tensor:
        """Cost values, shape ``(batch,)``."""
        return self.net(preprocess_obs(obs, self.observation_space).float()).squeeze(-1)


def _value_arch(net_arch: Any) -> list[int]:
    """The value network's hidden sizes from an SB3 ``net_arch`` (list or ``dict(pi=, vf=)``)."""
    if isinstance(net_arch, dict):
        return list(net_arch.get("vf", []))
    return list(net_arch or [])


class PPOLag(PPO):
    """PPO with a cost critic and a Lagrange multiplier (see the module docstring).

    Takes every :class:`~stable_baselines3.PPO` argument, plus:

    Args:
        cost_limit: ``d`` in ``J_c <= d`` (episodic cost; OmniSafe: 25.0).
        lagrangian_multiplier_init: ``lambda`` at the start (OmniSafe: 0.001).
        lambda_lr: The multiplier's learning rate (OmniSafe: 0.035).
        lambda_optimizer: ``torch.optim`` class name of the multiplier's optimiser (OmniSafe: Adam).
        cost_gamma: Discount of the cost (default: ``gamma``).
        cost_gae_lambda: GAE lambda of the cost advantage (default: ``gae_lambda``).
    """

    def __init__(
        self,
        policy: Any,
        env: Any,
        *,
        cost_limit: float = OMNISAFE_COST_LIMIT,
        lagrangian_multiplier_init: float = OMNISAFE_LAMBDA_INIT,
        lambda_lr: float = OMNISAFE_LAMBDA_LR,
        lambda_optimizer: str = OMNISAFE_LAMBDA_OPTIMIZER,
        cost_gamma: float | None = None,
        cost_gae_lambda: float | None = None,
        **kwargs: Any,
    ) -> None:
        self.cost_limit = float(cost_limit)
        self.lagrangian_multiplier_init = float(lagrangian_multiplier_init)
        self.lambda_lr = float(lambda_lr)
        self.lambda_optimizer = str(lambda_optimizer)
        self.cost_gamma = cost_gamma
        self.cost_gae_lambda = cost_gae_lambda
        super().__init__(policy, env, **kwargs)

    # -- model -----------------------------------------------------------------------------

    def _setup_model(self) -> None:
        super()._setup_model()
        self.cost_gamma = self.gamma if self.cost_gamma is None else float(self.cost_gamma)
        self.cost_gae_lambda = self.gae_lambda if self.cost_gae_lambda is None else float(self.cost_gae_lambda)
        self.lagrange = LagrangeMultiplier(
            self.cost_limit, self.lagrangian_multiplier_init, self.lambda_lr, self.lambda_optimizer
        )
        self.cost_critic = CostCritic(
            self.observation_space, _value_arch(self.policy.net_arch), self.policy.activation_fn
        ).to(self.device)
        self.cost_optimizer = th.optim.Adam(self.cost_critic.parameters(), lr=self.lr_schedule(1.0))
        self._step_costs: list[np.ndarray] = []
        self._running_costs = np.zeros(self.n_envs)
        self._rollout_episode_costs: list[float] = []
        self.cost_advantages = np.zeros((self.n_steps, self.n_envs))
        self.cost_returns = np.zeros((self.n_steps, self.n_envs))
        if not hasattr(self, "lagrange_history"):  # a loaded model keeps its saved history
            self.episode_costs: deque[float] = deque(maxlen=EPISODE_WINDOW)
            self.lagrange_history: list[dict[str, float]] = []

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        state_dicts, tensors = super()._get_torch_save_params()
        return [*state_dicts, "cost_critic", "cost_optimizer", "lagrange", "lagrange.optimizer"], tensors

    @property
    def lagrange_multiplier(self) -> float:
        """The current ``lambda``."""
        return self.lagrange.value.item()

    def cost_values(self, obs: np.ndarray) -> np.ndarray:
        """``V_c`` of a batch of observations (numpy in, numpy out)."""
        with th.no_grad():
            return self.cost_critic(th.as_tensor(obs, device=self.device)).cpu().numpy()

    # -- rollouts --------------------------------------------------------------------------

    def _update_info_buffer(self, infos: list[dict[str, Any]], dones: np.ndarray | None = None) -> None:
        """Called by ``collect_rollouts`` once per vector step: record each env's cost."""
        super()._update_info_buffer(infos, dones)
        if dones is None:  # not a rollout step (SB3 calls it with dones from collect_rollouts)
            return
        costs = np.zeros(len(infos))
        for i, info in enumerate(infos):
            if "cost" not in info:
                raise KeyError(
                    "PPO-Lagrangian needs info['cost'] at every step; the training env's info has none "
                    f"(keys: {sorted(info)})"
                )
            costs[i] = float(info["cost"])
        self._running_costs += costs
        for i, done in enumerate(dones):
            if not done:
                continue
            self._rollout_episode_costs.append(float(self._running_costs[i]))
            self.episode_costs.append(float(self._running_costs[i]))
            self._running_costs[i] = 0.0
            terminal = infos[i].get("terminal_observation")
            if terminal is not None and infos[i].get("TimeLimit.truncated", False):
                costs[i] += self.cost_gamma * float(self.cost_values(np.asarray(terminal)[None])[0])
        self._step_costs.append(costs)

    def collect_rollouts(self, env: VecEnv, callback: Any, rollout_buffer: Any, n_rollout_steps: int) -> bool:
        """PPO's rollout, then the cost advantage and returns of the same steps (:func:`gae`)."""
        self._step_costs = []
        self._rollout_episode_costs = []
        if not super().collect_rollouts(env, callback, rollout_buffer, n_rollout_steps):
            return False
        if len(self._step_costs) != n_rollout_steps:
            raise RuntimeError(
                f"recorded {len(self._step_costs)} cost steps for a rollout of {n_rollout_steps}: "
                "stable-baselines3's collect_rollouts no longer calls _update_info_buffer once per step"
            )
        costs = np.stack(self._step_costs)
        obs = rollout_buffer.observations
        values = self.cost_values(obs.reshape(-1, *obs.shape[2:])).reshape(costs.shape)
        last = self.cost_values(np.asarray(self._last_obs))
        self.cost_advantages, self.cost_returns = gae(
            costs,
            values,
            rollout_buffer.episode_starts,
            last,
            np.asarray(self._last_episode_starts, dtype=float),
            self.cost_gamma,
            self.cost_gae_lambda,
        )
        return True

    # -- updates ---------------------------------------------------------------------------

    def _episode_cost_for_lambda(self) -> float | None:
        """``J_c``: mean cost of the rollout's finished episodes, else of the last 100; None before any."""
        if self._rollout_episode_costs:
            return float(np.mean(self._rollout_episode_costs))
        if self.episode_costs:
            return float(np.mean(self.episode_costs))
        return None

    def combined_advantages(self, reward_advantages: np.ndarray) -> np.ndarray:
        """``(A_r - lambda A_c) / (1 + lambda)`` (``A_r`` standardised, ``A_c`` centred when
        ``normalize_advantage``), shape of the rollout."""
        adv_r = np.asarray(reward_advantages, dtype=np.float64)
        adv_c = np.asarray(self.cost_advantages, dtype=np.float64)
        if self.normalize_advantage:
            adv_r = (adv_r - adv_r.mean()) / (adv_r.std() + 1e-8)
            adv_c = adv_c - adv_c.mean()
        lam = self.lagrange_multiplier
        return ((adv_r - lam * adv_c) / (1.0 + lam)).astype(np.float32)

    def train(self) -> None:
        """Update ``lambda`` on this rollout's ``J_c``, then PPO on the combined advantage, then ``V_c``."""
        episode_cost = self._episode_cost_for_lambda()
        if episode_cost is not None:
            self.lagrange.update(episode_cost)
            self.lagrange_history.append(
                {"timesteps": float(self.num_timesteps), "ep_cost": episode_cost, "lambda": self.lagrange_multiplier}
            )
            self.logger.record("train/ep_cost_for_lambda", episode_cost)
        self.logger.record("train/lagrange_multiplier", self.lagrange_multiplier)
        if self.episode_costs:
            self.logger.record("rollout/ep_cost_mean", float(np.mean(self.episode_costs)))

        self._train_cost_critic()
        self.rollout_buffer.advantages = self.combined_advantages(self.rollout_buffer.advantages)
        normalize, self.normalize_advantage = self.normalize_advantage, False
        try:
            super().train()
        finally:
            self.normalize_advantage = normalize

    def _train_cost_critic(self) -> None:
        """``n_epochs`` of minibatch regression of ``V_c`` on the cost returns (before PPO's update,
        while the rollout buffer still has its ``(n_steps, n_envs, ...)`` layout)."""
        self._update_learning_rate(self.cost_optimizer)
        obs = self.rollout_buffer.observations
        obs = th.as_tensor(obs.reshape(-1, *obs.shape[2:]), device=self.device)
        targets = th.as_tensor(self.cost_returns.reshape(-1), dtype=th.float32, device=self.device)
        losses = []
        n = targets.shape[0]
        for _ in range(self.n_epochs):
            for idx in th.randperm(n, device=self.device).split(self.batch_size):
                loss = nn.functional.mse_loss(self.cost_critic(obs[idx]), targets[idx])
                self.cost_optimizer.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(self.cost_critic.parameters(), self.max_grad_norm)
                self.cost_optimizer.step()
                losses.append(loss.item())
        self.logger.record("train/cost_value_loss", float(np.mean(losses)))


def _full_signature() -> inspect.Signature:
    """PPO's constructor arguments (keyword-only after ``env``) followed by PPOLag's own, so that
    ``inspect.signature(PPOLag)`` lists every accepted argument (the config checks of
    :mod:`training.common` and the run's recorded constructor read it)."""
    ppo = inspect.signature(PPO.__init__).parameters.values()
    own = inspect.signature(PPOLag.__init__).parameters.values()
    head = [p for p in ppo if p.name in ("self", "policy", "env")]
    rest = [p.replace(kind=p.KEYWORD_ONLY) for p in ppo if p.name not in ("self", "policy", "env")]
    extra = [p for p in own if p.kind is p.KEYWORD_ONLY]
    return inspect.Signature([*head, *extra, *rest])


PPOLag.__init__.__signature__ = _full_signature()  # type: ignore[attr-defined]
