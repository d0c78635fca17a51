"""A tiny reaching environment that stands in for the WBC environments in the training tests.

It has what the training scripts read from a WBC environment: an ``action_mode`` keyword
(``"wbc"`` or ``"torque"``), and ``info["cost"]``, ``info["is_success"]``,
``info["violations"]`` (one entry per constraint kind) and ``info["fallback"]`` at every step,
plus ``unwrapped.wbc_timing`` (the solve times in µs of the last step's physics steps, zeros
in torque mode), as ``wbc_envs`` does. Importing this module
registers it as ``wbc_test/ToyReach-v0``; other processes (subprocesses, Ray workers) reach it
as ``test_training_env:wbc_test/ToyReach-v0`` with ``tests/`` on ``PYTHONPATH``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
import yaml
from gymnasium.utils.env_checker import check_env

TOY_ID = "wbc_test/ToyReach-v0"
TOY_MODULE_ID = f"test_training_env:{TOY_ID}"


class ToyReachEnv(gym.Env[np.ndarray, np.ndarray]):
    """A point in the plane that should reach a target; leaving the unit box costs 1.

    ``action_mode="wbc"`` moves the point by the action (a safe, kinematic interface: the
    position is clipped to the box, so the cost stays zero); ``action_mode="torque"`` treats the
    action as an acceleration, so the point can overshoot and leave the box.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, action_mode: str = "wbc", render_mode: str | None = None) -> None:
        if action_mode not in ("wbc", "torque"):
            raise ValueError(f"action_mode must be 'wbc' or 'torque', got {action_mode!r}")
        self.action_mode = action_mode
        self.render_mode = render_mode
        self.observation_space = gym.spaces.Box(-2.0, 2.0, shape=(6,), dtype=np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self._pos = np.zeros(2)
        self._vel = np.zeros(2)
        self._target = np.zeros(2)
        self.wbc_timing = np.zeros(2)

    def _obs(self) -> np.ndarray:
        obs = np.concatenate([self._pos, self._vel, self._target - self._pos])
        return np.clip(obs, -2.0, 2.0).astype(np.float32)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self._pos = self.np_random.uniform(-0.5, 0.5, size=2)
        self._vel = np.zeros(2)
        self._target = self.np_random.uniform(-0.8, 0.8, size=2)
        self.wbc_timing = np.zeros(2)
        return self._obs(), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        if self.action_mode == "wbc":
            self._vel = 0.2 * a
            self._pos = np.clip(self._pos + self._vel, -1.0, 1.0)
            fallback = bool(np.all(np.abs(a) > 0.999))
            self.wbc_timing = 10.0 + np.array([1.0, 2.0]) * float(np.abs(a).sum())
        else:
            self._vel = np.clip(self._vel + 0.1 * a, -0.5, 0.5)
            self._pos = self._pos + self._vel
            fallback = False
            self.wbc_timing = np.zeros(2)
        dist = float(np.linalg.norm(self._target - self._pos))
        outside = bool(np.any(np.abs(self._pos) > 1.0))
        fast = bool(np.linalg.norm(self._vel) > 0.45)
        info = {
            "cost": 1.0 if (outside or fast) else 0.0,
            "is_success": dist < 0.1,
            "violations": {"position": int(outside), "velocity": int(fast)},
            "fallback": fallback,
        }
        return self._obs(), -dist, False, False, info

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array":
            return None
        img = np.full((64, 64, 3), 255, dtype=np.uint8)
        for point, colour in ((self._target, (0, 160, 0)), (self._pos, (200, 0, 0))):
            px = np.clip(((point + 1.0) * 31.5).astype(int), 0, 61)
            img[px[1] : px[1] + 3, px[0] : px[0] + 3] = colour
        return img


#: Small networks and buffers, so that a few hundred steps take a few seconds.
TINY: dict[str, dict[str, Any]] = {
    "sac": {"learning_starts": 50, "batch_size": 32, "buffer_size": 2000, "policy_kwargs": {"net_arch": [16, 16]}},
    "td3": {
        "learning_starts": 50,
        "batch_size": 32,
        "buffer_size": 2000,
        "action_noise": {"type": "normal", "sigma": 0.1},
        "policy_kwargs": {"net_arch": [16, 16]},
    },
    "ppo": {"n_steps": 64, "batch_size": 32, "n_epochs": 2, "policy_kwargs": {"net_arch": [16, 16]}},
}
TINY_COMMON = {"eval_freq": 100, "n_eval_episodes": 2, "checkpoint_freq": 100}


def tiny_config(folder: Path, algo: str, **extra: Any) -> Path:
    """A config file (for ``--config``) whose ``default`` entry is the tiny config of ``algo``."""
    path = folder / f"tiny_{algo}.yaml"
    path.write_text(yaml.safe_dump({"default": {**TINY[algo], **TINY_COMMON, **extra}}))
    return path


if TOY_ID not in gym.registry:
    gym.register(TOY_ID, entry_point=ToyReachEnv, max_episode_steps=40)


def test_toy_env_passes_check_env() -> None:
    for mode in ("wbc", "torque"):
        check_env(gym.make(TOY_ID, action_mode=mode).unwrapped, skip_render_check=True)
