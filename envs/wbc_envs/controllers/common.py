"""What the controllers share: the result of a control step and the last-resort fallback."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

import wbc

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


def damping_torque(model: wbc.Model, qvel: FloatArray, rate: float, effort_max: FloatArray) -> FloatArray:
    """The last-resort torque ``g(q) - rate * diag(M) v`` on the actuated joints (the last
    ``effort_max.size`` dofs; a floating base's six are not actuated), clipped to the effort
    limits, never NaN (non-finite entries are 0). The model holds the current state."""
    n = effort_max.size
    inertia = np.diag(model.mass_matrix())[-n:]
    torque = model.gravity_forces()[-n:] - rate * inertia * np.asarray(qvel)[-n:]
    torque = np.where(np.isfinite(torque), torque, 0.0)
    return np.clip(torque, -effort_max, effort_max)
