"""What the legged-robot examples share: the MuJoCo scene built from the robot's URDF, the
closed loop that drives it by torques, what the loop measures, and smooth references.

The scene is the robot of ``wbc.robots`` (the URDF ``wbc.Model`` reads) with a free joint, one
torque motor per joint (``ctrlrange`` = the URDF effort limit), the model's armature, no joint
damping or friction loss, a floor, and as collision geometry only the feet (spheres): every
force the controller does not know about is then the floor's.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np

import wbc

#: MuJoCo's friction between the feet and the floor (the controllers' cones use less).
MUJOCO_FRICTION = 1.0
#: A reference trajectory: t -> (value, velocity, acceleration), each a 3-vector.
Trajectory = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]]
#: One control step: (q, v, t) -> (torques, QP status, tracked quantity, its reference).
Step = Callable[[np.ndarray, np.ndarray, float], tuple[np.ndarray, str, np.ndarray, np.ndarray]]


def build_scene(
    name: str,
    model: wbc.Model,
    feet: Callable[[mujoco.MjSpec], None],
    dt: float,
) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The scene of robot ``name`` (see the module docstring): every URDF geometry is removed,
    then ``feet(spec)`` adds the colliding feet."""
    spec = mujoco.MjSpec.from_string(wbc.robots.mujoco_urdf_text(name))
    spec.option.timestep = dt
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER
    spec.worldbody.first_body().add_freejoint()
    for geom in list(spec.geoms):
        spec.delete(geom)
    for mesh in list(spec.meshes):
        spec.delete(mesh)
    armature = dict(zip(model.joint_names, model.armature, strict=True))
    for joint in spec.joints:
        if joint.type == mujoco.mjtJoint.mjJNT_FREE:
            continue
        joint.damping = np.zeros(3)  # MuJoCo 4: damping polynomial coefficients
        joint.frictionloss = 0.0
        joint.armature = armature[joint.name]
        effort = float(joint.actfrcrange[1])
        motor = spec.add_actuator(name=f"{joint.name}_motor", target=joint.name)
        motor.trntype = mujoco.mjtTrn.mjTRN_JOINT
        motor.set_to_motor()
        motor.ctrllimited = True
        motor.ctrlrange = [-effort, effort]
    feet(spec)
    spec.worldbody.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[5.0, 5.0, 0.05],
        contype=1,
        conaffinity=1,
        condim=3,
        friction=[MUJOCO_FRICTION, 0.005, 0.0001],
    )
    mj = spec.compile()
    names = [mj.joint(mj.actuator_trnid[i, 0]).name for i in range(mj.nu)]
    if names != list(model.joint_names):
        raise RuntimeError("MuJoCo's motor order differs from the model's joint order")
    return mj, mujoco.MjData(mj)


def stance(model: wbc.Model, angles: dict[str, float]) -> np.ndarray:
    """The neutral configuration with every joint whose name ends with a key of ``angles`` at
    that angle (e.g. ``{"knee_joint": 0.4}`` bends both knees)."""
    q = model.neutral_configuration()
    offset = model.nq - len(model.joint_names)
    for j, name in enumerate(model.joint_names):
        for suffix, value in angles.items():
            if name.endswith(suffix):
                q[offset + j] = value
    return q


def add_sphere(body: mujoco.MjsBody, position: Sequence[float], radius: float) -> None:
    """A colliding sphere (a foot point) on ``body``."""
    body.add_geom(
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[radius, 0.0, 0.0],
        pos=list(position),
        contype=1,
        conaffinity=1,
        condim=3,
        friction=[MUJOCO_FRICTION, 0.005, 0.0001],
    )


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
    single contact, and the largest ``|F_t| / F_n`` of a body's resultant contact force.

    A foot on several points is statically indeterminate: MuJoCo shares its load among the
    points its own way, so single points can differ from the controller's forces while each
    foot's resultant (what the controller's forces add up to) agrees."""
    worst, force = 0.0, np.zeros(6)
    resultant: dict[int, np.ndarray] = {}
    active = 0
    for i in range(data.ncon):
        contact = data.contact[i]
        mujoco.mj_contactForce(mj, data, i, force)
        if force[0] <= 1e-9:
            continue
        active += 1
        worst = max(worst, float(np.linalg.norm(force[1:3]) / force[0]))
        frame = contact.frame.reshape(3, 3)  # rows: normal, tangents (world axes)
        body = int(mj.geom_bodyid[contact.geom[1]] or mj.geom_bodyid[contact.geom[0]])
        resultant[body] = resultant.get(body, np.zeros(3)) + frame.T @ force[:3]
    feet = max((float(np.linalg.norm(f[:2]) / f[2]) for f in resultant.values() if f[2] > 0), default=0.0)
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
