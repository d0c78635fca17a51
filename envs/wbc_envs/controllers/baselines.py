"""The baseline action spaces of the arm tasks: operational-space control and joint-PD targets.

Neither has a QP or any constraint beyond clipping the torque to the effort limits: they are
what RL users pick for an arm instead of a whole-body controller, and what
:class:`wbc_envs.wrappers.SafetyFilter` can put under the WBC stack's constraints.

:class:`OperationalSpaceController` follows robosuite 1.5's ``OSC_POSE`` controller
(``robosuite/controllers/parts/arm/osc.py`` with its default config
``controllers/config/default/parts/osc_pose.json``; written here from its description, not
copied):

* **goal** (once per policy step, ``set_goal``): the action ``a`` in ``[-1, 1]^6`` is scaled to
  a delta pose, ``dp = position_step * a[0:3]`` (m) and ``dr = rotation_step * a[3:6]`` (a
  rotation vector, rad); the goal is ``p_goal = p + dp`` and ``R_goal = exp(dr) R`` from the
  hand's *current* pose (robosuite's ``goal_update_mode="achieved"``), in the base frame, which
  is the world frame here (the Panda's base sits at the origin, unrotated). No interpolator
  (robosuite's default ``interpolation: null``): the goal is held for the policy step.
* **torque** (every physics step, ``compute``): ``F = kp (p_goal - p) - kd v``,
  ``M_r = kp e_R - kd w`` with ``e_R = 1/2 sum_i r_i x r_goal_i`` (the columns of ``R`` and
  ``R_goal``; robosuite's ``orientation_error``), ``kp = 150``, ``kd = 2 sqrt(kp)`` (damping
  ratio 1: critically damped). Position and orientation decoupled (robosuite's default
  ``uncouple_pos_ori=True``): the wrench is ``[Lambda_pos F; Lambda_ori M_r]`` with
  ``Lambda_pos = pinv(J_p M^-1 J_p^T)``, ``Lambda_ori = pinv(J_r M^-1 J_r^T)`` (robosuite's
  ``opspace_matrices``: ``Lambda = (J M^-1 J^T)^-1``, by pseudo-inverse there; here by inverse,
the pseudo-inverse only for a singular matrix: the same away from singularities). Then
  ``tau = J^T wrench + h(q, v) + N^T M (kn (q_home - q) - 2 sqrt(kn) v)``: the bias forces
  (gravity, Coriolis and centrifugal; robosuite's ``torque_compensation = qfrc_bias``) and a
  null-space posture PD towards the home posture, ``kn = 10`` (robosuite's
  ``nullspace_torques``), through ``N = I - Jbar J`` with ``Jbar = M^-1 J^T Lambda_full``,
  ``Lambda_full = pinv(J M^-1 J^T)``. The torque is clipped to the effort limits.

What differs from robosuite: the step sizes are the task's (PandaReach: 3 cm and 0.1 rad per
policy step at 25 Hz, the WBC mode's command step; robosuite's ``output_max`` is 5 cm and
0.5 rad at 20 Hz), the frame is ``panda_hand_tcp`` (robosuite: its gripper's grip site), and
the model is ``wbc.Model`` (the same ``M``, ``J`` and ``h`` as MuJoCo's ``mj_fullM``,
``mj_jacBody`` and ``qfrc_bias``, armature included).

:class:`JointPdController` follows ManiSkill 3's ``pd_joint_delta_pos`` for the Panda
(``mani_skill/agents/robots/panda/panda.py``: ``arm_stiffness = 1e3``, ``arm_damping = 1e2``,
``arm_force_limit = 100``, targets ``-0.1 ... 0.1`` rad, ``use_delta=True``; its
``PDJointPosController``):

* **target** (once per policy step): ``q_target = q + 0.1 a`` from the *current* joint
  positions (ManiSkill's default ``use_target=False``; its ``pd_joint_target_delta_pos`` adds
  the delta to the previous target instead), not clipped to the joint range (ManiSkill does
  not clip it either: the joint limits of the simulation stop the joint, and here that counts
  as a joint-limit violation), no interpolation (ManiSkill's default ``interpolate=False``).
* **torque** (every physics step): the PD of a PhysX joint drive,
  ``tau_pd = kp (q_target - q+) - kd v+``, clipped to the force limit 100 N m, plus gravity
  compensation ``g(q)``, the sum clipped to the effort limits (87 / 12 N m: tighter than 100).

Two choices, both to stay faithful to ManiSkill's physics:

* *Gravity compensation*: ManiSkill disables gravity on the robot's links when it sets a
  control mode (``BaseAgent.set_control_mode``, ``balance_passive_force=True`` by default), so
  its drives never carry the arm's weight. MuJoCo has no per-body gravity switch that keeps the
  scene shared by every mode, so the controller adds ``g(q)`` outside the drive's force limit:
  the same net effect (the Coriolis and centrifugal forces stay, as in ManiSkill).
* *Implicit drive*: PhysX integrates its joint drives implicitly (the spring and damper act on
  the position and velocity at the end of the step). An explicit PD with ``kd = 100`` at the
  2 ms step would sit at the stability edge of the wrist (``kd dt / lambda_min(M) = 1.9``, with
  ``lambda_min(M) = 0.106`` kg m^2 at home: a mode that flips sign every step). The controller
  solves the implicit law for MuJoCo's semi-implicit Euler step (``v+ = v + dt M^-1 (tau - h)``,
  ``q+ = q + dt v+``) in closed form: with ``K = kp dt + kd`` and ``s = K dt``,
  ``tau_pd = (M + s I)^-1 (M (kp (q_target - q) - K v) + s c)``, ``c = h - g``. As ``dt -> 0``
  it is the explicit PD ``kp (q_target - q) - kd v``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

import wbc

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class OscParams:
    """Gains and step sizes of :class:`OperationalSpaceController` (robosuite's defaults, the
    step sizes excepted: see the module docstring)."""

    #: Cartesian stiffness, position and orientation (robosuite ``kp``; 1/s^2 through Lambda).
    kp: float = 150.0
    #: ``kd = 2 sqrt(kp) damping_ratio`` (robosuite ``damping_ratio``).
    damping_ratio: float = 1.0
    #: Null-space posture stiffness (robosuite ``nullspace_torques``' ``joint_kp``), critically damped.
    nullspace_kp: float = 10.0
    #: Largest position change of the goal per policy step (m) and rotation (rad).
    position_step: float = 0.03
    rotation_step: float = 0.1


@dataclass(frozen=True)
class JointPdParams:
    """Gains of :class:`JointPdController` (ManiSkill 3's Panda ``pd_joint_delta_pos``)."""

    stiffness: float = 1e3
    damping: float = 1e2
    #: Largest drive torque (N m), before the gravity compensation is added.
    force_limit: float = 100.0
    #: Largest target change per policy step (rad).
    delta: float = 0.1


def rotation_from_vector(w: FloatArray) -> FloatArray:
    """The rotation matrix ``exp([w]x)`` of a rotation vector ``w`` (Rodrigues' formula)."""
    angle = float(np.linalg.norm(w))
    if angle < 1e-12:
        return np.eye(3)
    k = np.asarray(w, dtype=float) / angle
    skew = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(angle) * skew + (1.0 - np.cos(angle)) * skew @ skew


def orientation_error(goal: FloatArray, current: FloatArray) -> FloatArray:
    """``1/2 sum_i current[:, i] x goal[:, i]`` (robosuite's orientation error), computed as the
    axial vector of the skew part of ``S = goal current^T``: ``sin(theta) * axis`` of the
    rotation from ``current`` to ``goal`` (world axes; the axis-angle vector to first order)."""
    s = goal @ current.T
    return 0.5 * np.array([s[2, 1] - s[1, 2], s[0, 2] - s[2, 0], s[1, 0] - s[0, 1]])


def inverse_psd(a: FloatArray) -> FloatArray:
    """The inverse of a symmetric positive semi-definite matrix, the pseudo-inverse when it is
    singular (robosuite's ``np.linalg.pinv``; the two agree on an invertible matrix, and
    ``inv`` is several times faster)."""
    try:
        return np.linalg.inv(a)
    except np.linalg.LinAlgError:
        return np.linalg.pinv(a)


class OperationalSpaceController:
    """Robosuite's OSC_POSE on a fixed-base arm (see the module docstring).

    Args:
        model: The arm's ``wbc.Model`` (its state is set at each call).
        frame: The controlled frame (the hand).
        posture: The null-space posture (joint positions; the task's home posture).
        params: Gains and step sizes (``OscParams()``).
    """

    def __init__(self, model: wbc.Model, frame: str, *, posture: FloatArray, params: OscParams | None = None) -> None:
        self.model = model
        self.frame = frame
        self.params = params or OscParams()
        p = self.params
        if not (p.kp > 0.0 and p.damping_ratio >= 0.0 and p.nullspace_kp >= 0.0):
            raise ValueError(f"OSC gains must be kp > 0, damping_ratio >= 0, nullspace_kp >= 0, got {p}")
        self.posture = np.asarray(posture, dtype=float).copy()
        if self.posture.shape != (model.nv,):
            raise ValueError(f"posture of shape {self.posture.shape}, expected ({model.nv},)")
        self.kd = 2.0 * np.sqrt(p.kp) * p.damping_ratio
        self.nullspace_kd = 2.0 * np.sqrt(p.nullspace_kp)
        self.effort_max = model.effort_max.copy()
        self.goal_position = np.zeros(3)
        self.goal_rotation = np.eye(3)
        self._identity = np.eye(model.nv)

    def set_goal(self, qpos: FloatArray, qvel: FloatArray, action: FloatArray) -> None:
        """The goal pose of the policy step: the current hand pose moved by the scaled
        ``action`` (``[-1, 1]^6``: position, then rotation vector, world axes)."""
        self.model.set_state(qpos, qvel)
        position, rotation = self.model.frame_pose(self.frame)
        a = np.asarray(action, dtype=float)
        self.goal_position = position + self.params.position_step * a[:3]
        self.goal_rotation = rotation_from_vector(self.params.rotation_step * a[3:6]) @ rotation

    def compute(self, qpos: FloatArray, qvel: FloatArray) -> FloatArray:
        """The torque for the state ``(qpos, qvel)``, within the effort limits."""
        model, p = self.model, self.params
        model.set_state(qpos, qvel)
        position, rotation = model.frame_pose(self.frame)
        jac = model.frame_jacobian(self.frame)
        twist = model.frame_velocity(self.frame)
        mass = model.mass_matrix()
        v = np.asarray(qvel, dtype=float)
        force = p.kp * (self.goal_position - position) - self.kd * twist[:3]
        moment = p.kp * orientation_error(self.goal_rotation, rotation) - self.kd * twist[3:]
        mass_inv_jt = inverse_psd(mass) @ jac.T  # M^-1 J^T
        inverse_inertia = jac @ mass_inv_jt  # J M^-1 J^T: Lambda^-1
        lambda_full = inverse_psd(inverse_inertia)
        lambda_pos = inverse_psd(inverse_inertia[:3, :3])
        lambda_ori = inverse_psd(inverse_inertia[3:, 3:])
        wrench = np.concatenate([lambda_pos @ force, lambda_ori @ moment])
        nullspace = self._identity - mass_inv_jt @ lambda_full @ jac
        posture = mass @ (p.nullspace_kp * (self.posture - model.state()[0]) - self.nullspace_kd * v)
        torque = jac.T @ wrench + model.bias_forces() + nullspace.T @ posture
        torque = np.where(np.isfinite(torque), torque, 0.0)
        return np.clip(torque, -self.effort_max, self.effort_max)


class JointPdController:
    """ManiSkill's ``pd_joint_delta_pos`` on a fixed-base arm (see the module docstring).

    Args:
        model: The arm's ``wbc.Model`` (its state is set at each call).
        dt: The physics time step (s), for the implicit drive.
        params: Gains (``JointPdParams()``).
    """

    def __init__(self, model: wbc.Model, *, dt: float, params: JointPdParams | None = None) -> None:
        self.model = model
        self.params = params or JointPdParams()
        p = self.params
        if not (p.stiffness >= 0.0 and p.damping >= 0.0 and p.force_limit > 0.0 and p.delta > 0.0):
            raise ValueError(f"joint PD gains must be >= 0, force_limit and delta > 0, got {p}")
        if not dt > 0.0:
            raise ValueError(f"dt must be > 0, got {dt}")
        self.dt = float(dt)
        self.effort_max = model.effort_max.copy()
        self.target = np.zeros(model.nv)

    def set_target(self, qpos: FloatArray, action: FloatArray) -> None:
        """The target of the policy step: the current joint positions plus ``delta * action``."""
        self.model.set_state(qpos, np.zeros(self.model.nv))
        self.target = self.model.state()[0] + self.params.delta * np.asarray(action, dtype=float)

    def compute(self, qpos: FloatArray, qvel: FloatArray) -> FloatArray:
        """The torque for the state ``(qpos, qvel)``, within the effort limits."""
        model, p = self.model, self.params
        model.set_state(qpos, qvel)
        q, v = model.state()
        mass = model.mass_matrix()
        gravity = model.gravity_forces()
        coriolis = model.bias_forces() - gravity
        k = p.stiffness * self.dt + p.damping
        s = k * self.dt
        rhs = mass @ (p.stiffness * (self.target - q) - k * v) + s * coriolis
        drive = np.linalg.solve(mass + s * np.eye(model.nv), rhs)
        drive = np.clip(drive, -p.force_limit, p.force_limit)
        torque = drive + gravity
        torque = np.where(np.isfinite(torque), torque, 0.0)
        return np.clip(torque, -self.effort_max, self.effort_max)
