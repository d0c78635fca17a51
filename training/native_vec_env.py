"""The native vector env for stable-baselines3: its envs stepped by a pool of threads of one process.

``python -m training.train --vec-env native`` builds it with SB3's ``make_vec_env`` (so each env
has its ``Monitor``, as with ``dummy`` and ``subproc``), and ``VecNormalize`` goes on top as usual::

    from stable_baselines3.common.env_util import make_vec_env
    venv = make_vec_env(factory, n_envs=4, vec_env_cls=NativeVecEnv, vec_env_kwargs={"num_threads": 2})

:class:`NativeVecEnv` is SB3's :class:`~stable_baselines3.common.vec_env.DummyVecEnv` (the same
``reset`` returning the observations only, ``seed``, ``get_attr``/``set_attr``/``env_method``/
``env_is_wrapped``, ``render``) whose ``step_wait`` steps the envs in a
:class:`wbc_envs.core.pool.ChunkPool`, each thread one contiguous chunk of envs, with SB3's
autoreset in the same step: ``infos[i]["terminal_observation"]`` holds the last observation of
an episode that ended, ``infos[i]["TimeLimit.truncated"]`` whether it was cut by the time limit.
The threads run at the same time where the GIL is released (MuJoCo's ``mj_step``, the ``wbc``
calls), so the speed-up over ``dummy`` is what those calls take of a step.
"""

from __future__ import annotations

from collections.abc import Callable
from copy import deepcopy

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import DummyVecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvStepReturn

from wbc_envs.core.pool import ChunkPool
from wbc_envs.core.vector import check_render_mode

__all__ = ["NativeVecEnv"]


class NativeVecEnv(DummyVecEnv):
    """:class:`~stable_baselines3.common.vec_env.DummyVecEnv` whose steps run in ``num_threads``
    threads (the calling thread included; default one per core, at most one per env)."""

    def __init__(self, env_fns: list[Callable[[], gym.Env]], num_threads: int | None = None) -> None:
        self._pool = ChunkPool(len(env_fns), num_threads)
        try:
            super().__init__(env_fns)
        except BaseException:
            self._pool.close()
            raise
        try:
            check_render_mode(self.render_mode, self._pool.num_threads)
        except ValueError:
            self.close()
            raise

    @property
    def num_threads(self) -> int:
        """The threads that step the envs, the calling thread included."""
        return self._pool.num_threads

    def step_wait(self) -> VecEnvStepReturn:
        """Step every env in the threads (resetting those whose episode ended); batch the results."""
        self._pool.map(self._step_env)
        return self._obs_from_buf(), np.copy(self.buf_rews), np.copy(self.buf_dones), deepcopy(self.buf_infos)

    def _step_env(self, i: int) -> None:
        """Env ``i``'s part of :meth:`step_wait` (in a pool thread)."""
        env = self.envs[i]
        obs, self.buf_rews[i], terminated, truncated, info = env.step(self.actions[i])
        self.buf_dones[i] = terminated or truncated
        info["TimeLimit.truncated"] = truncated and not terminated
        if self.buf_dones[i]:
            info["terminal_observation"] = obs
            obs, self.reset_infos[i] = env.reset()
        self.buf_infos[i] = info
        self._save_obs(i, obs)

    def close(self) -> None:
        """Stop the threads and close the envs."""
        self._pool.close()
        super().close()
