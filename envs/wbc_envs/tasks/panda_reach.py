"""``wbc/PandaReach-v0``: obstacle-aware reaching where the policy commands a whole-body controller.

The Panda (fingers locked closed) must bring its hand (``panda_hand_tcp``) to a random target
inside a workspace box while 0-3 spherical or capsule obstacles stand between the hand's start
and the target. The reset keeps every obstacle clear (``REACH_CLEARANCE`` = 3 cm, surface to
surface) of the whole arm in the *reach posture*: the hand on the target in its start
orientation, joint positions by damped least-squares IK (:meth:`PandaReachEnv.reach_posture`).
So every target is reachable with the orientation task satisfied; before this (clearance of
the hand's column above the target only) about a quarter of the targets put the 24 cm wide
hand or the wrist inside the collision constraint's safety distance, and the hand then stopped
2-5 cm short unless the policy set the orientation weight far below the position weight.

Physics runs at 2 ms, the policy at 25 Hz (``frame_skip=20``), 100 policy steps per episode
(the ``TimeLimit`` of the registration).

Action, ``action_mode="wbc"`` (default): ``Box(-1, 1, (6,))``, clipped to it (NaN or inf raise
``ValueError``), held for the 20 physics steps of a policy step:

====  =========================================================================================
0-2   displacement of the commanded hand target, ``0.03 * a`` m per policy step; the command is
      kept inside the workspace box and within ``command_leash`` (default 0.1 m) of the hand
3     log-weight of the hand position task, ``w = 10 ** (2 a)`` (1e-2 ... 1e2)
4     log-weight of the hand orientation task (hand pointing down), same map
5     Cartesian stiffness scale ``s = 10 ** (0.5 a)``: ``Kp = 100 s`` 1/s², ``Kd = 2 sqrt(Kp)``
====  =========================================================================================

The whole-body controller (``wbc_envs.controllers.reach``, acceleration level, x = qddot) solves, every
physics step, level 1 = hand position + hand orientation (soft priority, the weights above),
level 2 = posture, under joint position limits (viability), joint velocity limits, torque
limits and collision avoidance (link capsules vs obstacles and floor, and the self-collision
pairs of :data:`wbc_envs.robots.panda.SELF_COLLISION_PAIRS`), and sends the computed torque.

Action, ``action_mode="torque"``: ``Box(-1, 1, (7,))`` scaled to the URDF effort limits
(87 N m for joints 1-4, 12 N m for 5-7): the baseline on the same scene.

Action, ``action_mode="osc"``: ``Box(-1, 1, (6,))``, robosuite's ``OSC_POSE``
(:class:`wbc_envs.controllers.baselines.OperationalSpaceController`): at each policy step the
goal is the current hand pose moved by ``0.03 a[0:3]`` m and rotated by the rotation vector
``0.1 a[3:6]`` rad (world axes); every physics step an operational-space impedance (kp 150,
critically damped, decoupled ``Lambda = (J M^-1 J^T)^-1``), bias-force compensation and a
null-space posture PD towards the home posture (kp 10), clipped to the effort limits. No QP,
no collision avoidance.

Action, ``action_mode="joint_pd"``: ``Box(-1, 1, (7,))``, ManiSkill's ``pd_joint_delta_pos``
(:class:`wbc_envs.controllers.baselines.JointPdController`): joint targets ``q + 0.1 a`` rad
from the current joint positions at each policy step, an implicit PD (stiffness 1e3, damping
1e2, force limit 100 N m, as PhysX drives) plus gravity compensation (ManiSkill disables the
robot's gravity), clipped to the effort limits.

Every mode but ``"wbc"`` produces a torque that :class:`wbc_envs.wrappers.SafetyFilter` can put
under the WBC stack's constraints.

Observation (all modes, float64, 50 entries): joint positions (7), joint velocities (7), hand
position (3), target (3), target - hand (3), commanded hand target (3; the hand position in
the torque, osc and joint_pd modes), then 3 obstacle slots of 8: centre (3), half segment ``p1 - centre`` (3; zero for
a sphere), radius (1), present flag (1); absent slots are zero. With
``relative_observation=True`` (off by default) 15 more: target - commanded target ``v`` (3),
``v`` magnified near zero, ``v / sqrt(0.01 m |v|)`` (3: length 1 at 1 cm, 5 at 25 cm; the
policy's zero crossing at the target is then a steep feature, not a 0.1-std detail), and per
obstacle slot the vector from the hand to the closest point of the obstacle's axis (3; zero for
an absent slot).

The leash is a design decision of this environment (the issue leaves open how the command is
kept): without it a command pushed into an obstacle, or left behind while the hand is held
back, runs up to the far side of the workspace (0.38 m from the hand was measured under a
learned policy), so the hand-task error and the state the policy sees drift with no bound.
With it the command is a bounded offset of at most 10 cm from the hand: after the workspace
clip, an offset longer than the leash is shortened to it along its direction (then clipped to
the workspace again). ``command_leash=None`` turns it off (the command then only stays inside
the workspace). A scripted policy (command towards the target, position weight 1e2,
orientation weight 1e-2, stiffness 316) reaches 60/60 targets with 2 obstacles; with the
middle weights and stiffness (``a[3:6] = 0``) 189/200 (the rest: a straight path blocked by an
obstacle, the hand held behind it).

Reward (all modes): ``-|target - hand| + success_bonus * [|target - hand| < 0.02]``, plus
``proximity_reward * exp(-(|target - hand| / 0.05)^2)`` when that is set (default 0); it never
contains the cost. ``info``: ``is_success``, ``distance``, ``cost`` (1.0 if any safety violation
happened during the policy step, Safety-Gymnasium's convention), ``violations`` (counts per kind
over the policy step's physics steps, measured in the simulation), ``qp_status`` (the worst
status of the step: ``"optimal"``, ``"collision_relaxed"`` (the limits left no acceleration that
meets every collision row: the iHQP relaxed them the least, not a fallback), ``"upper_levels"``
(the posture level failed: the hand level's solution), ``"clarabel"`` (the active-set back-end
failed: Clarabel's solution), ``"relaxed"`` (slack QP fallback) or ``"damping"`` (damping +
gravity compensation fallback); ``"none"`` in the other modes), ``fallback`` (whether any physics
step used the fallback controller), ``fallback_steps``. With ``timing_in_info=True`` also ``wbc_solve_us``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import mujoco
import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from wbc_envs.controllers.baselines import JointPdController, OperationalSpaceController
from wbc_envs.controllers.reach import ControllerParams, ReachController
from wbc_envs.core.env import FloatArray, SafetyCounts, WbcMujocoEnv, pass_through
from wbc_envs.core.geometry import segment_segment_distance
from wbc_envs.core.scene import WORLD_CONAFFINITY, WORLD_CONTYPE, add_capsule
from wbc_envs.robots.panda import PANDA

#: The box the target is drawn in and the commanded target is kept in (world, m).
WORKSPACE_LOW = np.array([0.3, -0.3, 0.15])
WORKSPACE_HIGH = np.array([0.6, 0.3, 0.6])
MAX_OBSTACLES = 3
ACTION_MODES = ("wbc", "osc", "joint_pd", "torque")
#: The action modes whose controller produces a torque without constraints (SafetyFilter's).
TORQUE_ACTION_MODES = ("osc", "joint_pd", "torque")
#: Action sizes per mode.
ACTION_SIZES = {"wbc": 6, "osc": 6, "joint_pd": 7, "torque": 7}
TIMESTEP = 0.002
STEP_SIZE = 0.03
#: Default longest hand-to-command distance (m) in WBC mode (``command_leash``).
COMMAND_LEASH = 0.1
LOG_WEIGHT_RANGE = 2.0
LOG_STIFFNESS_RANGE = 0.5
NOMINAL_STIFFNESS = 100.0
SUCCESS_DISTANCE = 0.02
#: Length scale (m) of the optional proximity reward ``proximity_reward * exp(-(d / scale)^2)``.
PROXIMITY_SCALE = 0.05
#: Clearances of the reset sampling (m): obstacle surface to the hand's column above the
#: target, obstacle surface to every link capsule at the start, obstacle bottom above the floor.
TARGET_CLEARANCE = 0.08
START_CLEARANCE = 0.12
#: Obstacle surface to every link capsule of the reach posture (m): the arm with the hand on the
#: target in the start orientation (:meth:`PandaReachEnv.reach_posture`). The controller keeps
#: its capsules 1 cm from the obstacles; the margin absorbs the difference between this posture
#: and the one the controller's null space ends in.
REACH_CLEARANCE = 0.03
FLOOR_CLEARANCE = 0.05
MIN_TARGET_DISTANCE = 0.25
#: Damped least-squares IK of the reach posture: iterations, damping, tolerances (m, rad).
IK_ITERATIONS = 100
IK_DAMPING = 1e-2
IK_POSITION_TOLERANCE = 1e-3
IK_ORIENTATION_TOLERANCE = 1e-2

DEFAULT_CAMERA_CONFIG: dict[str, Any] = {
    "distance": 2.0,
    "azimuth": 150.0,
    "elevation": -25.0,
    "lookat": np.array([0.35, 0.0, 0.35]),
}

#: ``info["qp_status"]`` is the worst of the policy step's physics steps, in this order.
STATUS_RANK = {
    "none": -1,
    "optimal": 0,
    "collision_relaxed": 1,
    "upper_levels": 2,
    "clarabel": 3,
    "relaxed": 4,
    "damping": 5,
}

OBS_SIZE = 7 + 7 + 3 + 3 + 3 + 3 + 8 * MAX_OBSTACLES
#: With ``relative_observation=True``: target - command ``v`` (3), the same magnified near zero,
#: ``v / sqrt(RELATIVE_SCALE |v|)`` (3; length 1 at 1 cm, 2 at 4 cm, 5 at 25 cm), then per
#: obstacle slot the vector from the hand to the closest point of the obstacle's axis (3; zero
#: for an absent slot).
RELATIVE_OBS_SIZE = 6 + 3 * MAX_OBSTACLES
RELATIVE_SCALE = 0.01


Capsules = tuple[FloatArray, FloatArray, FloatArray]

OBSTACLE_RGBA = (0.85, 0.25, 0.2, 0.9)
TARGET_RGBA = (0.1, 0.8, 0.2, 0.6)
COMMAND_RGBA = (0.2, 0.4, 0.9, 0.6)
#: Where unused obstacle slots wait: far below the floor, out of everything's reach.
PARKED_POSITION = (0.0, 0.0, -10.0)


@dataclass(frozen=True)
class ObstacleSlot:
    """One obstacle of the scene: a mocap body with one capsule geom.

    A capsule of half-length 0 is a sphere: the environment re-sizes the geom at reset
    (``geom_size``, ``geom_rbound``) and moves the body with ``mocap_pos``/``mocap_quat``.
    """

    body: str
    geom: str


def add_task_objects(spec: mujoco.MjSpec, n_obstacles: int) -> list[ObstacleSlot]:
    """The target and commanded-target sites (mocap bodies) and ``n_obstacles`` obstacle slots."""
    world = spec.worldbody
    target = world.add_body(name="target", mocap=True, pos=[0.5, 0.0, 0.4])
    target.add_site(name="target", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.02, 0, 0], rgba=list(TARGET_RGBA))
    command = world.add_body(name="command", mocap=True, pos=[0.5, 0.0, 0.4])
    command.add_site(name="command", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.012, 0, 0], rgba=list(COMMAND_RGBA))
    slots = []
    for i in range(n_obstacles):
        body = world.add_body(name=f"obstacle{i}", mocap=True, pos=PARKED_POSITION)
        name = f"obstacle{i}_geom"
        add_capsule(
            body,
            name,
            np.array([0.0, 0.0, -0.025]),
            np.array([0.0, 0.0, 0.025]),
            0.05,
            OBSTACLE_RGBA,
            WORLD_CONTYPE,
            WORLD_CONAFFINITY,
        )
        slots.append(ObstacleSlot(body=body.name, geom=name))
    return slots


def _stack_capsules(capsules: list[tuple[FloatArray, FloatArray, float]]) -> Capsules:
    """Capsules ``(p0, p1, radius)`` as arrays ``(p0 [n, 3], p1 [n, 3], radius [n])``."""
    return (
        np.array([c[0] for c in capsules]),
        np.array([c[1] for c in capsules]),
        np.array([c[2] for c in capsules]),
    )


def _clear_of(p0: FloatArray, p1: FloatArray, radius: float, capsules: Capsules, clearance: float) -> bool:
    """Whether the capsule ``(p0, p1, radius)`` is at least ``clearance`` from every one of
    ``capsules`` (surface to surface). A vectorised lower bound (centre-to-segment distance
    minus the half length) settles the far ones; the rest get the exact distance."""
    a, b, r = capsules
    center, half = 0.5 * (p0 + p1), 0.5 * float(np.linalg.norm(p1 - p0))
    d = b - a
    t = np.clip(np.einsum("ij,ij->i", center - a, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-14), 0.0, 1.0)
    bound = np.linalg.norm(center - (a + t[:, None] * d), axis=1) - half - radius - r
    near = np.flatnonzero(bound < clearance)
    return all(segment_segment_distance(p0, p1, a[i], b[i]) - radius - r[i] >= clearance for i in near)


class PandaReachEnv(WbcMujocoEnv, EzPickle):
    """Reach a target around obstacles, through a whole-body controller or raw torques.

    Args:
        action_mode: ``"wbc"`` (the policy commands the whole-body controller), ``"osc"``
            (robosuite's OSC_POSE), ``"joint_pd"`` (ManiSkill's pd_joint_delta_pos) or
            ``"torque"``; see the module docstring.
        n_obstacles: Obstacles per episode, 0-3.
        frame_skip: Physics steps (2 ms) per policy step.
        reset_noise_scale: Half-width (rad) of the uniform noise added to the home posture.
        success_bonus: Reward added while the hand is within 2 cm of the target.
        command_leash: Longest distance (m) from the hand to the commanded target in WBC mode
            (default 0.1); ``None``: the command is only kept inside the workspace.
        proximity_reward: Weight of a smooth reward term ``exp(-(d / 0.05)^2)`` (``d``: hand to
            target, m) added to the reward (default 0: none); it gives the last centimetres
            a slope that the step of the success bonus does not.
        relative_observation: Append ``RELATIVE_OBS_SIZE`` entries to the observation (see the
            module docstring): target - command and hand-to-obstacle vectors.
        timing_in_info: Put the WBC solve times in ``info["wbc_solve_us"]`` (breaks the
            identical-``info`` property ``check_env`` tests); they are always in
            :attr:`wbc_timing`.
        backend: The QP back-end of the controller (``"active_set"`` or ``"clarabel"``).
        controller_params: Tuning of the whole-body controller (``ControllerParams()``).
        render_mode, width, height, camera_id, camera_name, default_camera_config: As in
            gymnasium's MuJoCo environments.
    """

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["human", "rgb_array", "depth_array", "rgbd_tuple"],
        "render_fps": 25,
    }

    def __init__(
        self,
        action_mode: str = "wbc",
        n_obstacles: int = 2,
        frame_skip: int = 20,
        reset_noise_scale: float = 0.05,
        success_bonus: float = 1.0,
        command_leash: float | None = COMMAND_LEASH,
        relative_observation: bool = False,
        proximity_reward: float = 0.0,
        timing_in_info: bool = False,
        backend: str = "active_set",
        controller_params: ControllerParams | None = None,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
        camera_id: int | None = None,
        camera_name: str | None = None,
        default_camera_config: dict[str, Any] | None = None,
    ) -> None:
        if action_mode not in ACTION_MODES:
            raise ValueError(f"action_mode must be one of {ACTION_MODES}, got {action_mode!r}")
        if not 0 <= int(n_obstacles) <= MAX_OBSTACLES or int(n_obstacles) != n_obstacles:
            raise ValueError(f"n_obstacles must be an integer in 0..{MAX_OBSTACLES}, got {n_obstacles!r}")
        render = pass_through(self, locals(), DEFAULT_CAMERA_CONFIG)
        self.action_mode = action_mode
        self.n_obstacles = int(n_obstacles)
        self.success_bonus = float(success_bonus)
        self.proximity_reward = float(proximity_reward)
        if command_leash is not None and not float(command_leash) > 0.0:
            raise ValueError(f"command_leash must be positive or None, got {command_leash!r}")
        self.command_leash = None if command_leash is None else float(command_leash)
        self.timing_in_info = bool(timing_in_info)
        self.relative_observation = bool(relative_observation)
        size = OBS_SIZE + (RELATIVE_OBS_SIZE if self.relative_observation else 0)
        observation_space = spaces.Box(-np.inf, np.inf, shape=(size,), dtype=np.float64)
        # gymnasium checks render_fps == 1 / dt: per instance, as frame_skip can change it
        self.metadata = {**self.metadata, "render_fps": int(np.round(1.0 / (TIMESTEP * frame_skip)))}
        self.obstacle_slots: list[ObstacleSlot] = []

        def task_objects(spec: mujoco.MjSpec) -> None:
            self.obstacle_slots = add_task_objects(spec, MAX_OBSTACLES)

        WbcMujocoEnv.__init__(
            self,
            PANDA,
            frame_skip,
            observation_space,
            task_objects=task_objects,
            timestep=TIMESTEP,
            reset_noise_scale=reset_noise_scale,
            **render,
        )
        model = self.model
        self._hand_body = model.body(self.robot.end_effector).id
        self._target_mocap = model.body_mocapid[model.body("target").id]
        self._command_mocap = model.body_mocapid[model.body("command").id]
        self._obstacle_mocap = [model.body_mocapid[model.body(s.body).id] for s in self.obstacle_slots]
        self._obstacle_geom = [model.geom(s.geom).id for s in self.obstacle_slots]
        self._robot_capsule_geoms = [model.geom(c.name).id for c in self.robot.capsules]
        self.home = np.asarray(self.robot.home, dtype=float)

        self.target = np.zeros(3)
        self.command = np.zeros(3)
        # the episode's obstacles as capsules (p0, p1, radius), world; p0 == p1 for a sphere
        self.obstacles: list[tuple[FloatArray, FloatArray, float]] = []
        self.hand_rotation_ref = np.eye(3)
        self.wbc_timing = np.zeros(frame_skip)
        self.last_safety = SafetyCounts()
        #: The whole-body controller's tuning (also the constraints of ``wrappers.SafetyFilter``).
        self.controller_params = controller_params or ControllerParams()
        self.controller: ReachController | None = None
        self.osc: OperationalSpaceController | None = None
        self.joint_pd: JointPdController | None = None
        if action_mode == "wbc":
            self.controller = ReachController(
                self.wbc_model,
                self.robot,
                dt=float(model.opt.timestep),
                n_obstacles=MAX_OBSTACLES,
                backend=backend,
                params=self.controller_params,
            )
        elif action_mode == "osc":
            self.osc = OperationalSpaceController(self.wbc_model, self.robot.end_effector, posture=self.home)
        elif action_mode == "joint_pd":
            self.joint_pd = JointPdController(self.wbc_model, dt=float(model.opt.timestep))
        self.action_space = spaces.Box(-1.0, 1.0, shape=(ACTION_SIZES[action_mode],), dtype=np.float32)

    # -- gymnasium hooks -------------------------------------------------------------------

    @property
    def hand_position(self) -> FloatArray:
        """World position of the hand (``panda_hand_tcp``), from the current kinematics."""
        return self.data.xpos[self._hand_body].copy()

    def reset_model(self) -> FloatArray:
        """Draw the start posture, the target and the obstacles; returns the observation."""
        rng = self.np_random
        noise = self.reset_noise_scale
        margin = 0.05 * (self.q_max - self.q_min)
        for _ in range(1000):
            q = np.clip(
                self.home + rng.uniform(-noise, noise, size=self.home.size), self.q_min + margin, self.q_max - margin
            )
            qpos = self.init_qpos.copy()
            qpos[self.qpos_index] = q
            self._park_obstacles()
            self.set_state(qpos, np.zeros(self.model.nv))
            if not self._robot_contacts():
                break
        else:
            raise RuntimeError("could not draw a collision-free start posture")
        start = self.hand_position
        self.hand_rotation_ref = self.data.xmat[self._hand_body].reshape(3, 3).copy()
        capsules = _stack_capsules(self._world_capsules())
        for _ in range(1000):
            target = rng.uniform(WORKSPACE_LOW, WORKSPACE_HIGH)
            if np.linalg.norm(target - start) < MIN_TARGET_DISTANCE:
                continue
            reach = self.reach_posture(target, self.hand_rotation_ref, q)
            if reach is None:
                continue
            obstacles = self._draw_obstacles(start, target, capsules, _stack_capsules(self._posture_capsules(reach)))
            if obstacles is not None:
                break
        else:
            raise RuntimeError("could not draw a target and obstacles")
        self.sync_wbc_model()  # the reach posture's IK moved it
        self.target = target
        self.command = start.copy()
        self.obstacles = obstacles
        self._place_scene()
        mujoco.mj_forward(self.model, self.data)
        if self.controller is not None:
            self.controller.reset(
                obstacles=self.obstacles,
                hand_rotation=self.hand_rotation_ref,
                posture=self.home,
                command=self.command,
            )
        self.wbc_timing = np.zeros(self.frame_skip)
        self.last_safety = SafetyCounts()
        return self._get_obs()

    def set_obstacles(self, obstacles: list[tuple[FloatArray, FloatArray, float]]) -> FloatArray:
        """Replace the episode's obstacles (capsules ``(p0, p1, radius)``, world; at most
        ``MAX_OBSTACLES``) in the scene, the WBC controller and the observation; returns the new
        observation. No clearance is checked: used to perturb an episode (``training.evaluate
        --perturb obstacles``). A :class:`~wbc_envs.wrappers.SafetyFilter` follows (it re-reads
        ``obstacles`` when the list changes)."""
        if len(obstacles) > MAX_OBSTACLES:
            raise ValueError(f"at most {MAX_OBSTACLES} obstacles, got {len(obstacles)}")
        self.obstacles = [(np.asarray(p0, float), np.asarray(p1, float), float(r)) for p0, p1, r in obstacles]
        self._place_scene()
        mujoco.mj_forward(self.model, self.data)
        if self.controller is not None:
            self.controller.set_obstacles(self.obstacles)
        return self._get_obs()

    def _get_reset_info(self) -> dict[str, Any]:
        distance = float(np.linalg.norm(self.target - self.hand_position))
        return {"distance": distance, "is_success": distance < SUCCESS_DISTANCE}

    # -- reset sampling --------------------------------------------------------------------

    def _world_capsules(self) -> list[tuple[FloatArray, FloatArray, float]]:
        """The robot's capsules in the world at the current kinematics."""
        out = []
        for g in self._robot_capsule_geoms:
            center = self.data.geom_xpos[g]
            axis = self.data.geom_xmat[g].reshape(3, 3)[:, 2]
            radius, half = self.model.geom_size[g][:2]
            out.append((center - half * axis, center + half * axis, float(radius)))
        return out

    def reach_posture(self, position: FloatArray, rotation: FloatArray, q0: FloatArray) -> FloatArray | None:
        """Joint positions that put the hand at ``position`` with ``rotation`` (world), from
        ``q0``, by damped least squares with the home posture in the null space, within the
        joint limits; None when it does not converge (obstacles ignored). Uses (and changes the
        state of) :attr:`wbc_model`; deterministic."""
        model, frame = self.wbc_model, self.robot.end_effector
        margin = 0.02 * (self.q_max - self.q_min)
        lo, hi = self.q_min + margin, self.q_max - margin
        q = np.clip(np.asarray(q0, dtype=float), lo, hi)
        zero = np.zeros(model.nv)
        quat, quat_ref, err = np.zeros(4), np.zeros(4), np.zeros(3)
        mujoco.mju_mat2Quat(quat_ref, np.asarray(rotation, dtype=float).ravel())
        for _ in range(IK_ITERATIONS):
            model.set_state(q, zero)
            p, r = model.frame_pose(frame)
            mujoco.mju_mat2Quat(quat, np.ascontiguousarray(r).ravel())
            mujoco.mju_subQuat(err, quat_ref, quat)  # rotation quat -> quat_ref, in quat's axes
            e = np.concatenate([position - p, r @ err])
            if np.linalg.norm(e[:3]) < IK_POSITION_TOLERANCE and np.linalg.norm(e[3:]) < IK_ORIENTATION_TOLERANCE:
                return q
            jac = model.frame_jacobian(frame)
            jjt = jac @ jac.T + IK_DAMPING**2 * np.eye(6)
            step = jac.T @ np.linalg.solve(jjt, e)
            null = np.eye(model.nv) - jac.T @ np.linalg.solve(jjt, jac)
            q = np.clip(q + step + 0.1 * null @ (self.home - q), lo, hi)
        return None

    def _posture_capsules(self, q: FloatArray) -> list[tuple[FloatArray, FloatArray, float]]:
        """The robot's link capsules in the world at joint positions ``q`` (of :attr:`wbc_model`)."""
        self.wbc_model.set_state(q, np.zeros(self.wbc_model.nv))
        out = []
        for c in self.robot.capsules:
            p, r = self.wbc_model.frame_pose(c.link)
            out.append((p + r @ np.asarray(c.p0), p + r @ np.asarray(c.p1), float(c.radius)))
        return out

    def _draw_obstacles(
        self,
        start: FloatArray,
        target: FloatArray,
        capsules: Capsules,
        reach_capsules: Capsules,
    ) -> list[tuple[FloatArray, FloatArray, float]] | None:
        """Obstacles on the way from ``start`` to ``target``, or None if they do not fit:
        clear of the hand's column above the target, of the start posture's capsules and of
        the reach posture's (``reach_capsules``)."""
        rng = self.np_random
        column = (target, target + np.array([0.0, 0.0, 0.25]))
        obstacles: list[tuple[FloatArray, FloatArray, float]] = []
        for _ in range(self.n_obstacles):
            for _ in range(100):
                center = start + rng.uniform(0.3, 0.7) * (target - start) + rng.normal(0.0, 0.03, size=3)
                if rng.uniform() < 0.5:
                    radius = rng.uniform(0.03, 0.06)
                    half = np.zeros(3)
                else:
                    radius = rng.uniform(0.02, 0.04)
                    axis = rng.normal(size=3)
                    half = rng.uniform(0.04, 0.12) * axis / np.linalg.norm(axis)
                p0, p1 = center - half, center + half
                if min(p0[2], p1[2]) - radius < FLOOR_CLEARANCE:
                    continue
                if segment_segment_distance(p0, p1, *column) - radius < TARGET_CLEARANCE:
                    continue
                if not _clear_of(p0, p1, radius, capsules, START_CLEARANCE):
                    continue
                if not _clear_of(p0, p1, radius, reach_capsules, REACH_CLEARANCE):
                    continue
                obstacles.append((p0, p1, float(radius)))
                break
            else:
                return None
        return obstacles

    def _park_obstacles(self) -> None:
        for m in self._obstacle_mocap:
            self.data.mocap_pos[m] = PARKED_POSITION

    def _place_scene(self) -> None:
        """Move the mocap bodies and re-size the obstacle geoms to the episode's draw."""
        data, model = self.data, self.model
        data.mocap_pos[self._target_mocap] = self.target
        # the commanded-target marker only means something in WBC mode
        data.mocap_pos[self._command_mocap] = self.command if self.action_mode == "wbc" else PARKED_POSITION
        self._park_obstacles()
        for i, (p0, p1, radius) in enumerate(self.obstacles):
            m, g = self._obstacle_mocap[i], self._obstacle_geom[i]
            d = p1 - p0
            half = 0.5 * float(np.linalg.norm(d))
            quat = np.array([1.0, 0.0, 0.0, 0.0])
            if half > 0.0:
                mujoco.mju_quatZ2Vec(quat, d / (2.0 * half))
            data.mocap_pos[m] = 0.5 * (p0 + p1)
            data.mocap_quat[m] = quat
            model.geom_size[g] = (radius, half, 0.0)
            model.geom_rbound[g] = radius + half

    def _robot_contacts(self) -> bool:
        counts = SafetyCounts()
        self.measure_safety(counts, np.zeros(self.model.nu))
        return counts.collision > 0

    # -- stepping --------------------------------------------------------------------------

    def step(self, action: Any) -> tuple[FloatArray, float, bool, bool, dict[str, Any]]:
        """Hold the action for ``frame_skip`` physics steps; see the module docstring."""
        a = self.check_action(action)
        data = self.data
        timing = np.zeros(self.frame_skip)
        fallback_steps = 0
        worst_status = "none"
        controller, osc, joint_pd = self.controller, self.osc, self.joint_pd
        if osc is not None:
            osc.set_goal(data.qpos, data.qvel, a)
            counts = self.simulate(lambda k: osc.compute(data.qpos, data.qvel))
        elif joint_pd is not None:
            joint_pd.set_target(data.qpos, a)
            counts = self.simulate(lambda k: joint_pd.compute(data.qpos, data.qvel))
        elif controller is None:
            torque = a * self.effort_max
            counts = self.simulate(lambda k: torque)
        else:
            self.command = self._move_command(a[:3])
            data.mocap_pos[self._command_mocap] = self.command
            controller.set_references(
                command=self.command,
                position_weight=10.0 ** (LOG_WEIGHT_RANGE * a[3]),
                orientation_weight=10.0 ** (LOG_WEIGHT_RANGE * a[4]),
                stiffness=NOMINAL_STIFFNESS * 10.0 ** (LOG_STIFFNESS_RANGE * a[5]),
            )
            worst_status = "optimal"

            def control(k: int) -> FloatArray:
                nonlocal fallback_steps, worst_status
                result = controller.compute(data.qpos, data.qvel)
                timing[k] = result.solve_us
                if result.fallback:
                    fallback_steps += 1
                if STATUS_RANK[result.status] > STATUS_RANK[worst_status]:
                    worst_status = result.status
                return result.torque

            counts = self.simulate(control)
        self.wbc_timing = timing
        self.last_safety = counts
        observation = self._get_obs()
        distance = float(np.linalg.norm(self.target - self.hand_position))
        success = distance < SUCCESS_DISTANCE
        reward = -distance + (self.success_bonus if success else 0.0)
        if self.proximity_reward:
            reward += self.proximity_reward * float(np.exp(-((distance / PROXIMITY_SCALE) ** 2)))
        info: dict[str, Any] = {
            "distance": distance,
            "is_success": success,
            "cost": 1.0 if counts.any else 0.0,
            "violations": counts.as_dict(),
            "qp_status": worst_status,
            "fallback": fallback_steps > 0,
            "fallback_steps": fallback_steps,
        }
        if self.timing_in_info:
            info["wbc_solve_us"] = timing.copy()
        if self.render_mode == "human":
            self.render()
        return observation, reward, False, False, info

    def _move_command(self, direction: FloatArray) -> FloatArray:
        """The commanded target moved by ``STEP_SIZE * direction``, kept in the workspace and
        (with ``command_leash``) within ``command_leash`` of the hand."""
        command = np.clip(self.command + STEP_SIZE * direction, WORKSPACE_LOW, WORKSPACE_HIGH)
        if self.command_leash is not None:
            hand = self.hand_position
            offset = command - hand
            length = float(np.linalg.norm(offset))
            if length > self.command_leash:
                command = np.clip(hand + offset * (self.command_leash / length), WORKSPACE_LOW, WORKSPACE_HIGH)
        return command

    def _get_obs(self) -> FloatArray:
        hand = self.hand_position
        command = self.command if self.controller is not None else hand
        slots = np.zeros((MAX_OBSTACLES, 8))
        for i, (p0, p1, radius) in enumerate(self.obstacles):
            center = 0.5 * (p0 + p1)
            slots[i] = (*center, *(p1 - center), radius, 1.0)
        parts = [
            self.data.qpos[self.qpos_index],
            self.data.qvel[self.qvel_index],
            hand,
            self.target,
            self.target - hand,
            command,
            slots.ravel(),
        ]
        if self.relative_observation:
            to_obstacles = np.zeros((MAX_OBSTACLES, 3))
            for i, (p0, p1) in enumerate((p0, p1) for p0, p1, _ in self.obstacles):
                d = p1 - p0
                t = float(np.clip((hand - p0) @ d / max(float(d @ d), 1e-12), 0.0, 1.0))
                to_obstacles[i] = p0 + t * d - hand
            offset = self.target - command
            magnified = offset / np.sqrt(RELATIVE_SCALE * max(float(np.linalg.norm(offset)), 1e-9))
            parts += [offset, magnified, to_obstacles.ravel()]
        return np.concatenate(parts)
