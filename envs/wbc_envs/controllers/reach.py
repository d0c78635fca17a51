"""The whole-body controller of the reaching environments (acceleration level, ``x = qddot``).

Stack (OpenSoT algebra, solved by ``wbc.iHQP`` every physics step)::

    level 1: hand pose, W = diag(w_pos I3, w_ori I3)   (soft priority: position vs orientation)
    level 2: posture
    constraints: joint limits (viability) << velocity limits << torque limits
                 << collision avoidance (link capsules vs obstacles and floor, self pairs)

then ``tau = wbc.computed_torque(model, qddot)``. The collision constraint is relaxable
(``Constraint.set_relaxable``): when the joint, velocity and torque limits leave no
acceleration that meets every collision row, the iHQP widens those rows by the least amount
that makes level 1 feasible and solves the hierarchy as usual (status
``"collision_relaxed"``, not a fallback). When the hierarchical QP fails (``wbc.SolverError``),
the controller falls back, and says so in :class:`ControlResult`:

0. **upper levels** (``"upper_levels"``): when a lower level fails (the posture), the solution
   of the levels above it, which satisfies every constraint;
1. **Clarabel** (``"clarabel"``): the same stack solved by the interior-point back-end, for
   when the active-set back-end fails on a feasible QP;
2. **relaxed QP** (``"relaxed"``): for when the joint, velocity and torque limits exclude
   each other (e.g. a state beyond the velocity limits): one QP on ``z = [qddot; s]`` that
   keeps the torque limits hard (always feasible: ``M`` is invertible) and relaxes the active
   collision rows (slacks ``s >= 0`` penalised by ``1e6 |s|^2``) and the joint-limit bounds
   (penalty ``1e10``); cost: the level-1 task rows plus a small posture term. Solved by the
   same back-end, then by Clarabel.
3. **damping + gravity compensation** (``"damping"``): ``tau = g(q) - D v`` (``D`` from the joints' inertia),
   clipped to the effort limits.

The joint-limit constraint's maximum decelerations ``a_max`` come from the torque left after
gravity in the worst posture (:func:`braking_accelerations`).

The constraints and the fallback chain live in :class:`ConstrainedArmController`;
:class:`ReachController` adds the tasks above, and the safety filter
(:mod:`wbc_envs.controllers.safety_filter`) the task "the torque closest to a command" on the
same constraints (its relaxed QP's cost is that task's rows).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

import wbc
from wbc.constraints.acceleration import CollisionAvoidance, JointLimits, TorqueLimits, VelocityLimits
from wbc.tasks.acceleration import Cartesian, Postural
from wbc_envs.controllers.common import ControlResult, all_finite, braking_accelerations, damping_torque
from wbc_envs.robots import RobotSpec

FloatArray = npt.NDArray[np.float64]

#: Where unused obstacles of the collision constraint wait (far from everything).
PARKED_OBSTACLE = ("sphere", (0.0, 0.0, -10.0), 0.0)
FLOOR_NAME = "floor"
SLACK_PENALTY = 1e6
#: Joint-limit slacks cost much more than collision slacks: joint limits are relaxed last.
JOINT_SLACK_PENALTY = 1e10


@dataclass(frozen=True)
class ControllerParams:
    """Tuning of :class:`ReachController` (the defaults are the environment's)."""

    #: Collision avoidance: influence and safety distances (m), damper stiffness (1/s^2).
    influence_distance: float = 0.15
    safety_distance: float = 0.01
    collision_kp: float = 100.0
    #: Posture task stiffness (1/s^2), critically damped.
    posture_kp: float = 25.0
    #: Fraction of the torque left after gravity used for braking at the joint limits.
    braking_fraction: float = 0.5
    #: Regularisation ``eps |qddot|^2`` of every level (level 1 has 6 rows for 7 joints: its
    #: Hessian is singular without it). With smaller values (wbc's default 1e-9, and still
    #: 1e-5 when the task weights are at their extremes) the active-set back-end reports
    #: NumericalFailure on some of these QPs that Clarabel solves (tests/data/README.md);
    #: 1e-4 weighs 1 % of the smallest task weight (1e-2).
    eps_regularisation: float = 1e-4
    #: Damping of the last-resort fallback, as a rate (1/s) times the joint inertia.
    fallback_damping: float = 20.0


class ConstrainedArmController:
    """The constraints of the reaching stack and its fallback chain, for a fixed-base arm.

    Joint limits (viability) << velocity limits << torque limits << collision avoidance (link
    capsules vs ``n_obstacles`` obstacle slots and the floor, and the robot's self pairs; the
    collision rows relaxable). A subclass gives the tasks: :meth:`_build_stack` puts them on
    :attr:`constraints` (called at the end of ``__init__``), :meth:`_relaxation_tasks` names the
    ones whose rows are the relaxed fallback QP's cost, and :attr:`eps_regularisation` may be
    set there too. :class:`ReachController` (hand over posture) and
    :class:`wbc_envs.controllers.safety_filter.TorqueFilter` (the torque closest to a command)
    share these constraints, so the safety filter enforces exactly what the WBC mode does.

    Args:
        model: The arm's ``wbc.Model`` (its state is set at each call).
        robot: The robot (capsules, self pairs, floor links, home posture).
        dt: The physics time step (s) the discrete-time limits are written for.
        n_obstacles: Obstacle slots of the collision constraint.
        backend: The QP back-end (``"active_set"`` or ``"clarabel"``).
        params: The tuning (``ControllerParams()``).
    """

    def __init__(
        self,
        model: wbc.Model,
        robot: RobotSpec,
        *,
        dt: float,
        n_obstacles: int,
        backend: str = "active_set",
        params: ControllerParams | None = None,
    ) -> None:
        self.model = model
        self.robot = robot
        self.dt = float(dt)
        self.backend = backend
        self.params = params or ControllerParams()
        #: The regularisation ``eps |qddot|^2`` of every level (a subclass may change it).
        self.eps_regularisation = self.params.eps_regularisation
        p = self.params
        self.effort_max = model.effort_max.copy()
        self.a_max = braking_accelerations(model, p.braking_fraction)
        model.set_state(np.asarray(robot.home, dtype=float), np.zeros(model.nv))

        self.joint_limits = JointLimits(model, self.dt, a_max=self.a_max)
        self.velocity_limits = VelocityLimits(model, self.dt)
        self.torque_limits = TorqueLimits(model)
        self.obstacle_names = [f"obstacle{i}" for i in range(n_obstacles)]
        capsules = [(c.name, c.link, c.p0, c.p1, c.radius) for c in robot.capsules]
        obstacles = [(name, PARKED_OBSTACLE) for name in self.obstacle_names]
        obstacles.append((FLOOR_NAME, ("box", (0.0, 0.0, -0.5), np.eye(3), (5.0, 5.0, 0.5))))
        moving = [c for c in robot.capsules if c.link != robot.capsules[0].link]
        pairs = [(c.name, o) for c in moving for o in self.obstacle_names]
        pairs += [(robot.capsule(link).name, FLOOR_NAME) for link in robot.floor_links]
        pairs += [(robot.capsule(a).name, robot.capsule(b).name) for a, b in robot.self_collision_pairs]
        self.collision = CollisionAvoidance(
            model,
            self.dt,
            capsules,
            obstacles,
            pairs,
            influence_distance=p.influence_distance,
            safety_distance=p.safety_distance,
            kp=p.collision_kp,
        )
        # hard whenever the joint, velocity and torque limits allow it, else relaxed the least
        self.collision.set_relaxable(True)
        self.constraints = (self.joint_limits, self.velocity_limits, self.torque_limits, self.collision)
        self._reference: wbc.iHQP | None = None
        self.stack = self._build_stack()
        self.solver = self._new_solver(self.backend)

    def _build_stack(self) -> wbc.AutoStack:
        """The subclass's tasks on :attr:`constraints` (each one global to the stack)."""
        raise NotImplementedError

    def _constrained(self, stack: wbc.Task | wbc.AutoStack) -> wbc.AutoStack:
        """``stack << c`` for every constraint of :attr:`constraints`."""
        out = stack if isinstance(stack, wbc.AutoStack) else wbc.AutoStack(stack)
        for constraint in self.constraints:
            out = out << constraint
        return out

    def _new_solver(self, backend: str) -> wbc.iHQP:
        return wbc.iHQP(self.stack, backend=backend, eps_regularisation=self.eps_regularisation)

    def _relaxation_tasks(self) -> Sequence[tuple[wbc.Task, float]]:
        """The tasks (and their scales) whose rows are the cost of the relaxed fallback QP."""
        raise NotImplementedError

    def set_obstacles(self, obstacles: Sequence[tuple[FloatArray, FloatArray, float]]) -> None:
        """The obstacles of the collision constraint: capsules ``(p0, p1, radius)``, world (a
        sphere when ``p0 == p1``); the slots beyond them are parked far away."""
        if len(obstacles) > len(self.obstacle_names):
            raise ValueError(f"{len(obstacles)} obstacles for {len(self.obstacle_names)} slots")
        for i, name in enumerate(self.obstacle_names):
            if i < len(obstacles):
                p0, p1, radius = obstacles[i]
                self.collision.set_obstacle(name, ("capsule", np.asarray(p0), np.asarray(p1), float(radius)))
            else:
                self.collision.set_obstacle(name, PARKED_OBSTACLE)

    def restart(self) -> None:
        """Rebuild the solvers, so that no warm start carries over between episodes (same seed,
        same actions: same torques)."""
        self.solver = self._new_solver(self.backend)
        self._reference = None

    # -- control ---------------------------------------------------------------------------

    def compute(self, qpos: FloatArray, qvel: FloatArray) -> ControlResult:
        """The torque for the state ``(qpos, qvel)``; never NaN, never raises on a QP failure."""
        start = time.perf_counter_ns()
        model = self.model
        model.set_state(qpos, qvel)
        self._before_update()
        status, fallback = "optimal", False
        try:
            qddot = self.solver.solve(update=True)
            if max(self.solver.relaxation) > 0.0:
                status = "collision_relaxed"
        except wbc.SolverError:
            fallback = True
            qddot = None
            if self.solver.level_status[0] == "optimal":
                # a lower level failed: the levels above hold every constraint already
                status, qddot = "upper_levels", self.solver.last_solution
            if qddot is None and self.backend != "clarabel":
                qddot = self._reference_qddot()
                status = "clarabel"
            if qddot is None:
                status, qddot = "relaxed", self._relaxed_qddot()
        if qddot is not None:
            torque = wbc.computed_torque(model, qddot)
        else:
            status = "damping"
            torque = self._damping_torque(qvel)
        if not all_finite(torque):
            status, fallback = "damping", True
            torque = self._damping_torque(qvel)
        elapsed = (time.perf_counter_ns() - start) * 1e-3
        return ControlResult(torque=torque, status=status, fallback=fallback, solve_us=elapsed)

    def _before_update(self) -> None:
        """Called after ``set_state``, before ``stack.update()``: a subclass sets its task rows."""

    def _reference_qddot(self) -> FloatArray | None:
        """The same stack solved by Clarabel (the back-end failed, or the QP is infeasible)."""
        if self._reference is None:
            self._reference = self._new_solver("clarabel")
        try:
            return self._reference.solve()
        except wbc.SolverError:
            if self._reference.level_status[0] == "optimal":
                return self._reference.last_solution
            return None

    def _damping_torque(self, qvel: FloatArray) -> FloatArray:
        """``g(q) - D v`` within the effort limits (the model holds the current state)."""
        return damping_torque(self.model, qvel, self.params.fallback_damping, self.effort_max)

    def _relaxed_qddot(self) -> FloatArray | None:
        """Fallback 2: the slack-relaxed QP (see the module docstring), or None if it fails.

        Reached when the joint, velocity and torque limits exclude each other (the iHQP
        already relaxes the collision rows alone): collision rows and joint-limit bounds get
        slacks, the torque limits stay hard.
        """
        n = self.model.nv
        h = 2.0 * self.eps_regularisation * np.eye(n)
        g = np.zeros(n)
        for task, scale in self._relaxation_tasks():
            a, b, w = task.get_A(), task.get_b(), task.get_weight()
            h += 2.0 * scale * a.T @ w @ a
            g -= 2.0 * scale * a.T @ w @ b
        # the joint-limit bounds include the velocity limits and never cross, even in a state
        # that is not viable (the velocity-limit bounds can then exclude them)
        lo, hi = self.joint_limits.get_lower_bound(), self.joint_limits.get_upper_bound()
        c_ca, l_ca = self.collision.get_C(), self.collision.get_lower_bound()
        active = np.isfinite(l_ca)
        torque_rows = (
            self.torque_limits.get_C(),
            self.torque_limits.get_lower_bound(),
            self.torque_limits.get_upper_bound(),
        )
        return self._slack_qp(h, g, lo, hi, c_ca[active], l_ca[active], torque_rows)

    def _slack_qp(
        self,
        h: FloatArray,
        g: FloatArray,
        lo: FloatArray,
        hi: FloatArray,
        c_ca: FloatArray,
        l_ca: FloatArray,
        torque_rows: tuple[FloatArray, FloatArray, FloatArray],
    ) -> FloatArray | None:
        """``min cost(qddot) + penalty |s|^2`` with ``C_ca qddot + s_ca >= l_ca``, torque rows
        hard, and the joint bounds relaxed as ``lo - s <= qddot <= hi + s``."""
        n, k = h.shape[0], c_ca.shape[0]
        n_slack = k + n
        size = n + n_slack
        c_tl, l_tl, u_tl = torque_rows
        joint_slack = np.hstack([np.eye(n), np.zeros((n, k)), np.eye(n)])
        rows = [
            np.hstack([c_ca, np.eye(k), np.zeros((k, n))]),
            np.hstack([c_tl, np.zeros((n, n_slack))]),
            joint_slack,
            joint_slack * np.concatenate([np.ones(n), np.ones(k), -np.ones(n)]),
        ]
        lower = [l_ca, l_tl, lo, np.full(n, -np.inf)]
        upper = [np.full(k, np.inf), u_tl, np.full(n, np.inf), hi]
        lb = np.concatenate([np.full(n, -np.inf), np.zeros(n_slack)])
        ub = np.full(size, np.inf)
        hz = np.zeros((size, size))
        hz[:n, :n] = h
        penalty = np.concatenate([np.full(k, SLACK_PENALTY), np.full(n, JOINT_SLACK_PENALTY)])
        hz[n:, n:] = np.diag(2.0 * penalty)
        gz = np.concatenate([g, np.zeros(n_slack)])
        a_all = np.vstack(rows)
        for backend in dict.fromkeys((self.backend, "clarabel")):
            qp = wbc.QP(size, a_all.shape[0], backend=backend)
            try:
                z = qp.solve(hz, gz, a_all, np.concatenate(lower), np.concatenate(upper), lb, ub)
            except wbc.WbcError:  # e.g. crossed torque bounds: no solution from this back-end
                continue
            if qp.status == "optimal" and np.all(np.isfinite(z)):
                return z[:n]
        return None


class ReachController(ConstrainedArmController):
    """Hand position and orientation over posture, under joint, torque and collision limits."""

    def _build_stack(self) -> wbc.AutoStack:
        # One Cartesian task with block weights: the same cost as w_pos * (hand % [0, 1, 2]) +
        # w_ori * (hand % [3, 4, 5]), with the task computed once per update.
        self.hand = Cartesian("hand", self.model, self.robot.end_effector)
        self.posture = Postural(self.model)
        self.posture.set_kp(self.params.posture_kp)
        self.posture.set_reference(np.asarray(self.robot.home, dtype=float))
        self._weight = np.ones(6)
        return self._constrained(self.hand / self.posture)

    def _relaxation_tasks(self) -> Sequence[tuple[wbc.Task, float]]:
        return ((self.hand, 1.0), (self.posture, 1e-3))

    # -- references ------------------------------------------------------------------------

    def reset(
        self,
        *,
        obstacles: Sequence[tuple[FloatArray, FloatArray, float]],
        hand_rotation: FloatArray,
        posture: FloatArray,
        command: FloatArray,
    ) -> None:
        """Start an episode: obstacles (capsules ``(p0, p1, radius)``, world), references.

        The solver is rebuilt so that its warm start does not carry over between episodes
        (same seed, same actions: same torques).
        """
        self.set_obstacles(obstacles)
        self._rotation = np.asarray(hand_rotation, dtype=float).copy()
        self.posture.set_reference(np.asarray(posture, dtype=float))
        self.set_references(command=command, position_weight=1.0, orientation_weight=1.0, stiffness=100.0)
        self.restart()

    def set_references(
        self, *, command: FloatArray, position_weight: float, orientation_weight: float, stiffness: float
    ) -> None:
        """The policy's references: hand target, task weights, Cartesian stiffness (1/s^2)."""
        self.hand.set_reference((np.asarray(command, dtype=float), self._rotation))
        self.hand.set_kp(float(stiffness))  # Kd follows: critically damped
        self._weight[:3] = position_weight
        self._weight[3:] = orientation_weight
        self.hand.set_weight(np.diag(self._weight))
