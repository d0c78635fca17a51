"""The robots of the environments by name."""

from __future__ import annotations

from wbc_envs.robots.spec import RobotSpec


def robot_spec(name: str) -> RobotSpec:
    """The :class:`RobotSpec` of a robot (``"panda"``, ``"g1"``, ``"go2"``)."""
    from wbc_envs.robots.g1 import G1
    from wbc_envs.robots.go2 import GO2
    from wbc_envs.robots.panda import PANDA

    robots = {"panda": PANDA, "g1": G1, "go2": GO2}
    try:
        return robots[name]
    except KeyError:
        raise ValueError(f"unknown robot {name!r}; known: {sorted(robots)}") from None
