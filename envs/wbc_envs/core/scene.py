"""The scene builder: a MuJoCo scene (``mujoco.MjSpec``) for any robot of ``wbc.robots``.

Use it to simulate your own URDF the way the environments do::

    from wbc_envs.core.scene import build_model, build_spec, compile_scene, home_configuration

    spec = build_spec(robot)               # robot: a wbc_envs.robots.RobotSpec
    spec.worldbody.add_body(...)            # task objects: targets, obstacles (optional)
    mj_model, mj_data = compile_scene(spec, 640, 480)
    model = build_model(robot)              # the wbc.Model of the same robot
    mj_data.qpos[:] = home_configuration(robot, model)

The robot comes from the same URDF text ``wbc.robots`` gives ``wbc.Model``, with the same
locked joints and armature, so that MuJoCo's ``M(q)`` and ``qfrc_bias`` equal the model's.
The builder then

* makes the locked joints ``fixed`` (their position folded into the joint origin) and drops
  the ``<mimic>`` elements that referred to them; adds a free joint for a floating base;
* zeroes the URDF joint damping and friction loss (the controller must know every force);
* replaces every collision mesh by the robot's capsules and contact spheres
  (:class:`~wbc_envs.robots.RobotSpec`), and excludes the robot-robot contacts that are not
  in ``self_collision_pairs``; ``contact_geometry(spec)`` may add more;
* adds one torque motor per joint, ``ctrlrange`` = the URDF effort limit;
* adds a floor, lights and a camera. Task objects (targets, obstacles) are the task's.

Collision bits: robot geoms ``contype=1, conaffinity=1`` (robot-robot contacts are on unless
excluded), floor and task objects ``contype=2, conaffinity=1`` (they touch the robot, not each
other). MuJoCo's friction is its default, 1.0, everywhere.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Callable, Mapping, Sequence
from itertools import combinations

import mujoco
import numpy as np

import wbc
from wbc_envs.core.geometry import rpy_matrix
from wbc_envs.robots import RobotSpec

ROBOT_CONTYPE, ROBOT_CONAFFINITY = 1, 1
WORLD_CONTYPE, WORLD_CONAFFINITY = 2, 1
ROBOT_RGBA = (0.85, 0.85, 0.9, 1.0)
FOOT_RGBA = (0.3, 0.3, 0.35, 1.0)


def matrix_rpy(r: np.ndarray) -> tuple[float, float, float]:
    """Roll-pitch-yaw angles of a rotation matrix (the inverse of :func:`rpy_matrix`)."""
    pitch = float(np.arcsin(np.clip(-r[2, 0], -1.0, 1.0)))
    if abs(np.cos(pitch)) > 1e-9:
        roll = float(np.arctan2(r[2, 1], r[2, 2]))
        yaw = float(np.arctan2(r[1, 0], r[0, 0]))
    else:  # gimbal lock: put everything in the yaw
        roll = 0.0
        yaw = float(np.arctan2(-r[0, 1], r[1, 1]))
    return roll, pitch, yaw


def _axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    axis = axis / np.linalg.norm(axis)
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)


def lock_joints(urdf: str, locked: Mapping[str, float]) -> str:
    """The URDF with each locked joint turned ``fixed`` at its position.

    A revolute joint at angle ``q`` about ``axis`` becomes the fixed transform
    ``origin * Rot(axis, q)``, a prismatic one ``origin * Trans(q axis)``. ``<mimic>`` elements
    of locked joints or pointing at them are removed.
    """
    root = ET.fromstring(urdf)
    joints = {j.get("name"): j for j in root.iter("joint")}
    missing = sorted(set(locked) - set(joints))
    if missing:
        raise ValueError(f"locked joints not in the URDF: {missing}")
    for name, q in locked.items():
        joint = joints[name]
        kind = joint.get("type")
        origin = joint.find("origin")
        if origin is None:
            origin = ET.SubElement(joint, "origin")
        xyz = np.array([float(v) for v in origin.get("xyz", "0 0 0").split()])
        rot = rpy_matrix(float(v) for v in origin.get("rpy", "0 0 0").split())
        axis_el = joint.find("axis")
        axis = np.array([float(v) for v in (axis_el.get("xyz") if axis_el is not None else "1 0 0").split()])
        if kind in ("revolute", "continuous"):
            rot = rot @ _axis_angle(axis, q)
        elif kind == "prismatic":
            xyz = xyz + rot @ (axis / np.linalg.norm(axis)) * q
        elif kind != "fixed":
            raise ValueError(f"cannot lock joint {name!r} of type {kind!r}")
        origin.set("xyz", " ".join(repr(float(v)) for v in xyz))
        origin.set("rpy", " ".join(repr(v) for v in matrix_rpy(rot)))
        joint.set("type", "fixed")
        for child in list(joint):
            if child.tag in ("axis", "limit", "dynamics", "mimic", "safety_controller", "calibration"):
                joint.remove(child)
    for joint in joints.values():
        mimic = joint.find("mimic")
        if mimic is not None and mimic.get("joint") in locked:
            joint.remove(mimic)
    return ET.tostring(root, encoding="unicode")


def robot_urdf(robot: RobotSpec) -> str:
    """The robot's URDF text as ``wbc.robots`` gives it (absolute mesh paths)."""
    return wbc.robots.urdf_text(robot.name)


