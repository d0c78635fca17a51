"""Constraints: the rows ``l <= C x <= u`` a stack keeps at every level they apply to.

``GenericConstraint`` and ``Bounds`` hold constant rows; the robot constraints live in
``wbc.constraints.velocity`` and ``wbc.constraints.acceleration``, the constraints on contact
forces in ``wbc.constraints.force``.
"""

from wbc._wbc import Bounds, GenericConstraint
from wbc.constraints import acceleration, force, velocity

__all__ = ["Bounds", "GenericConstraint", "acceleration", "force", "velocity"]
