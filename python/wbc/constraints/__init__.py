"""Constraints: the rows ``l <= C x <= u`` a stack keeps at every level they apply to.

``GenericConstraint`` and ``Bounds`` hold constant rows; ``TaskToConstraint(task)`` imposes a
task's rows as equalities ``A x = b`` (OpenSoT's TaskToConstraint); the robot constraints live in
``wbc.constraints.velocity`` and ``wbc.constraints.acceleration``, the constraints on contact
forces in ``wbc.constraints.force``.
"""

from wbc._wbc import Bounds, GenericConstraint, TaskToConstraint
from wbc.constraints import acceleration, force, velocity

__all__ = ["Bounds", "GenericConstraint", "TaskToConstraint", "acceleration", "force", "velocity"]
