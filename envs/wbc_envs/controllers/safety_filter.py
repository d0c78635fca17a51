"""The safety filter: the torque closest to a commanded one under the WBC stack's constraints.

Every physics step, with ``x = qddot`` and the torque ``tau = M qddot + h`` (fixed base)::

    min |M qddot + h - tau_cmd|^2        (= |tau - tau_cmd|^2; one GenericTask, A = M, b = tau_cmd - h)
    s.t. joint limits (viability) << velocity limits << torque limits << collision avoidance

solved by ``wbc.iHQP`` (one level), then ``tau = wbc.computed_torque(model, qddot)``. The
constraints are those of the reaching controller, built by the same code
(:class:`wbc_envs.controllers.reach.ConstrainedArmController`: the same capsules, obstacle
slots, floor and self pairs, influence and safety distances, braking accelerations), and so is
the fallback chain when the QP fails (Clarabel, the slack-relaxed QP with this task as its
cost, damping + gravity compensation), reported in :class:`ControlResult`.

The regularisation is 0 (``M^T M`` is positive definite, so the QP is strictly convex without
it): a command that violates nothing comes back unchanged to round-off (~1e-13 N m measured),
not biased by ``eps (M^2 + eps)^-1 tau`` (1e-5 N m at the default 1e-9).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

import wbc
from wbc.tasks import GenericTask
from wbc_envs.controllers.common import ControlResult
from wbc_envs.controllers.reach import ConstrainedArmController

FloatArray = npt.NDArray[np.float64]


class TorqueFilter(ConstrainedArmController):
    """The torque closest to a command under joint, velocity, torque and collision limits.

    Args (those of :class:`ConstrainedArmController`):
        model: The arm's ``wbc.Model`` (its state is set at each call).
        robot: The robot (capsules, self pairs, floor links).
        dt: The physics time step (s) the discrete-time limits are written for.
        n_obstacles: Obstacle slots of the collision constraint.
        backend: The QP back-end (``"active_set"`` or ``"clarabel"``).
        params: The constraints' tuning, as the reaching controller's (``ControllerParams()``);
            its ``eps_regularisation`` is not used (see the module docstring).
    """

    def _build_stack(self) -> wbc.AutoStack:
        self.eps_regularisation = 0.0
        n = self.model.nv
        self.task = GenericTask(np.eye(n), np.zeros(n), name="torque_command")
        self._command = np.zeros(n)
        return self._constrained(self.task)

    def reset(self, obstacles: Sequence[tuple[FloatArray, FloatArray, float]]) -> None:
        """Start an episode: the obstacles (capsules ``(p0, p1, radius)``, world), fresh solvers."""
        self.set_obstacles(obstacles)
        self.restart()

    def filter(self, qpos: FloatArray, qvel: FloatArray, torque: FloatArray) -> ControlResult:
        """The torque closest to ``torque`` that keeps every constraint at ``(qpos, qvel)``.

        ``ValueError`` for a torque of the wrong size or with non-finite entries."""
        command = np.asarray(torque, dtype=float)
        if command.shape != self._command.shape:
            raise ValueError(f"torque of shape {command.shape}, expected {self._command.shape}")
        if not np.all(np.isfinite(command)):
            raise ValueError(f"torque entries {np.flatnonzero(~np.isfinite(command)).tolist()} are not finite")
        self._command = command
        return self.compute(qpos, qvel)

    def _before_update(self) -> None:
        model = self.model
        self.task.set_A_b(model.mass_matrix(), self._command - model.bias_forces())

    def _relaxation_tasks(self) -> Sequence[tuple[wbc.Task, float]]:
        return ((self.task, 1.0),)
