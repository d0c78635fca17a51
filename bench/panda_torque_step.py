#!/usr/bin/env python3
"""Per-control-step time of the Panda acceleration stack from Python (torque control).

The stack of ``wbc/PandaReach-v0``'s controller (``envs/wbc_envs/controller.py``) without its
collision constraint, on the environment's model (``wbc_envs.core.scene.build_model``: fingers
locked, armature 0.1)::

    Cartesian("hand") / Postural << JointLimits(a_max) << VelocityLimits << TorqueLimits

hand ``Kp = 100`` and posture ``Kp = 25`` (towards ``q0``), critically damped; the viability
joint limits use the controller's braking decelerations (``braking_accelerations``); URDF
velocity and effort limits; ``eps_regularisation = 1e-4`` (the controller's). The hand
follows the ``panda_diffik`` target circle of the anchors (10 cm, period 2 s, dt 2 ms).

One timed step = ``Cartesian.set_reference`` + ``Model.set_state(q, v)`` +
``AutoStack.update`` + ``iHQP.solve`` + ``wbc.computed_torque``. The plant (untimed) is a
second ``wbc.Model``: ``qddot = M^-1 (tau - h)``, semi-implicit Euler. 500 warm-up steps, then
3000 timed steps with ``time.perf_counter_ns``, GC disabled; the phase medians come from a
second run with a timer around each phase.

Run: ``OMP_NUM_THREADS=1 .venv/bin/python bench/panda_torque_step.py`` (``WARMUP`` / ``STEPS``
env vars override 500 / 3000). Not a test: nothing is asserted about time.
"""

from __future__ import annotations

import gc
import math
import os
import time

import numpy as np
import numpy.typing as npt

import wbc
from wbc.constraints.acceleration import JointLimits, TorqueLimits, VelocityLimits
from wbc.tasks.acceleration import Cartesian, Postural
from wbc_envs.controllers.reach import ControllerParams, braking_accelerations
from wbc_envs.core.scene import build_model
from wbc_envs.robots.panda import PANDA

WARMUP = int(os.environ.get("WARMUP", "500"))
STEPS = int(os.environ.get("STEPS", "3000"))
DT = 0.002
RADIUS = 0.10
PERIOD = 2.0
FloatArray = npt.NDArray[np.float64]


class TorqueLoop:
    """The controller's stack (no collision constraint) and an untimed plant."""

    def __init__(self) -> None:
        params = ControllerParams()
        self.model = build_model(PANDA)
        self.plant = build_model(PANDA)
        home = np.asarray(PANDA.home, dtype=float)
        a_max = braking_accelerations(self.model, params.braking_fraction)
        self.q, self.v = home.copy(), np.zeros(self.model.nv)
        self.model.set_state(self.q, self.v)
        self.p0, self.r0 = self.model.frame_pose(PANDA.end_effector)
        self.hand = Cartesian("hand", self.model, PANDA.end_effector)
        self.hand.set_kp(100.0)
        self.posture = Postural(self.model)
        self.posture.set_kp(params.posture_kp)
        self.posture.set_reference(home)
        self.stack = (
            self.hand / self.posture
            << JointLimits(self.model, DT, a_max=a_max)
            << VelocityLimits(self.model, DT)
            << TorqueLimits(self.model)
        )
        self.solver = wbc.iHQP(self.stack, eps_regularisation=params.eps_regularisation)
        self.tau = np.zeros(self.model.nv)
        self.failures = 0

    def target(self, k: int) -> tuple[FloatArray, FloatArray]:
        """Reference pose of step k."""
        w = 2.0 * math.pi / PERIOD
        t = k * DT
        offset = np.array([0.0, RADIUS * math.sin(w * t), RADIUS * (1.0 - math.cos(w * t))])
        return self.p0 + offset, self.r0

    def control(self, target: tuple[FloatArray, FloatArray]) -> FloatArray:
        """The timed step: the torque at the current state."""
        self.hand.set_reference(target)
        self.model.set_state(self.q, self.v)
        self.stack.update()
        try:
            qddot = self.solver.solve()
        except wbc.SolverError:  # as the controller: the levels above hold every constraint
            self.failures += 1
            qddot = self.solver.last_solution
        return wbc.computed_torque(self.model, qddot)

    def integrate(self, tau: FloatArray) -> None:
        """The plant (untimed): semi-implicit Euler of ``qddot = M^-1 (tau - h)``."""
        self.plant.set_state(self.q, self.v)
        qddot = np.linalg.solve(self.plant.mass_matrix(), tau - self.plant.bias_forces())
        self.v = self.v + DT * qddot
        self.q = self.q + DT * self.v


def total() -> tuple[FloatArray, int, float]:
    """Per-step times (µs), failed solves, and the largest hand error (m)."""
    loop = TorqueLoop()
    for k in range(WARMUP):
        loop.integrate(loop.control(loop.target(k)))
    out = np.empty(STEPS)
    now = time.perf_counter_ns
    err = 0.0
    gc.disable()
    try:
        for i in range(STEPS):
            target = loop.target(WARMUP + i)
            t0 = now()
            tau = loop.control(target)
            out[i] = now() - t0
            loop.integrate(tau)
            err = max(err, float(np.linalg.norm(loop.hand.get_error()[:3])))
    finally:
        gc.enable()
    return out / 1e3, loop.failures, err


def phases() -> FloatArray:
    """Medians (µs) of set_reference, set_state, update, solve, computed_torque."""
    loop = TorqueLoop()
    for k in range(WARMUP):
        loop.integrate(loop.control(loop.target(k)))
    out = np.empty((STEPS, 5))
    now = time.perf_counter_ns
    hand, model, stack, solver = loop.hand, loop.model, loop.stack, loop.solver
    gc.disable()
    try:
        for i in range(STEPS):
            target = loop.target(WARMUP + i)
            t0 = now()
            hand.set_reference(target)
            t1 = now()
            model.set_state(loop.q, loop.v)
            t2 = now()
            stack.update()
            t3 = now()
            try:
                qddot = solver.solve()
            except wbc.SolverError:
                qddot = solver.last_solution
            t4 = now()
            tau = wbc.computed_torque(model, qddot)
            t5 = now()
            out[i] = (t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4)
            loop.integrate(tau)
    finally:
        gc.enable()
    return np.median(out, axis=0) / 1e3


def main() -> None:
    load = os.getloadavg()[0]
    t, failures, err = total()
    ph = phases()
    print(
        f"wbc panda acceleration step from Python: median {np.median(t):.1f} us, "
        f"p90 {np.percentile(t, 90):.1f} us over {STEPS} steps, load average {load:.1f} "
        f"(phase medians: set_reference {ph[0]:.2f}, set_state {ph[1]:.2f}, update {ph[2]:.2f}, "
        f"solve {ph[3]:.2f}, computed_torque {ph[4]:.2f} us); failed solves {failures}, "
        f"max hand position error {err * 1e3:.2f} mm"
    )


if __name__ == "__main__":
    main()
