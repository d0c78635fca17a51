"""Type stub of the compiled extension ``wbc._wbc``.

The signature rule of every task and constraint: ``Class(model, required..., optional...,
variable=None, ..., name=None)``; the name is optional, last, and defaults to the class name
(``"<Class>_<frame>"`` for classes bound to one frame); OpenSoT's positional order with the
name first is accepted too (the second overload of each such constructor).
"""

from collections.abc import Mapping, Sequence
from os import PathLike
from types import ModuleType
from typing import Self, TypeAlias, overload

import numpy as np
import numpy.typing as npt

_Vector: TypeAlias = npt.NDArray[np.float64]
_Matrix: TypeAlias = npt.NDArray[np.float64]
_ArrayLike: TypeAlias = npt.ArrayLike
#: A pose: ``(position[3], rotation[3, 3])`` or a 4x4 homogeneous matrix.
_PoseIn: TypeAlias = tuple[_ArrayLike, _ArrayLike] | _ArrayLike
#: A pose returned: ``(position[3], rotation[3, 3])``.
_Pose: TypeAlias = tuple[_Vector, _Matrix]

class WbcError(ValueError):
    """Base class of every error raised by wbc (a ValueError)."""

class ModelError(WbcError):
    """The robot model rejected a URDF, an option or a state."""

class UnknownNameError(WbcError):
    """A frame, joint, task, variable or back-end name that does not exist."""

class DimensionError(WbcError):
    """A vector or matrix of the wrong size, or an index past the end of what it indexes."""

class NotFiniteError(WbcError):
    """NaN or inf where only finite numbers are allowed."""

class InvalidParameterError(WbcError):
    """A parameter outside its admissible range."""

class InvalidWeightError(InvalidParameterError):
    """A task weight that is not symmetric positive definite (or a non-positive scalar)."""

class InvertedBoundsError(InvalidParameterError):
    """A lower bound above its upper bound."""

class FloatingBaseRequiredError(WbcError):
    """Something that exists only on a floating-base model was asked of a fixed-base one."""

class UnsupportedError(WbcError):
    """A solver or operation cannot handle this kind of task or constraint."""

class InvalidArgumentError(WbcError):
    """Any other invalid argument, with its explanation."""

class Model:
    """A rigid-body model read from URDF or a compiled MuJoCo model, with its state (MuJoCo's
    conventions).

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

    @staticmethod
    def from_mujoco(mj_model: object, root: str | None = None) -> Model:
        """The model of a compiled ``mujoco.MjModel``, in MuJoCo's joint order and coordinates:
        bodies then sites as frames (unnamed ones ``body{id}``/``site{id}``), hinge and slide
        joints (several per body, at their anchors, with ``ref``), one free joint, armature,
        ranges, damping and springs (in ``bias_forces``), effort limits and the actuator map
        from the actuators (0 for unactuated joints). Raises ``UnsupportedError`` naming what it
        cannot represent (ball joints, equality constraints, tendons with forces, non-joint
        transmissions, friction loss, gravity compensation, fluid forces). ``root`` (a body
        name) takes that body's subtree only, welded to the world where it is (the bodies above
        it must have no joints); ``qpos_indices``, ``dof_indices`` and ``actuator_indices`` map
        the model to MuJoCo's arrays."""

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
        """Every URDF link, in MuJoCo's body order (from MuJoCo: the bodies but the world, then
        the sites)."""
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
    @property
    def damping(self) -> _Vector:
        """Viscous damping per dof [nv] (``dof_damping``; its force is in ``bias_forces``)."""
    @property
    def stiffness(self) -> _Vector:
        """Spring stiffness per movable joint (``jnt_stiffness``; in ``bias_forces`` and
        ``gravity_forces``)."""
    @property
    def spring_reference(self) -> _Vector:
        """Spring rest position per movable joint (``qpos_spring``)."""
    @property
    def actuator_names(self) -> list[str]:
        """Actuators in MuJoCo's order (empty for a URDF model)."""
    @property
    def actuator_to_joint(self) -> list[int]:
        """Index in ``joint_names`` of the joint each actuator drives."""
    @property
    def actuator_dof(self) -> list[int]:
        """Index in ``v`` of the dof each actuator drives: ``ctrl[actuator_indices] =
        tau[actuator_dof] / actuator_gear`` for unit-gain motors."""
    @property
    def actuator_gear(self) -> _Vector:
        """Gear of each actuator (``actuator_gear[:, 0]``)."""
    @property
    def actuator_indices(self) -> list[int]:
        """Index in MuJoCo's ``ctrl`` of each actuator."""
    @property
    def qpos_indices(self) -> list[int]:
        """Index in MuJoCo's ``qpos`` of each entry of ``q`` (``q = qpos[qpos_indices]``)."""
    @property
    def dof_indices(self) -> list[int]:
        """Index in MuJoCo's ``qvel`` of each entry of ``v`` (``v = qvel[dof_indices]``)."""
    def neutral_configuration(self) -> _Vector:
        """Zero joint positions, identity base quaternion."""
    def set_armature(self, values: _ArrayLike) -> None:
        """Set the armature (rotor inertia on the diagonal of M) of every movable joint."""
    def set_state(self, q: _ArrayLike, v: _ArrayLike) -> None:
        """Set the state and run the forward kinematics. A base quaternion within 1e-3 of unit
        norm is normalised; others, wrong lengths and NaN/inf raise ``WbcError``."""
    def integrate(self, q: _ArrayLike, v: _ArrayLike, dt: float) -> _Vector:
        """``q ⊕ v dt`` (nq), as MuJoCo's ``mj_integratePos`` (a floating base turns its quaternion by
        its body-frame angular velocity). The model's state is not changed."""
    def state(self) -> tuple[_Vector, _Vector]:
        """The state of the last ``set_state`` (q, v), quaternion normalised."""
    def frame_pose(self, name: str) -> _Pose:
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
        """ "optimal", "infeasible", "iteration_limit" or "numerical_failure"."""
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

