"""The native vector env: N environments of one process stepped by a pool of threads.

::

    import gymnasium
    import wbc_envs

    envs = gymnasium.make_vec("wbc/PandaReach-v0", num_envs=4, vectorization_mode="vector_entry_point")
    envs = gymnasium.make_vec("wbc/G1Stand-v0", 8, vectorization_mode="vector_entry_point",
                              num_threads=2, autoreset_mode="SameStep", action_mode="torque")

:class:`ThreadVectorEnv` is gymnasium's :class:`~gymnasium.vector.SyncVectorEnv` (the same
construction, ``reset``, ``render``, ``call``/``get_attr``/``set_attr``, the same
observations, rewards, terminations, truncations and ``info`` dict-of-arrays with ``_key``
masks, and the same three autoreset modes) whose ``step`` steps the envs in a
:class:`~wbc_envs.core.pool.ChunkPool`: each thread steps one contiguous chunk of envs, the
autoreset included; the infos are then gathered in env order in the calling thread.
``reset`` stays sequential (it is rare; autoresets happen inside ``step``). Each env owns its
random generator, so the results do not depend on how the threads interleave. ``step`` keeps its
state in ``SyncVectorEnv``'s own arrays (``_env_obs``, ``_rewards``, ``_terminations``,
``_truncations``, ``_autoreset_envs``), so that the inherited ``reset`` sees it: after a
gymnasium upgrade, ``tests/envs/test_vector_env.py`` (exact equality with ``SyncVectorEnv``)
says whether they still mean the same.

Each registered env id has a ``vector_entry_point`` here (:func:`make_panda_reach`, ...): a
``module:name`` string in the registry keeps the env spec JSON-serialisable.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from copy import deepcopy
from typing import Any

import gymnasium
import numpy as np
from gymnasium import Env
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from gymnasium.vector.utils import concatenate, iterate

from wbc_envs.core.pool import ChunkPool

__all__ = [
    "ThreadVectorEnv",
    "check_render_mode",
    "make_g1_stand",
    "make_go2_walk",
    "make_panda_reach",
    "make_vector_env",
]


class ThreadVectorEnv(SyncVectorEnv):
    """:class:`~gymnasium.vector.SyncVectorEnv` whose ``step`` runs in ``num_threads`` threads.

    ``num_threads`` counts the calling thread; it defaults to one per core and is capped at
    the number of envs. ``close()`` closes the envs and stops the threads.
    """

    def __init__(
        self,
        env_fns: Sequence[Callable[[], Env]],
        *,
        num_threads: int | None = None,
        copy: bool = True,
        observation_mode: str | tuple[gymnasium.Space, gymnasium.Space] = "same",
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
    ) -> None:
        self._pool = ChunkPool(len(env_fns), num_threads)
        try:
            super().__init__(env_fns, copy=copy, observation_mode=observation_mode, autoreset_mode=autoreset_mode)
            check_render_mode(self.render_mode, self._pool.num_threads)
        except BaseException:
            self.close()
            raise
        self._actions: list[Any] = []
        self._env_infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        #: Per env, ``{"final_obs": ..., "final_info": ...}`` of an episode that ended in this
        #: step (SAME_STEP autoreset), else None.
        self._finals: list[dict[str, Any] | None] = [None] * self.num_envs

    @property
    def num_threads(self) -> int:
        """The threads that step the envs, the calling thread included."""
        return self._pool.num_threads

    def step(self, actions: Any) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every env (or autoreset it, by the autoreset mode) in the threads; batch the results."""
        expected = self.action_space.shape
        if expected is not None and np.shape(actions) != expected:
            raise ValueError(
                f"actions of shape {np.shape(actions)}, expected {expected} "
                f"(num_envs {self.num_envs} x the single action shape {self.single_action_space.shape})"
            )
        if self.autoreset_mode == AutoresetMode.DISABLED and self._autoreset_envs.any():
            ended = np.flatnonzero(self._autoreset_envs).tolist()
            raise RuntimeError(
                f"envs {ended} ended in the last step and autoreset_mode is DISABLED: reset them "
                "first, e.g. reset(options={'reset_mask': mask})"
            )
        self._actions = list(iterate(self.action_space, actions))
        if len(self._actions) != self.num_envs:
            raise ValueError(f"{len(self._actions)} actions for {self.num_envs} envs")
        self._pool.map(self._step_env)

        infos: dict[str, Any] = {}
        for i, (final, env_info) in enumerate(zip(self._finals, self._env_infos, strict=True)):
            if final is not None:
                infos = self._add_info(infos, final, i)
            infos = self._add_info(infos, env_info, i)
        self._observations = concatenate(self.single_observation_space, self._env_obs, self._observations)
        self._autoreset_envs = np.logical_or(self._terminations, self._truncations)
        return (
            deepcopy(self._observations) if self.copy else self._observations,
            np.copy(self._rewards),
            np.copy(self._terminations),
            np.copy(self._truncations),
            infos,
        )

    def _step_env(self, i: int) -> None:
        """Env ``i``'s part of :meth:`step` (in a pool thread): its step or autoreset."""
        env = self.envs[i]
        self._finals[i] = None
        if self.autoreset_mode == AutoresetMode.NEXT_STEP and self._autoreset_envs[i]:
            self._env_obs[i], self._env_infos[i] = env.reset()
            self._rewards[i] = 0.0
            self._terminations[i] = False
            self._truncations[i] = False
            return
        obs, self._rewards[i], self._terminations[i], self._truncations[i], info = env.step(self._actions[i])
        if self.autoreset_mode == AutoresetMode.SAME_STEP and (self._terminations[i] or self._truncations[i]):
            self._finals[i] = {"final_obs": obs, "final_info": info}
            obs, info = env.reset()
        self._env_obs[i], self._env_infos[i] = obs, info

    def close_extras(self, **kwargs: Any) -> None:
        """Close the envs and stop the threads."""
        if hasattr(self, "_pool"):
            self._pool.close()
        super().close_extras(**kwargs)

    def __repr__(self) -> str:
        name = f"{self.spec.id}, " if self.spec is not None else ""
        return f"ThreadVectorEnv({name}num_envs={self.num_envs}, num_threads={self.num_threads})"


