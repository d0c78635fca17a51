"""Whole-body inverse dynamics of the Unitree G1 humanoid in MuJoCo, by torques only.

The stack of the OpenSoT inverse-dynamics example (Mingo Hoffman, ICRA 2017 / the OpenSoT
slides), on the G1 of example-robot-data (29 joints, free-floating base, no weld, no root
actuation), four contact points per foot (the sole spheres of the URDF):

    x = [qddot (35), f_0 … f_7 (3 each)]
    (0.1*com + 0.1*(base % [3, 4, 5]) + Σ 10*contact_i) / posture
        << dynamics << joint_limits << velocity_limits << friction cones << torque_limits

solved by ``wbc.iHQP`` at every physics step (2 ms); the torques ``dynamics.computed_torque(x)``
go to MuJoCo's motors. The loop moves the CoM reference (a lateral sinusoid by default) and can
push the pelvis. ``python examples/g1_inverse_dynamics.py`` runs 10 s and prints the tracking
error, the contact forces' friction use and the torques' share of their limits.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np

import wbc
from wbc.constraints.acceleration import JointLimits, TorqueLimits, VelocityLimits
from wbc.constraints.force import FrictionCone, WrenchLimits
from wbc.tasks.acceleration import Cartesian, CoM, Contact, DynamicFeasibility, Postural

DT = 0.002
MU = 0.5  # friction coefficient of the controller's cones (MuJoCo's floor and soles: 1.0)
MUJOCO_FRICTION = 1.0
ARMATURE = 0.01
#: iHQP regularisation eps ||x||^2: it also spreads the contact forces (they appear in no task).
EPS = 1e-6
SIDES = ("left", "right")
FOOT = "{}_ankle_roll_link"
#: Sole contact points in the ankle-roll frame: the bottoms of the URDF's sole spheres.
SOLE_POINTS = ((-0.05, 0.025, -0.035), (-0.05, -0.025, -0.035), (0.12, 0.03, -0.035), (0.12, -0.03, -0.035))
PENETRATION = 5e-4
#: Minimum normal force per contact point (N): keeps every sole corner pressed (the centre of
#: pressure off the sole's edges), so that MuJoCo's contacts never open or slip.
F_MIN = 5.0
#: A slightly crouched stance (hip pitch, knee, ankle pitch per leg; elbows bent).
STANCE = {
    "hip_pitch_joint": -0.2,
    "knee_joint": 0.42,
    "ankle_pitch_joint": -0.22,
    "elbow_joint": 0.3,
}


def contact_frames() -> list[tuple[str, tuple[float, float, float]]]:
    """The eight contacts: (frame, point in the frame)."""
    return [(FOOT.format(side), p) for side in SIDES for p in SOLE_POINTS]


def initial_configuration(model: wbc.Model) -> np.ndarray:
    """The stance, with the base height that puts the soles on the floor (z = 0), pressed
    ``PENETRATION`` into it so that MuJoCo sees all eight contacts from the first step."""
    q = model.neutral_configuration()
    for j, name in enumerate(model.joint_names):
        for suffix, value in STANCE.items():
            if name.endswith(suffix):
                q[7 + j] = value
    model.set_state(q, np.zeros(model.nv))
    lowest = min(
        (model.frame_pose(frame)[0] + model.frame_pose(frame)[1] @ np.asarray(p))[2] for frame, p in contact_frames()
    )
    q[2] -= lowest + PENETRATION
    return q


def build_model() -> wbc.Model:
    model = wbc.Model.from_urdf_string(wbc.robots.urdf_text("g1"), floating_base=True)
    model.set_armature(np.full(len(model.joint_names), ARMATURE))
    return model


def build_scene(model: wbc.Model) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """MuJoCo G1 from the same URDF: free joint, motors at the effort limits, the same armature,
    no joint damping or friction, and only the sole spheres colliding with a floor."""
    spec = mujoco.MjSpec.from_string(wbc.robots.mujoco_urdf_text("g1"))
    spec.option.timestep = DT
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER
    spec.worldbody.first_body().add_freejoint()
    for geom in list(spec.geoms):
        body = geom.parent.name if geom.parent is not None else ""
        if geom.type == mujoco.mjtGeom.mjGEOM_SPHERE and body.endswith("ankle_roll_link"):
            geom.contype, geom.conaffinity, geom.condim = 1, 1, 3
            geom.friction = [MUJOCO_FRICTION, 0.005, 0.0001]
        else:
            spec.delete(geom)
    for mesh in list(spec.meshes):
        spec.delete(mesh)
    for joint in spec.joints:
        if joint.type == mujoco.mjtJoint.mjJNT_FREE:
            continue
        joint.damping = np.zeros(3)
        joint.frictionloss = 0.0
        joint.armature = ARMATURE
        effort = float(joint.actfrcrange[1])
        motor = spec.add_actuator(name=f"{joint.name}_motor", target=joint.name)
        motor.trntype = mujoco.mjtTrn.mjTRN_JOINT
        motor.set_to_motor()
        motor.ctrllimited = True
        motor.ctrlrange = [-effort, effort]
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
    data = mujoco.MjData(mj)
    names = [mj.joint(mj.actuator_trnid[i, 0]).name for i in range(mj.nu)]
    if names != list(model.joint_names):
        raise RuntimeError("MuJoCo's motor order differs from the model's joint order")
    return mj, data


@dataclass
class Controller:
    """The stack, its solver and the objects the loop needs."""

    model: wbc.Model
    solver: wbc.iHQP
    com: CoM
    base: Cartesian
    posture: Postural
    dynamics: DynamicFeasibility
    forces: list[wbc.AffineHelper]
    variables: wbc.OptvarHelper

    def step(
        self, q: np.ndarray, v: np.ndarray, com_ref: tuple[np.ndarray, np.ndarray, np.ndarray]
    ) -> tuple[np.ndarray, np.ndarray]:
        """Torques for the state (q, v) and the CoM reference (position, velocity,
        acceleration); also returns x."""
        self.model.set_state(q, v)
        self.com.set_reference(*com_ref)
        self.solver.stack.update()
        x = self.solver.solve()
        return self.dynamics.computed_torque(x), x


def build_controller(model: wbc.Model, backend: str = "active_set", faces: int = 4) -> Controller:
    """The inverse-dynamics stack at the model's current state (which it holds)."""
    contacts = contact_frames()
    names = [f"contact_{i}" for i in range(len(contacts))]
    variables = wbc.OptvarHelper({"qddot": model.nv, **{n: 3 for n in names}})
    qddot = variables.get_variable("qddot")
    forces = [variables.get_variable(n) for n in names]

    com = CoM(model, qddot)
    base = Cartesian("base", model, "pelvis", "world", qddot)
    contact_tasks = [Contact(n, model, frame, qddot, offset=p) for n, (frame, p) in zip(names, contacts, strict=True)]
    posture = Postural(model, qddot)
    specs = [(frame, p) for frame, p in contacts]
    dynamics = DynamicFeasibility("floating_base_dynamics", model, qddot, forces, specs)
    joint_limits = JointLimits(model, DT, qddot)
    velocity_limits = VelocityLimits(model, DT, qddot)
    torque_limits = TorqueLimits(model, qddot, forces=forces, contacts=specs)
    cones = [
        FrictionCone(f"cone_{i}", f, model, MU, faces=faces, exact=backend == "clarabel") for i, f in enumerate(forces)
    ]

    pressed = [WrenchLimits(f"pressed_{i}", f, model, f_min=F_MIN) for i, f in enumerate(forces)]

    lv1 = 0.1 * com + 0.1 * (base % [3, 4, 5])
    for task in contact_tasks:
        lv1 = lv1 + 10.0 * task
    stack = (lv1 / posture) << dynamics << joint_limits << velocity_limits
    for c in cones + pressed:
        stack = stack << c
    stack = stack << torque_limits
    solver = wbc.iHQP(stack, backend=backend, eps_regularisation=EPS)
    return Controller(model, solver, com, base, posture, dynamics, forces, variables)