class SolverError(WbcError):
    """A priority level of a hierarchical solver could not be solved. Raised by
    ``iHQP.solve`` as one of the subclasses below, with the failed ``level`` (0: highest
    priority) and its ``status`` as attributes."""

    level: int
    status: str

class InfeasibleError(SolverError):
    """A priority level's constraints admit no point."""

class IterationLimitError(SolverError):
    """A priority level's QP reached the iteration limit."""

class NumericalFailureError(SolverError):
    """A priority level's QP failed numerically."""

class AffineHelper:
    """``y = M x + p``, an affine map of the QP variable (OpenSoT's AffineHelper)."""

    def __init__(self, m: _ArrayLike, p: _ArrayLike | None = None) -> None: ...
    @staticmethod
    def identity(n: int) -> AffineHelper:
        """``y = x`` on an ``n``-vector ``x``."""
    @property
    def M(self) -> _Matrix: ...
    @property
    def p(self) -> _Vector: ...
    @property
    def input_size(self) -> int: ...
    @property
    def output_size(self) -> int: ...
    def get_value(self, x: _ArrayLike) -> _Vector:
        """``M x + p``."""
    def __add__(self, other: AffineHelper | _ArrayLike) -> AffineHelper: ...
    def __sub__(self, other: AffineHelper | _ArrayLike) -> AffineHelper: ...
    def __rmul__(self, k: float | _ArrayLike) -> AffineHelper: ...
    def __rmatmul__(self, k: _ArrayLike) -> AffineHelper: ...
    def __truediv__(self, other: AffineHelper) -> AffineHelper:
        """Vertical concatenation."""
    def vstack(self, other: AffineHelper) -> AffineHelper: ...

class OptvarHelper:
    """Named slices of the QP variable (OpenSoT's OptvarHelper)."""

    def __init__(self, variables: Mapping[str, int] | Sequence[tuple[str, int]]) -> None:
        """Variables in order: ``{"qddot": nv, "f1": 3, ...}`` or ``[("qddot", nv), ...]``."""
    def get_variable(self, name: str) -> AffineHelper: ...
    @property
    def size(self) -> int: ...
    @property
    def names(self) -> list[str]: ...

class Task:
    """Base class of every task: ``{A, b, W, c}``, cost ``||A x - b||²_W + cᵀx``.

    Operators (OpenSoT): ``T1 + T2`` soft priority, ``a * T`` / ``W * T`` weight (returns T),
    ``T % [rows]`` sub-task, ``T1 / T2`` hard priority (an AutoStack), ``T << C`` a local
    constraint (returns T).
    """

    @property
    def name(self) -> str: ...
    def get_A(self) -> _Matrix:
        """``A`` (rows x size of x) at the last update."""
    def get_b(self) -> _Vector:
        """``b`` at the last update."""
    def get_c(self) -> _Vector:
        """The linear term ``c``."""
    def get_weight(self) -> _Matrix:
        """The weight ``W``."""
    def set_weight(self, w: float | _ArrayLike) -> None:
        """A scalar ``w > 0`` (W = w I) or a symmetric positive-definite matrix."""
    def get_lambda(self) -> float: ...
    def set_lambda(self, value: float) -> None:
        """Set the gain lambda (finite, >= 0)."""
    def set_active(self, active: bool = True) -> None:
        """OpenSoT's ``setActive``: an inactive task contributes nothing (rows kept, zero: same
        QP shape; weight, gains, references kept); back on, it recomputes at the next
        ``update()``. On a sum, every part; on a subtask, the task it selects rows of."""
    def is_active(self) -> bool:
        """Whether the task contributes (a composite: while any part does)."""
    def set_active_joints_mask(self, mask: Sequence[bool]) -> None:
        """Restrict the task to the joints (columns of its variable) marked True."""
    def get_active_joints_mask(self) -> list[bool]: ...
    def update(self) -> None:
        """Recompute ``A``, ``b`` from the model (``stack.update()`` does it for all tasks)."""
    def __add__(self, other: Task) -> Task: ...
    def __rmul__(self, w: float | _ArrayLike) -> Self: ...
    def __mul__(self, w: float | _ArrayLike) -> Self: ...
    def __mod__(self, rows: Sequence[int]) -> Task: ...
    def __truediv__(self, other: Task | AutoStack) -> AutoStack: ...
    def __lshift__(self, c: Constraint) -> Self: ...

