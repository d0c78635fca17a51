"""Franka Emika Panda (example-robot-data's ``panda.urdf``), fingers locked closed.

The capsules come from the URDF's collision geometry: :func:`wbc_envs.core.geometry.fit_capsule` on
the vertices of ``meshes/collision/link*.stl`` and ``hand.stl``, and on the corners of the
fingers' ``<box>`` elements, rounded to the millimetre with the radius rounded up so the
capsule still holds every vertex (``tests/envs/test_env_scene.py`` checks it).
Regenerate with ``python -m wbc_envs.core.geometry panda``.
"""

from __future__ import annotations

from wbc_envs.core.geometry import Capsule
from wbc_envs.robots.spec import RobotSpec

CAPSULES: tuple[Capsule, ...] = (
    Capsule("panda_link0", (-0.057, 0.0, 0.013), (0.0, 0.0, 0.052), 0.105),
    Capsule("panda_link1", (0.0, -0.053, 0.001), (0.0, -0.001, -0.141), 0.077),
    Capsule("panda_link2", (0.0, 0.0, 0.053), (-0.002, -0.143, 0.001), 0.077),
    Capsule("panda_link3", (-0.001, 0.001, -0.08), (0.082, 0.042, 0.0), 0.07),
    Capsule("panda_link4", (-0.082, 0.083, 0.0), (0.0, 0.0, 0.042), 0.07),
    Capsule("panda_link5", (0.0, 0.063, 0.002), (0.0, 0.01, -0.241), 0.069),
    Capsule("panda_link6", (0.024, 0.004, 0.005), (0.086, 0.009, 0.0), 0.076),
    Capsule("panda_link7", (-0.005, -0.005, 0.073), (0.033, 0.033, 0.082), 0.05),
    Capsule("panda_hand", (0.0, -0.079, 0.021), (0.0, 0.064, 0.029), 0.049),
    Capsule("panda_leftfinger", (0.0, 0.014, 0.006), (0.0, 0.011, 0.045), 0.018),
    Capsule("panda_rightfinger", (0.0, -0.014, 0.007), (0.0, -0.011, 0.045), 0.018),
)

#: The link pairs the SRDF (``srdf/panda.srdf``) does not disable: the wrist, the hand and the
#: fingers can fold back onto the base, the shoulder and the upper arm, and the fingers onto the
#: forearm (joint 6). Every other pair is adjacent or never touches within the joint limits
#: (``tests/envs/test_env_scene.py`` checks the list against the SRDF).
_WRIST = ("panda_link6", "panda_link7", "panda_hand", "panda_leftfinger", "panda_rightfinger")
SELF_COLLISION_PAIRS: tuple[tuple[str, str], ...] = (
    *((a, b) for a in ("panda_link5", *_WRIST) for b in ("panda_link0", "panda_link1", "panda_link2")),
    ("panda_link5", "panda_leftfinger"),
    ("panda_link5", "panda_rightfinger"),
)

PANDA = RobotSpec(
    name="panda",
    locked_joints={"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0},
    armature=(0.1,) * 7,
    capsules=CAPSULES,
    self_collision_pairs=SELF_COLLISION_PAIRS,
    home=(0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785),
    end_effectors=("panda_hand_tcp",),
    floor_links=(
        "panda_link3",
        "panda_link4",
        "panda_link5",
        "panda_link6",
        "panda_link7",
        "panda_hand",
        "panda_leftfinger",
        "panda_rightfinger",
    ),
)