@dataclass
class Log:
    """What a run measured, per physics step."""

    time: list[float] = field(default_factory=list)
    com: list[np.ndarray] = field(default_factory=list)
    com_ref: list[np.ndarray] = field(default_factory=list)
    torque_ratio: list[float] = field(default_factory=list)
    friction_ratio: list[float] = field(default_factory=list)
    foot_friction_ratio: list[float] = field(default_factory=list)
    contacts: list[int] = field(default_factory=list)
    pelvis_height: list[float] = field(default_factory=list)
    foot_drift: list[float] = field(default_factory=list)
    statuses: set[str] = field(default_factory=set)

    def com_error(self, after: float = 0.0) -> np.ndarray:
        """|com - com_ref| per step from time ``after``."""
        t = np.asarray(self.time)
        e = np.linalg.norm(np.asarray(self.com) - np.asarray(self.com_ref), axis=1)
        return e[t >= after]


def measured_contacts(mj: mujoco.MjModel, data: mujoco.MjData) -> tuple[int, float, float]:
    """MuJoCo's contact forces: the number of active contacts, the largest ``|f_t| / f_n`` of a
    single contact, and the largest ``|F_t| / F_n`` of a foot's resultant force (world axes).

    A foot on four points is statically indeterminate: MuJoCo shares its load among the points
    its own way, so single points can differ from the controller's forces while each foot's
    resultant (what the controller's forces add up to) agrees."""
    worst, force = 0.0, np.zeros(6)
    resultant = {}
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


