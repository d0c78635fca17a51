"""``wbc/Go2Walk-v0``: the Unitree Go2 quadruped tracks a velocity command on a flat floor, kicked.

The Go2 of example-robot-data (12 torque motors at the URDF effort limits, free-floating base,
``wbc_envs.robots.go2``) starts in its stand pose. Physics runs at 2 ms, the policy at 50 Hz
(``frame_skip=10``), 1,000 policy steps (20 s) per episode (the ``TimeLimit`` of the
registration). As MuJoCo Playground's ``Go1JoystickFlatTerrain`` / ``Go2JoystickFlatTerrain``:

* the command ``(v_x, v_y, omega_z)`` (base heading frame, m/s and rad/s) is sampled at reset:
  each component uniform in ``±(1.5, 0.8, 1.2)`` and kept with probability ``(0.9, 0.25, 0.5)``,
  else zero (Playground's ``command_config`` ``a`` and ``b``). Playground also re-samples it
  during an episode; here it holds for the episode (``reset(options={"command": c})`` fixes
  it);
* kicks (Playground's ``pert_config``, which Playground leaves off by default; on here): after
  a wait uniform in [1, 3] s, a horizontal force of random direction pushes the trunk for a
  duration uniform in [0.05, 0.2] s with the profile ``0.5 sin(pi t / T) m k / T`` (``m`` the
  robot's mass, ``k`` uniform in ``[0, max_kick]`` m/s: a velocity change of ``k / pi``), then
  the next wait starts. Playground's ``velocity_kick`` range is [0, 3]; the default
  :data:`MAX_KICK` here is stated with what the zero action survives (docs/environments.md).
  Playground holds the force per 20 ms control step; here it follows the sine at every 2 ms
  physics step. ``max_kick=0`` turns kicks off.

Differences from Playground besides: Go2 of example-robot-data with torque motors (Playground's
Go2 has position actuators, kp 35, kd 0.5: this env's ``joint_pd`` mode), 2 ms physics (its
4 ms), no observation noise, no domain randomisation, no initial position/yaw/velocity noise,
a fall (termination) is the trunk on the floor or a tilt above 60 degrees (Playground: the
trunk upside down); a thigh or calf on the floor is a cost, not a fall.

Action, ``action_mode="wbc"`` (default): ``Box(-1, 1, (16,))``, clipped (NaN or inf raise
``ValueError``), read by the walking controller of ``wbc_envs.controllers.locomotion`` (trot,
period 0.4 s, duty factor 0.5; Raibert footholds; swing apex 8 cm) that runs at every physics
step:

=====  ====================================================================================
0-2    added to the command: ``0.5 a`` m/s (v_x, v_y), ``0.5 a`` rad/s (omega_z)
3      base height offset ``0.05 a`` m
4-11   foothold offsets from the heuristic, per leg (FL, FR, RL, RR) x then y (heading
       frame), ``0.05 a`` m
12     swing apex ``0.08 + 0.04 a`` m
13-15  log-weights of the base, swing-foot and posture tasks, ``w = w0 * 10 ** a``
       (``w0`` = 1, 1, 1)
=====  ====================================================================================

The zero action trots at the command with the hand-written heuristic. Its constraints are
always on: floating-base dynamics, friction pyramids (mu = 0.5, four faces, inscribed) for the
standing feet, zero force on a swinging foot, at least 1 N on a standing one, joint position
(viability), velocity and torque limits. When its QP fails, the stance controller's fallback
(``"upper_levels"``, else damping + gravity compensation) gives the torque and
``info["fallback"]`` says so.

``action_mode="joint_pd"``: ``Box(-1, 1, (12,))``, joint targets ``q_home + 0.5 a`` (rad,
clipped to the joint range) tracked at every physics step with Playground's Go2 gains (kp 35,
kd 0.5), the torque clipped to the effort limits. ``action_mode="torque"``: ``a`` times the
effort limits.

Observation (float64): base linear velocity and angular velocity in the base frame (3 + 3),
gravity in the base frame (3), joint positions minus home and joint velocities (12 + 12), the
command (3), each foot's measured contact (4, 1.0 when the floor pushes it with more than 1 N),
the previous action (16 or 12); in WBC mode also the gait's clock (sin, cos of the first leg's
phase) and its scheduled stance per foot (2 + 4). Not the kicks.

Reward: Playground's Go1 joystick terms and scales: ``1.0 exp(-|v_xy - c_xy|^2 / 0.25) +
0.5 exp(-(omega_z - c_omega)^2 / 0.25) - 0.5 v_z^2 - 0.05 |omega_xy|^2 - 5 |g_xy|^2
- 2e-4 (|tau| + |tau|_1) - 0.01 |a - a_prev|^2 - 0.001 sum |qd tau| - 1 [fall]``, times the
control period 0.02 s and clipped at 0 below (as Playground); velocities in the base frame,
``g_xy`` the horizontal part of the base's up axis. Playground's gait-shaping terms (feet air
time, clearance, slip, pose, stand still) are left out: the WBC mode's gait makes them moot, and
they would reward one gait over another in the comparison.

``info``: ``is_success`` (not fallen), ``cost`` (1.0 if any violation happened in the policy
step), ``violations`` per kind, measured in MuJoCo over the policy step's physics steps:
``joint_position``, ``joint_velocity``, ``torque``, ``collision`` (any robot contact but a foot
sphere on the floor: trunk, thighs, calves), ``slip`` (a foot whose measured resultant has
``|F_t| > (mu + 0.05) F_n`` with ``F_n > 10 N``), ``fall``; ``command``, ``tracking_error``
(``|v_xy - c_xy|`` and ``|omega_z - c_omega|`` at the step's end), ``qp_status`` (the worst of
the step: ``"optimal"``, ``"upper_levels"``, ``"damping"``; ``"none"`` in the other modes),
``fallback``, ``fallback_steps``, ``kicking`` (whether a kick acted during the step).
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from wbc_envs.controllers.common import ControlLog
from wbc_envs.controllers.gait import trot
from wbc_envs.controllers.locomotion import LocomotionParams, Walker, WalkModifiers
from wbc_envs.core.contacts import contact_resultants, count_slipping
from wbc_envs.core.env import FloatArray, WbcMujocoEnv, pass_through
from wbc_envs.core.scene import home_configuration
from wbc_envs.robots.go2 import GO2

TIMESTEP = 0.002
FRAME_SKIP = 10
EPISODE_STEPS = 1000
ACTION_MODES = ("wbc", "joint_pd", "torque")
#: Playground's Go1/Go2 ``command_config``: ranges ``a`` and the probability ``b`` of a nonzero
#: component.
COMMAND_RANGE = np.array([1.5, 0.8, 1.2])
COMMAND_NONZERO = np.array([0.9, 0.25, 0.5])
#: Largest kick (m/s of Playground's ``velocity_kick``; the velocity change is ``k / pi``).
MAX_KICK = 3.0
KICK_DURATION = (0.05, 0.2)
KICK_WAIT = (1.0, 3.0)
FALL_TILT = np.deg2rad(60.0)
#: Policy-mode scales of the WBC action.
VELOCITY_RANGE = np.array([0.5, 0.5, 0.5])
HEIGHT_RANGE = 0.05
FOOTHOLD_RANGE = 0.05
APEX = 0.08
APEX_RANGE = 0.04
LOG_WEIGHT_RANGE = 1.0
JOINT_PD_SCALE = 0.5
#: Playground's Go2 position actuators.
PD_KP, PD_KD = 35.0, 0.5
SLIP_TOLERANCE = 0.05
SLIP_MIN_NORMAL = 10.0
TOUCH_FORCE = 1.0
#: Playground's Go1 joystick reward scales (the terms kept, see the module docstring).
REWARD_SCALES = {
    "tracking_lin_vel": 1.0,
    "tracking_ang_vel": 0.5,
    "lin_vel_z": -0.5,
    "ang_vel_xy": -0.05,
    "orientation": -5.0,
    "torques": -0.0002,
    "action_rate": -0.01,
    "energy": -0.001,
    "termination": -1.0,
}
TRACKING_SIGMA = 0.25

DEFAULT_CAMERA_CONFIG: dict[str, Any] = {
    "distance": 2.0,
    "azimuth": 135.0,
    "elevation": -20.0,
    "trackbodyid": 1,
}


class Go2WalkEnv(WbcMujocoEnv, EzPickle):
    """The Go2 follows a velocity command under kicks, through a whole-body controller, joint PD
    or torques.

    Args:
        action_mode: ``"wbc"``, ``"joint_pd"`` or ``"torque"`` (see the module docstring).
        max_kick: Largest kick (m/s, >= 0; 0: no kicks; default :data:`MAX_KICK`).
        backend: The QP back-end of the controller (``"active_set"`` or ``"clarabel"``).
        locomotion_params: Tuning of the walking controller (``LocomotionParams()``).
        render_mode, width, height, camera_id, camera_name, default_camera_config: As in
            gymnasium's MuJoCo environments (``"human"`` needs a display).
    """

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["human", "rgb_array", "depth_array", "rgbd_tuple"],
        "render_fps": round(1.0 / (TIMESTEP * FRAME_SKIP)),
    }

    def __init__(
        self,
        action_mode: str = "wbc",
        max_kick: float = MAX_KICK,
        backend: str = "active_set",
        locomotion_params: LocomotionParams | None = None,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
        camera_id: int | None = None,
        camera_name: str | None = None,
        default_camera_config: dict[str, Any] | None = None,
    ) -> None:
        if action_mode not in ACTION_MODES:
            raise ValueError(f"action_mode must be one of {ACTION_MODES}, got {action_mode!r}")
        if not (np.isfinite(max_kick) and max_kick >= 0.0):
            raise ValueError(f"max_kick must be a finite velocity >= 0 (m/s), got {max_kick!r}")
        render = pass_through(self, locals(), DEFAULT_CAMERA_CONFIG)
        self.action_mode = action_mode
        self.max_kick = float(max_kick)
        n_joints = len(GO2.home)
        self.n_action = 16 if action_mode == "wbc" else n_joints
        size = 3 + 3 + 3 + 2 * n_joints + 3 + 4 + self.n_action + (6 if action_mode == "wbc" else 0)
        observation_space = spaces.Box(-np.inf, np.inf, shape=(size,), dtype=np.float64)
        WbcMujocoEnv.__init__(
            self,
            GO2,
            FRAME_SKIP,
            observation_space,
            timestep=TIMESTEP,
            floor_size=50.0,
            **render,
        )
        model = self.model
        self.action_space = spaces.Box(-1.0, 1.0, shape=(self.n_action,), dtype=np.float32)
        self._base = model.body(GO2.base_frame).id
        self._feet = [model.body(f).id for f in GO2.feet]
        self._trunk_geom = model.geom(GO2.capsule(GO2.base_frame).name).id
        self._mass = float(model.body_subtreemass[self._base])
        self._mu = GO2.contacts[0].mu
        self.home_qpos = home_configuration(GO2, self.wbc_model)
        self.home_joints = np.asarray(GO2.home, dtype=float)
        self.walker: Walker | None = None
        if action_mode == "wbc":
            self.wbc_model.set_state(self.home_qpos, np.zeros(self.wbc_model.nv))
            self.walker = Walker(
                self.wbc_model, GO2, dt=TIMESTEP, gait=trot(), backend=backend, params=locomotion_params
            )
        self.command = np.zeros(3)
        self.previous_action = np.zeros(self.n_action)
        self.foot_forces = np.zeros((4, 3))
        self.wbc_timing = np.zeros(FRAME_SKIP)
        self._physics_step = 0
        self._kick: tuple[int, int, FloatArray] = (0, 0, np.zeros(3))
        self._reset_options: dict[str, Any] = {}
        self.fallen = False

    # -- gymnasium hooks -------------------------------------------------------------------

    def reset_model(self) -> FloatArray:
        """The stand pose, the episode's command and its first kick; the observation."""
        self.set_state(self.home_qpos.copy(), np.zeros(self.model.nv))
        command = self._reset_options.get("command")
        if command is None:
            rng = self.np_random
            sampled = rng.uniform(-COMMAND_RANGE, COMMAND_RANGE)
            command = np.where(rng.uniform(size=3) < COMMAND_NONZERO, sampled, 0.0)
        self.command = np.asarray(command, dtype=float).copy()
        self._physics_step = 0
        self._kick = self._next_kick(0)
        self.data.xfrc_applied[:] = 0.0
        if self.walker is not None:
            self.sync_wbc_model()
            self.walker.reset()
            self.walker.set_command(self.command)
        self.previous_action = np.zeros(self.n_action)
        self.foot_forces = contact_resultants(self.model, self.data)[2][self._feet]  # (set_state ran mj_forward)
        self.wbc_timing = np.zeros(FRAME_SKIP)
        self.fallen = False
        return self._get_obs()

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[FloatArray, dict]:
        """As gymnasium's; ``options={"command": (v_x, v_y, omega_z)}`` fixes this episode's
        command; other options are refused."""
        options = dict(options or {})
        unknown = sorted(set(options) - {"command"})
        if unknown:
            raise ValueError(f"unknown reset options {unknown}; known: ['command']")
        command = options.get("command")
        if command is not None:
            c = np.asarray(command, dtype=float)
            if c.shape != (3,) or not np.all(np.isfinite(c)):
                raise ValueError(f"command must be 3 finite numbers (v_x, v_y, omega_z), got {command!r}")
        self._reset_options = options
        try:
            return super().reset(seed=seed)
        finally:
            self._reset_options = {}

    def _get_reset_info(self) -> dict[str, Any]:
        return {"is_success": True, "command": self.command.copy()}

    # -- kicks -----------------------------------------------------------------------------

    def _next_kick(self, after: int) -> tuple[int, int, FloatArray]:
        """(first physics step, duration in steps, peak force) of the kick after step ``after``."""
        rng = self.np_random
        start = after + round(rng.uniform(*KICK_WAIT) / TIMESTEP)
        duration = rng.uniform(*KICK_DURATION)
        kick = rng.uniform(0.0, self.max_kick)
        angle = rng.uniform(0.0, 2.0 * np.pi)
        peak = 0.5 * self._mass * kick / duration
        return start, max(round(duration / TIMESTEP), 1), peak * np.array([np.cos(angle), np.sin(angle), 0.0])

    def _kick_force(self, step: int) -> FloatArray | None:
        """The kick's force at physics step ``step`` (None between kicks); draws the next kick
        when one ends."""
        start, steps, peak = self._kick
        if step < start or self.max_kick == 0.0:
            return None
        if step >= start + steps:
            self._kick = self._next_kick(start + steps)
            return None
        return peak * np.sin(np.pi * (step - start + 0.5) / steps)

    # -- stepping --------------------------------------------------------------------------

    def _modifiers(self, a: FloatArray) -> WalkModifiers:
        return WalkModifiers(
            velocity=tuple(VELOCITY_RANGE * a[0:3]),
            height=HEIGHT_RANGE * float(a[3]),
            footholds=FOOTHOLD_RANGE * a[4:12].reshape(4, 2),
            apex=APEX + APEX_RANGE * float(a[12]),
            weights=tuple(10.0 ** (LOG_WEIGHT_RANGE * a[13:16])),
        )

    def step(self, action: Any) -> tuple[FloatArray, float, bool, bool, dict[str, Any]]:
        """Hold the action for ``frame_skip`` physics steps; see the module docstring."""
        a = self.check_action(action)
        data = self.data
        kicking = False
        slips = 0
        applied = np.zeros(self.effort_max.size)
        walker = self.walker
        log = ControlLog(FRAME_SKIP, controlled=walker is not None)
        if walker is not None:
            modifiers = self._modifiers(a)
        elif self.action_mode == "joint_pd":
            target = np.clip(self.home_joints + JOINT_PD_SCALE * a, self.q_min, self.q_max)
        else:
            torque = a * self.effort_max

        def control(k: int) -> FloatArray:
            nonlocal kicking
            force = self._kick_force(self._physics_step)
            data.xfrc_applied[self._base, :3] = 0.0 if force is None else force
            kicking = kicking or force is not None
            self._physics_step += 1
            if walker is not None:
                touching = self.foot_forces[:, 2] > TOUCH_FORCE
                tau = log.record(k, walker.compute(data.qpos, data.qvel, touching, modifiers))
            elif self.action_mode == "joint_pd":
                q, v = data.qpos[self.qpos_index], data.qvel[self.qvel_index]
                tau = np.clip(PD_KP * (target - q) - PD_KD * v, -self.effort_max, self.effort_max)
            else:
                tau = torque
            applied[:] = np.clip(tau, -self.effort_max, self.effort_max)
            return tau

        def measure(k: int) -> None:
            nonlocal slips
            _, _, resultant = contact_resultants(self.model, self.data)
            self.foot_forces = resultant[self._feet]
            slips += count_slipping(self.foot_forces, self._mu, SLIP_TOLERANCE, SLIP_MIN_NORMAL)

        counts = self.simulate(control, measure)
        self.wbc_timing = log.timing
        self.fallen = (counts.collision > 0 and self._trunk_down()) or self._tilted()
        violations = counts.as_dict()
        violations["slip"] = slips
        violations["fall"] = int(self.fallen)
        reward = self._reward(a, applied)
        self.previous_action = a
        observation = self._get_obs()
        info: dict[str, Any] = {
            "is_success": not self.fallen,
            "cost": 1.0 if any(violations.values()) else 0.0,
            "violations": violations,
            "command": self.command.copy(),
            "tracking_error": self._tracking_error(),
            "qp_status": log.worst_status,
            "fallback": log.fallback_steps > 0,
            "fallback_steps": log.fallback_steps,
            "kicking": kicking,
        }
        if self.render_mode == "human":
            self.render()
        return observation, reward, self.fallen, False, info

    # -- measurements ------------------------------------------------------------------------

    def _trunk_down(self) -> bool:
        """Whether the trunk's capsule touches anything now (only the floor can: self contacts
        are excluded)."""
        data = self.data
        ncon = data.ncon
        if not ncon:
            return False
        geoms = data.contact.geom[:ncon]
        trunk = (geoms == self._trunk_geom).any(axis=1)
        return bool(np.any(trunk & (data.contact.dist[:ncon] < 0.0)))

    def _tilted(self) -> bool:
        return float(np.arccos(np.clip(self.data.xmat[self._base, 8], -1.0, 1.0))) > FALL_TILT

    def _base_velocities(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Linear and angular velocity in the base frame, and the base's rotation."""
        data = self.data
        rotation = data.xmat[self._base].reshape(3, 3)
        return rotation.T @ data.qvel[:3], data.qvel[3:6].copy(), rotation

    def _tracking_error(self) -> FloatArray:
        linear, angular, _ = self._base_velocities()
        return np.array([np.hypot(*(linear[:2] - self.command[:2])), abs(angular[2] - self.command[2])])

    def _reward(self, a: FloatArray, torque: FloatArray) -> float:
        linear, angular, rotation = self._base_velocities()
        error_xy = float(np.sum((linear[:2] - self.command[:2]) ** 2))
        error_yaw = float((angular[2] - self.command[2]) ** 2)
        world_angular = rotation @ angular
        qd = self.data.qvel[self.qvel_index]
        terms = {
            "tracking_lin_vel": np.exp(-error_xy / TRACKING_SIGMA),
            "tracking_ang_vel": np.exp(-error_yaw / TRACKING_SIGMA),
            "lin_vel_z": self.data.qvel[2] ** 2,
            "ang_vel_xy": float(np.sum(world_angular[:2] ** 2)),
            "orientation": float(np.sum(rotation[2, :2] ** 2)),
            "torques": float(np.linalg.norm(torque) + np.sum(np.abs(torque))),
            "action_rate": float(np.sum((a - self.previous_action) ** 2)),
            "energy": float(np.sum(np.abs(qd * torque))),
            "termination": float(self.fallen),
        }
        total = sum(REWARD_SCALES[k] * float(v) for k, v in terms.items())
        return max(total * TIMESTEP * FRAME_SKIP, 0.0)

    def _get_obs(self) -> FloatArray:
        data = self.data
        linear, angular, rotation = self._base_velocities()
        parts = [
            linear,
            angular,
            -rotation[2],  # R^T (0, 0, -1): gravity's direction in the base frame
            data.qpos[self.qpos_index] - self.home_joints,
            data.qvel[self.qvel_index],
            self.command,
            (self.foot_forces[:, 2] > TOUCH_FORCE).astype(float),
            self.previous_action,
        ]
        if self.walker is not None:
            phase = 2.0 * np.pi * self.walker.scheduler.phases()[0]
            parts += [[np.sin(phase), np.cos(phase)], self.walker.scheduler.stance.astype(float)]
        return np.concatenate(parts)
