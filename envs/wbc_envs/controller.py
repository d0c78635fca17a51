"""The whole-body controller of the reaching environments (acceleration level, ``x = qddot``).

Stack (OpenSoT algebra, solved by ``wbc.iHQP`` every physics step)::

    level 1: w_pos * hand position + w_ori * hand orientation   (soft priority)
    level 2: posture
    constraints: joint limits (viability) << velocity limits << torque limits
                 << collision avoidance (link capsules vs obstacles and floor, self pairs)

then ``tau = wbc.computed_torque(model, qddot)``. When the hierarchical QP fails
(``wbc.SolverError``), the controller falls back, and says so in :class:`ControlResult`:

0. **upper levels**: when a lower level fails (the posture), the solution of the levels
   above it, which satisfies every constraint;
1. **relaxed QP**: one QP on ``z = [qddot; s]`` that keeps the torque limits hard (always
   feasible: ``M`` is invertible) and relaxes the joint-limit bounds and the active
   collision rows by slacks ``s >= 0`` penalised by ``1e6 |s|^2``; cost: the level-1 task rows
   plus a small posture term. Solved by the same back-end, then by Clarabel.
2. **damping + gravity compensation**: ``tau = g(q) - D v`` (``D`` from the joints' inertia),
   clipped to the effort limits.

The joint-limit constraint's maximum decelerations ``a_max`` come from the torque left after
gravity in the worst posture (:func:`braking_accelerations`).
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
from wbc_envs.robots import RobotSpec

FloatArray = npt.NDArray[np.float64]

#: Where unused obstacles of the collision constraint wait (far from everything).
PARKED_OBSTACLE = ("sphere", (0.0, 0.0, -10.0), 0.0)
FLOOR_NAME = "floor"
SLACK_PENALTY = 1e6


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
    #: Hessian is singular without it; 1e-9, wbc's default, leaves the active-set back-end
    #: with a nearly singular problem that it sometimes fails on).
    eps_regularisation: float = 1e-7
    #: Damping of the last-resort fallback, as a rate (1/s) times the joint inertia.
    fallback_damping: float = 20.0


@dataclass(frozen=True)
class ControlResult:
    """One physics step of the controller."""

    torque: FloatArray
    #: ``"optimal"`` (hierarchical QP), ``"upper_levels"`` (a lower level failed), ``"relaxed"``
    #: (slack QP), ``"damping"`` (last resort).
    status: str
    fallback: bool
    #: Wall time of set_state + update + solve + computed torque (µs).
    solve_us: float


def braking_accelerations(
    model: wbc.Model, fraction: float, samples: int = 500, seed: int = 0
) -> FloatArray:
    """Decelerations ``a_max`` (one per joint) for the joint-limit constraint.

    ``a_j = fraction * (tau_j - max|g_j|) / max M_jj`` over ``samples`` random joint positions
    (seeded): the torque left after gravity in the worst posture, over the largest inertia.
    Coupling and Coriolis forces are left to the torque-limit rows (when they conflict, the
    controller's fallback takes over). The model's state is changed.
    """
    rng = np.random.default_rng(seed)
    tau = model.effort_max
    inertia = np.zeros(tau.size)
    gravity = np.zeros(tau.size)
    for _ in range(samples):
        model.set_state(rng.uniform(model.q_min, model.q_max), np.zeros(model.nv))
        inertia = np.maximum(inertia, np.diag(model.mass_matrix()))
        gravity = np.maximum(gravity, np.abs(model.gravity_forces()))
    if np.any(gravity >= tau):
        raise ValueError(f"gravity torques {gravity} reach the effort limits {tau}")
    return fraction * (tau - gravity) / inertia


class ReachController:
    """Hand position and orientation over posture, under joint, torque and collision limits."""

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
        p = self.params
        self.effort_max = model.effort_max.copy()
        self.a_max = braking_accelerations(model, p.braking_fraction)
        model.set_state(np.asarray(robot.home, dtype=float), np.zeros(model.nv))

        self.hand = Cartesian("hand", model, robot.end_effector)
        self.position = self.hand % [0, 1, 2]
        self.orientation = self.hand % [3, 4, 5]
        self.posture = Postural(model)
        self.posture.set_kp(p.posture_kp)
        self.posture.set_reference(np.asarray(robot.home, dtype=float))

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
        self.constraints = (self.joint_limits, self.velocity_limits, self.torque_limits, self.collision)
        self.stack = (
            (self.position + self.orientation)
            / self.posture
            << self.joint_limits
            << self.velocity_limits
            << self.torque_limits
            << self.collision
        )
        self.solver = wbc.iHQP(self.stack, backend=backend, eps_regularisation=p.eps_regularisation)
        self._qddot = np.zeros(model.nv)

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
        if len(obstacles) > len(self.obstacle_names):
            raise ValueError(f"{len(obstacles)} obstacles for {len(self.obstacle_names)} slots")
        for i, name in enumerate(self.obstacle_names):
            if i < len(obstacles):
                p0, p1, radius = obstacles[i]
                self.collision.set_obstacle(name, ("capsule", np.asarray(p0), np.asarray(p1), float(radius)))
            else:
                self.collision.set_obstacle(name, PARKED_OBSTACLE)
        self._rotation = np.asarray(hand_rotation, dtype=float).copy()
        self.posture.set_reference(np.asarray(posture, dtype=float))
        self.set_references(command=command, position_weight=1.0, orientation_weight=1.0, stiffness=100.0)
        self.solver = wbc.iHQP(self.stack, backend=self.backend, eps_regularisation=self.params.eps_regularisation)

    def set_references(
        self, *, command: FloatArray, position_weight: float, orientation_weight: float, stiffness: float
    ) -> None:
        """The policy's references: hand target, task weights, Cartesian stiffness (1/s^2)."""
        self.hand.set_reference((np.asarray(command, dtype=float), self._rotation))
        self.hand.set_kp(float(stiffness))  # Kd follows: critically damped
        self.position.set_weight(float(position_weight))
        self.orientation.set_weight(float(orientation_weight))

    # -- control ---------------------------------------------------------------------------

    def compute(self, qpos: FloatArray, qvel: FloatArray) -> ControlResult:
        """The torque for the state ``(qpos, qvel)``; never NaN, never raises on a QP failure."""
        start = time.perf_counter_ns()
        model = self.model
        model.set_state(qpos, qvel)
        self.stack.update()
        status, fallback = "optimal", False
        try:
            qddot = self.solver.solve()
        except wbc.SolverError:
            fallback = True
            qddot = None
            if self.solver.level_status[0] == "optimal":
                # a lower level failed: the levels above hold every constraint already
                status, qddot = "upper_levels", self.solver.last_solution
            if qddot is None:
                status, qddot = "relaxed", self._relaxed_qddot()
        if qddot is not None:
            torque = wbc.computed_torque(model, qddot)
        else:
            status = "damping"
            torque = self._damping_torque(qvel)
        if not np.all(np.isfinite(torque)):
            status, fallback = "damping", True
            torque = self._damping_torque(qvel)
        elapsed = (time.perf_counter_ns() - start) * 1e-3
        return ControlResult(torque=torque, status=status, fallback=fallback, solve_us=elapsed)

    def _damping_torque(self, qvel: FloatArray) -> FloatArray:
        """``g(q) - D v`` within the effort limits (the model holds the current state)."""
        inertia = np.diag(self.model.mass_matrix())
        torque = self.model.gravity_forces() - self.params.fallback_damping * inertia * np.asarray(qvel)
        torque = np.where(np.isfinite(torque), torque, 0.0)
        return np.clip(torque, -self.effort_max, self.effort_max)

    def _relaxed_qddot(self) -> FloatArray | None:
        """Fallback 1: the slack-relaxed QP (see the module docstring), or None if it fails."""
        n = self.model.nv
        level1 = [self.position, self.orientation]
        h = 1e-6 * np.eye(n)
        g = np.zeros(n)
        for task in level1:
            a, b, w = task.get_A(), task.get_b(), task.get_weight()
            h += a.T @ w @ a
            g -= a.T @ w @ b
        a, b = self.posture.get_A(), self.posture.get_b()
        h += 1e-3 * a.T @ a
        g -= 1e-3 * a.T @ b
        # soft rows: joint-limit bounds and the active collision rows; hard: torque limits
        jl_lo, jl_hi = self.joint_limits.get_lower_bound(), self.joint_limits.get_upper_bound()
        c_ca = self.collision.get_C()
        l_ca = self.collision.get_lower_bound()
        active = np.isfinite(l_ca)
        c_ca, l_ca = c_ca[active], l_ca[active]
        n_soft = n + c_ca.shape[0]
        c_tl = self.torque_limits.get_C()
        rows = [
            np.hstack([np.eye(n), np.eye(n), np.zeros((n, n_soft - n))]),  # qdd + s >= lo
            np.hstack([np.eye(n), -np.eye(n), np.zeros((n, n_soft - n))]),  # qdd - s <= hi
            np.hstack([c_ca, np.zeros((c_ca.shape[0], n)), np.eye(c_ca.shape[0])]),  # C qdd + s >= l
            np.hstack([c_tl, np.zeros((c_tl.shape[0], n_soft))]),
        ]
        inf = np.full(n, np.inf)
        lower = np.concatenate([jl_lo, -inf, l_ca, self.torque_limits.get_lower_bound()])
        upper = np.concatenate([inf, jl_hi, np.full(c_ca.shape[0], np.inf), self.torque_limits.get_upper_bound()])
        hz = np.zeros((n + n_soft, n + n_soft))
        hz[:n, :n] = h
        hz[n:, n:] = SLACK_PENALTY * np.eye(n_soft)
        gz = np.concatenate([g, np.zeros(n_soft)])
        lb = np.concatenate([np.full(n, -np.inf), np.zeros(n_soft)])
        ub = np.full(n + n_soft, np.inf)
        a_all = np.vstack(rows)
        for backend in dict.fromkeys((self.backend, "clarabel")):
            qp = wbc.QP(n + n_soft, a_all.shape[0], backend=backend)
            z = qp.solve(hz, gz, a_all, lower, upper, lb, ub)
            if qp.status == "optimal" and np.all(np.isfinite(z)):
                return z[:n]
        return None
