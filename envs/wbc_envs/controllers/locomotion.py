"""Whole-body locomotion: the stance stack with contacts that come and go, and a walking
controller that follows a velocity command with a gait, swing trajectories and footholds.

:class:`LocomotionController` is :class:`~wbc_envs.controllers.stance.StanceController` (its
stack, constraints and fallbacks) with one more task per foot in the first level: the foot's
position (``Cartesian(foot) % [0, 1, 2]``, weight ``foot_weight``, stiffness ``foot_kp``,
critically damped). :meth:`~LocomotionController.set_stance` switches each foot between

* stance: its contact task on, its swing task off, its force free within the friction cone and
  at least ``f_min``;
* swing: its contact task off, its swing task on, its force released (zero),

with ``set_active`` and ``set_released``: the QP keeps its shape (and its warm start) across a
switch.

:class:`Walker` drives it from a velocity command ``(v_x, v_y, omega_z)`` (the base's heading
frame): a :class:`~wbc_envs.controllers.gait.GaitScheduler` says which feet stand; the base's
reference moves at the command (position and yaw integrated, kept within ``leash`` of the
measured base, height and roll/pitch held, twist as feed-forward); a swinging foot follows
:func:`~wbc_envs.controllers.gait.swing_trajectory` from where it lifted off to the
:func:`~wbc_envs.controllers.gait.raibert_foothold` of its hip (its nominal position: where the
foot stood in the home stance, relative to the base's heading frame), recomputed at every
step. :class:`WalkModifiers` are what a policy may add: velocity and height offsets, foothold
offsets, the swing apex, task weights.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

import wbc
from wbc.tasks.acceleration import Cartesian
from wbc_envs.controllers.common import ControlResult
from wbc_envs.controllers.gait import Gait, GaitScheduler, raibert_foothold, swing_trajectory, trot
from wbc_envs.controllers.stance import StanceController, StanceParams
from wbc_envs.robots import RobotSpec

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class LocomotionParams:
    """Tuning of :class:`LocomotionController` and :class:`Walker`."""

    #: The stance stack's settings (the base's whole pose, no CoM task, by default).
    stance: StanceParams = field(
        default_factory=lambda: StanceParams(
            com_weight=None,
            base_task="pose",
            base_weight=1.0,
            f_min=1.0,
            limit_margin=0.02,
            velocity_margin=0.2,
        )
    )
    #: Weight of each swing-foot task (first level).
    foot_weight: float = 1.0
    #: Stiffness of the swing-foot tasks (1/s^2), critically damped.
    foot_kp: float = 900.0
    #: Stiffness of the base task: horizontal position, height, orientation (1/s^2).
    base_kp: tuple[float, float, float] = (50.0, 200.0, 200.0)
    #: Apex of a swing above the straight line from lift-off to touch-down (m).
    apex: float = 0.08
    #: How far the base's horizontal reference may lead or trail the base (m), and its yaw (rad).
    leash: tuple[float, float] = (0.05, 0.2)

    def __post_init__(self) -> None:
        for name in ("foot_weight", "foot_kp", "apex"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)!r}")
        if len(self.base_kp) != 3 or min(self.base_kp) <= 0.0:
            raise ValueError(f"base_kp must be three gains > 0, got {self.base_kp!r}")
        if len(self.leash) != 2 or min(self.leash) <= 0.0:
            raise ValueError(f"leash must be (m, rad) > 0, got {self.leash!r}")


class LocomotionController(StanceController):
    """The stance stack plus a swing task per foot, feet switched by :meth:`set_stance`."""

    def __init__(
        self,
        model: wbc.Model,
        robot: RobotSpec,
        *,
        dt: float,
        backend: str = "active_set",
        params: LocomotionParams | None = None,
    ) -> None:
        self.locomotion = params or LocomotionParams()
        if self.locomotion.stance.contacts != "points" or any(len(c.points) != 1 for c in robot.contacts):
            raise ValueError("LocomotionController needs one contact point per foot (contacts='points')")
        super().__init__(model, robot, dt=dt, backend=backend, params=self.locomotion.stance)
        self.stance = np.ones(len(robot.contacts), dtype=bool)

    def _first_level(self, qddot: wbc.AffineHelper) -> wbc.Task:
        """The stance level plus the swing-foot position tasks (inactive until a foot swings)."""
        level = super()._first_level(qddot)
        self.swing_feet = [
            Cartesian(self.model, c.frame, "world", qddot, name=f"swing_{c.frame}") for c in self.robot.contacts
        ]
        #: The position rows of each swing task, as the first level holds them (their weight is
        #: theirs, not the Cartesian task's).
        self.swing_rows = [foot % [0, 1, 2] for foot in self.swing_feet]
        for foot, rows in zip(self.swing_feet, self.swing_rows, strict=True):
            foot.set_kp(self.locomotion.foot_kp)
            level = level + self.locomotion.foot_weight * rows
            foot.set_active(False)
        return level

    def set_stance(self, stance: npt.ArrayLike) -> None:
        """Which feet stand (bool per foot); the others swing (see the module docstring)."""
        stance = np.asarray(stance, dtype=bool)
        if stance.shape != self.stance.shape:
            raise ValueError(f"stance needs one entry per foot ({self.stance.size}), got shape {stance.shape}")
        for i in np.flatnonzero(stance != self.stance):
            on = bool(stance[i])
            self.contacts[i].set_active(on)
            self.pressed[i].set_released(not on)
            self.swing_feet[i].set_active(not on)
        self.stance = stance.copy()

    def set_swing_reference(
        self, foot: int, position: FloatArray, velocity: FloatArray, acceleration: FloatArray
    ) -> None:
        """The reference (world) of a swinging foot's position."""
        task = self.swing_feet[foot]
        zero = np.zeros(3)
        task.set_reference(
            (position, np.eye(3)), np.concatenate([velocity, zero]), np.concatenate([acceleration, zero])
        )


