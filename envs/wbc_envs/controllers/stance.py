"""Whole-body inverse dynamics of a standing legged robot (the OpenSoT ID example, floating base).

The stack of the OpenSoT inverse-dynamics example (Mingo Hoffman, ICRA 2017), for a robot whose
feet are :attr:`RobotSpec.contacts <wbc_envs.robots.RobotSpec.contacts>`::

    x = [qddot (nv), f_0 ... f_k (3 each; 6 with contacts="surface")]
    (w_com com + w_base base + Σ w_c contact_i) / posture
        << dynamics << joint_limits << velocity_limits << friction cones << min normal force
        [<< CoP << normal torque] << torque_limits

(``StanceParams.posture_weight``: the posture in the first level instead, one QP, TSID's
formulation) solved by ``wbc.iHQP`` at every physics step; the torques are ``dynamics.computed_torque(x)``
(the actuated joints only: no root actuation). ``base`` is the base frame's orientation
(``base_task="orientation"``, the G1) or its whole pose (``"pose"``, the Go2); the CoM task is
left out when ``com_weight`` is None. The contacts are tasks of the first level (weight 10),
which a push can violate for a moment rather than make the QP infeasible.

``contacts="points"``: a 3D force at each contact point; ``"surface"``: one 6D wrench per foot
about the sole's centre, its centre of pressure inside ``ContactSpec.cop_half_size``
(``CoP``), the moment about the normal bounded (``NormalTorque``), at least
``points x f_min`` of normal force per foot (placo's contact model).

When the hierarchical QP fails (``wbc.SolverError``) the controller falls back, and says so in
:class:`~wbc_envs.controllers.common.ControlResult`: ``"upper_levels"`` when only the posture
level failed (the first level's solution satisfies every constraint), else ``"damping"``:
``tau = g_j(q) - D v_j`` on the joints (``D``: ``fallback_damping`` times the joints' inertia),
clipped to the effort limits, never NaN. A standing robot does not stay up on it; it is a safe,
bounded torque until the next physics step's QP.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

import wbc
from wbc.constraints.acceleration import JointLimits, TorqueLimits, VelocityLimits
from wbc.constraints.force import CoP, FrictionCone, NormalTorque, WrenchLimits
from wbc.tasks.acceleration import Cartesian, CoM, Contact, DynamicFeasibility, Postural
from wbc_envs.controllers.common import ControlResult, all_finite, braking_accelerations, damping_torque
from wbc_envs.robots import RobotSpec

FloatArray = npt.NDArray[np.float64]

CONTACT_MODELS = ("points", "surface")
BASE_TASKS = ("orientation", "pose")


@dataclass(frozen=True)
class StanceParams:
    """Tuning of :class:`StanceController` (the defaults are the G1 example's)."""

    #: Weight of the CoM task in the first level (None: no CoM task).
    com_weight: float | None = 0.1
    #: Which rows of the base frame's Cartesian task the first level holds, and their weight.
    base_task: str = "orientation"
    base_weight: float = 0.1
    #: Weight of each contact task (first level).
    contact_weight: float = 10.0
    #: Stiffness (1/s^2) of the CoM and base tasks, critically damped.
    kp: float = 100.0
    #: Minimum normal force per contact point (N): keeps every point pressed.
    f_min: float = 5.0
    #: ``"points"`` or ``"surface"`` (see the module docstring).
    contacts: str = "points"
    #: Faces of the friction pyramid (inscribed in the cone of ``ContactSpec.mu``).
    friction_faces: int = 4
    #: iHQP regularisation eps ||x||^2: it also spreads the contact forces (no task has them).
    eps_regularisation: float = 1e-6
    #: Damping of the last-resort fallback, as a rate (1/s) times the joint inertia.
    fallback_damping: float = 20.0
    #: Maximum decelerations of the joint-limit constraint: ``None`` is ``JointLimits``'
    #: default (half of ``tau_max / M_jj``, the example's); a fraction ``r`` takes
    #: :func:`~wbc_envs.controllers.common.braking_accelerations` (``r`` of the torque left
    #: after gravity): the G1's waist holds the torso's weight with 24 of its 35 N m, so the
    #: default plans braking it cannot deliver.
    braking_fraction: float | None = None
    #: Safety margins of the joint position and velocity limits the controller plans with, as
    #: fractions: positions kept ``limit_margin`` of the joint's range inside its limits, speeds
    #: below ``(1 - velocity_margin) v_max``. MuJoCo's accelerations differ from the planned
    #: ones at contact switches and impacts (a foot landing), so a plan at the limit overshoots.
    limit_margin: float = 0.0
    velocity_margin: float = 0.0
    #: Where the posture task is: ``None``, a level below the first (two QPs per step, the
    #: OpenSoT example); a weight ``w``, in the first level with weight ``w`` (one QP per step,
    #: TSID's formulation: the posture then trades off against the CoM and base tasks instead
    #: of living in their null space). The posture weight of :meth:`StanceController.set_references`
    #: multiplies ``w``.
    posture_weight: float | None = None

    def __post_init__(self) -> None:
        if self.contacts not in CONTACT_MODELS:
            raise ValueError(f"contacts must be 'points' or 'surface', got {self.contacts!r}")
        if self.base_task not in BASE_TASKS:
            raise ValueError(f"base_task must be 'orientation' or 'pose', got {self.base_task!r}")
        for name in ("base_weight", "contact_weight", "kp", "eps_regularisation"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)!r}")
        for name in ("com_weight", "posture_weight"):
            value = getattr(self, name)
            if value is not None and not value > 0.0:
                raise ValueError(f"{name} must be > 0 or None, got {value!r}")
        if self.f_min < 0.0 or self.fallback_damping < 0.0:
            raise ValueError("f_min and fallback_damping must be >= 0")
        for name in ("limit_margin", "velocity_margin"):
            if not 0.0 <= getattr(self, name) < 0.5:
                raise ValueError(f"{name} must be in [0, 0.5), got {getattr(self, name)!r}")
        if self.braking_fraction is not None and not 0.0 < self.braking_fraction <= 1.0:
            raise ValueError(f"braking_fraction must be in (0, 1] or None, got {self.braking_fraction!r}")


