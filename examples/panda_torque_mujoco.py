#!/usr/bin/env python3
"""Torque control of the MuJoCo Panda by the acceleration stack, within every limit.

The scene is the environments' (``wbc_envs.core.scene``): the Panda of example-robot-data with the
fingers locked, one torque motor per joint with ``ctrlrange`` = the URDF effort limit, the same
armature as ``wbc.Model``, capsules as collision geometry, a floor, and one obstacle slot made a
ball (radius 0.08 m) placed between the hand and its first target. The stack is the reaching
controller's (``wbc_envs.controllers.reach.ReachController``), at the acceleration level
(``x = qddot``), in OpenSoT notation::

    hand / posture
        << JointLimits (viability: the joint can still stop before its limit)
        << VelocityLimits << TorqueLimits (|M qddot + h| <= effort)
        << CollisionAvoidance (link capsules vs the ball, the floor and the wrist vs the base)

Every physics step (dt = 2 ms, MuJoCo's semi-implicit Euler): ``model.set_state(qpos, qvel)``,
``stack.update()``, ``solver.solve()`` (a ``wbc.SolverError`` is recorded as a failure),
``tau = wbc.computed_torque(model, qddot)`` -> ``data.ctrl`` -> ``mj_step``. The hand target
moves at 0.5 m/s through random waypoints drawn 0.2-1.6 m from the shoulder in any direction
(the arm reaches about 0.85 m: often out of reach, inside the ball or the floor), the first one
behind the ball, and turns at 1 rad/s towards random orientations (its velocity is the task's
feed-forward). Every ``hold`` steps (seeded) the task weights change, ``diag(w_p I3, w_o I3)``
with ``w_p, w_o`` log-uniform in [1e-2, 1e2], with a random Cartesian stiffness, posture
weight and a posture reference 0.5 rad beyond one of the limits of every joint. What is
measured, in MuJoCo: joint positions against ``jnt_range``, joint speeds against the URDF
velocity limits, the torques sent and the actuator forces applied against the effort limits,
the contacts of the robot, and the distance from every robot geom to the ball
(``mj_geomDistance``).

The collision constraint is relaxable (``Constraint.set_relaxable``): in states where the
joint-limit braking (at most ``a_max`` per joint) leaves no acceleration that meets every
collision row, the iHQP widens those rows by the least amount that makes level 0 feasible and
the summary counts the step. Over 30 seeds of 2000 steps this happened once (``--seed 1``,
step 1537: the hand folded back at the robot's base near the floor; 1.2 m/s^2), with no
contact, no QP failure and no limit exceeded.

Run ``python examples/panda_torque_mujoco.py`` (``--steps``, ``--seed``, ``--backend``,
``--eps``) for a summary.
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import dataclass, field

import mujoco
import numpy as np
import numpy.typing as npt

import wbc
from wbc_envs.controllers.reach import ControllerParams, ReachController
from wbc_envs.core.scene import build_model, build_spec, compile_scene
from wbc_envs.robots.panda import PANDA
from wbc_envs.tasks.panda_reach import add_task_objects

FloatArray = npt.NDArray[np.float64]

DT = 0.002
#: The ball: between the hand's start (0.31, 0, 0.49) and its first target.
BALL_CENTER = np.array([0.5, 0.0, 0.45])
BALL_RADIUS = 0.08
#: The first target, behind the ball as seen from the hand.
FIRST_TARGET = np.array([0.75, 0.0, 0.42])
SHOULDER = np.array([0.0, 0.0, 0.333])
#: Fraction of the torque left after gravity that the joint-limit constraint brakes with
#: (``wbc_envs.controllers.reach.braking_accelerations``). The rest is for the coupling and Coriolis
#: torques of the other joints; the environments' 0.5 leaves too little of it here (the joint
#: limits and the torque limits then conflict at some states), much less leaves too little
#: deceleration for the collision damper.
BRAKING_FRACTION = 0.35
#: Steps between reference changes (0.4 s).
HOLD = 200
LOG_WEIGHT_RANGE = 2.0
#: Cartesian stiffness, log10 range (1/s^2).
LOG_STIFFNESS_RANGE = (1.0, 2.5)
#: Speed of the hand target (m/s) and turn rate of its orientation (rad/s).
TARGET_SPEED = 0.5
TARGET_TURN_RATE = 1.0
#: Beyond the limit that the posture reference is put (rad).
POSTURE_OVERSHOOT = 0.5


@dataclass
class Measured:
    """What a run measured (ratios: value / limit; distances in m)."""

    steps: int
    backend: str
    eps_regularisation: float
    #: Largest excess of a joint position over its range, relative to the range's width
    #: (negative: the smallest margin left).
    max_position_excess: float = -math.inf
    #: Largest ``|qvel| / v_max``.
    max_velocity_ratio: float = 0.0
    #: Largest ``|tau| / effort`` of the torques sent (``data.ctrl``).
    max_torque_ratio: float = 0.0
    #: Largest ``|actuator_force| / effort`` of the forces MuJoCo applied.
    max_force_ratio: float = 0.0
    #: Smallest distance from a robot geom to the ball (``mj_geomDistance``).
    min_ball_distance: float = math.inf
    #: Contacts of the ball with the robot, and robot contacts with negative distance (anything).
    ball_contacts: int = 0
    penetrations: int = 0
    #: Steps where a joint was within 1e-3 rad of a limit, a torque within 1e-3 of its effort
    #: limit, a speed within 1e-3 of its limit (the limits were reached, so they were tested).
    position_limit_steps: int = 0
    torque_limit_steps: int = 0
    velocity_limit_steps: int = 0
    #: Steps where the hierarchical QP failed: ``(step, message, level statuses)``.
    failures: list[tuple[int, str, list[str | None]]] = field(default_factory=list)
    #: Steps where the collision rows had to be relaxed (the other limits left no acceleration
    #: that meets them), and the largest relaxation (m/s^2, ``iHQP.relaxation``).
    relaxed_steps: int = 0
    max_relaxation: float = 0.0
    #: Every level status seen, with its count.
    statuses: dict[str, int] = field(default_factory=dict)
    solve_us: FloatArray = field(default_factory=lambda: np.zeros(0))


class PandaTorqueLoop:
    """The MuJoCo scene, the whole-body controller and the random references of one run."""

    def __init__(self, seed: int = 0, backend: str = "active_set", eps: float = 1e-9) -> None:
        spec = build_spec(PANDA, timestep=DT)
        slots = add_task_objects(spec, 1)
        self.mj_model, self.data = compile_scene(spec, 64, 64)
        m = self.mj_model
        self.model = build_model(PANDA)
        self.controller = ReachController(
            self.model,
            PANDA,
            dt=DT,
            n_obstacles=1,
            backend=backend,
            params=ControllerParams(eps_regularisation=eps, braking_fraction=BRAKING_FRACTION),
        )
        # The obstacle slot becomes the ball (a capsule of half-length 0).
        ball = m.geom(slots[0].geom).id
        m.geom_size[ball] = (BALL_RADIUS, 0.0, 0.0)
        m.geom_rbound[ball] = BALL_RADIUS
        self.data.mocap_pos[m.body_mocapid[m.body(slots[0].body).id]] = BALL_CENTER
        self.ball_geom = ball
        robot_bodies = {m.body(link).id for link in PANDA.links}
        self.robot_geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] in robot_bodies]
        self.is_robot_geom = np.array([m.geom_bodyid[g] in robot_bodies for g in range(m.ngeom)])

        home = np.asarray(PANDA.home, dtype=float)
        self.data.qpos[:] = home
        self.data.qvel[:] = 0.0
        mujoco.mj_forward(m, self.data)
        self.model.set_state(home, np.zeros(self.model.nv))
        _, self.hand_rotation = self.model.frame_pose(PANDA.end_effector)
        self.controller.reset(
            obstacles=[(BALL_CENTER, BALL_CENTER, BALL_RADIUS)],
            hand_rotation=self.hand_rotation,
            posture=home,
            command=FIRST_TARGET,
        )
        self.rng = np.random.default_rng(seed)
        hand_position, _ = self.model.frame_pose(PANDA.end_effector)
        self.target, self.waypoint = hand_position, FIRST_TARGET.copy()
        self.quat = np.zeros(4)
        mujoco.mju_mat2Quat(self.quat, self.hand_rotation.flatten())
        self.goal_quat = self.quat.copy()
        self.q_lo, self.q_hi = m.jnt_range[:, 0].copy(), m.jnt_range[:, 1].copy()
        self.v_max = self.model.v_max.copy()
        self.effort = m.actuator_ctrlrange[:, 1].copy()

    def draw_references(self, first: bool) -> None:
        """New random weights, stiffness, posture reference and orientation goal."""
        rng, c = self.rng, self.controller
        if not first:
            quat = rng.normal(size=4)
            self.goal_quat = quat / np.linalg.norm(quat)
        w_pos, w_ori = 10.0 ** rng.uniform(-LOG_WEIGHT_RANGE, LOG_WEIGHT_RANGE, size=2)
        c.hand.set_weight(np.diag([w_pos] * 3 + [w_ori] * 3))
        c.hand.set_kp(float(10.0 ** rng.uniform(*LOG_STIFFNESS_RANGE)))
        beyond = rng.uniform(size=self.q_lo.size) < 0.5
        c.posture.set_reference(np.where(beyond, self.q_lo - POSTURE_OVERSHOOT, self.q_hi + POSTURE_OVERSHOOT))
        c.posture.set_weight(float(10.0 ** rng.uniform(-LOG_WEIGHT_RANGE, LOG_WEIGHT_RANGE)))

    def move_target(self) -> None:
        """Advance the hand target one step along its path, and set the hand's reference.

        The position moves at ``TARGET_SPEED`` towards a waypoint, then the next one (drawn
        0.2-1.6 m from the shoulder in any direction: often out of reach, inside the ball or
        the floor); the orientation turns at ``TARGET_TURN_RATE`` towards its goal. The
        reference twist is the target's velocity.
        """
        to_go = self.waypoint - self.target
        dist = float(np.linalg.norm(to_go))
        if dist < 1e-9:
            direction = self.rng.normal(size=3)
            self.waypoint = SHOULDER + self.rng.uniform(0.2, 1.6) * direction / np.linalg.norm(direction)
            to_go = self.waypoint - self.target
            dist = float(np.linalg.norm(to_go))
        step = min(dist, TARGET_SPEED * DT)
        velocity = to_go / dist * (step / DT)
        self.target = self.target + velocity * DT
        # orientation: a rotation about a fixed axis towards the goal, at most TURN_RATE dt
        rel = np.zeros(4)
        neg = np.zeros(4)
        mujoco.mju_negQuat(neg, self.quat)
        mujoco.mju_mulQuat(rel, self.goal_quat, neg)
        axis_angle = np.zeros(3)
        mujoco.mju_quat2Vel(axis_angle, rel, 1.0)
        angle = float(np.linalg.norm(axis_angle))
        omega = np.zeros(3)
        if angle > 1e-9:
            turn = min(angle, TARGET_TURN_RATE * DT)
            omega = axis_angle / angle * (turn / DT)
            delta = np.zeros(4)
            mujoco.mju_axisAngle2Quat(delta, axis_angle / angle, turn)
            mujoco.mju_mulQuat(self.quat, delta, self.quat.copy())
        rotation = np.zeros(9)
        mujoco.mju_quat2Mat(rotation, self.quat)
        self.controller.hand.set_reference((self.target, rotation.reshape(3, 3)), np.concatenate([velocity, omega]))

    def torque(self, step: int, out: Measured) -> FloatArray:
        """The controller's torque at the current MuJoCo state; failures are recorded."""
        c, data = self.controller, self.data
        start = time.perf_counter_ns()
        self.model.set_state(data.qpos, data.qvel)
        c.stack.update()
        try:
            qddot = c.solver.solve()
        except wbc.SolverError as e:
            out.failures.append((step, str(e), list(c.solver.level_status)))
            # keep the run going on the controller's documented fallback chain
            return c.compute(data.qpos, data.qvel).torque
        tau = wbc.computed_torque(self.model, qddot)
        out.solve_us[step] = (time.perf_counter_ns() - start) * 1e-3
        relaxation = max(c.solver.relaxation)
        if relaxation > 0.0:
            out.relaxed_steps += 1
            out.max_relaxation = max(out.max_relaxation, relaxation)
        for s in c.solver.level_status:
            key = str(s)
            out.statuses[key] = out.statuses.get(key, 0) + 1
        return tau

    def measure_state(self, out: Measured) -> None:
        """Positions, speeds, contacts and ball distance of the current state (after mj_step1)."""
        m, data = self.mj_model, self.data
        q, v = data.qpos, data.qvel
        span = self.q_hi - self.q_lo
        excess = np.maximum(q - self.q_hi, self.q_lo - q) / span
        out.max_position_excess = max(out.max_position_excess, float(excess.max()))
        out.position_limit_steps += int(np.min(np.minimum(q - self.q_lo, self.q_hi - q)) < 1e-3)
        ratio = np.abs(v) / self.v_max
        out.max_velocity_ratio = max(out.max_velocity_ratio, float(ratio.max()))
        out.velocity_limit_steps += int(ratio.max() > 1.0 - 1e-3)
        for i in range(data.ncon):
            con = data.contact[i]
            g1, g2 = int(con.geom[0]), int(con.geom[1])
            if self.is_robot_geom[g1] or self.is_robot_geom[g2]:
                if self.ball_geom in (g1, g2):
                    out.ball_contacts += 1
                if con.dist < 0.0:
                    out.penetrations += 1
        fromto = np.zeros(6)
        for g in self.robot_geoms:
            d = mujoco.mj_geomDistance(m, data, g, self.ball_geom, 1.0, fromto)
            out.min_ball_distance = min(out.min_ball_distance, float(d))

    def measure_forces(self, tau: FloatArray, out: Measured) -> None:
        """The torques sent and the actuator forces applied (after mj_step2)."""
        sent = np.abs(tau) / self.effort
        applied = np.abs(self.data.actuator_force) / self.effort
        out.max_torque_ratio = max(out.max_torque_ratio, float(sent.max()))
        out.max_force_ratio = max(out.max_force_ratio, float(applied.max()))
        out.torque_limit_steps += int(sent.max() > 1.0 - 1e-3)


