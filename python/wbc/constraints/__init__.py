"""Constraints: the rows ``l <= C x <= u`` a stack keeps at every level they apply to.

``GenericConstraint`` and ``Bounds`` hold constant rows; the robot constraints live in
``wbc.constraints.velocity`` and ``wbc.constraints.acceleration``.
"""

from wbc._wbc import Bounds, GenericConstraint
from wbc.constraints import acceleration, velocity

__all__ = ["Bounds", "GenericConstraint", "acceleration", "velocity"]
