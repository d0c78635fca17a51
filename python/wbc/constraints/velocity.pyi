"""Type stub of ``wbc.constraints.velocity`` (velocity-level constraints, ``x = qdot``)."""

from wbc._wbc import AffineHelper, Constraint, Model, _ArrayLike, _PoseIn, _Vector

class JointLimits(Constraint):
    """``gain (q_min - q) / dt <= qdot <= gain (q_max - q) / dt`` (bounds; gain 1 by default)."""

    def __init__(
        self,
        model: Model,
        dt: float,
        variable: AffineHelper | None = None,
        q_min: _ArrayLike | None = None,
        q_max: _ArrayLike | None = None,
        name: str | None = None,
    ) -> None: ...
    def set_limits(self, q_min: _ArrayLike, q_max: _ArrayLike) -> None: ...
    def set_gain(self, gain: float) -> None:
        """``0 < gain <= 1``."""
    def set_dt(self, dt: float) -> None: ...
    @property
    def q_min(self) -> _Vector: ...
    @property
    def q_max(self) -> _Vector: ...

class VelocityLimits(Constraint):
    """``-v_max <= qdot <= v_max`` (bounds; URDF limits by default; ``dt`` does not change them)."""

    def __init__(
        self,
        model: Model,
        dt: float | None = None,
        variable: AffineHelper | None = None,
        v_max: float | _ArrayLike | None = None,
        name: str | None = None,
    ) -> None: ...
    def set_limits(self, v_max: float | _ArrayLike) -> None: ...
    def scale_limits(self, factor: float) -> None: ...
    @property
    def v_max(self) -> _Vector: ...
    @property
    def dt(self) -> float | None: ...

class CartesianPosition(Constraint):
    """The origin of ``frame`` inside ``{p : A p <= b}`` (world; velocity damper per plane)."""

    def __init__(
        self,
        model: Model,
        frame: str,
        a: _ArrayLike,
        b: _ArrayLike,
        dt: float,
        variable: AffineHelper | None = None,
        name: str | None = None,
    ) -> None: ...
    def set_offset(self, offset: _ArrayLike) -> None: ...
    def set_half_spaces(self, a: _ArrayLike, b: _ArrayLike) -> None: ...
    def set_gain(self, gain: float) -> None: ...
    def set_dt(self, dt: float) -> None: ...
    def get_slack(self) -> _Vector:
        """``b - A p`` at the model's current state (negative outside)."""
    @property
    def frame(self) -> str: ...

class CollisionAvoidance(Constraint):
    """Link capsules kept apart from each other and from obstacles (one row per pair)."""

    def __init__(
        self,
        model: Model,
        influence_distance: float = 0.1,
        safety_distance: float = 0.01,
        gain: float = 1.0,
        variable: AffineHelper | None = None,
        name: str | None = None,
    ) -> None: ...
    def add_link_capsule(self, name: str, frame: str, p0: _ArrayLike, p1: _ArrayLike, radius: float) -> None: ...
    def add_sphere(self, name: str, center: _ArrayLike, radius: float) -> None: ...
    def add_capsule(self, name: str, p0: _ArrayLike, p1: _ArrayLike, radius: float) -> None: ...
    def add_box(self, name: str, pose: _PoseIn, half_extents: _ArrayLike) -> None: ...
    def add_pair(self, a: str, b: str) -> None:
        """Only before the constraint goes into a task, a stack or an aggregate."""
    def set_obstacle_pose(self, name: str, pose: _PoseIn) -> None: ...
    def set_parameters(
        self,
        influence_distance: float | None = None,
        safety_distance: float | None = None,
        gain: float | None = None,
    ) -> None: ...
    def get_parameters(self) -> dict[str, float]: ...
    def get_pairs(self) -> list[tuple[str, str]]: ...
    def get_distances(self) -> _Vector:
        """Signed distance of every pair at the last update."""
    def get_closest_points(self, index: int) -> tuple[_Vector, _Vector, float, _Vector]:
        """``(on_a, on_b, distance, normal)`` of pair ``index`` at the model's state (points on
        the shapes' cores: segment, sphere centre, box surface; normal from b to a)."""