def run(steps: int = 2000, seed: int = 0, backend: str = "active_set", eps: float = 1e-9, hold: int = HOLD) -> Measured:
    """Run ``steps`` physics steps with references redrawn every ``hold`` steps; the maxima."""
    loop = PandaTorqueLoop(seed=seed, backend=backend, eps=eps)
    m, data = loop.mj_model, loop.data
    out = Measured(steps=steps, backend=backend, eps_regularisation=eps, solve_us=np.full(steps, np.nan))
    mujoco.mj_step1(m, data)
    for step in range(steps):
        if step % hold == 0:
            loop.draw_references(first=step == 0)
        loop.move_target()
        loop.measure_state(out)
        tau = loop.torque(step, out)
        data.ctrl[:] = tau
        mujoco.mj_step2(m, data)
        loop.measure_forces(tau, out)
        mujoco.mj_step1(m, data)
    loop.measure_state(out)  # the state after the last step
    return out


def summary(s: Measured) -> str:
    """A few lines about a run."""
    solve = s.solve_us[np.isfinite(s.solve_us)]
    timing = f"{np.median(solve):.1f} µs median" if solve.size else "n/a"
    return (
        f"panda_torque_mujoco: {s.steps} steps of {DT * 1e3:g} ms, backend {s.backend}, "
        f"eps {s.eps_regularisation:g}: {len(s.failures)} QP failures, collision rows relaxed at "
        f"{s.relaxed_steps} steps (at most {s.max_relaxation:.3g} m/s^2)\n"
        f"  max position excess {s.max_position_excess:+.3e} of the range, "
        f"max |qvel|/v_max {s.max_velocity_ratio:.9f}, max |tau|/effort {s.max_torque_ratio:.9f} "
        f"(applied {s.max_force_ratio:.9f})\n"
        f"  closest approach to the ball {s.min_ball_distance * 1e3:.2f} mm, ball contacts {s.ball_contacts}, "
        f"penetrations {s.penetrations}\n"
        f"  steps at a limit: position {s.position_limit_steps}, velocity {s.velocity_limit_steps}, "
        f"torque {s.torque_limit_steps}; control step (set_state + update + solve + torque) {timing}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000, help="physics steps of 2 ms (default 2000)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random references (default 0)")
    parser.add_argument("--backend", default="active_set", choices=["active_set", "clarabel"])
    parser.add_argument("--eps", type=float, default=1e-9, help="eps_regularisation of every level (default 1e-9)")
    args = parser.parse_args()
    s = run(args.steps, seed=args.seed, backend=args.backend, eps=args.eps)
    print(summary(s))
    for step, message, levels in s.failures[:5]:
        print(f"  step {step}: {message} (levels {levels})")


if __name__ == "__main__":
    main()
