"""pyopensot's acceleration tasks over ``wbc.tasks.acceleration`` (see ``wbc.opensot``).

``Cartesian(task_id, model, distal_link, base_link, variable)`` takes ``"world"`` as either
link, as OpenSoT does. With ``"world"`` as the distal link (the world seen from
``base_link``, e.g. OpenSoT's ``Cartesian("base", model, "world", "base_link", x)``) the rows
are those of ``base_link`` in the world, the reference being converted (the pose of the
world in ``base_link`` is the inverse of that of ``base_link`` in the world): the same
fixed point and null space, the rows expressed in world axes instead of ``base_link`` axes;
such a task takes pose references only.
"""

from __future__ import annotations

from typing import Self

import numpy as np
import numpy.typing as npt

import wbc
from wbc.opensot import TaskMethods
from wbc.tasks import acceleration as _native
from wbc.tasks.velocity import homogeneous

__all__ = ["AngularMomentum", "Cartesian", "CoM", "DynamicFeasibility", "Postural"]

_Variable = wbc.AffineHelper | None


class GainMethods:
    """pyopensot's gain methods of the acceleration tasks."""

    def _gains(self) -> _native.AccelerationTask:
        assert isinstance(self, _native.AccelerationTask)
        return self

    def setKp(self, kp: float | npt.ArrayLike) -> None:
        self._gains().set_kp(kp)

    def setKd(self, kd: float | npt.ArrayLike) -> None:
        self._gains().set_kd(kd)

    def setGains(self, kp: float | npt.ArrayLike, kd: float | npt.ArrayLike) -> None:
        self.setKp(kp)
        self.setKd(kd)

    def getKp(self) -> npt.NDArray[np.float64]:
        return self._gains().get_kp()

    def getKd(self) -> npt.NDArray[np.float64]:
        return self._gains().get_kd()


def _inverse(pose: npt.ArrayLike | tuple[npt.ArrayLike, npt.ArrayLike]) -> npt.NDArray[np.float64]:
    """The inverse of a 4x4 pose (or of a ``(position, rotation)`` pair)."""
    h = homogeneous(pose) if isinstance(pose, tuple) else np.asarray(pose, dtype=np.float64)
    out = np.eye(4)
    out[:3, :3] = h[:3, :3].T
    out[:3, 3] = -h[:3, :3].T @ h[:3, 3]
    return out


class Cartesian(TaskMethods, GainMethods, _native.Cartesian):
    """``Cartesian(task_id, model, distal_link, base_link, variable=None)`` (see the module)."""

    _world_distal: bool
    _opensot_links: tuple[str, str]

    def __new__(
        cls, task_id: str, model: wbc.Model, distal_link: str, base_link: str, variable: _Variable = None
    ) -> Self:
        world_distal = distal_link == "world"
        distal, base = (base_link, "world") if world_distal else (distal_link, base_link)
        obj = super().__new__(cls, model, distal, base, variable, name=task_id)
        obj._world_distal = world_distal
        obj._opensot_links = (distal_link, base_link)
        return obj

    def setReference(
        self,
        pose: npt.ArrayLike,
        twist: npt.ArrayLike | None = None,
        acceleration: npt.ArrayLike | None = None,
    ) -> None:
        """The reference pose (4x4, or ``(position, rotation)``), twist and acceleration."""
        if not self._world_distal:
            self.set_reference(pose, twist, acceleration)
            return
        if twist is not None or acceleration is not None:
            raise wbc.InvalidArgumentError(
                f"Cartesian '{self.name}' has 'world' as its distal link: it takes a pose reference only"
            )
        self.set_reference(_inverse(pose))

    def getReference(self) -> npt.NDArray[np.float64]:
        """The reference pose (4x4) of the distal link in the base link."""
        h = homogeneous(self.get_reference())
        return _inverse(h) if self._world_distal else h

    def getActualPose(self) -> npt.NDArray[np.float64]:
        """The pose (4x4) of the distal link in the base link at the last update."""
        h = homogeneous(self.get_actual_pose())
        return _inverse(h) if self._world_distal else h

    def getError(self) -> npt.NDArray[np.float64]:
        return self.get_error()

    def getDistalLink(self) -> str:
        return self._opensot_links[0]

    def getBaseLink(self) -> str:
        return self._opensot_links[1]

    def baseLinkIsWorld(self) -> bool:
        return self._opensot_links[1] == "world"


class CoM(TaskMethods, GainMethods, _native.CoM):
    """``CoM(model, variable=None)``: the centre of mass (world)."""

    def __new__(cls, model: wbc.Model, variable: _Variable = None) -> Self:
        return super().__new__(cls, model, variable)

    def setReference(
        self,
        position: npt.ArrayLike,
        velocity: npt.ArrayLike | None = None,
        acceleration: npt.ArrayLike | None = None,
    ) -> None:
        self.set_reference(position, velocity, acceleration)

    def getReference(self) -> npt.NDArray[np.float64]:
        return self.get_reference()

    def getPosError(self) -> npt.NDArray[np.float64]:
        return self.get_error()


class Postural(TaskMethods, GainMethods, _native.Postural):
    """``Postural(model, variable=None, task_id="Postural")``: every movable joint."""

    def __new__(cls, model: wbc.Model, variable: _Variable = None, task_id: str = "Postural") -> Self:
        return super().__new__(cls, model, variable, name=task_id)

    def setReference(self, q: npt.ArrayLike, dq: npt.ArrayLike | None = None, ddq: npt.ArrayLike | None = None) -> None:
        self.set_reference(q, dq, ddq)

    def getReference(self) -> npt.NDArray[np.float64]:
        return self.get_reference()

    def getError(self) -> npt.NDArray[np.float64]:
        return self.get_error()


class AngularMomentum(TaskMethods, GainMethods, _native.AngularMomentum):
    """``AngularMomentum(model, variable)``: the centroidal angular momentum."""

    def __new__(cls, model: wbc.Model, variable: _Variable = None) -> Self:
        return super().__new__(cls, model, variable)

    def setReference(self, momentum: npt.ArrayLike, rate: npt.ArrayLike | None = None) -> None:
        self.set_reference(momentum, rate)

    def getReference(self) -> npt.NDArray[np.float64]:
        return self.get_reference()


class DynamicFeasibility(_native.DynamicFeasibility):
    """``DynamicFeasibility(task_id, model, qddot, contact_vars, contact_links)``: the
    floating-base rows of the dynamics (a constraint in wbc: ``stack << dynamics``)."""

    def __new__(
        cls,
        task_id: str,
        model: wbc.Model,
        qddot: wbc.AffineHelper,
        contact_vars: list[wbc.AffineHelper],
        contact_links: list[str],
    ) -> Self:
        return super().__new__(cls, model, qddot, contact_vars, contact_links, name=task_id)