@dataclass(frozen=True)
class WalkModifiers:
    """What a policy adds to :class:`Walker`'s hand-written references (zeros: none)."""

    #: Added to the command (v_x, v_y in the heading frame, m/s; omega_z, rad/s).
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    #: Added to the base's height reference (m).
    height: float = 0.0
    #: Per foot, added to its heuristic foothold (heading frame, m): shape (feet, 2).
    footholds: FloatArray | None = None
    #: The swing apex (m; None: the params').
    apex: float | None = None
    #: Weights of the base, swing-foot and posture tasks (None: the params', posture 1).
    weights: tuple[float, float, float] | None = None


def _yaw(rotation: FloatArray) -> float:
    return float(np.arctan2(rotation[1, 0], rotation[0, 0]))


def _rot_z(angle: float) -> FloatArray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class Walker:
    """Follows a velocity command with a gait (see the module docstring). Built at the model's
    current state, the home stance: the base height and the feet's nominal positions."""

    def __init__(
        self,
        model: wbc.Model,
        robot: RobotSpec,
        *,
        dt: float,
        gait: Gait | None = None,
        backend: str = "active_set",
        params: LocomotionParams | None = None,
    ) -> None:
        self.model = model
        self.robot = robot
        self.dt = float(dt)
        self.controller = LocomotionController(model, robot, dt=dt, backend=backend, params=params)
        self.params = self.controller.locomotion
        self.scheduler = GaitScheduler(gait or trot())
        position, rotation = model.frame_pose(robot.base_frame)
        heading = _rot_z(_yaw(rotation))
        feet = np.array([model.frame_pose(f)[0] for f in robot.feet])
        #: Each foot's home position relative to the base, in the heading frame.
        self.nominal = (feet - position) @ heading
        self.foot_height = feet[:, 2].copy()
        self.height = float(position[2])
        self.command = np.zeros(3)
        self.reset()

    def reset(self, gait: Gait | None = None) -> None:
        """Start over at the model's current state: references at the current base pose, the
        gait at time 0 (every foot standing)."""
        self.controller.reset()
        self.scheduler.reset(gait)
        self.controller.set_stance(np.ones(len(self.robot.feet), dtype=bool))
        position, rotation = self.model.frame_pose(self.robot.base_frame)
        self.reference_xy = position[:2].copy()
        self.reference_yaw = _yaw(rotation)
        self.lift_off = np.array([self.model.frame_pose(f)[0] for f in self.robot.feet])
        self.targets = self.lift_off.copy()
        kp_xy, kp_z, kp_rot = self.params.base_kp
        self.controller.base.set_kp(np.array([kp_xy, kp_xy, kp_z, kp_rot, kp_rot, kp_rot]))

    def set_command(self, command: npt.ArrayLike) -> None:
        """The velocity command ``(v_x, v_y, omega_z)`` (heading frame; m/s, rad/s)."""
        command = np.asarray(command, dtype=float)
        if command.shape != (3,) or not np.all(np.isfinite(command)):
            raise ValueError(f"command must be 3 finite numbers (v_x, v_y, omega_z), got {command!r}")
        self.command = command.copy()

    def compute(
        self,
        qpos: FloatArray,
        qvel: FloatArray,
        touching: npt.ArrayLike | None = None,
        modifiers: WalkModifiers | None = None,
    ) -> ControlResult:
        """The torques of one physics step at ``(qpos, qvel)``; ``touching`` (bool per foot,
        measured) applies the gait's early-contact rule. The result's ``solve_us`` is the whole
        step's wall time: the plan (gait, base reference, footholds, swing references) and the
        controller's set_state + update + solve + computed torque."""
        start = time.perf_counter_ns()
        mods = modifiers or WalkModifiers()
        model, controller, scheduler = self.model, self.controller, self.scheduler
        model.set_state(qpos, qvel)
        previous = controller.stance
        scheduler.update(self.dt, touching)
        stance = scheduler.stance
        for i in np.flatnonzero(previous & ~stance):
            self.lift_off[i] = model.frame_pose(self.robot.feet[i])[0]
        controller.set_stance(stance)
        command = self.command + np.asarray(mods.velocity, dtype=float)
        base_position, base_rotation = model.frame_pose(self.robot.base_frame)
        base_velocity = model.frame_velocity(self.robot.base_frame)
        yaw = _yaw(base_rotation)
        self._move_base_reference(command, base_position, yaw, mods.height)
        heading = _rot_z(yaw)
        v_world = heading[:2, :2] @ command[:2]
        apex = self.params.apex if mods.apex is None else float(mods.apex)
        gait = scheduler.gait
        time_left = scheduler.time_to_touchdown()
        for i in np.flatnonzero(~stance):
            t = float(time_left[i])
            turn = _rot_z(yaw + command[2] * t)
            hip = base_position[:2] + base_velocity[:2] * t + (turn @ self.nominal[i])[:2]
            foothold = raibert_foothold(hip, base_velocity[:2], v_world, gait.stance_time, self.height)
            if mods.footholds is not None:
                foothold = foothold + heading[:2, :2] @ np.asarray(mods.footholds, dtype=float)[i]
            self.targets[i] = (*foothold, self.foot_height[i])
            p, v, a = swing_trajectory(self.lift_off[i], self.targets[i], apex, scheduler.progress[i], gait.swing_time)
            controller.set_swing_reference(int(i), p, v, a)
        defaults = (self.params.stance.base_weight, self.params.foot_weight, 1.0)
        w_base, w_foot, w_posture = (float(w) for w in (mods.weights or defaults))
        controller.base_level.set_weight(w_base)
        for rows in controller.swing_rows:
            rows.set_weight(w_foot)
        controller.set_posture_weight(w_posture)
        return controller.compute_at_model_state(qvel, start)

    def _move_base_reference(self, command: FloatArray, position: FloatArray, yaw: float, height: float) -> None:
        """Integrate the command into the base's reference, within the leash of the measured base."""
        dt = self.dt
        self.reference_yaw += command[2] * dt
        reach, turn = self.params.leash
        self.reference_yaw = yaw + float(np.clip(self.reference_yaw - yaw, -turn, turn))
        heading = _rot_z(self.reference_yaw)
        v_world = heading[:2, :2] @ command[:2]
        self.reference_xy += v_world * dt
        lead = self.reference_xy - position[:2]
        norm = float(np.linalg.norm(lead))
        if norm > reach:
            self.reference_xy = position[:2] + lead * (reach / norm)
        target = np.array([*self.reference_xy, self.height + height])
        twist = np.array([*v_world, 0.0, 0.0, 0.0, command[2]])
        self.controller.base.set_reference((target, heading), twist, np.zeros(6))
