"""Robot descriptions of the environments: which URDF, which joints are locked, the capsules.

Each robot module defines one :class:`RobotSpec`; the scene builder (``wbc_envs.scene``) and
the whole-body controller (``wbc_envs.controller``) both read it, so that the MuJoCo collision
geometry and the collision-avoidance constraint use the same capsules, and MuJoCo and
``wbc.Model`` the same armature.
"""

from wbc_envs.robots.spec import RobotSpec

__all__ = ["RobotSpec"]
