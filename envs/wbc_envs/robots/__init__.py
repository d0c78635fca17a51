"""Robot descriptions of the environments: which URDF, which joints are locked, the capsules.

Each robot module defines one :class:`RobotSpec` (``panda``, ``g1``, ``go2``); the scene
builder (``wbc_envs.core.scene``) and the whole-body controllers (``wbc_envs.controllers``) both
read it, so that the MuJoCo collision geometry and the controllers use the same capsules and
contact points, and MuJoCo and ``wbc.Model`` the same armature.
"""

from wbc_envs.robots.spec import ContactSpec, RobotSpec

__all__ = ["ContactSpec", "RobotSpec"]
