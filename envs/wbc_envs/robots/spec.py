"""The data that describes one robot of the environments."""

from __future__ import annotations

from dataclasses import dataclass, field

from wbc_envs.core.geometry import Capsule


@dataclass(frozen=True)
class ContactSpec:
    """A foot (or any link meant to touch the floor): where it touches and how hard it may push.

    Attributes:
        frame: The link whose frame the points are given in.
        points: The contact points (link frame): the controller puts a 3D force at each.
        radius: Radius of the scene's contact spheres (m), one per point.
        mu: Friction coefficient of the controller's cones (MuJoCo's floor has 1.0).
        sphere_lift: Height (link z, m) of each sphere's centre above its point: ``radius``
            puts the sphere's bottom at the point (the G1's sole corners), 0 its centre (the
            Go2's feet: the moment of the tangential force about the centre is not modelled).
        cop_half_size: Half sizes (x, y, m) of the rectangle about :attr:`sole_centre` the
            centre of pressure is kept in, for a controller that models the foot as one
            surface contact (``None``: the foot is points only).
    """

    frame: str
    points: tuple[tuple[float, float, float], ...]
    radius: float
    mu: float
    sphere_lift: float = 0.0
    cop_half_size: tuple[float, float] | None = None

    @property
    def sphere_centres(self) -> list[tuple[float, float, float]]:
        """The centres of the scene's contact spheres (link frame)."""
        return [(x, y, z + self.sphere_lift) for x, y, z in self.points]

    @property
    def sole_centre(self) -> tuple[float, float, float]:
        """The centre of the contact points' bounding box (link frame)."""
        lo = [min(p[i] for p in self.points) for i in range(3)]
        hi = [max(p[i] for p in self.points) for i in range(3)]
        return (0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2]))


@dataclass(frozen=True)
class RobotSpec:
    """Everything the scene and the controllers need to know about a robot beyond its URDF.

    Attributes:
        name: The robot's name in ``wbc.robots`` (which gives its URDF and whether its base
            floats).
        locked_joints: Joints made fixed at the given positions (in MuJoCo and in ``wbc.Model``).
        armature: Rotor inertia per movable joint, added to both MuJoCo and ``wbc.Model``.
        capsules: The collision capsules, in link frames (with the contact spheres of
            ``contacts``, the only collision geometry).
        self_collision_pairs: The link pairs that can touch and are kept apart; MuJoCo's other
            robot-robot contacts are excluded (they cannot happen or are between neighbours).
        home: The joint positions an episode starts from (before any reset noise), in the
            model's joint order.
        end_effectors: The frames the manipulation tasks move (the first: the reaching frame).
        floor_links: The links with a capsule that can reach the floor; for a fixed-base robot
            the controller keeps them above it, for a legged robot their floor contact is a
            violation.
        contacts: The feet: frames, contact points, friction (empty for a fixed-base arm).
        base_frame: The floating base's frame (``None`` for a fixed base).
        penetration: How far (m) the lowest contact point of the home posture is pressed into
            the floor, so that MuJoCo sees every contact from the first step.
    """

    name: str
    locked_joints: dict[str, float]
    armature: tuple[float, ...]
    capsules: tuple[Capsule, ...]
    self_collision_pairs: tuple[tuple[str, str], ...]
    home: tuple[float, ...]
    end_effectors: tuple[str, ...] = field(default=())
    floor_links: tuple[str, ...] = field(default=())
    contacts: tuple[ContactSpec, ...] = field(default=())
    base_frame: str | None = None
    penetration: float = 5e-4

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

    @property
    def end_effector(self) -> str:
        """The reaching frame (the first of :attr:`end_effectors`)."""
        if not self.end_effectors:
            raise ValueError(f"robot {self.name!r} has no end effector")
        return self.end_effectors[0]

    @property
    def floating_base(self) -> bool:
        """Whether the robot has a free-floating base."""
        return self.base_frame is not None

    @property
    def contact_points(self) -> list[tuple[str, tuple[float, float, float]]]:
        """Every contact point as ``(frame, point)``, foot after foot."""
        return [(c.frame, p) for c in self.contacts for p in c.points]

    @property
    def feet(self) -> tuple[str, ...]:
        """The frames of the contacts."""
        return tuple(c.frame for c in self.contacts)
