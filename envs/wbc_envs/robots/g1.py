"""Unitree G1 humanoid (example-robot-data's ``g1_29dof_rev_1_0.urdf``, 29 joints, free base).

The feet are the URDF's own collision geometry: four sole spheres (radius 5 mm) per ankle-roll
link, whose bottoms are the controller's contact points. The other links' capsules come from
the URDF's collision meshes and cylinders (:func:`wbc_envs.core.geometry.fit_capsule`, rounded
to the millimetre, the radius rounded up so the capsule still holds every vertex; regenerate
with ``python -m wbc_envs.core.geometry g1``): they only touch the floor when the robot falls
or kneels, which the environment counts as a violation.
"""

from __future__ import annotations

from wbc_envs.core.geometry import Capsule
from wbc_envs.robots.spec import ContactSpec, RobotSpec

SIDES = ("left", "right")
#: Sole contact points in the ankle-roll frame: the bottoms of the URDF's sole spheres.
SOLE_POINTS = ((-0.05, 0.025, -0.035), (-0.05, -0.025, -0.035), (0.12, 0.03, -0.035), (0.12, -0.03, -0.035))
SOLE_RADIUS = 0.005
#: With the foot as one surface contact: the half sizes (x, y) of the rectangle the centre of
#: pressure stays in, 2 cm and 7 mm inside the box of the sole points (0.085 x 0.025). With the
#: whole box, a corner can unload: MuJoCo's contact there slips (|f_t|/f_n = 1.0 at one point
#: under a lateral CoM sinusoid, 7 of 8 in contact).
COP_HALF_SIZE = (0.065, 0.018)
#: Friction coefficient of the controller's cones (MuJoCo's floor and soles: 1.0).
MU = 0.5

#: A slightly crouched stance: hip pitch -0.2, knee 0.42, ankle pitch -0.22 per leg; elbows 0.3.
_LEG = (-0.2, 0.0, 0.0, 0.42, -0.22, 0.0)
_ARM = (0.0, 0.0, 0.0, 0.3, 0.0, 0.0, 0.0)
HOME = (*_LEG, *_LEG, 0.0, 0.0, 0.0, *_ARM, *_ARM)

CAPSULES: tuple[Capsule, ...] = (
    Capsule("pelvis_contour_link", (0.002, 0.0, -0.076), (0.0, 0.0, -0.061), 0.079),
    Capsule("torso_link", (0.002, -0.001, 0.085), (0.004, 0.0, 0.231), 0.114),
    Capsule("head_link", (0.006, 0.0, 0.458), (-0.007, 0.0, 0.346), 0.081),
    Capsule("left_hip_pitch_link", (0.003, 0.051, -0.03), (0.007, 0.033, -0.01), 0.058),
    Capsule("left_hip_roll_link", (0.026, 0.0, -0.11), (0.032, 0.001, -0.011), 0.058),
    Capsule("left_hip_yaw_link", (-0.07, -0.007, -0.174), (0.001, 0.0, -0.022), 0.061),
    Capsule("left_knee_link", (0.006, -0.003, -0.266), (0.01, 0.002, 0.002), 0.057),
    Capsule("left_shoulder_pitch_link", (-0.014, 0.04, -0.01), (0.014, 0.04, -0.01), 0.032),
    Capsule("left_shoulder_roll_link", (-0.004, 0.006, -0.053), (-0.004, 0.006, -0.053), 0.034),
    Capsule("left_shoulder_yaw_link", (0.014, -0.005, -0.081), (0.0, 0.001, 0.002), 0.045),
    Capsule("left_elbow_link", (0.004, 0.014, -0.004), (0.079, 0.001, -0.012), 0.038),
    Capsule("left_wrist_roll_link", (0.009, 0.0, 0.0), (0.036, 0.0, 0.0), 0.032),
    Capsule("left_wrist_pitch_link", (0.0, -0.001, 0.0), (0.046, 0.0, -0.001), 0.034),
    Capsule("left_wrist_yaw_link", (0.001, 0.0, 0.0), (0.028, 0.0, 0.0), 0.032),
    Capsule("right_hip_pitch_link", (0.003, -0.051, -0.03), (0.007, -0.035, -0.009), 0.058),
    Capsule("right_hip_roll_link", (0.026, 0.0, -0.11), (0.032, 0.002, -0.011), 0.059),
    Capsule("right_hip_yaw_link", (-0.07, 0.006, -0.175), (0.001, -0.001, -0.02), 0.061),
    Capsule("right_knee_link", (0.007, 0.006, -0.267), (0.01, -0.002, 0.003), 0.057),
    Capsule("right_shoulder_pitch_link", (-0.014, -0.04, -0.01), (0.014, -0.04, -0.01), 0.032),
    Capsule("right_shoulder_roll_link", (-0.004, -0.006, -0.053), (-0.004, -0.006, -0.053), 0.034),
    Capsule("right_shoulder_yaw_link", (0.014, 0.005, -0.081), (0.0, -0.001, 0.002), 0.045),
    Capsule("right_elbow_link", (0.002, -0.013, -0.004), (0.079, -0.002, -0.012), 0.038),
    Capsule("right_wrist_roll_link", (0.009, 0.0, 0.0), (0.036, 0.0, 0.0), 0.032),
    Capsule("right_wrist_pitch_link", (0.0, 0.001, 0.0), (0.046, 0.0, -0.001), 0.034),
    Capsule("right_wrist_yaw_link", (0.001, 0.001, 0.0), (0.028, 0.0, 0.0), 0.032),
)

#: Self contacts that can happen and are counted (all other robot-robot pairs are excluded):
#: the shanks, thighs and feet against the other leg's, the hands against each other, the
#: torso, the pelvis and their own leg. Each pair is at least 9 cm apart in the home stance;
#: the closer ones (the elbows 1 cm from the torso, the arm's own links) are excluded.
_LEG_PAIRS = (
    ("left_knee_link", "right_knee_link"),
    ("left_hip_yaw_link", "right_hip_yaw_link"),
    ("left_knee_link", "right_hip_yaw_link"),
    ("left_hip_yaw_link", "right_knee_link"),
    ("left_ankle_roll_link", "right_ankle_roll_link"),
    ("left_ankle_roll_link", "right_knee_link"),
    ("left_knee_link", "right_ankle_roll_link"),
)
_HAND_PAIRS = tuple(
    (f"{side}_wrist_yaw_link", other)
    for side in SIDES
    for other in (
        "torso_link",
        "pelvis_contour_link",
        f"{side}_hip_roll_link",
        f"{side}_hip_yaw_link",
        f"{side}_knee_link",
    )
)
SELF_COLLISION_PAIRS: tuple[tuple[str, str], ...] = (
    *_LEG_PAIRS,
    *_HAND_PAIRS,
    ("left_wrist_yaw_link", "right_wrist_yaw_link"),
)

G1 = RobotSpec(
    name="g1",
    locked_joints={},
    armature=(0.01,) * 29,
    capsules=CAPSULES,
    self_collision_pairs=SELF_COLLISION_PAIRS,
    home=HOME,
    end_effectors=("left_wrist_yaw_link", "right_wrist_yaw_link"),
    floor_links=tuple(c.link for c in CAPSULES),
    contacts=tuple(
        ContactSpec(
            frame=f"{side}_ankle_roll_link",
            points=SOLE_POINTS,
            radius=SOLE_RADIUS,
            mu=MU,
            sphere_lift=SOLE_RADIUS,
            cop_half_size=COP_HALF_SIZE,
        )
        for side in SIDES
    ),
    base_frame="pelvis",
)
