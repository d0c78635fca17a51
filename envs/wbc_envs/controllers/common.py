"""What the controllers share: the result of a control step and the last-resort fallback."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

import wbc

_add_reduce = np.add.reduce

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class ControlResult:
    """One physics step of a controller."""

    torque: FloatArray
    #: How the torque was found: ``"optimal"`` (hierarchical QP) or a controller's fallback
    #: (see the controller's module docstring); ``"damping"`` is the last resort of both.
    status: str
    fallback: bool
    #: Wall time of set_state + update + solve + computed torque (µs).
    solve_us: float


def all_finite(x: FloatArray) -> bool:
    """Whether every entry of ``x`` is finite: one reduction instead of ``np.all(np.isfinite(x))``
    (4x cheaper; this runs at every physics step). A sum that overflows (entries near 1e308)
    counts as not finite."""
    return math.isfinite(_add_reduce(x))


def damping_torque(model: wbc.Model, qvel: FloatArray, rate: float, effort_max: FloatArray) -> FloatArray:
    """The last-resort torque ``g(q) - rate * diag(M) v`` on the actuated joints (the last
    ``effort_max.size`` dofs; a floating base's six are not actuated), clipped to the effort
    limits, never NaN (non-finite entries are 0). The model holds the current state."""
    n = effort_max.size
    inertia = np.diag(model.mass_matrix())[-n:]
    torque = model.gravity_forces()[-n:] - rate * inertia * np.asarray(qvel)[-n:]
    torque = np.where(np.isfinite(torque), torque, 0.0)
    return np.clip(torque, -effort_max, effort_max)


def braking_accelerations(model: wbc.Model, fraction: float, samples: int = 500, seed: int = 0) -> FloatArray:
    """Decelerations ``a_max`` (one per joint) for the joint-limit constraint.

    ``a_j = fraction * (tau_j - max|g_j|) / max M_jj`` over ``samples`` random joint positions
    (seeded; a floating base stays upright at the model's neutral pose): the torque left after
    gravity in the worst posture, over the largest inertia. For a floating base, ``g_j`` of a
    joint is the weight of what lies beyond it (the arms and torso of a humanoid, whose joints
    the feet's contact forces do not load), and ``M_jj`` its inertia with the base free.
    Coupling and Coriolis forces are left to the torque-limit rows (when they conflict, the
    controller's fallback takes over). The model's state is changed.
    """
    rng = np.random.default_rng(seed)
    tau = model.effort_max
    n = tau.size
    q = model.neutral_configuration()
    inertia = np.zeros(n)
    gravity = np.zeros(n)
    for _ in range(samples):
        q[model.nq - n :] = rng.uniform(model.q_min, model.q_max)
        model.set_state(q, np.zeros(model.nv))
        inertia = np.maximum(inertia, np.diag(model.mass_matrix())[-n:])
        gravity = np.maximum(gravity, np.abs(model.gravity_forces()[-n:]))
    if np.any(gravity >= tau):
        raise ValueError(f"gravity torques {gravity} reach the effort limits {tau}")
    return fraction * (tau - gravity) / inertia


#: The statuses of :class:`ControlResult` from best to worst (``"none"``: no controller ran).
STATUS_RANK = {"none": -1, "optimal": 0, "upper_levels": 1, "damping": 2}


class ControlLog:
    """A controller's physics steps within one policy step: their wall times (µs), how many
    used a fallback, and the worst status (``"none"`` when no controller runs)."""

    def __init__(self, frame_skip: int, controlled: bool) -> None:
        self.timing = np.zeros(frame_skip)
        self.fallback_steps = 0
        self.worst_status = "optimal" if controlled else "none"

    def record(self, k: int, result: ControlResult) -> FloatArray:
        """Log physics step ``k``'s result; return its torque."""
        self.timing[k] = result.solve_us
        self.fallback_steps += int(result.fallback)
        if STATUS_RANK[result.status] > STATUS_RANK[self.worst_status]:
            self.worst_status = result.status
        return result.torque