class GenericTask(Task):
    """``GenericTask(A, b, variable=None, name=None)``: the constant cost ``||A y - b||²``."""

    @overload
    def __init__(
        self,
        a: _ArrayLike,
        b: _ArrayLike,
        variable: AffineHelper | None = None,
        name: str | None = None,
    ) -> None:
        """The name defaults to ``"GenericTask"``; OpenSoT's order (name first) is accepted."""
    @overload
    def __init__(
        self,
        name: str,
        a: _ArrayLike,
        b: _ArrayLike,
        variable: AffineHelper | None = None,
    ) -> None: ...
    def set_A_b(self, a: _ArrayLike, b: _ArrayLike) -> None:
        """Replace ``A`` and ``b`` (same sizes)."""

class Constraint:
    """Base class of every constraint: ``l <= C x <= u`` (a bound when ``C = I`` on a slice)."""

    @property
    def name(self) -> str: ...
    def get_C(self) -> _Matrix:
        """``C`` at the last update (0 rows for a bound)."""
    def get_lower_bound(self) -> _Vector: ...
    def get_upper_bound(self) -> _Vector: ...
    def is_bound(self) -> bool: ...
    def update(self) -> None:
        """Recompute from the model."""
    def set_active(self, active: bool = True) -> None:
        """OpenSoT's ``setActive``: an inactive constraint is dropped from its level (rows kept,
        zero, limits ±inf: same QP shape); back on, it recomputes at the next ``update()``."""
    def is_active(self) -> bool: ...
    def set_relaxable(self, relaxable: bool = True) -> None:
        """Enforced whenever the level can be solved with these rows; when it cannot, widened by
        the least amount (least squares) that makes it feasible (``iHQP.relaxation`` reports it).
        Read when a solver is built; on an aggregate, every part. Bounds cannot be relaxed."""
    def is_relaxable(self) -> bool: ...
    def __lshift__(self, other: Constraint) -> Constraint:
        """Both constraints together."""

class GenericConstraint(Constraint):
    """``GenericConstraint(C, l, u, variable=None, name=None)``: constant rows ``l <= C y <= u``."""

    @overload
    def __init__(
        self,
        c: _ArrayLike,
        l: _ArrayLike,
        u: _ArrayLike,
        variable: AffineHelper | None = None,
        name: str | None = None,
    ) -> None:
        """The name defaults to ``"GenericConstraint"``; OpenSoT's order (name first) is accepted."""
    @overload
    def __init__(
        self,
        name: str,
        c: _ArrayLike,
        l: _ArrayLike,
        u: _ArrayLike,
        variable: AffineHelper | None = None,
    ) -> None: ...

class Bounds(Constraint):
    """``Bounds(l, u, variable=None, name=None)``: ``l <= y <= u``."""

    @overload
    def __init__(
        self,
        l: _ArrayLike,
        u: _ArrayLike,
        variable: AffineHelper | None = None,
        name: str | None = None,
    ) -> None:
        """The name defaults to ``"Bounds"``; OpenSoT's order (name first) is accepted."""
    @overload
    def __init__(
        self,
        name: str,
        l: _ArrayLike,
        u: _ArrayLike,
        variable: AffineHelper | None = None,
    ) -> None: ...

class TaskToConstraint(Constraint):
    """``TaskToConstraint(task, name=None)``: the task's rows as equalities ``A x = b``.

    OpenSoT's TaskToConstraint: e.g. a contact task imposed as hard as the dynamics in one QP
    (instead of a level above). The constraint updates the task at each of its updates and
    follows its references, gains and mask; the task's weight, linear term and local
    constraints are not carried over. The name defaults to ``<task name>_constraint``.
    """

    def __init__(self, task: Task, name: str | None = None) -> None: ...
    @property
    def task(self) -> Task:
        """The task whose rows are imposed (the very object given)."""