def check_render_mode(render_mode: str | None, num_threads: int) -> None:
    """``ValueError`` for ``render_mode="human"`` with more than one thread: such envs draw their
    window inside ``step``, which then runs in the pool's threads, and a window (GLFW) belongs to
    the thread that opened it."""
    if render_mode == "human" and num_threads > 1:
        raise ValueError(
            f'render_mode="human" draws a window inside step(), which would run in {num_threads} threads; '
            'use num_threads=1, or render_mode="rgb_array" and render() from the calling thread'
        )


def make_vector_env(
    env_id: str,
    num_envs: int,
    *,
    num_threads: int | None = 1,
    autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
    **env_kwargs: Any,
) -> ThreadVectorEnv:
    """``num_envs`` envs of ``gymnasium.make(env_id, **env_kwargs)`` in a :class:`ThreadVectorEnv`.

    ``env_kwargs`` may include ``max_episode_steps`` (``gymnasium.make_vec`` passes the
    registered one) and ``render_mode``. ``num_threads`` is 1 unless given (``None``: one per
    core): measured on 2 cores (2026-12-20, ``bench/vector_throughput.py``, docs/vector_env.md),
    two threads stepped PandaReach at 0.65x and G1Stand at 1.06x the env steps/s of one env,
    since about half of a step is Python holding the GIL, while subprocesses
    (``vectorization_mode="async"``, SB3's ``SubprocVecEnv``) gave 0.9x and 1.6x; as
    ``gymnasium.make_vec(id, N)`` without a mode comes here, its default must not be the slower.
    """
    if num_envs < 1:
        raise ValueError(f"num_envs must be >= 1, got {num_envs}")
    make = functools.partial(gymnasium.make, env_id, **env_kwargs)
    return ThreadVectorEnv([make] * num_envs, num_threads=num_threads, autoreset_mode=autoreset_mode)


#: The ``vector_entry_point`` of each registered env id (``wbc_envs/__init__.py``).
make_panda_reach = functools.partial(make_vector_env, "wbc/PandaReach-v0")
make_g1_stand = functools.partial(make_vector_env, "wbc/G1Stand-v0")
make_go2_walk = functools.partial(make_vector_env, "wbc/Go2Walk-v0")
