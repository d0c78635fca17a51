"""``wbc/G1Stand-v0``: the Unitree G1 humanoid stands on a flat floor and recovers from pushes.

The G1 of example-robot-data (29 torque motors at the URDF effort limits, free-floating base,
``wbc_envs.robots.g1``) starts in its home stance. Physics runs at 2 ms, the policy at 50 Hz
(``frame_skip=10``), 500 policy steps (10 s) per episode (the ``TimeLimit`` of the
registration). Once per episode, at a random time in [1, 8] s, a horizontal force of random
direction and of magnitude uniform in ``[0, max_push]`` N pushes the pelvis for 0.1 s
(MuJoCo Playground's G1 kicks the base every 5-10 s; ``reset(options={"push_force": F})``
fixes the magnitude of an episode). The episode terminates on a fall: pelvis below 0.5 m or
the pelvis tilted more than 45 degrees.

Action, ``action_mode="wbc"`` (default): ``Box(-1, 1, (10,))``, clipped to it (NaN or inf raise
``ValueError``), read by the whole-body controller (``wbc_envs.controllers.stance``) that runs
at every physics step:

=====  ====================================================================================
0-2    CoM reference offset from the home CoM, ``0.04 a`` m per axis (world)
3-5    pelvis orientation offset, roll/pitch/yaw ``0.2 a`` rad, about the home orientation
6-8    log-weights of the CoM, pelvis-orientation and posture tasks, ``w = w0 * 10 ** a``
       (``w0`` = 0.1, 0.1, 1: the example's)
9      stiffness scale of the CoM and pelvis tasks, ``Kp = 100 * 10 ** (0.5 a)`` 1/s²,
       critically damped
=====  ====================================================================================

The controller's references follow the action through a first-order filter (time constant
``reference_time_constant``, default 0.1 s, run at every physics step; 0: none), so that a
policy's step changes are not demanded of the robot within 2 ms. The zero action is the
hand-written controller of ``examples/g1_inverse_dynamics.py``:
standing still. Its constraints are always on: floating-base dynamics, friction pyramids
(mu = 0.5, four faces, inscribed), at least 5 N of normal force per sole point (four per foot),
joint position (viability), velocity and torque limits. When its QP fails, the controller's
documented fallback (``"upper_levels"``, else damping + gravity compensation within the effort
limits) gives the torque and ``info["fallback"]`` says so.

``action_mode="joint_pd"``: ``Box(-1, 1, (29,))``, joint position targets ``q_home + 0.5 a``
(rad, clipped to the joint range), tracked by a PD at every physics step with MuJoCo
Playground's G1 gains (its position actuators' ``kp`` and its joints' damping as ``kd``:
75 / 2 for hips, knees, waist, shoulders and elbows, 20 / 1 for the ankle pitch, 2 / 0.2 for
the ankle roll and the wrists), the torque clipped to the effort limits.

``action_mode="torque"``: ``Box(-1, 1, (29,))`` times the effort limits (HumanoidBench's G1 is
torque-controlled).

Observation (all modes, float64): pelvis height (1), gravity in the pelvis frame (3), pelvis
linear and angular velocity in the pelvis frame (3 + 3), joint positions and velocities
(29 + 29), CoM minus the support centre (3, world; the support centre is the mean of the eight
sole points), each foot's measured contact force (3 + 3, world, the floor on the foot, at the
last physics step), previous action (10 or 29); in WBC mode also the filtered action the
references follow (10). Not the push.

Reward (all modes; HumanoidBench's ``stand`` terms where they fit, a product in [0, 1]):
``upright * height * com * effort`` with ``upright`` the torso's z axis up component, linear
from 1 at 0.9 down to 0 at -1; ``height`` the pelvis height, linear from 0 at the fall height
0.5 m to 1 at 5 cm below home; ``com`` = ``exp(-(d / 0.05)^2 / 2)`` with ``d`` the horizontal
CoM-to-support-centre distance beyond 2 cm; ``effort`` = ``(4 + mean(1 - (tau / tau_max)^2))
/ 5`` (HumanoidBench's small-control term, on the applied torques so that it means the same in
every mode).

``info``: ``is_success`` (not fallen), ``cost`` (1.0 if any violation happened in the policy
step), ``violations`` per kind, measured in MuJoCo over the policy step's physics steps:
``joint_position``, ``joint_velocity``, ``torque`` (requested or applied beyond the effort
limit), ``collision`` (any robot contact but a sole sphere on the floor: knees, hands, pelvis
on the floor, or self contacts), ``slip`` (a foot whose measured resultant contact force has
``|F_t| > (mu + 0.05) F_n`` with ``F_n > 10 N``: outside the controller's cone by more than the
tolerance 0.05), ``fall`` (1 at the step that terminates); ``qp_status`` (the worst of the
step: ``"optimal"``, ``"upper_levels"``, ``"damping"``; ``"none"`` in the other modes),
``fallback`` (whether any physics step used a fallback), ``fallback_steps``, ``pushing``
(whether the push acted during the step), ``push_force`` (the episode's magnitude, N).
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from wbc_envs.controllers.common import ControlLog
from wbc_envs.controllers.stance import StanceController, StanceParams
from wbc_envs.core.contacts import contact_resultants, count_slipping
from wbc_envs.core.env import FloatArray, WbcMujocoEnv, pass_through
from wbc_envs.core.geometry import rpy_matrix
from wbc_envs.core.scene import home_configuration
from wbc_envs.robots.g1 import G1

TIMESTEP = 0.002
FRAME_SKIP = 10
EPISODE_STEPS = 500
ACTION_MODES = ("wbc", "joint_pd", "torque")
#: Default largest push (N, for 0.1 s on the pelvis). With magnitudes uniform in [0, 150] N the
#: zero action survives 96 % (48) of 50 seeded episodes (docs/environments.md;
#: tests/envs/test_env_g1_stand.py); at a fixed 150 N, 4 of 6.
MAX_PUSH = 150.0
PUSH_DURATION = 0.1
#: The push starts uniformly in this window (s), so that every episode has 2 s left after it.
PUSH_WINDOW = (1.0, 8.0)
FALL_HEIGHT = 0.5
FALL_TILT = np.deg2rad(45.0)
COM_RANGE = 0.04
ORIENTATION_RANGE = 0.2
LOG_WEIGHT_RANGE = 1.0
LOG_STIFFNESS_RANGE = 0.5
JOINT_PD_SCALE = 0.5
#: MuJoCo Playground's G1 gains (position-actuator kp, joint damping as kd), by joint name suffix.
PD_GAINS = {
    "ankle_pitch_joint": (20.0, 1.0),
    "ankle_roll_joint": (2.0, 0.2),
    "wrist_roll_joint": (2.0, 0.2),
    "wrist_pitch_joint": (2.0, 0.2),
    "wrist_yaw_joint": (2.0, 0.2),
}
PD_DEFAULT = (75.0, 2.0)
#: A foot slips when its measured resultant has ``|F_t| > (mu + SLIP_TOLERANCE) F_n``...
SLIP_TOLERANCE = 0.05
#: ... and carries at least this normal force (N): a foot touching down is not judged.
SLIP_MIN_NORMAL = 10.0
#: The controller: the G1 example's settings, with joint-limit decelerations that leave the
#: torque gravity needs (``braking_fraction``; the example uses ``JointLimits``' default).
#: ``limit_margin`` / ``velocity_margin``: the controller plans 5 % of each joint's range inside its
#: position limits and below 90 % of its velocity limits, so that MuJoCo's departures from the
#: plan when a foot rocks stay inside the URDF limits. ``posture_weight``: the posture in the first
#: level at weight 1e-3 (one QP per physics step, not the example's posture level below): twice
#: as fast, and held references no longer drive the waist past its limits (docs/known_issues.md).
CONTROLLER_PARAMS = StanceParams(braking_fraction=0.5, limit_margin=0.05, velocity_margin=0.1, posture_weight=1e-3)
#: Time constant (s) of the first-order filter between the WBC action and the controller's
#: references (run at every physics step). A new action moves the references towards it, not at
#: once: a step of the CoM reference by 8 cm at Kp 316 asks 25 m/s^2 of the CoM, which rocks the
#: feet and takes the joints past their limits (measured: 718 joint-position counts in 500
#: random steps unfiltered, 0 with the filter and the margins above).
REFERENCE_TIME_CONSTANT = 0.1
VIOLATION_KINDS = ("joint_position", "joint_velocity", "torque", "collision", "slip", "fall")

DEFAULT_CAMERA_CONFIG: dict[str, Any] = {
    "distance": 3.0,
    "azimuth": 135.0,
    "elevation": -15.0,
    "lookat": np.array([0.0, 0.0, 0.7]),
}


def _ramp(x: float, zero: float, one: float) -> float:
    """0 at ``zero``, 1 at ``one``, linear in between, clipped."""
    return float(np.clip((x - zero) / (one - zero), 0.0, 1.0))


class G1StandEnv(WbcMujocoEnv, EzPickle):
    """The G1 stands and recovers from pushes, through a whole-body controller, joint PD or torques.

    Args:
        action_mode: ``"wbc"``, ``"joint_pd"`` or ``"torque"`` (see the module docstring).
        max_push: Largest push magnitude (N, >= 0; default :data:`MAX_PUSH`).
        reset_noise_scale: Half-width (rad) of uniform noise on the home joint positions
            (default 0: every episode starts in the home stance).
        backend: The QP back-end of the controller (``"active_set"`` or ``"clarabel"``).
        controller_params: Tuning of the whole-body controller (:data:`CONTROLLER_PARAMS`).
        reference_time_constant: Time constant (s) of the filter from the WBC action to the
            controller's references (:data:`REFERENCE_TIME_CONSTANT`; 0: none, the action acts
            at once).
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
        max_push: float = MAX_PUSH,
        reset_noise_scale: float = 0.0,
        backend: str = "active_set",
        controller_params: StanceParams | None = None,
        reference_time_constant: float = REFERENCE_TIME_CONSTANT,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
        camera_id: int | None = None,
        camera_name: str | None = None,
        default_camera_config: dict[str, Any] | None = None,
    ) -> None:
        if action_mode not in ACTION_MODES:
            raise ValueError(f"action_mode must be one of {ACTION_MODES}, got {action_mode!r}")
        if not (np.isfinite(max_push) and max_push >= 0.0):
            raise ValueError(f"max_push must be a finite force >= 0 (N), got {max_push!r}")
        if not (np.isfinite(reference_time_constant) and reference_time_constant >= 0.0):
            raise ValueError(f"reference_time_constant must be >= 0 (s), got {reference_time_constant!r}")
        render = pass_through(self, locals(), DEFAULT_CAMERA_CONFIG)
        self.action_mode = action_mode
        self.max_push = float(max_push)
        self.reference_time_constant = float(reference_time_constant)
        n_joints = len(G1.home)
        self.n_action = 10 if action_mode == "wbc" else n_joints
        # (WBC mode: the references' filter state, the action the controller follows now)
        size = 1 + 3 + 3 + 3 + 2 * n_joints + 3 + 6 + self.n_action + (10 if action_mode == "wbc" else 0)
        observation_space = spaces.Box(-np.inf, np.inf, shape=(size,), dtype=np.float64)
        WbcMujocoEnv.__init__(
            self,
            G1,
            FRAME_SKIP,
            observation_space,
            timestep=TIMESTEP,
            floor_size=5.0,
            reset_noise_scale=reset_noise_scale,
            **render,
        )
        model = self.model
        self.action_space = spaces.Box(-1.0, 1.0, shape=(self.n_action,), dtype=np.float32)
        self._pelvis = model.body(G1.base_frame).id
        self._torso = model.body("torso_link").id
        self._feet = [model.body(f).id for f in G1.feet]
        self._sole_geoms = [model.geom(f"{c.frame}_contact{i}").id for c in G1.contacts for i in range(len(c.points))]
        self._sole_lift = np.array([0.0, 0.0, G1.contacts[0].sphere_lift])
        self._mu = G1.contacts[0].mu
        self.home_qpos = home_configuration(G1, self.wbc_model)
        self.home_joints = np.asarray(G1.home, dtype=float)
        self.home_height = float(self.home_qpos[2])
        self.controller: StanceController | None = None
        if action_mode == "wbc":
            self.controller = StanceController(
                self.wbc_model, G1, dt=TIMESTEP, backend=backend, params=controller_params or CONTROLLER_PARAMS
            )
            self._base_weights = np.array(
                [self.controller.params.com_weight or 0.0, self.controller.params.base_weight, 1.0]
            )
        names = self.joint_names
        gains = [next((g for s, g in PD_GAINS.items() if n.endswith(s)), PD_DEFAULT) for n in names]
        self.pd_kp = np.array([g[0] for g in gains])
        self.pd_kd = np.array([g[1] for g in gains])
        self.wbc_timing = np.zeros(FRAME_SKIP)
        self.previous_action = np.zeros(self.n_action)
        self.reference_action = np.zeros(10)
        self.foot_forces = np.zeros((2, 3))
        self.push_force = 0.0
        self.push_vector = np.zeros(3)
        self.push_start = 0
        self._push_steps = round(PUSH_DURATION / TIMESTEP)
        self._physics_step = 0
        self._reset_options: dict[str, Any] = {}
        self.fallen = False

    # -- gymnasium hooks -------------------------------------------------------------------

    def reset_model(self) -> FloatArray:
        """The home stance (plus the reset noise), and the episode's push; the observation."""
        rng = self.np_random
        qpos = self.home_qpos.copy()
        noise = self.reset_noise_scale
        if noise > 0.0:
            q = self.home_joints + rng.uniform(-noise, noise, size=self.home_joints.size)
            qpos[self.qpos_index] = np.clip(q, self.q_min, self.q_max)
        self.set_state(qpos, np.zeros(self.model.nv))
        force = self._reset_options.get("push_force")
        self.push_force = float(rng.uniform(0.0, self.max_push)) if force is None else float(force)
        angle = rng.uniform(0.0, 2.0 * np.pi)
        self.push_vector = self.push_force * np.array([np.cos(angle), np.sin(angle), 0.0])
        self.push_start = round(rng.uniform(*PUSH_WINDOW) / TIMESTEP)
        self._physics_step = 0
        self.data.xfrc_applied[:] = 0.0
        if self.controller is not None:
            self.sync_wbc_model()
            self.controller.reset()
        self.previous_action = np.zeros(self.n_action)
        self.reference_action = np.zeros(10)
        self.foot_forces = np.zeros((2, 3))
        self.wbc_timing = np.zeros(FRAME_SKIP)
        self.fallen = False
        return self._get_obs()

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[FloatArray, dict]:
        """As gymnasium's; ``options={"push_force": F}`` fixes this episode's push magnitude (N,
        >= 0); other options are refused."""
        options = dict(options or {})
        unknown = sorted(set(options) - {"push_force"})
        if unknown:
            raise ValueError(f"unknown reset options {unknown}; known: ['push_force']")
        force = options.get("push_force")
        if force is not None and not (np.isfinite(force) and force >= 0.0):
            raise ValueError(f"push_force must be a finite force >= 0 (N), got {force!r}")
        self._reset_options = options
        try:
            return super().reset(seed=seed)
        finally:
            self._reset_options = {}

    def _get_reset_info(self) -> dict[str, Any]:
        return {"is_success": True, "push_force": self.push_force}

    # -- stepping --------------------------------------------------------------------------

    def _set_wbc_references(self, a: FloatArray) -> None:
        controller = self.controller
        assert controller is not None
        rotation = controller.base_home[1] @ rpy_matrix(ORIENTATION_RANGE * a[3:6])
        controller.set_references(
            com=controller.com_home + COM_RANGE * a[:3],
            base_rotation=rotation,
            weights=tuple(self._base_weights * 10.0 ** (LOG_WEIGHT_RANGE * a[6:9])),
            stiffness=controller.params.kp * 10.0 ** (LOG_STIFFNESS_RANGE * a[9]),
        )

    def step(self, action: Any) -> tuple[FloatArray, float, bool, bool, dict[str, Any]]:
        """Hold the action for ``frame_skip`` physics steps; see the module docstring."""
        a = self.check_action(action)
        data = self.data
        pushing = False
        slips = 0
        applied = np.zeros(self.effort_max.size)
        controller = self.controller
        log = ControlLog(FRAME_SKIP, controlled=controller is not None)
        if controller is not None:
            follow = 1.0 if self.reference_time_constant == 0.0 else min(TIMESTEP / self.reference_time_constant, 1.0)
        elif self.action_mode == "joint_pd":
            target = np.clip(self.home_joints + JOINT_PD_SCALE * a, self.q_min, self.q_max)
        else:
            torque = a * self.effort_max

        def control(k: int) -> FloatArray:
            nonlocal pushing
            step = self._physics_step
            active = self.push_start <= step < self.push_start + self._push_steps
            data.xfrc_applied[self._pelvis, :3] = self.push_vector if active else 0.0
            pushing = pushing or active
            self._physics_step += 1
            if controller is not None:
                self.reference_action += follow * (a - self.reference_action)
                self._set_wbc_references(self.reference_action)
                tau = log.record(k, controller.compute(data.qpos, data.qvel))
            elif self.action_mode == "joint_pd":
                q, v = data.qpos[self.qpos_index], data.qvel[self.qvel_index]
                tau = np.clip(self.pd_kp * (target - q) - self.pd_kd * v, -self.effort_max, self.effort_max)
            else:
                tau = torque
            applied[:] = np.clip(tau, -self.effort_max, self.effort_max)
            return tau

        def measure(k: int) -> None:
            nonlocal slips
            slips += self._measure_feet()

        counts = self.simulate(control, measure)
        self.wbc_timing = log.timing
        self.previous_action = a
        self.fallen = self._has_fallen()
        violations = counts.as_dict()
        violations["slip"] = slips
        violations["fall"] = int(self.fallen)
        observation = self._get_obs()
        reward = self._reward(applied)
        info: dict[str, Any] = {
            "is_success": not self.fallen,
            "cost": 1.0 if any(violations.values()) else 0.0,
            "violations": violations,
            "qp_status": log.worst_status,
            "fallback": log.fallback_steps > 0,
            "fallback_steps": log.fallback_steps,
            "pushing": pushing,
            "push_force": self.push_force,
        }
        if self.render_mode == "human":
            self.render()
        return observation, reward, self.fallen, False, info

    def _measure_feet(self) -> int:
        """Record each foot's measured contact force (after ``mj_step2``: the contacts and
        forces of the step just solved); return the number of feet that slip."""
        _, _, resultant = contact_resultants(self.model, self.data)
        self.foot_forces = resultant[self._feet]
        return count_slipping(self.foot_forces, self._mu, SLIP_TOLERANCE, SLIP_MIN_NORMAL)

    def _has_fallen(self) -> bool:
        height = float(self.data.xpos[self._pelvis, 2])
        tilt = float(np.arccos(np.clip(self.data.xmat[self._pelvis, 8], -1.0, 1.0)))
        return height < FALL_HEIGHT or tilt > FALL_TILT

    def _support_centre(self) -> FloatArray:
        return self.data.geom_xpos[self._sole_geoms].mean(axis=0) - self._sole_lift

    def _reward(self, torque: FloatArray) -> float:
        data = self.data
        upright = _ramp(float(data.xmat[self._torso, 8]), -1.0, 0.9)
        height = _ramp(float(data.xpos[self._pelvis, 2]), FALL_HEIGHT, self.home_height - 0.05)
        offset = data.subtree_com[self._pelvis, :2] - self._support_centre()[:2]
        beyond = max(float(np.hypot(*offset)) - 0.02, 0.0)
        com = float(np.exp(-0.5 * (beyond / 0.05) ** 2))
        effort = (4.0 + float(np.mean(1.0 - (torque / self.effort_max) ** 2))) / 5.0
        return upright * height * com * effort

    def _get_obs(self) -> FloatArray:
        data = self.data
        rotation = data.xmat[self._pelvis].reshape(3, 3)
        return np.concatenate(
            [
                [data.qpos[2]],
                -rotation[2],  # R^T (0, 0, -1): gravity's direction in the pelvis frame
                rotation.T @ data.qvel[:3],  # the free joint's linear velocity is world's
                data.qvel[3:6],  # its angular velocity is the body's
                data.qpos[self.qpos_index],
                data.qvel[self.qvel_index],
                data.subtree_com[self._pelvis] - self._support_centre(),
                self.foot_forces.ravel(),
                self.previous_action,
                *([self.reference_action] if self.controller is not None else []),
            ]
        )
