"""Unitree Go2 quadruped (example-robot-data's ``go2.urdf``, 12 joints, free-floating base).

A point contact per foot: the centre of the foot sphere (radius 22 mm, MuJoCo's only collision
geometry of the robot); the controller leaves out the moment of the tangential force about
it, ``r |f_t|`` (small when standing). No link capsules: a fall is not judged on this robot.
"""

from __future__ import annotations

from wbc_envs.robots.spec import ContactSpec, RobotSpec

LEGS = ("FL", "FR", "RL", "RR")
FOOT_RADIUS = 0.022
#: Unitree's stand pose per leg: hip, thigh, calf.
STAND = (0.0, 0.9, -1.8)

GO2 = RobotSpec(
    name="go2",
    locked_joints={},
    armature=(0.01,) * 12,
    capsules=(),
    self_collision_pairs=(),
    home=STAND * len(LEGS),
    contacts=tuple(
        ContactSpec(frame=f"{leg}_foot", points=((0.0, 0.0, 0.0),), radius=FOOT_RADIUS, mu=0.5) for leg in LEGS
    ),
    base_frame="base",
)
