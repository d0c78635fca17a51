"""Tasks: the costs ``||A x - b||^2_W + c^T x`` that a stack combines.

``GenericTask`` holds constant rows; the robot tasks live in ``wbc.tasks.velocity`` (x = qdot)
and ``wbc.tasks.acceleration`` (x = qddot, or an OptvarHelper variable).
"""

from wbc._wbc import GenericTask
from wbc.tasks import acceleration, velocity

__all__ = ["GenericTask", "acceleration", "velocity"]
