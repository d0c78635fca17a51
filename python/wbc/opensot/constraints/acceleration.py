"""pyopensot's acceleration constraints over ``wbc.constraints.acceleration`` (see
``wbc.opensot``)."""

from __future__ import annotations

from typing import Self

import numpy as np
import numpy.typing as npt

import wbc
from wbc.constraints import acceleration as _native
from wbc.opensot import ConstraintMethods

__all__ = ["JointLimits", "TorqueLimits", "VelocityLimits"]


def _per_joint(model: wbc.Model, values: float | npt.ArrayLike) -> npt.NDArray[np.float64]:
    """One value per movable joint: a scalar is broadcast; nv values on a floating base lose
    their six base entries (OpenSoT sizes them nv)."""
    joints = len(model.joint_names)
    v = np.asarray(values, dtype=np.float64)
    if v.ndim == 0:
        return np.full(joints, float(v))
    if model.floating_base and v.shape == (model.nv,):
        return v[6:]
    return v


class JointLimits(ConstraintMethods, _native.JointLimits):
    """``JointLimits(model, qddot, qmax, qmin, qddotmax, dt)``: wbc's viability bounds with
    ``q_max = qmax``, ``q_min = qmin`` and the maximum decelerations ``a_max = qddotmax``."""

    def __new__(
        cls,
        model: wbc.Model,
        qddot: wbc.AffineHelper,
        qmax: npt.ArrayLike,
        qmin: npt.ArrayLike,
        qddotmax: float | npt.ArrayLike,
        dt: float,
    ) -> Self:
        return super().__new__(
            cls,
            model,
            dt,
            qddot,
            q_min=_per_joint(model, qmin),
            q_max=_per_joint(model, qmax),
            a_max=_per_joint(model, qddotmax),
        )

    def setJointAccMax(self, qddotmax: npt.ArrayLike) -> None:
        self.set_acceleration_limits(qddotmax)


class VelocityLimits(ConstraintMethods, _native.VelocityLimits):
    """``VelocityLimits(model, qddot, dqmax, dt)``: ``|v + dt qddot| <= dqmax`` (a scalar or one
    value per joint)."""

    _model: wbc.Model

    def __new__(cls, model: wbc.Model, qddot: wbc.AffineHelper, dqmax: float | npt.ArrayLike, dt: float) -> Self:
        obj = super().__new__(cls, model, dt, qddot, v_max=_per_joint(model, dqmax))
        obj._model = model
        return obj

    def setVelocityLimits(self, dqmax: float | npt.ArrayLike) -> None:
        self.set_limits(_per_joint(self._model, dqmax))


class TorqueLimits(ConstraintMethods, _native.TorqueLimits):
    """``TorqueLimits(model, qddot, contact_vars, contact_links, torque_limits)``: the joint
    torques of ``M qddot + h - sum J_i^T f_i`` within ``torque_limits``."""

    _model: wbc.Model

    def __new__(
        cls,
        model: wbc.Model,
        qddot: wbc.AffineHelper,
        contact_vars: list[wbc.AffineHelper],
        contact_links: list[str],
        torque_limits: npt.ArrayLike,
    ) -> Self:
        obj = super().__new__(
            cls, model, qddot, tau_max=_per_joint(model, torque_limits), contacts=contact_links, forces=contact_vars
        )
        obj._model = model
        return obj

    def setTorqueLimits(self, torque_limits: npt.ArrayLike) -> None:
        self.set_limits(_per_joint(self._model, torque_limits))
