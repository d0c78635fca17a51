"""Disturbances for ``training.evaluate --perturb``: pushes and obstacle shifts of a stated size.

``--perturb KIND`` or ``--perturb KIND=SIZE`` (SIZE in the unit of the kind):

=====================  ==========  ==================================================================
env                    kind        what happens in every evaluation episode
=====================  ==========  ==================================================================
``wbc/PandaReach-v0``  ``push``    a horizontal force of SIZE N (default 20 N) in a random direction
                                   on the hand body (``xfrc_applied``) for :data:`PUSH_POLICY_STEPS`
                                   policy steps (0.2 s at 25 Hz), starting at a policy step uniform in
                                   :data:`PUSH_START_STEPS` (0.4-2.4 s); no controller knows the force
``wbc/PandaReach-v0``  ``obstacles``  after the reset, every obstacle moves by SIZE m (default 0.05 m)
                                   in a random direction (scene, WBC controller, SafetyFilter and
                                   observation follow; the reset's 3 cm clearances no longer hold)
``wbc/G1Stand-v0``     ``push``    the env's own pelvis push with its magnitude fixed to SIZE N
                                   (default 150 N, the env's largest): ``reset(options={"push_force"})``;
                                   0.1 s, random direction, start uniform in 1-8 s
``wbc/Go2Walk-v0``     ``kick``    the env's own trunk kicks with ``max_kick=SIZE`` m/s (default 3.0,
                                   Playground's largest): kicks uniform in [0, SIZE], every 1-3 s
=====================  ==========  ==================================================================

The random draws come from the wrapper's own generator, seeded by the episode's reset seed, so an
evaluation is reproducible and the same seeds give the same disturbances to every policy.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import gymnasium as gym
import numpy as np

from training.common import ConfigError, split_env_id

#: Policy steps of a PandaReach hand push (0.2 s at the env's 25 Hz).
PUSH_POLICY_STEPS = 5
#: First policy step of a PandaReach hand push: uniform in [10, 60) of the 100-step episode.
PUSH_START_STEPS = (10, 60)
#: Kinds per env id and their default size (unit).
KINDS: dict[str, dict[str, tuple[float, str]]] = {
    "wbc/PandaReach-v0": {"push": (20.0, "N"), "obstacles": (0.05, "m")},
    "wbc/G1Stand-v0": {"push": (150.0, "N")},
    "wbc/Go2Walk-v0": {"kick": (3.0, "m/s")},
}
#: Offset of the perturbation generator's seed from the episode seed.
SEED_OFFSET = 7_919


@dataclasses.dataclass(frozen=True)
class Perturbation:
    """One disturbance: its env id, kind and size (in :data:`KINDS`' unit)."""

    env_id: str
    kind: str
    size: float

    @property
    def unit(self) -> str:
        """The unit of ``size``."""
        return KINDS[self.env_id][self.kind][1]

    def describe(self) -> str:
        """A one-line statement of the disturbance, for reports."""
        text = {
            "push": "horizontal force on the hand for 0.2 s"
            if self.env_id == "wbc/PandaReach-v0"
            else "pelvis push for 0.1 s",
            "obstacles": "every obstacle shifted at reset",
            "kick": "trunk kicks uniform in [0, max_kick]",
        }[self.kind]
        return f"{self.kind} {self.size:g} {self.unit} ({text})"

    @property
    def name(self) -> str:
        """A file-name-safe tag, e.g. ``push20``."""
        return f"{self.kind}{self.size:g}".replace(".", "p")

    def env_kwargs(self) -> dict[str, Any]:
        """Keyword arguments the env needs for the perturbation (Go2's ``max_kick``)."""
        return {"max_kick": self.size} if self.kind == "kick" else {}

    def wrap(self, env: gym.Env) -> gym.Env:
        """``env`` with the disturbance (a wrapper; Go2's kicks are an env kwarg and need none)."""
        if self.kind == "kick":
            return env
        if self.kind == "push" and self.env_id == "wbc/G1Stand-v0":
            return _ResetOptions(env, {"push_force": self.size})
        if self.kind == "push":
            return HandPush(env, self.size)
        return ObstacleShift(env, self.size)


def parse_perturbation(spec: str, env_id: str) -> Perturbation:
    """``"push"`` or ``"push=30"`` for ``env_id`` -> :class:`Perturbation`; a ConfigError otherwise."""
    _, name = split_env_id(env_id)
    if name not in KINDS:
        raise ConfigError(f"--perturb supports {', '.join(KINDS)}; run env is {env_id!r}")
    kind, sep, raw = spec.partition("=")
    kind = kind.strip()
    if kind not in KINDS[name]:
        raise ConfigError(f"--perturb {kind!r} is not a disturbance of {name}; choose one of {sorted(KINDS[name])}")
    default, unit = KINDS[name][kind]
    try:
        size = float(raw) if sep else default
    except ValueError as err:
        raise ConfigError(f"--perturb {spec!r}: the size after '=' must be a number ({unit})") from err
    if not np.isfinite(size) or size < 0.0:
        raise ConfigError(f"--perturb {spec!r}: the size must be a finite number >= 0 ({unit})")
    return Perturbation(name, kind, size)


def _episode_rng(seed: int | None) -> np.random.Generator:
    return np.random.default_rng(None if seed is None else seed + SEED_OFFSET)


def _horizontal_direction(rng: np.random.Generator) -> np.ndarray:
    angle = rng.uniform(0.0, 2.0 * np.pi)
    return np.array([np.cos(angle), np.sin(angle), 0.0])


class _ResetOptions(gym.Wrapper):
    """Adds fixed ``options`` to every reset (G1Stand's ``push_force``)."""

    def __init__(self, env: gym.Env, options: dict[str, Any]) -> None:
        super().__init__(env)
        self._options = dict(options)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        return self.env.reset(seed=seed, options={**(options or {}), **self._options})


class HandPush(gym.Wrapper):
    """PandaReach: ``force`` N horizontally on the hand for :data:`PUSH_POLICY_STEPS` policy steps.

    ``info["perturbing"]`` tells whether the push acted during the step.
    """

    def __init__(self, env: gym.Env, force: float) -> None:
        super().__init__(env)
        base = env.unwrapped
        self._data = base.data
        self._body = base.model.body(base.robot.end_effector).id
        self.force = float(force)
        self._start, self._vector, self._step = 0, np.zeros(3), 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        rng = _episode_rng(seed)
        self._start = int(rng.integers(*PUSH_START_STEPS))
        self._vector = self.force * _horizontal_direction(rng)
        self._step = 0
        self._data.xfrc_applied[self._body] = 0.0
        return self.env.reset(seed=seed, options=options)

    def step(self, action: Any) -> tuple[Any, Any, bool, bool, dict[str, Any]]:
        pushing = self._start <= self._step < self._start + PUSH_POLICY_STEPS
        self._data.xfrc_applied[self._body, :3] = self._vector if pushing else 0.0
        try:
            obs, reward, terminated, truncated, info = self.env.step(action)
        finally:
            self._data.xfrc_applied[self._body] = 0.0
        self._step += 1
        return obs, reward, terminated, truncated, {**info, "perturbing": pushing}


class ObstacleShift(gym.Wrapper):
    """PandaReach: after each reset, every obstacle moves by ``distance`` m in a random direction."""

    def __init__(self, env: gym.Env, distance: float) -> None:
        super().__init__(env)
        self.distance = float(distance)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(seed=seed, options=options)
        rng = _episode_rng(seed)
        base = self.env.unwrapped
        shifted = []
        for p0, p1, radius in base.obstacles:
            direction = rng.normal(size=3)
            offset = self.distance * direction / np.linalg.norm(direction)
            shifted.append((p0 + offset, p1 + offset, radius))
        obs = base.set_obstacles(shifted)
        return obs, info