def build_model(robot: RobotSpec) -> wbc.Model:
    """The ``wbc.Model`` of the robot: same URDF, same locked joints, same armature as the scene."""
    model = wbc.Model.from_urdf_string(
        robot_urdf(robot),
        floating_base=wbc.robots.is_floating_base(robot.name),
        locked_joints=dict(robot.locked_joints),
    )
    if len(robot.armature) != model.nv - (6 if model.floating_base else 0):
        raise ValueError(f"robot {robot.name!r}: {len(robot.armature)} armature values for {model.nv} dofs")
    model.set_armature(np.asarray(robot.armature, dtype=float))
    return model


def home_configuration(robot: RobotSpec, model: wbc.Model) -> np.ndarray:
    """The robot's home ``qpos``: :attr:`RobotSpec.home`, and for a floating base the base
    upright at the origin, at the height that presses the lowest contact sphere
    :attr:`RobotSpec.penetration` into the floor (z = 0). Changes the model's state."""
    home = np.asarray(robot.home, dtype=float)
    if not robot.floating_base:
        return home.copy()
    q = model.neutral_configuration()
    q[model.nq - home.size :] = home
    model.set_state(q, np.zeros(model.nv))
    lowest = np.inf
    for contact in robot.contacts:
        position, rotation = model.frame_pose(contact.frame)
        for centre in contact.sphere_centres:
            lowest = min(lowest, float((position + rotation @ np.asarray(centre))[2]) - contact.radius)
    if not np.isfinite(lowest):
        raise ValueError(f"robot {robot.name!r} floats but has no contacts to stand on")
    q[2] -= lowest + robot.penetration
    model.set_state(q, np.zeros(model.nv))
    return q


def _exclusions(robot: RobotSpec) -> list[tuple[str, str]]:
    """Robot link pairs whose MuJoCo contacts are excluded: all but the self-collision pairs."""
    keep = {frozenset(p) for p in robot.self_collision_pairs}
    links = list(dict.fromkeys((*robot.links, *robot.feet)))
    return [(a, b) for a, b in combinations(links, 2) if frozenset((a, b)) not in keep]


