"""The Unitree Go2 quadruped standing in MuJoCo on whole-body inverse dynamics, by torques only.

The Go2 of example-robot-data (12 joints, free-floating base), a point contact per foot:

    x = [qddot (18), f_FL, f_FR, f_RL, f_RR (3 each)]
    (base + Σ 10*contact_i) / posture
        << dynamics << joint_limits << velocity_limits << friction cones << min normal force
        << torque_limits

``base`` is the 6D pose of the trunk (``Cartesian("base", model, "base", "world")``): the loop
moves its height reference (a sinusoid by default) and can tilt it. The contact point is the
centre of the foot sphere (radius 22 mm): the moment of the tangential force about it,
``r |f_t|``, is not modelled (small when standing). ``python examples/go2_stand.py`` runs 10 s.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

import wbc
from wbc.constraints.acceleration import JointLimits, TorqueLimits, VelocityLimits
from wbc.constraints.force import FrictionCone, WrenchLimits
from wbc.tasks.acceleration import Cartesian, Contact, DynamicFeasibility, Postural

sys.path.insert(0, str(Path(__file__).resolve().parent))
from legged_scene import Log, Trajectory, add_sphere, build_scene, hold, run, smooth_sinusoid, stance

DT = 0.002
MU = 0.5
F_MIN = 5.0
EPS = 1e-6
ARMATURE = 0.01
LEGS = ("FL", "FR", "RL", "RR")
FOOT_RADIUS = 0.022
PENETRATION = 5e-4
#: Standing joint angles (hip, thigh, calf), Unitree's stand pose.
STANCE = {"hip_joint": 0.0, "thigh_joint": 0.9, "calf_joint": -1.8}


def build_model() -> wbc.Model:
    model = wbc.Model.from_urdf_string(wbc.robots.urdf_text("go2"), floating_base=True)
    model.set_armature(np.full(len(model.joint_names), ARMATURE))
    return model


def initial_configuration(model: wbc.Model) -> np.ndarray:
    """The stand pose with the feet on the floor (pressed ``PENETRATION`` into it)."""
    q = stance(model, STANCE)
    model.set_state(q, np.zeros(model.nv))
    lowest = min(model.frame_pose(f"{leg}_foot")[0][2] for leg in LEGS) - FOOT_RADIUS
    q[2] -= lowest + PENETRATION
    return q


def scene(model: wbc.Model) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The MuJoCo Go2 (``legged_scene.build_scene``), a sphere per foot as collision geometry."""

    def feet(spec: mujoco.MjSpec) -> None:
        for leg in LEGS:
            add_sphere(spec.body(f"{leg}_foot"), (0.0, 0.0, 0.0), FOOT_RADIUS)

    return build_scene("go2", model, feet, DT)


@dataclass
class Controller:
    """The stack, its solver and the objects the loop needs."""

    model: wbc.Model
    solver: wbc.iHQP
    base: Cartesian
    dynamics: DynamicFeasibility

    def step(
        self, q: np.ndarray, v: np.ndarray, pose: tuple[np.ndarray, np.ndarray], twist: np.ndarray, acc: np.ndarray
    ) -> np.ndarray:
        """Torques for the state (q, v) and the base reference (pose, twist, acceleration)."""
        self.model.set_state(q, v)
        self.base.set_reference(pose, twist, acc)
        self.solver.stack.update()
        return self.dynamics.computed_torque(self.solver.solve())