class StanceController:
    """Balance a floating-base robot on its feet by torques (see the module docstring).

    Built at the model's current state, which becomes the posture reference and the base and
    CoM references (change them with :meth:`set_references`).
    """

    def __init__(
        self,
        model: wbc.Model,
        robot: RobotSpec,
        *,
        dt: float,
        backend: str = "active_set",
        params: StanceParams | None = None,
    ) -> None:
        if not robot.floating_base or not robot.contacts:
            raise ValueError(f"robot {robot.name!r} needs a floating base and contacts to stand")
        self.model = model
        self.robot = robot
        self.dt = float(dt)
        self.backend = backend
        self.params = p = params or StanceParams()
        self.effort_max = model.effort_max.copy()
        a_max = None
        if p.braking_fraction is not None:
            state = model.state()
            a_max = braking_accelerations(model, p.braking_fraction)
            model.set_state(*state)
        surface = p.contacts == "surface"
        if surface:
            missing = [c.frame for c in robot.contacts if c.cop_half_size is None]
            if missing:
                raise ValueError(f"contacts='surface' needs ContactSpec.cop_half_size for {missing}")
            specs = [(c.frame, c.sole_centre) for c in robot.contacts]
        else:
            specs = robot.contact_points
        names = [f"contact_{i}" for i in range(len(specs))]
        variables = wbc.OptvarHelper({"qddot": model.nv, **{n: 6 if surface else 3 for n in names}})
        qddot = variables.get_variable("qddot")
        self.variables = variables
        self.forces = [variables.get_variable(n) for n in names]

        self.com = CoM(model, qddot) if p.com_weight is not None else None
        self.base = Cartesian("base", model, robot.base_frame, "world", qddot)
        self.contacts = [
            Contact(n, model, frame, qddot, offset=point, surface=surface)
            for n, (frame, point) in zip(names, specs, strict=True)
        ]
        self.posture = Postural(model, qddot)
        self.dynamics = DynamicFeasibility("floating_base_dynamics", model, qddot, self.forces, specs)
        margin = p.limit_margin * (model.q_max - model.q_min)
        self.joint_limits = JointLimits(
            model, self.dt, qddot, q_min=model.q_min + margin, q_max=model.q_max - margin, a_max=a_max
        )
        self.velocity_limits = VelocityLimits(model, self.dt, qddot, v_max=(1.0 - p.velocity_margin) * model.v_max)
        self.torque_limits = TorqueLimits(model, qddot, forces=self.forces, contacts=specs)
        feet = robot.contacts if surface else [c for c in robot.contacts for _ in c.points]
        force_constraints: list[wbc.Constraint] = [
            FrictionCone(f"cone_{i}", f, model, foot.mu, faces=p.friction_faces, exact=backend == "clarabel")
            for i, (f, foot) in enumerate(zip(self.forces, feet, strict=True))
        ]
        #: The minimum normal force of each contact (``set_released(True)``: zero force).
        self.pressed = [
            WrenchLimits(f"pressed_{i}", f, model, f_min=(len(foot.points) if surface else 1) * p.f_min)
            for i, (f, foot) in enumerate(zip(self.forces, feet, strict=True))
        ]
        force_constraints += self.pressed
        if surface:
            for i, (f, foot) in enumerate(zip(self.forces, robot.contacts, strict=True)):
                x, y = foot.cop_half_size  # type: ignore[misc]  (checked above)
                centre = foot.sole_centre
                force_constraints.append(CoP(f"cop_{i}", f, model, foot.frame, -x, x, -y, y, offset=centre))
                force_constraints.append(
                    NormalTorque(f"normal_torque_{i}", f, model, foot.frame, x, y, foot.mu, offset=centre)
                )

        self.base_level = self.base % [3, 4, 5] if p.base_task == "orientation" else self.base
        first = self._first_level(qddot)
        if p.posture_weight is None:
            stack = first / self.posture
        else:
            stack = wbc.AutoStack(first + p.posture_weight * self.posture)
        stack = stack << self.dynamics << self.joint_limits << self.velocity_limits
        for c in force_constraints:
            stack = stack << c
        self.stack = stack << self.torque_limits
        self.reset()

    def _first_level(self, qddot: wbc.AffineHelper) -> wbc.Task:
        """The first level: the weighted sum of the CoM, base and contact tasks (a subclass adds
        its own tasks of ``qddot`` here)."""
        p = self.params
        level = p.base_weight * self.base_level
        if self.com is not None:
            level = p.com_weight * self.com + level
        for task in self.contacts:
            level = level + p.contact_weight * task
        return level

    def reset(self) -> None:
        """Start over at the model's current state: the CoM and base references are the current
        CoM and base pose, the weights and stiffness the params'; the solver is rebuilt so that
        its warm start does not carry over (same state, same torques)."""
        p = self.params
        if self.com is not None:
            self.com_home = self.model.com().copy()
        self.base_home = self.model.frame_pose(self.robot.base_frame)
        self.set_references(
            com=self.com_home if self.com is not None else None,
            base_rotation=self.base_home[1],
            weights=(p.com_weight or 0.0, p.base_weight, 1.0),
            stiffness=p.kp,
        )
        self.solver = wbc.iHQP(self.stack, backend=self.backend, eps_regularisation=p.eps_regularisation)

    def set_references(
        self,
        *,
        com: FloatArray | None,
        base_rotation: FloatArray,
        weights: tuple[float, float, float],
        stiffness: float,
        com_velocity: FloatArray | None = None,
        com_acceleration: FloatArray | None = None,
    ) -> None:
        """The references of a control step: CoM position (with feed-forward velocity and
        acceleration; ignored without a CoM task), base orientation (world; the position
        reference stays the home's), weights of the CoM, base and posture tasks, and the
        stiffness (1/s^2, critically damped) of the CoM and base tasks."""
        if self.com is not None and com is not None:
            self.com.set_reference(com, com_velocity, com_acceleration)
            self.com.set_weight(float(weights[0]))
            self.com.set_kp(float(stiffness))
        self.base.set_reference((self.base_home[0], np.asarray(base_rotation, dtype=float)))
        self.base_level.set_weight(float(weights[1]))
        self.base.set_kp(float(stiffness))
        self.set_posture_weight(float(weights[2]))

    def set_posture_weight(self, weight: float) -> None:
        """The posture task's weight: ``weight`` in its own level, ``weight * posture_weight``
        in the first level (:attr:`StanceParams.posture_weight`)."""
        self.posture.set_weight(weight * (self.params.posture_weight or 1.0))

    def compute(self, qpos: FloatArray, qvel: FloatArray) -> ControlResult:
        """The joint torques for the state ``(qpos, qvel)``; never NaN, never raises on a QP
        failure (the fallbacks of the module docstring)."""
        start = time.perf_counter_ns()
        self.model.set_state(qpos, qvel)
        return self.compute_at_model_state(qvel, start)

    def compute_at_model_state(self, qvel: FloatArray, start: int | None = None) -> ControlResult:
        """:meth:`compute` when the model already holds the state (``qvel`` its velocity): for a
        caller that set it to plan first. ``start`` (``perf_counter_ns``) is when the step's
        timing began (default: now)."""
        start = time.perf_counter_ns() if start is None else start
        model = self.model
        status, fallback, torque = "optimal", False, None
        try:
            torque = self.dynamics.computed_torque(self.solver.solve(update=True))
        except wbc.SolverError:
            fallback = True
            if self.solver.level_status[0] == "optimal":
                status = "upper_levels"
                torque = self.dynamics.computed_torque(self.solver.last_solution)
        if torque is None or not all_finite(torque):
            status, fallback = "damping", True
            torque = damping_torque(model, qvel, self.params.fallback_damping, self.effort_max)
        elapsed = (time.perf_counter_ns() - start) * 1e-3
        return ControlResult(torque=torque, status=status, fallback=fallback, solve_us=elapsed)
