"""Type stub of ``wbc.tasks.acceleration`` (acceleration-level tasks, ``x = qddot``)."""

from typing import TypeAlias, overload

from wbc._wbc import AffineHelper, Model, Task, _ArrayLike, _Matrix, _Pose, _PoseIn, _Vector
from wbc.constraints.acceleration import DynamicFeasibility as DynamicFeasibility

_Gain: TypeAlias = float | _ArrayLike

class AccelerationTask(Task):
    """Base of the acceleration tasks: PD gains ``Kp`` (default 100) and ``Kd`` (2 sqrt(Kp))."""

    def set_kp(self, kp: _Gain) -> None:
        """Stiffness: scalar, diagonal or matrix; ``Kd`` follows as ``2 sqrt(Kp)`` until set."""
    def set_kd(self, kd: _Gain) -> None:
        """Damping: scalar, diagonal or matrix; then it stays."""
    def set_critical_damping(self) -> None:
        """``Kd = 2 sqrt(Kp)`` again, following ``Kp``."""
    def get_kp(self) -> _Matrix: ...
    def get_kd(self) -> _Matrix: ...

class Cartesian(AccelerationTask):
    """6D pose of ``distal_link`` relative to ``base_link``: ``b = a_ref + Kd (v_ref - v) + lambda Kp e - J̇v``."""

    @overload
    def __init__(
        self,
        model: Model,
        distal_link: str,
        base_link: str = "world",
        variable: AffineHelper | None = None,
        name: str | None = None,
    ) -> None:
        """The name defaults to ``"Cartesian_<distal_link>"``; OpenSoT's order (name first) is accepted."""
    @overload
    def __init__(
        self,
        name: str,
        model: Model,
        distal_link: str,
        base_link: str = "world",
        variable: AffineHelper | None = None,
    ) -> None: ...
    def set_reference(
        self, pose: _PoseIn, twist: _ArrayLike | None = None, acceleration: _ArrayLike | None = None
    ) -> None:
        """Reference pose, twist ``[v; ω]`` and acceleration ``[a; α]`` (base-link axes, zero if omitted)."""
    def set_position_reference(self, position: _ArrayLike) -> None:
        """Move only the reference position (orientation kept, zero twist and acceleration)."""
    def get_reference(self) -> _Pose: ...
    def get_actual_pose(self) -> _Pose: ...
    def get_actual_twist(self) -> _Vector: ...
    def get_error(self) -> _Vector:
        """``[p_ref - p; orientation error]`` (6) at the last update."""
    @property
    def distal_link(self) -> str: ...
    @property
    def base_link(self) -> str: ...

class Postural(AccelerationTask):
    """Every movable joint: ``qddot ≈ qdd_ref + Kd (qd_ref - qd) + lambda Kp (q_ref - q)``."""

    def __init__(
        self,
        model: Model,
        variable: AffineHelper | None = None,
        name: str | None = None,
    ) -> None: ...
    def set_reference(self, q: _ArrayLike, qd: _ArrayLike | None = None, qdd: _ArrayLike | None = None) -> None: ...
    def get_reference(self) -> _Vector: ...
    def get_error(self) -> _Vector: ...

class CoM(AccelerationTask):
    """Centre of mass (world): ``J qddot ≈ a_ref + Kd (v_ref - v) + lambda Kp (c_ref - c) - J̇v``."""

    def __init__(
        self,
        model: Model,
        variable: AffineHelper | None = None,
        name: str | None = None,
    ) -> None: ...
    def set_reference(
        self, position: _ArrayLike, velocity: _ArrayLike | None = None, acceleration: _ArrayLike | None = None
    ) -> None: ...
    def get_reference(self) -> _Vector: ...
    def get_error(self) -> _Vector: ...

class AngularMomentum(AccelerationTask):
    """Centroidal angular momentum: ``A_ang qddot ≈ L̇_ref + Kd (L_ref - L) - Ȧ_ang v`` (only ``Kd``, default 10)."""

    def __init__(
        self,
        model: Model,
        variable: AffineHelper | None = None,
        name: str | None = None,
    ) -> None: ...
    def set_reference(self, momentum: _ArrayLike, rate: _ArrayLike | None = None) -> None: ...
    def get_reference(self) -> _Vector: ...
    def get_momentum(self) -> _Vector: ...

class Contact(AccelerationTask):
    """A contact that does not accelerate: ``J_c qddot + J̇_c v = 0`` (3 rows, or 6 with ``surface=True``)."""

    @overload
    def __init__(
        self,
        model: Model,
        frame: str,
        variable: AffineHelper | None = None,
        offset: _ArrayLike | None = None,
        surface: bool = False,
        name: str | None = None,
    ) -> None:
        """The name defaults to ``"Contact_<frame>"``; OpenSoT's order (name first) is accepted."""
    @overload
    def __init__(
        self,
        name: str,
        model: Model,
        frame: str,
        variable: AffineHelper | None = None,
        offset: _ArrayLike | None = None,
        surface: bool = False,
    ) -> None: ...
    def reset_reference(self) -> None:
        """Hold the contact's current pose (the reference of ``Kp``; gains are zero by default)."""
    def get_velocity(self) -> _Vector: ...
    @property
    def frame(self) -> str: ...