#: A CoM reference trajectory relative to the start: t -> (offset, velocity, acceleration).
Trajectory = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]]


def simulate(
    seconds: float,
    com_offset: Trajectory | None = None,
    push: tuple[float, float, np.ndarray] | None = None,
    backend: str = "active_set",
) -> Log:
    """Run the G1 for ``seconds``: ``com_offset(t)`` moves the CoM reference from its start
    (with its velocity and acceleration as feed-forward);
    ``push = (start, duration, force)`` applies a world force on the pelvis. Raises
    ``wbc.SolverError`` if a QP fails."""
    model = build_model()
    mj, data = build_scene(model)
    q0 = initial_configuration(model)
    data.qpos[:] = q0
    mujoco.mj_forward(mj, data)
    model.set_state(q0, np.zeros(model.nv))
    controller = build_controller(model, backend)
    com0 = model.com()
    pelvis = mj.body("pelvis").id
    limits = np.asarray(model.effort_max)
    feet = [mj.body(FOOT.format(side)).id for side in SIDES]
    feet0 = data.xpos[feet].copy()
    log = Log()
    for k in range(round(seconds / DT)):
        t = k * DT
        offset, velocity, acceleration = com_offset(t) if com_offset else (np.zeros(3),) * 3
        ref = com0 + offset
        tau, _ = controller.step(data.qpos.copy(), data.qvel.copy(), (ref, velocity, acceleration))
        log.statuses.add(controller.solver.status)
        data.ctrl[:] = tau
        data.xfrc_applied[pelvis] = 0.0
        if push is not None and push[0] <= t < push[0] + push[1]:
            data.xfrc_applied[pelvis, :3] = push[2]
        log.time.append(t)
        log.com.append(model.com())
        log.com_ref.append(ref)
        log.torque_ratio.append(float(np.max(np.abs(tau) / limits)))
        mujoco.mj_step(mj, data)
        active, friction, foot = measured_contacts(mj, data)
        log.contacts.append(active)
        log.friction_ratio.append(friction)
        log.foot_friction_ratio.append(foot)
        log.pelvis_height.append(float(data.xpos[pelvis, 2]))
        log.foot_drift.append(float(np.max(np.linalg.norm(data.xpos[feet] - feet0, axis=1))))
    return log


def lateral_sinusoid(amplitude: float = 0.03, frequency: float = 0.5, ramp: float = 1.0) -> Trajectory:
    """CoM offset ``(0, s(t) amplitude sin(2 pi f t), 0)`` and its derivatives, with the envelope
    ``s`` rising smoothly from 0 to 1 during the first ``ramp`` seconds (a sinusoid started at
    full amplitude would ask for a velocity step)."""
    w = 2.0 * np.pi * frequency
    axis = np.array([0.0, amplitude, 0.0])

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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--amplitude", type=float, default=0.03, help="lateral CoM sinusoid (m)")
    parser.add_argument("--backend", default="active_set", choices=["active_set", "clarabel"])
    args = parser.parse_args()
    log = simulate(args.seconds, lateral_sinusoid(args.amplitude), backend=args.backend)
    error = log.com_error()
    print(f"CoM error: max {1000 * error.max():.2f} mm, mean {1000 * error.mean():.2f} mm")
    print(
        f"max |f_t|/f_n measured in MuJoCo: per point {max(log.friction_ratio):.3f}, per foot "
        f"{max(log.foot_friction_ratio):.3f} (controller mu {MU})"
    )
    print(f"max |tau|/tau_max: {max(log.torque_ratio):.3f}; QP statuses: {sorted(log.statuses)}")
    print(f"pelvis height: {min(log.pelvis_height):.3f}..{max(log.pelvis_height):.3f} m")
    print(f"largest foot displacement: {1000 * max(log.foot_drift):.2f} mm")


if __name__ == "__main__":
    main()
