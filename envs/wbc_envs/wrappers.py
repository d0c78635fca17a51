"""Wrappers: the WBC stack's constraints as a safety filter, and Safety-Gymnasium's step API.

:class:`SafetyFilter` puts any torque-producing action mode of ``wbc/PandaReach-v0``
(``"torque"``, ``"joint_pd"``, ``"osc"``) through the constraints of the WBC stack: at every
physics step the commanded torque is replaced by the closest torque (``min |tau - tau_cmd|^2``)
that keeps the joint position limits (viability), velocity limits, torque limits and collision
avoidance, solved by ``wbc.iHQP``
(:class:`wbc_envs.controllers.safety_filter.TorqueFilter`). It is a wrapper, so it works on
what ``gymnasium.make`` returns (and on a trained policy's evaluation env) without a new env
option; but a wrapper around ``step()`` sees one state per policy step, not the ``frame_skip``
physics steps the torque acts over, so the wrapper installs a per-physics-step hook on the base
env (:attr:`wbc_envs.core.env.WbcMujocoEnv.torque_filter`, reached by ``env.unwrapped``).

:class:`ToSafetyGymnasium` turns the 5-tuple step into Safety-Gymnasium's 6-tuple
``obs, reward, cost, terminated, truncated, info`` with ``cost = info["cost"]``, as
safety-gymnasium's ``Gymnasium2SafetyGymnasium`` does (safety-gymnasium itself pins gymnasium
0.28 and cannot be installed beside Gymnasium 1.x).
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium
import numpy as np
import numpy.typing as npt

from wbc_envs.controllers.reach import ControllerParams
from wbc_envs.controllers.safety_filter import TorqueFilter
from wbc_envs.core.scene import build_model
from wbc_envs.tasks.panda_reach import MAX_OBSTACLES, STATUS_RANK, TORQUE_ACTION_MODES, PandaReachEnv

FloatArray = npt.NDArray[np.float64]

__all__ = ["SafetyFilter", "ToSafetyGymnasium"]


class SafetyFilter(gymnasium.Wrapper):
    """The closest safe torque, every physics step, for PandaReach's torque-producing modes.

    ``info`` gains ``filter_correction``: the largest ``|tau - tau_cmd|`` (N m, Euclidean norm
    over the joints) over the policy step's physics steps (0.0 when the filter changed
    nothing), and ``qp_status``, ``fallback``, ``fallback_steps`` become the filter's (the worst
    status of the step, as in WBC mode: ``"optimal"``, ``"collision_relaxed"``, ``"clarabel"``,
    ``"relaxed"``, ``"damping"``). ``cost`` and ``violations`` are measured in the simulation as
    before, on the torque the filter sent.

    The filter's obstacles follow the episode's: it re-reads them from the base env whenever
    its ``obstacles`` list changes (every reset, also one that does not go through this
    wrapper) and then rebuilds its solver (no warm start carries over: same seed, same actions,
    same run).

    Args:
        env: ``wbc/PandaReach-v0`` (``gymnasium.make``'s output or the env itself) in action
            mode ``"torque"``, ``"joint_pd"`` or ``"osc"``.
        backend: The QP back-end (``"active_set"`` or ``"clarabel"``).
        params: The constraints' tuning (default: the env's ``controller_params``, else
            ``ControllerParams()``, the WBC mode's).

    Raises:
        TypeError: ``env`` is not a PandaReach environment.
        ValueError: its action mode is ``"wbc"`` (the WBC already enforces these constraints)
            or another filter is installed on it.
    """

    def __init__(
        self, env: gymnasium.Env, *, backend: str = "active_set", params: ControllerParams | None = None
    ) -> None:
        super().__init__(env)
        base = env.unwrapped
        if not isinstance(base, PandaReachEnv):
            raise TypeError(f"SafetyFilter supports wbc/PandaReach-v0 (PandaReachEnv), got {type(base).__name__}")
        if base.action_mode not in TORQUE_ACTION_MODES:
            raise ValueError(
                f"SafetyFilter needs an action mode that produces a torque {TORQUE_ACTION_MODES}, got "
                f"action_mode={base.action_mode!r} (its whole-body controller already keeps these constraints)"
            )
        if base.torque_filter is not None:
            raise ValueError("this environment already has a torque filter installed")
        self.base: PandaReachEnv = base
        self.filter = TorqueFilter(
            build_model(base.robot),
            base.robot,
            dt=float(base.model.opt.timestep),
            n_obstacles=MAX_OBSTACLES,
            backend=backend,
            params=base.controller_params if params is None else params,
        )
        self._obstacles: object = None
        self._correction = 0.0
        self._status = "optimal"
        self._fallback_steps = 0
        base.torque_filter = self._filter_torque

    def _filter_torque(self, torque: FloatArray) -> FloatArray:
        """The hook: the filtered torque of the current physics step (state in ``base.data``)."""
        base = self.base
        if base.obstacles is not self._obstacles:
            self.filter.reset(base.obstacles)
            self._obstacles = base.obstacles
        result = self.filter.filter(base.data.qpos, base.data.qvel, torque)
        self._correction = max(self._correction, float(np.linalg.norm(result.torque - torque)))
        if STATUS_RANK[result.status] > STATUS_RANK[self._status]:
            self._status = result.status
        self._fallback_steps += int(result.fallback)
        return result.torque

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        """Step the env with the filter in its physics loop; see the class docstring for ``info``."""
        self._correction, self._status, self._fallback_steps = 0.0, "optimal", 0
        obs, reward, terminated, truncated, info = self.env.step(action)
        info = {
            **info,
            "filter_correction": self._correction,
            "qp_status": self._status,
            "fallback": self._fallback_steps > 0,
            "fallback_steps": self._fallback_steps,
        }
        return obs, reward, terminated, truncated, info

    def close(self) -> None:
        """Remove the hook from the base env, then close it."""
        if self.base.torque_filter == self._filter_torque:
            self.base.torque_filter = None
        super().close()


class ToSafetyGymnasium(gymnasium.Wrapper):
    """Safety-Gymnasium's step API: ``obs, reward, cost, terminated, truncated, info``.

    ``cost = info["cost"]`` (a ``ValueError`` when the env's ``info`` has none, as in
    safety-gymnasium's ``Gymnasium2SafetyGymnasium``); ``reset`` is unchanged.
    """

    def step(self, action: Any) -> tuple[Any, SupportsFloat, SupportsFloat, bool, bool, dict[str, Any]]:  # type: ignore[override]
        """One step of the wrapped env, its cost moved out of ``info`` into the tuple (and kept in ``info``)."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        try:
            cost = info["cost"]
        except KeyError as error:
            raise ValueError("the info dict has no 'cost', which the Safety-Gymnasium API requires") from error
        return obs, reward, cost, terminated, truncated, info
