#!/usr/bin/env python3
"""Velocity IK on the Panda: the hand tracks a circle while the joint limits hold.

The ``panda_diffik`` case of the project's anchors (shared/bench/ANCHORS.md): Panda from
example-robot-data with the fingers locked (nq = nv = 7), q0 = [0, -0.785, 0, -2.356, 0, 1.571,
0.785], the frame ``panda_hand_tcp`` follows p0 + r [0, sin wt, 1 - cos wt] (a circle of
r = 0.10 m in the world y-z plane, period 2 s) at the initial orientation, dt = 2 ms.

Stack (OpenSoT notation)::

    Cartesian / Postural << JointLimits << VelocityLimits

The Cartesian task has the gain lambda = 1 / dt (one step corrects the whole error, as mink's
and pink's ``gain=1``), the posture task (reference q0) works in its null space, and the joint
limits (gain 0.95, as mink's ``ConfigurationLimit``) and URDF velocity limits are global
constraints. Each step: ``set_reference``, ``model.set_state(q, 0)``, ``stack.update()``,
``solver.solve()``, then ``q = model.integrate(q, qdot, dt)`` (``q + dt qdot``). The tracking
error is the distance from the TCP after the step to the target of that step (as in
``bench/anchor_bench.py``).

Run ``python examples/panda_ik.py`` (add ``--steps N``) for a summary.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

import wbc
from wbc.constraints.velocity import JointLimits, VelocityLimits
from wbc.tasks.velocity import Cartesian, Postural

Q0 = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
EE = "panda_hand_tcp"
DT = 0.002
RADIUS = 0.10
PERIOD = 2.0
FINGERS = {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}


def circle(t: float, radius: float = RADIUS, period: float = PERIOD) -> npt.NDArray[np.float64]:
    """Offset of the target from p0 at time t: a circle in the y-z plane through 0 at t = 0."""
    w = 2.0 * math.pi / period
    return np.array([0.0, radius * math.sin(w * t), radius * (1.0 - math.cos(w * t))])


def panda_model() -> wbc.Model:
    """The 7-joint Panda (fingers locked at 0)."""
    return wbc.Model.from_urdf_string(wbc.robots.urdf_text("panda"), locked_joints=FINGERS)


@dataclass
class PandaIK:
    """The stack, its solver and the state of the IK loop."""

    dt: float = DT
    model: wbc.Model = field(default_factory=panda_model)

    def __post_init__(self) -> None:
        self.q = Q0.copy()
        self.v = np.zeros(self.model.nv)
        self.model.set_state(self.q, self.v)
        self.p0, self.r0 = self.model.frame_pose(EE)
        self.cartesian = Cartesian("ee", self.model, EE)
        self.cartesian.set_lambda(1.0 / self.dt)
        self.postural = Postural(self.model)
        self.postural.set_reference(Q0)
        self.postural.set_lambda(1.0 / self.dt)
        self.joint_limits = JointLimits(self.model, self.dt)
        self.joint_limits.set_gain(0.95)
        self.velocity_limits = VelocityLimits(self.model, self.dt)
        self.stack = (self.cartesian / self.postural) << self.joint_limits << self.velocity_limits
        self.solver = wbc.iHQP(self.stack)

    def target(self, k: int) -> npt.NDArray[np.float64]:
        """Target position of step k."""
        return self.p0 + circle(k * self.dt)

    def step(self, k: int) -> npt.NDArray[np.float64]:
        """One control step towards the target of step k; returns qdot."""
        self.cartesian.set_reference((self.target(k), self.r0))
        self.model.set_state(self.q, self.v)
        self.stack.update()
        qdot = self.solver.solve()
        self.q = self.model.integrate(self.q, qdot, self.dt)
        return qdot


@dataclass
class Summary:
    """What a run of the IK loop measured."""

    steps: int
    max_error_m: float
    max_error_step: int
    max_limit_violation: float
    min_limit_margin: float
    max_speed_ratio: float
    errors_m: npt.NDArray[np.float64]


def run(steps: int = 3500, dt: float = DT) -> Summary:
    """Run ``steps`` control steps; the error and the limits are checked after every step."""
    ik = PandaIK(dt=dt)
    q_min, q_max, v_max = ik.model.q_min, ik.model.q_max, ik.model.v_max
    errors = np.empty(steps)
    violation, margin, speed = 0.0, math.inf, 0.0
    for k in range(steps):
        qdot = ik.step(k)
        ik.model.set_state(ik.q, ik.v)
        errors[k] = np.linalg.norm(ik.model.frame_pose(EE)[0] - ik.target(k))
        violation = max(violation, float(np.max(q_min - ik.q)), float(np.max(ik.q - q_max)))
        margin = min(margin, float(np.min(np.minimum(ik.q - q_min, q_max - ik.q))))
        speed = max(speed, float(np.max(np.abs(qdot) / v_max)))
    worst = int(np.argmax(errors))
    return Summary(
        steps=steps,
        max_error_m=float(errors[worst]),
        max_error_step=worst,
        max_limit_violation=max(violation, 0.0),
        min_limit_margin=margin,
        max_speed_ratio=speed,
        errors_m=errors,
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3500, help="control steps (default 3500 = 7 s)")
    args = parser.parse_args()
    s = run(args.steps)
    print(
        f"panda_ik: {s.steps} steps of {DT * 1e3:g} ms; max TCP error {s.max_error_m * 1e3:.4f} mm "
        f"(step {s.max_error_step}), median {np.median(s.errors_m) * 1e3:.4f} mm; "
        f"min joint-limit margin {s.min_limit_margin:.4f} rad, max |qdot|/v_max {s.max_speed_ratio:.3f}"
    )
    assert s.max_limit_violation <= 1e-9, f"joint limits violated by {s.max_limit_violation}"
    assert s.max_speed_ratio <= 1.0 + 1e-9, "velocity limits violated"


if __name__ == "__main__":
    main()
