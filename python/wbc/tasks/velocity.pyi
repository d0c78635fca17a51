"""Type stub of ``wbc.tasks.velocity`` (velocity-level tasks, ``x = qdot``)."""

from typing import overload

from wbc._wbc import AffineHelper, Model, Task, _ArrayLike, _Matrix, _Pose, _PoseIn, _Vector

def homogeneous(pose: tuple[_ArrayLike, _ArrayLike]) -> _Matrix:
    """The 4x4 homogeneous matrix of a ``(position[3], rotation[3, 3])`` pose."""

class Cartesian(Task):
    """The 6D pose of ``distal_link`` relative to ``base_link`` (or ``"world"``).

    Rows ``A qdot ≈ lambda * error + twist_ref`` (6, ``[linear; angular]``, base-link axes);
    error ``[p_ref - p; rotation vector of R_ref Rᵀ]``. A new task holds the current pose.
    """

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
    def set_reference(self, pose: _PoseIn, twist: _ArrayLike | None = None) -> None:
        """Set the reference pose (base-link axes) and the feed-forward twist (6, or zero)."""
    def get_reference(self) -> _Pose:
        """The reference pose ``(position, rotation)``."""
    def get_reference_twist(self) -> _Vector:
        """The feed-forward twist ``[v; ω]`` (6)."""
    def get_actual_pose(self) -> _Pose:
        """The distal link's pose in the base link at the last update."""
    def get_error(self) -> _Vector:
        """``[p_ref - p; orientation error]`` (6) at the last update."""
    def get_position_error(self) -> _Vector:
        """``p_ref - p`` (3) at the last update."""
    def get_orientation_error(self) -> _Vector:
        """The orientation error (3) at the last update."""
    @property
    def distal_link(self) -> str: ...
    @property
    def base_link(self) -> str: ...

class Postural(Task):
    """Every movable joint towards a reference: ``qdot_j ≈ lambda (q_ref_j - q_j) + qdot_ref_j``."""

    def __init__(
        self,
        model: Model,
        variable: AffineHelper | None = None,
        name: str | None = None,
    ) -> None: ...
    def set_reference(self, q_ref: _ArrayLike, qdot_ref: _ArrayLike | None = None) -> None:
        """Joint positions (one per movable joint) or a whole ``q`` (nq; base part ignored)."""
    def get_reference(self) -> _Vector: ...
    def get_error(self) -> _Vector:
        """``q_ref - q`` on the movable joints at the last update."""

class CoM(Task):
    """The centre of mass: ``J_com qdot ≈ lambda (c_ref - c) + ċ_ref`` (3, world)."""

    def __init__(
        self,
        model: Model,
        variable: AffineHelper | None = None,
        name: str | None = None,
    ) -> None: ...
    def set_reference(self, position: _ArrayLike, velocity: _ArrayLike | None = None) -> None: ...
    def get_reference(self) -> _Vector: ...
    def get_actual_position(self) -> _Vector:
        """The CoM at the last update."""
    def get_error(self) -> _Vector:
        """``c_ref - c`` at the last update."""

class Gaze(Task):
    """Point ``axis`` (frame axes, default x) of ``frame`` at a target point (2 rows)."""

    @overload
    def __init__(
        self,
        model: Model,
        frame: str,
        axis: _ArrayLike | None = None,
        variable: AffineHelper | None = None,
        name: str | None = None,
    ) -> None:
        """The name defaults to ``"Gaze_<frame>"``; OpenSoT's order (name first) is accepted."""
    @overload
    def __init__(
        self,
        name: str,
        model: Model,
        frame: str,
        axis: _ArrayLike | None = None,
        variable: AffineHelper | None = None,
    ) -> None: ...
    def set_reference(self, target: _ArrayLike) -> None:
        """Set the target point (3, world)."""
    def set_target(self, target: _ArrayLike) -> None:
        """Same as ``set_reference``."""
    def get_reference(self) -> _Vector: ...
    def get_error(self) -> _Vector:
        """The pointing error (2) at the last update."""
    @property
    def axis(self) -> _Vector: ...
    @property
    def frame(self) -> str: ...

class AngularMomentum(Task):
    """The centroidal angular momentum towards a reference (3, world axes; lambda unused)."""

    def __init__(
        self,
        model: Model,
        variable: AffineHelper | None = None,
        name: str | None = None,
    ) -> None: ...
    def set_reference(self, momentum: _ArrayLike) -> None: ...
    def get_reference(self) -> _Vector: ...

class MinimumEffort(Task):
    """The joints down the gradient of ``E(q) = Σ (g_j(q) / τmax_j)²``."""

    def __init__(
        self,
        model: Model,
        variable: AffineHelper | None = None,
        name: str | None = None,
    ) -> None: ...
    def get_effort(self) -> float:
        """``E`` at the last update."""
    def get_gradient(self) -> _Vector:
        """``∂E/∂q`` (nv) at the last update."""

class Manipulability(Task):
    """The joints up the gradient of ``w = sqrt(det(J Jᵀ))`` of ``frame``."""

    def __init__(
        self,
        model: Model,
        frame: str,
        variable: AffineHelper | None = None,
        name: str | None = None,
    ) -> None: ...
    def get_manipulability(self) -> float:
        """``w`` at the last update."""
    def get_gradient(self) -> _Vector:
        """``∂w/∂q`` (nv) at the last update."""
    @property
    def frame(self) -> str: ...
