"""The data that describes one robot of the environments."""

from __future__ import annotations

from dataclasses import dataclass, field

from wbc_envs.geometry import Capsule


@dataclass(frozen=True)
class RobotSpec:
    """Everything the scene and the controller need to know about a robot beyond its URDF.

    Attributes:
        name: The robot's name in ``wbc.robots`` (which gives its URDF).
        locked_joints: Joints made fixed at the given positions (in MuJoCo and in ``wbc.Model``).
        armature: Rotor inertia per movable joint, added to both MuJoCo and ``wbc.Model``.
        capsules: The collision capsules, in link frames; the only collision geometry.
        self_collision_pairs: The link pairs that can touch and are kept apart; MuJoCo's other
            robot-robot contacts are excluded (they cannot happen or are between neighbours).
        home: The joint positions an episode starts from (before the reset noise).
        end_effector: The frame the reaching tasks move.
        floor_links: The links that can reach the floor and are kept above it.
    """

    name: str
    locked_joints: dict[str, float]
    armature: tuple[float, ...]
    capsules: tuple[Capsule, ...]
    self_collision_pairs: tuple[tuple[str, str], ...]
    home: tuple[float, ...]
    end_effector: str
    floor_links: tuple[str, ...] = field(default=())

    def capsule(self, link: str) -> Capsule:
        """The capsule of a link."""
        for capsule in self.capsules:
            if capsule.link == link:
                return capsule
        raise ValueError(f"robot {self.name!r} has no capsule on link {link!r}")

    @property
    def links(self) -> tuple[str, ...]:
        """The links that have a capsule."""
        return tuple(c.link for c in self.capsules)
