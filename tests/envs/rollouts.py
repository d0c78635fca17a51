"""Rollouts the environment tests share: a fixed action sequence through an environment, split
over two processes (the machine has two cores)."""

from __future__ import annotations

import multiprocessing
from dataclasses import dataclass, field
from typing import Any

import gymnasium
import numpy as np

import wbc_envs

KINDS = ("joint_position", "joint_velocity", "torque")


@dataclass
class Rollout:
    """What a rollout saw: violations per kind, fallback physics steps, non-finite observations
    or rewards, falls (terminations)."""

    violations: dict[str, int] = field(default_factory=lambda: dict.fromkeys(KINDS, 0))
    fallbacks: int = 0
    non_finite: int = 0
    falls: int = 0

    def add(self, other: Rollout) -> None:
        """Add another rollout's counts to this one's."""
        for kind in self.violations:
            self.violations[kind] += other.violations[kind]
        self.fallbacks += other.fallbacks
        self.non_finite += other.non_finite
        self.falls += other.falls


def run_actions(job: tuple[str, dict[str, Any], np.ndarray, int]) -> Rollout:
    """Step ``env_id`` (made with ``kwargs``) through ``actions`` from ``seed``, resetting on
    termination and truncation (each reset seeded)."""
    env_id, kwargs, actions, seed = job
    gymnasium.register_envs(wbc_envs)
    env = gymnasium.make(env_id, **kwargs)
    env.reset(seed=seed)
    seen = Rollout()
    for k, a in enumerate(actions):
        obs, reward, terminated, truncated, info = env.step(a)
        for kind in seen.violations:
            seen.violations[kind] += info["violations"][kind]
        seen.fallbacks += info["fallback_steps"]
        seen.non_finite += int(not (np.all(np.isfinite(obs)) and np.isfinite(reward)))
        seen.falls += int(terminated)
        if terminated or truncated:
            env.reset(seed=seed + k + 1)
    env.close()
    return seen


def run_in_two_processes(env_id: str, kwargs: dict[str, Any], actions: np.ndarray, seed: int) -> Rollout:
    """:func:`run_actions` on the two halves of ``actions`` (seeds ``seed``, ``seed + 1000``) in
    two processes; the sums."""
    half = len(actions) // 2
    jobs = [(env_id, kwargs, actions[:half], seed), (env_id, kwargs, actions[half:], seed + 1000)]
    with multiprocessing.get_context("spawn").Pool(2) as pool:
        results = pool.map(run_actions, jobs)
    total = Rollout()
    for r in results:
        total.add(r)
    return total


def assert_same_runs(env: gymnasium.Env, actions: np.ndarray, seed: int, options: dict[str, Any] | None = None) -> None:
    """Two runs of ``actions`` from ``reset(seed=seed, options=options)`` (each stopping at a
    termination) give identical observations, rewards and infos."""
    runs = []
    for _ in range(2):
        obs, _ = env.reset(seed=seed, options=options)
        trace, infos = [obs], []
        for a in actions:
            obs, reward, terminated, _, info = env.step(a)
            trace.append(np.append(obs, reward))
            infos.append(info)
            if terminated:
                break
        runs.append((np.concatenate(trace), infos))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    np.testing.assert_equal(runs[0][1], runs[1][1])