class AutoStack:
    """Priority levels and global constraints (OpenSoT's AutoStack)."""

    def __init__(self, task: Task) -> None:
        """A stack of one level; further levels come with ``/``, constraints with ``<<``."""
    def __truediv__(self, other: Task | AutoStack) -> AutoStack: ...
    def __lshift__(self, c: Constraint) -> Self:
        """A constraint global to every level."""
    def update(self) -> None:
        """Update every task and constraint once from the model."""
    def get_task(self, name: str) -> Task:
        """The task object named ``name`` (the very object you built)."""
    @property
    def levels(self) -> list[Task]: ...
    @property
    def constraints(self) -> list[Constraint]: ...
    def __len__(self) -> int: ...

class iHQP:
    """``iHQP(stack, backend="active_set", eps_regularisation=1e-9, on_failure="degrade",
    fallback="clarabel")``: one QP per level, levels numbered from 0 (highest priority).

    A level that its back-end cannot solve is retried: with its equalities eliminated (exact),
    then with the optimum of the levels above kept to within 1e-6 (relative), then that on
    ``fallback`` (``None``: none); ``level_fallback``/``level_retry`` say where. If it still fails:
    ``on_failure="degrade"`` returns the solution of the levels above (every global constraint
    holds; ``status``/``degraded_level`` say which level degraded), ``"raise"`` raises
    ``SolverError``. A failure of level 0 always raises.
    """

    def __init__(
        self,
        stack: AutoStack | Task,
        backend: str = "active_set",
        eps_regularisation: float = ...,
        on_failure: str = "degrade",
        fallback: str | None = ...,
    ) -> None: ...
    def solve(self, update: bool = False) -> _Vector:
        """Solve at the stack's last update (see the class docstring for failures); with
        ``update=True`` update the stack from its model first (``stack.update()`` and the solve
        in one call, one release of the GIL)."""
    @property
    def status(self) -> str:
        """``"optimal"``, ``"degraded: level <i> <status>"`` or the last error's message."""
    @property
    def level_status(self) -> list[str | None]: ...
    @property
    def degraded_level(self) -> int | None:
        """The level the last solve degraded past (``on_failure="degrade"``), or None."""
    @property
    def on_failure(self) -> str: ...
    @property
    def level_fallback(self) -> list[bool]:
        """Per level: whether the back-end failed it in the last solve, so that it was retried."""
    @property
    def level_retry(self) -> list[str | None]:
        """Per level, the last retry of the last solve: ``None``, ``"eliminated"``, ``"banded"``
        or ``"fallback"``; its outcome is the level's status."""
    def level_problem(self, i: int) -> dict[str, npt.NDArray[np.float64]]:
        """The QP level ``i`` was last handed: ``h, g, a, l, u, lb, ub`` (``QP.solve(**qp)``)."""
    @property
    def last_solution(self) -> _Vector:
        """The solution of the levels the last solve completed (after a failure of level i:
        of the levels above i)."""
    @property
    def relaxation(self) -> list[float]:
        """Per level, how far the last solve widened its relaxable rows (0.0: not at all)."""
    @property
    def stack(self) -> AutoStack: ...

def solve_all(solvers: Sequence[iHQP], update: bool = True, threads: int | None = None) -> list[_Vector]:
    """Update each solver's stack from its model (when ``update``) and solve it, the solvers
    spread over ``threads`` Rust threads (default: one per core); their solutions, in order.

    Bit for bit ``[(s.stack.update(), s.solve())[1] for s in solvers]``, each solver's
    ``status`` and warm start as after its own ``solve()``. With ``update`` every solver needs
    its own ``Model``. All are solved even if one fails; then the first failure is raised
    (a note names its index)."""

class eHQP:
    """``eHQP(stack, damping=0.0)``: equality-only hierarchy by null-space projections."""

    def __init__(self, stack: AutoStack | Task, damping: float = 0.0) -> None: ...
    def solve(self) -> _Vector: ...

#: The compiled velocity-level tasks (re-exported and typed by ``wbc.tasks.velocity``).
tasks_velocity: ModuleType
#: The compiled velocity-level constraints (re-exported and typed by ``wbc.constraints.velocity``).
constraints_velocity: ModuleType
#: The compiled acceleration-level tasks (re-exported and typed by ``wbc.tasks.acceleration``).
tasks_acceleration: ModuleType
#: The compiled acceleration-level constraints (typed by ``wbc.constraints.acceleration``).
constraints_acceleration: ModuleType
#: The compiled force constraints (typed by ``wbc.constraints.force``).
constraints_force: ModuleType

def computed_torque(model: Model, qddot: _ArrayLike) -> _Vector:
    """Joint torques (movable joints) realising ``qddot``: the joint rows of ``M qddot + h``.

    With contact forces in ``x``, use ``DynamicFeasibility.computed_torque(x)``."""