def build_controller(model: wbc.Model, backend: str = "active_set") -> Controller:
    """The standing stack at the model's current state (which it holds)."""
    feet = [f"{leg}_foot" for leg in LEGS]
    variables = wbc.OptvarHelper({"qddot": model.nv, **{f: 3 for f in feet}})
    qddot = variables.get_variable("qddot")
    forces = [variables.get_variable(f) for f in feet]
    base = Cartesian("base", model, "base", "world", qddot)
    contacts = [Contact(f"contact_{f}", model, f, qddot) for f in feet]
    posture = Postural(model, qddot)
    dynamics = DynamicFeasibility("floating_base_dynamics", model, qddot, forces, feet)
    constraints = [
        dynamics,
        JointLimits(model, DT, qddot),
        VelocityLimits(model, DT, qddot),
        *[
            FrictionCone(f"cone_{f}", v, model, MU, exact=backend == "clarabel")
            for f, v in zip(feet, forces, strict=True)
        ],
        *[WrenchLimits(f"pressed_{f}", v, model, f_min=F_MIN) for f, v in zip(feet, forces, strict=True)],
        TorqueLimits(model, qddot, forces=forces, contacts=feet),
    ]
    level = base
    for c in contacts:
        level = level + 10.0 * c
    stack = level / posture
    for c in constraints:
        stack = stack << c
    return Controller(model, wbc.iHQP(stack, backend=backend, eps_regularisation=EPS), base, dynamics)


def simulate(
    seconds: float,
    height: Trajectory | None = None,
    pitch: float = 0.0,
    backend: str = "active_set",
    push: tuple[float, float, np.ndarray] | None = None,
) -> Log:
    """Stand for ``seconds``: ``height(t)`` moves the base position reference from its start
    (offset, velocity, acceleration), ``pitch`` tilts the base orientation reference. The log's
    tracked quantity is the base position and the rotation vector from the base orientation to
    its reference (reference: zero). Raises ``wbc.SolverError`` if a QP fails."""
    model = build_model()
    mj, data = scene(model)
    q0 = initial_configuration(model)
    data.qpos[:] = q0
    model.set_state(q0, np.zeros(model.nv))
    controller = build_controller(model, backend)
    p0, r0 = model.frame_pose("base")
    c, s = np.cos(pitch), np.sin(pitch)
    rotation = r0 @ np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    offset = height or hold()

    def step(q: np.ndarray, v: np.ndarray, t: float) -> tuple[np.ndarray, str, np.ndarray, np.ndarray]:
        dp, dv, da = offset(t)
        reference = p0 + dp
        twist, acc = np.concatenate([dv, np.zeros(3)]), np.concatenate([da, np.zeros(3)])
        tau = controller.step(q, v, (reference, rotation), twist, acc)
        position, actual = model.frame_pose("base")
        error = np.zeros(3)
        mujoco.mju_mat2Quat(quat := np.zeros(4), (rotation @ actual.T).ravel())
        mujoco.mju_quat2Vel(error, quat, 1.0)
        return (
            tau,
            controller.solver.status,
            np.concatenate([position, error]),
            np.concatenate([reference, np.zeros(3)]),
        )

    feet = [f"{leg}_foot" for leg in LEGS]
    return run(mj, data, step, seconds, "base", feet, np.asarray(model.effort_max), push)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--amplitude", type=float, default=0.03, help="base height sinusoid (m)")
    parser.add_argument("--pitch", type=float, default=0.0, help="base pitch reference (rad)")
    parser.add_argument("--backend", default="active_set", choices=["active_set", "clarabel"])
    args = parser.parse_args()
    log = simulate(args.seconds, smooth_sinusoid((0.0, 0.0, args.amplitude), 0.5), args.pitch, args.backend)
    tracked, reference = np.asarray(log.tracked), np.asarray(log.reference)
    position = np.linalg.norm(tracked[:, :3] - reference[:, :3], axis=1)
    angle = np.linalg.norm(tracked[:, 3:], axis=1)
    print(f"base position error: max {1000 * position.max():.2f} mm, mean {1000 * position.mean():.2f} mm")
    print(f"base orientation error: max {angle.max():.4f} rad, at the end {angle[-1]:.5f} rad")
    print(f"max |f_t|/f_n measured in MuJoCo: {max(log.friction_ratio):.3f} (controller mu {MU})")
    print(f"max |tau|/tau_max: {max(log.torque_ratio):.3f}; QP statuses: {sorted(log.statuses)}")
    print(f"largest foot displacement: {1000 * max(log.foot_drift):.2f} mm; contacts: {min(log.contacts)}")


if __name__ == "__main__":
    main()