def build_spec(
    robot: RobotSpec,
    *,
    timestep: float = 0.002,
    floor_size: float = 2.0,
    contact_geometry: Callable[[mujoco.MjSpec], None] | None = None,
) -> mujoco.MjSpec:
    """The scene's ``MjSpec`` (not yet compiled; see the module docstring).

    ``contact_geometry(spec)``, if given, is called after the robot's capsules and contact
    spheres are added (e.g. to give a foot another shape); add task objects to the returned
    spec with ``contype=2, conaffinity=1`` (:data:`WORLD_CONTYPE`) so that they touch the robot.
    """
    urdf = lock_joints(robot_urdf(robot), robot.locked_joints)
    spec = mujoco.MjSpec.from_string(wbc.robots.with_mujoco_compiler(urdf))
    spec.modelname = f"wbc_{robot.name}"
    spec.option.timestep = timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER
    if robot.floating_base != wbc.robots.is_floating_base(robot.name):
        raise ValueError(f"robot {robot.name!r}: base_frame does not match wbc.robots' floating base")
    if robot.floating_base:
        spec.worldbody.first_body().add_freejoint()

    for geom in list(spec.geoms):
        spec.delete(geom)
    for mesh in list(spec.meshes):
        spec.delete(mesh)

    joints = [j for j in spec.joints if j.type != mujoco.mjtJoint.mjJNT_FREE]
    if len(joints) != len(robot.armature):
        raise ValueError(f"robot {robot.name!r}: {len(robot.armature)} armature values for {len(joints)} joints")
    for joint, armature in zip(joints, robot.armature, strict=True):
        joint.damping = np.zeros(3)  # MuJoCo 4: damping polynomial coefficients
        joint.frictionloss = 0.0
        joint.armature = armature
        effort = float(joint.actfrcrange[1])
        if not np.isfinite(effort) or effort <= 0.0:
            raise ValueError(f"joint {joint.name!r} has no effort limit in the URDF")
        motor = spec.add_actuator(name=f"{joint.name}_motor", target=joint.name)
        motor.trntype = mujoco.mjtTrn.mjTRN_JOINT
        motor.set_to_motor()
        motor.ctrllimited = True
        motor.ctrlrange = [-effort, effort]

    for capsule in robot.capsules:
        body = spec.body(capsule.link)
        if body is None:
            raise ValueError(f"capsule on unknown link {capsule.link!r}")
        add_capsule(
            body, capsule.name, *capsule.segment(), capsule.radius, ROBOT_RGBA, ROBOT_CONTYPE, ROBOT_CONAFFINITY
        )
    for contact in robot.contacts:
        body = spec.body(contact.frame)
        if body is None:
            raise ValueError(f"contact on unknown link {contact.frame!r}")
        for i, centre in enumerate(contact.sphere_centres):
            body.add_geom(
                name=f"{contact.frame}_contact{i}",
                type=mujoco.mjtGeom.mjGEOM_SPHERE,
                size=[contact.radius, 0.0, 0.0],
                pos=list(centre),
                rgba=list(FOOT_RGBA),
                contype=ROBOT_CONTYPE,
                conaffinity=ROBOT_CONAFFINITY,
                group=1,
                condim=3,
            )
    if contact_geometry is not None:
        contact_geometry(spec)
    for a, b in _exclusions(robot):
        spec.add_exclude(bodyname1=a, bodyname2=b)

    # discardvisual (needed to read the URDF without its visual meshes) would also drop the
    # floor's material: the robot's meshes are gone now, so keep the scene's visuals.
    spec.compiler.discardvisual = False
    _add_world(spec, floor_size)
    return spec


def add_capsule(
    body: mujoco.MjsBody,
    name: str,
    p0: np.ndarray,
    p1: np.ndarray,
    radius: float,
    rgba: Sequence[float],
    contype: int,
    conaffinity: int,
) -> mujoco.MjsGeom:
    """Add a capsule geom to ``body``, centred between ``p0`` and ``p1`` (body frame) with its
    z axis along the segment (a sphere when they coincide)."""
    center = 0.5 * (p0 + p1)
    d = p1 - p0
    half = 0.5 * float(np.linalg.norm(d))
    quat = np.array([1.0, 0.0, 0.0, 0.0])
    if half > 0.0:
        mujoco.mju_quatZ2Vec(quat, d / (2.0 * half))
    return body.add_geom(
        name=name,
        type=mujoco.mjtGeom.mjGEOM_CAPSULE if half > 0.0 else mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[radius, half, 0.0],
        pos=center,
        quat=quat,
        rgba=list(rgba),
        contype=contype,
        conaffinity=conaffinity,
        group=1,
        condim=3,
    )


def _add_world(spec: mujoco.MjSpec, floor_size: float) -> None:
    """Floor, lights and a camera."""
    spec.add_texture(
        name="grid",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        rgb1=[0.25, 0.3, 0.35],
        rgb2=[0.35, 0.4, 0.45],
        width=256,
        height=256,
    )
    material = spec.add_material(name="floor", texrepeat=[8, 8], reflectance=0.1)
    material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "grid"
    world = spec.worldbody
    world.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[floor_size, floor_size, 0.05],
        material="floor",
        contype=WORLD_CONTYPE,
        conaffinity=WORLD_CONAFFINITY,
        condim=3,
    )
    world.add_light(name="key", pos=[1.0, -1.0, 2.5], dir=[-0.4, 0.4, -1.0], diffuse=[0.7, 0.7, 0.7])
    world.add_light(name="fill", pos=[-1.0, 1.0, 2.0], dir=[0.4, -0.4, -1.0], diffuse=[0.3, 0.3, 0.3])
    world.add_camera(name="front", pos=[1.6, 0.0, 0.9], xyaxes=[0.0, 1.0, 0.0, -0.45, 0.0, 0.9])


def compile_scene(spec: mujoco.MjSpec, width: int, height: int) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """Compile the spec, with an offscreen buffer at least ``width`` x ``height``."""
    model = spec.compile()
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
    model.vis.global_.offheight = max(model.vis.global_.offheight, height)
    return model, mujoco.MjData(model)
