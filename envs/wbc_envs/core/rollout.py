"""Closed-loop runs of a scene outside gymnasium, for the examples and tests of the controllers:
drive the scene by a control function, log what MuJoCo measures (contacts, friction use,
torque use, base height, foot drift), and smooth references.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np

from wbc_envs.core.contacts import contact_resultants

#: A reference trajectory: t -> (value, velocity, acceleration), each a 3-vector.
Trajectory = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]]
#: One control step: (q, v, t) -> (torques, QP status, tracked quantity, its reference).
Step = Callable[[np.ndarray, np.ndarray, float], tuple[np.ndarray, str, np.ndarray, np.ndarray]]


@dataclass
class Log:
    """What a run measured, per physics step."""

    time: list[float] = field(default_factory=list)
    tracked: list[np.ndarray] = field(default_factory=list)
    reference: list[np.ndarray] = field(default_factory=list)
    torque_ratio: list[float] = field(default_factory=list)
    friction_ratio: list[float] = field(default_factory=list)
    foot_friction_ratio: list[float] = field(default_factory=list)
    contacts: list[int] = field(default_factory=list)
    base_height: list[float] = field(default_factory=list)
    foot_drift: list[float] = field(default_factory=list)
    statuses: set[str] = field(default_factory=set)

    def tracking_error(self, after: float = 0.0) -> np.ndarray:
        """|tracked - reference| per step from time ``after``."""
        t = np.asarray(self.time)
        e = np.linalg.norm(np.asarray(self.tracked) - np.asarray(self.reference), axis=1)
        return e[t >= after]


def measured_contacts(mj: mujoco.MjModel, data: mujoco.MjData) -> tuple[int, float, float]:
    """MuJoCo's contact forces: the number of active contacts, the largest ``|f_t| / f_n`` of a
    single contact, and the largest ``|F_t| / F_n`` of a body's resultant contact force
    (:func:`~wbc_envs.core.contacts.contact_resultants`)."""
    active, worst, resultant = contact_resultants(mj, data)
    feet = max((float(np.linalg.norm(f[:2]) / f[2]) for f in resultant if f[2] > 0), default=0.0)
    return active, worst, feet


def run(
    mj: mujoco.MjModel,
    data: mujoco.MjData,
    step: Step,
    seconds: float,
    base: str,
    feet: Sequence[str],
    limits: np.ndarray,
    push: tuple[float, float, np.ndarray] | None = None,
) -> Log:
    """Drive the scene by ``step``'s torques for ``seconds``; ``push = (start, duration,
    force)`` applies a world force on the body ``base``."""
    base_id = mj.body(base).id
    feet_ids = [mj.body(f).id for f in feet]
    mujoco.mj_forward(mj, data)
    feet0 = data.xpos[feet_ids].copy()
    log = Log()
    for k in range(round(seconds / mj.opt.timestep)):
        t = k * mj.opt.timestep
        tau, status, tracked, reference = step(data.qpos.copy(), data.qvel.copy(), t)
        log.statuses.add(status)
        data.ctrl[:] = tau
        data.xfrc_applied[base_id] = 0.0
        if push is not None and push[0] <= t < push[0] + push[1]:
            data.xfrc_applied[base_id, :3] = push[2]
        log.time.append(t)
        log.tracked.append(tracked)
        log.reference.append(reference)
        log.torque_ratio.append(float(np.max(np.abs(tau) / limits)))
        mujoco.mj_step(mj, data)
        active, friction, foot = measured_contacts(mj, data)
        log.contacts.append(active)
        log.friction_ratio.append(friction)
        log.foot_friction_ratio.append(foot)
        log.base_height.append(float(data.xpos[base_id, 2]))
        log.foot_drift.append(float(np.max(np.linalg.norm(data.xpos[feet_ids] - feet0, axis=1))))
    return log


def smooth_sinusoid(amplitude: Sequence[float], frequency: float, ramp: float = 1.0) -> Trajectory:
    """``s(t) amplitude sin(2 pi f t)`` and its derivatives, with the envelope ``s`` rising
    smoothly from 0 to 1 during the first ``ramp`` seconds (a sinusoid started at full
    amplitude would ask for a velocity step)."""
    w = 2.0 * np.pi * frequency
    axis = np.asarray(amplitude, dtype=float)

    def trajectory(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        u = min(t / ramp, 1.0) if ramp > 0.0 else 1.0
        # smoothstep s = 3u² - 2u³ and its time derivatives
        s, ds, dds = 3 * u**2 - 2 * u**3, 0.0, 0.0
        if u < 1.0:
            ds, dds = (6 * u - 6 * u**2) / ramp, (6 - 12 * u) / ramp**2
        sin, cos = np.sin(w * t), np.cos(w * t)
        y = s * sin
        dy = ds * sin + s * w * cos
        ddy = dds * sin + 2 * ds * w * cos - s * w * w * sin
        return axis * y, axis * dy, axis * ddy

    return trajectory


def hold() -> Trajectory:
    """The zero offset: hold the start."""
    zero = np.zeros(3)
    return lambda t: (zero, zero, zero)
