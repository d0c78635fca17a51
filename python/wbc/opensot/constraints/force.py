"""pyopensot's force constraints over ``wbc.constraints.force`` (see ``wbc.opensot``)."""

from __future__ import annotations

from typing import Self

import numpy as np
import numpy.typing as npt

import wbc
from wbc.constraints import force as _native
from wbc.opensot import ConstraintMethods

__all__ = ["FrictionCone"]


class FrictionCone(ConstraintMethods, _native.FrictionCone):
    """``FrictionCone(task_id, variable, model, friction_cone)`` with ``friction_cone = (R, mu)``:
    the contact's rotation (its z axis is the normal, world axes) and the friction
    coefficient; wbc's pyramid of 4 faces inscribed in the cone."""

    def __new__(
        cls, task_id: str, variable: wbc.AffineHelper, model: wbc.Model, friction_cone: tuple[npt.ArrayLike, float]
    ) -> Self:
        rotation, mu = friction_cone
        normal = np.asarray(rotation, dtype=np.float64)[:, 2]
        return super().__new__(cls, model, variable, mu, normal=normal, name=task_id)

    def setMu(self, mu: float) -> None:
        self.set_mu(mu)

    def setContactRotationMatrix(self, rotation: npt.ArrayLike) -> None:
        self.set_normal(np.asarray(rotation, dtype=np.float64)[:, 2])
