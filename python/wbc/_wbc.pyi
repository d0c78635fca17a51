"""Type stub of the compiled extension ``wbc._wbc``."""

from collections.abc import Mapping
from os import PathLike

import numpy as np
import numpy.typing as npt

_Vector = npt.NDArray[np.float64]
_Matrix = npt.NDArray[np.float64]
_ArrayLike = npt.ArrayLike

class WbcError(ValueError):
    """Base class of every error raised by wbc (a ValueError)."""

class Model:
    """A rigid-body model read from URDF, with its state (MuJoCo's conventions).

    Call ``set_state(q, v)`` once per state, then any query. With a floating base
    ``q = [p(3), quat(w, x, y, z), joints]`` and ``v = [linear velocity of the base origin
    (world axes), angular velocity (base axes), joint rates]``. Jacobians are
    ``[linear; angular]`` in world axes, of the frame origin.
    """

    @staticmethod
    def from_urdf(
        path: str | PathLike[str],
        floating_base: bool = False,
        locked_joints: Mapping[str, float] | None = None,
    ) -> Model:
        """Read a URDF file; ``locked_joints`` maps joint names to the positions at which they
        become fixed joints. Raises ``WbcError`` on bad input."""

    @staticmethod
    def from_urdf_string(
        xml: str,
        floating_base: bool = False,
        locked_joints: Mapping[str, float] | None = None,
    ) -> Model:
        """Read a URDF from its text (see ``from_urdf``)."""

    @property
    def nq(self) -> int:
        """Number of position coordinates."""
    @property
    def nv(self) -> int:
        """Number of velocity coordinates."""
    @property
    def floating_base(self) -> bool:
        """Whether the root link has a free joint."""
    @property
    def joint_names(self) -> list[str]:
        """Movable joints (not the free joint), in q order (MuJoCo's order)."""
    @property
    def frame_names(self) -> list[str]:
        """Every URDF link, in MuJoCo's body order."""
    @property
    def total_mass(self) -> float:
        """Total mass."""
    @property
    def q_min(self) -> _Vector:
        """Lower position limits per movable joint (-inf if unlimited)."""
    @property
    def q_max(self) -> _Vector:
        """Upper position limits per movable joint (inf if unlimited)."""
    @property
    def v_max(self) -> _Vector:
        """Velocity limits per movable joint (inf if absent)."""
    @property
    def effort_max(self) -> _Vector:
        """Effort limits per movable joint (inf if absent)."""
    @property
    def armature(self) -> _Vector:
        """Armature per movable joint."""
    def neutral_configuration(self) -> _Vector:
        """Zero joint positions, identity base quaternion."""
    def set_armature(self, values: _ArrayLike) -> None:
        """Set the armature (rotor inertia on the diagonal of M) of every movable joint."""
    def set_state(self, q: _ArrayLike, v: _ArrayLike) -> None:
        """Set the state and run the forward kinematics. A base quaternion within 1e-3 of unit
        norm is normalised; others, wrong lengths and NaN/inf raise ``WbcError``."""
    def state(self) -> tuple[_Vector, _Vector]:
        """The state of the last ``set_state`` (q, v), quaternion normalised."""
    def frame_pose(self, name: str) -> tuple[_Vector, _Matrix]:
        """World pose of a frame: (position [3], rotation matrix [3, 3])."""
    def frame_jacobian(self, name: str) -> _Matrix:
        """Jacobian [6, nv] (``[linear; angular]``, world axes) of a frame's origin."""
    def frame_velocity(self, name: str) -> _Vector:
        """Velocity [6] (``[linear; angular]``, world axes) of a frame's origin."""
    def frame_jdot_v(self, name: str) -> _Vector:
        """``Jdot v`` [6] of a frame's origin (its acceleration at zero joint acceleration)."""
    def com(self) -> _Vector:
        """Centre of mass [3] in world coordinates."""
    def com_jacobian(self) -> _Matrix:
        """Jacobian [3, nv] of the centre of mass."""
    def com_jdot_v(self) -> _Vector:
        """``Jdot v`` [3] of the centre of mass."""
    def mass_matrix(self) -> _Matrix:
        """Joint-space mass matrix [nv, nv] (armature on the diagonal), as ``mj_fullM``."""
    def bias_forces(self) -> _Vector:
        """Bias forces [nv] ``C(q, v) v + g(q)``, as MuJoCo's ``qfrc_bias``."""
    def gravity_forces(self) -> _Vector:
        """Gravity forces [nv] ``g(q)``."""
    def inverse_dynamics(self, qdd: _ArrayLike) -> _Vector:
        """Joint forces [nv] ``M(q) qdd + h(q, v)`` for the acceleration ``qdd`` [nv]."""
    def centroidal_momentum(self) -> _Vector:
        """Centroidal momentum [6]: ``[linear; angular about the CoM]``, world axes."""
    def centroidal_momentum_matrix(self) -> _Matrix:
        """Centroidal momentum matrix [6, nv] (``h = A v``)."""

class QP:
    """A QP solver for problems of ``n`` variables and ``m`` general rows.

    minimise ½ xᵀHx + gᵀx  subject to  l ≤ A x ≤ u,  lb ≤ x ≤ ub.
    Rows with ``l == u`` are equalities; ``±inf`` marks a missing side. Multipliers follow
    ``H x + g + Aᵀy + z = 0`` (``y[i] > 0``: row ``i`` at its upper limit).
    """

    def __init__(self, n: int, m: int, backend: str = "active_set") -> None: ...
    def solve(
        self,
        h: npt.NDArray[np.float64],
        g: npt.NDArray[np.float64],
        a: npt.NDArray[np.float64] | None = None,
        l: npt.NDArray[np.float64] | None = None,
        u: npt.NDArray[np.float64] | None = None,
        lb: npt.NDArray[np.float64] | None = None,
        ub: npt.NDArray[np.float64] | None = None,
    ) -> npt.NDArray[np.float64]:
        """Solve and return x (valid only when ``status == "optimal"``)."""
    @property
    def status(self) -> str:
        """"optimal", "infeasible", "iteration_limit" or "numerical_failure"."""
    @property
    def iterations(self) -> int: ...
    @property
    def y(self) -> npt.NDArray[np.float64]:
        """Row multipliers of the last solve (length m)."""
    @property
    def z(self) -> npt.NDArray[np.float64]:
        """Bound multipliers of the last solve (length n)."""
    @property
    def backend(self) -> str: ...
    @property
    def n(self) -> int: ...
    @property
    def m(self) -> int: ...
    def reset(self) -> None:
        """Forget the warm start."""
