"""The robots of the environments by name."""

from __future__ import annotations

from wbc_envs.robots.spec import RobotSpec


def robot_spec(name: str) -> RobotSpec:
    """The :class:`RobotSpec` of a robot (``"panda"``)."""
    from wbc_envs.robots.panda import PANDA

    robots = {"panda": PANDA}
    try:
        return robots[name]
    except KeyError:
        raise ValueError(f"unknown robot {name!r}; known: {sorted(robots)}") from None
