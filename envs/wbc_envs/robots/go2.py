"""Unitree Go2 quadruped (example-robot-data's ``go2.urdf``, 12 joints, free-floating base).

A point contact per foot: the centre of the foot sphere (radius 22 mm); the controller leaves
out the moment of the tangential force about it, ``r |f_t|`` (small when standing). The trunk,
thighs and calves get capsules fitted to the URDF's collision meshes
(:func:`wbc_envs.core.geometry.fit_capsule`, rounded to the millimetre, radius rounded up): they
touch the floor only when the robot falls or kneels, which the environments count. A calf's
capsule holds its mesh down to 15 cm below the knee only (its lower 6 cm end in the foot
sphere): fitted to the whole calf, the capsule's bottom would be 4 mm above the floor in the
stand pose, so a foot on the floor would make its shin touch too.
"""

from __future__ import annotations

from wbc_envs.core.geometry import Capsule
from wbc_envs.robots.spec import ContactSpec, RobotSpec

LEGS = ("FL", "FR", "RL", "RR")
FOOT_RADIUS = 0.022
#: Unitree's stand pose per leg: hip, thigh, calf.
STAND = (0.0, 0.9, -1.8)

CAPSULES: tuple[Capsule, ...] = (
    Capsule("base", (-0.101, 0.0, -0.009), (0.274, 0.0, -0.009), 0.105),
    Capsule("FL_thigh", (-0.013, -0.002, -0.176), (0.0, -0.032, 0.0), 0.055),
    Capsule("FL_calf", (-0.004, -0.001, 0.02), (0.016, -0.001, -0.133), 0.021),
    Capsule("FR_thigh", (-0.003, -0.001, -0.174), (0.0, 0.031, 0.0), 0.056),
    Capsule("FR_calf", (-0.003, 0.0, 0.017), (0.018, -0.001, -0.13), 0.021),
    Capsule("RL_thigh", (-0.013, -0.002, -0.176), (0.0, -0.032, 0.0), 0.055),
    Capsule("RL_calf", (-0.004, -0.001, 0.02), (0.016, -0.001, -0.133), 0.021),
    Capsule("RR_thigh", (-0.003, -0.001, -0.174), (0.0, 0.031, 0.0), 0.056),
    Capsule("RR_calf", (-0.003, 0.0, 0.017), (0.018, -0.001, -0.13), 0.021),
)

GO2 = RobotSpec(
    name="go2",
    locked_joints={},
    armature=(0.01,) * 12,
    capsules=CAPSULES,
    self_collision_pairs=(),
    home=STAND * len(LEGS),
    floor_links=tuple(c.link for c in CAPSULES),
    contacts=tuple(
        ContactSpec(frame=f"{leg}_foot", points=((0.0, 0.0, 0.0),), radius=FOOT_RADIUS, mu=0.5) for leg in LEGS
    ),
    base_frame="base",
)
