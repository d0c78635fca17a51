"""Type stub of ``wbc.constraints.acceleration`` (acceleration-level constraints, ``x = qddot``)."""

from collections.abc import Sequence
from typing import TypeAlias, overload

from wbc._wbc import AffineHelper, Constraint, Model, _ArrayLike, _Vector

#: ``("sphere", center, radius)``, ``("capsule", p0, p1, radius)`` or
#: ``("box", position, rotation[3, 3], half_extents)``, world coordinates.
_Obstacle: TypeAlias = tuple[object, ...]
#: A contact: its frame, or ``(frame, offset[3])`` with the offset in the frame's axes.
_Contact: TypeAlias = str | tuple[str, _ArrayLike]

class JointLimits(Constraint):
    """Viability bounds on qddot for semi-implicit Euler with step ``dt`` (Del Prete 2018)."""

    def __init__(
        self,
        model: Model,
        dt: float,
        variable: AffineHelper | None = None,
        q_min: _ArrayLike | None = None,
        q_max: _ArrayLike | None = None,
        a_max: _ArrayLike | None = None,
        name: str | None = None,
    ) -> None: ...
    def set_limits(self, q_min: _ArrayLike, q_max: _ArrayLike) -> None: ...
    def set_velocity_limits(self, v_max: _ArrayLike) -> None: ...
    def set_acceleration_limits(self, a_max: _ArrayLike) -> None: ...
    def is_viable(self, j: int, q: float, v: float) -> bool: ...
    @property
    def a_max(self) -> _Vector: ...
    @property
    def q_min(self) -> _Vector: ...
    @property
    def q_max(self) -> _Vector: ...

class VelocityLimits(Constraint):
    """``-v_max <= v + dt qddot <= v_max``."""

    def __init__(
        self,
        model: Model,
        dt: float,
        variable: AffineHelper | None = None,
        v_max: _ArrayLike | None = None,
        name: str | None = None,
    ) -> None: ...
    def set_limits(self, v_max: _ArrayLike) -> None: ...
    @property
    def v_max(self) -> _Vector: ...

class TorqueLimits(Constraint):
    """``|M qddot + h - sum J_i^T f_i| <= tau_max`` on the movable joints."""

    def __init__(
        self,
        model: Model,
        variable: AffineHelper | None = None,
        tau_max: _ArrayLike | None = None,
        contacts: Sequence[tuple[str, int]] | Sequence[_Contact] | None = None,
        forces: Sequence[AffineHelper] | None = None,
        name: str | None = None,
    ) -> None:
        """With ``forces``, ``variable`` is qddot and ``contacts`` one frame or
        ``(frame, offset)`` per force; else ``contacts`` are ``(frame, dim)`` pairs and
        ``variable`` the whole ``[qddot; f1; ...]``."""
    def set_limits(self, tau_max: _ArrayLike) -> None: ...
    @property
    def tau_max(self) -> _Vector: ...

class DynamicFeasibility(Constraint):
    """The six floating-base rows of ``M qddot + h = S^T tau + sum J_i^T f_i`` (equalities).

    A 3-entry force variable is a point force at its contact, a 6-entry one a wrench
    ``[f; tau]`` about it (world axes). Use as ``stack << dynamics``.
    """

    @overload
    def __init__(
        self,
        model: Model,
        qddot: AffineHelper,
        forces: Sequence[AffineHelper],
        contacts: Sequence[_Contact],
        name: str | None = None,
    ) -> None:
        """The name defaults to ``"DynamicFeasibility"``; OpenSoT's order (name first) is accepted."""
    @overload
    def __init__(
        self,
        name: str,
        model: Model,
        qddot: AffineHelper,
        forces: Sequence[AffineHelper],
        contacts: Sequence[_Contact],
    ) -> None: ...
    def computed_torque(self, x: _ArrayLike) -> _Vector:
        """Joint torques (``joint_names`` order) realising the solution ``x``."""
    def residual(self, x: _ArrayLike) -> _Vector:
        """``(M qddot + h - sum J_i^T f_i)[0:6]`` at ``x`` (zero when feasible)."""

class CollisionAvoidance(Constraint):
    """Capsule pairs kept apart by a second-order damper on their distances."""

    def __init__(
        self,
        model: Model,
        dt: float,
        link_capsules: Sequence[tuple[str, str, _ArrayLike, _ArrayLike, float]],
        obstacles: Sequence[tuple[str, _Obstacle]],
        pairs: Sequence[tuple[str, str]],
        influence_distance: float = 0.1,
        safety_distance: float = 0.01,
        kp: float = 100.0,
        kd: float | None = None,
        variable: AffineHelper | None = None,
        name: str | None = None,
    ) -> None: ...
    def set_obstacle(self, name: str, obstacle: _Obstacle) -> None: ...
    def distances(self) -> _Vector: ...
    @property
    def pairs(self) -> list[tuple[str, str]]: ...
    @property
    def parameters(self) -> dict[str, float]: ...
