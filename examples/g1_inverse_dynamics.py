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
error, the contact forces' friction use and the torques' share of their limits; with
``--contacts surface`` each foot is one 6D wrench about the sole's centre with CoP and
normal-torque constraints instead (placo's contact model, 47 variables).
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
from wbc.constraints.force import CoP, FrictionCone, NormalTorque, WrenchLimits
from wbc.tasks.acceleration import Cartesian, CoM, Contact, DynamicFeasibility, Postural

sys.path.insert(0, str(Path(__file__).resolve().parent))
from legged_scene import Log, Trajectory, add_sphere, build_scene, hold, run, smooth_sinusoid, stance

DT = 0.002
MU = 0.5  # friction coefficient of the controller's cones (MuJoCo's floor and soles: 1.0)
ARMATURE = 0.01
#: iHQP regularisation eps ||x||^2: it also spreads the contact forces (they appear in no task).
EPS = 1e-6
SIDES = ("left", "right")
FOOT = "{}_ankle_roll_link"
#: Sole contact points in the ankle-roll frame: the bottoms of the URDF's sole spheres.
SOLE_POINTS = ((-0.05, 0.025, -0.035), (-0.05, -0.025, -0.035), (0.12, 0.03, -0.035), (0.12, -0.03, -0.035))
#: ``contacts="surface"``: the centre of the four sole points (ankle-roll frame), and the half
#: sizes (x, y) of the rectangle the centre of pressure stays in: 2 cm and 7 mm inside the box
#: of the sole points (0.085 x 0.025). With the whole box, a corner can unload: MuJoCo's
#: contact there slips (|f_t|/f_n = 1.0 at one point under the sinusoid, 7 of 8 in contact).
SOLE_CENTRE = (0.035, 0.0, -0.035)
SOLE_HALF_SIZE = (0.065, 0.018)
SOLE_RADIUS = 0.005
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
    q = stance(model, STANCE)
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


def scene(model: wbc.Model) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The MuJoCo G1 (``legged_scene.build_scene``) whose only colliding geometry is the sole
    spheres of the URDF (four per foot, radius 5 mm)."""

    def feet(spec: mujoco.MjSpec) -> None:
        for side in SIDES:
            for x, y, z in SOLE_POINTS:
                add_sphere(spec.body(FOOT.format(side)), (x, y, z + SOLE_RADIUS), SOLE_RADIUS)

    return build_scene("g1", model, feet, DT)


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


def build_controller(
    model: wbc.Model, backend: str = "active_set", faces: int = 4, contacts: str = "points"
) -> Controller:
    """The inverse-dynamics stack at the model's current state (which it holds).

    ``contacts="points"``: a 3D force at each of the eight sole points (the issue's stack).
    ``contacts="surface"``: one 6D wrench per foot about the sole's centre, a 6-row ``Contact``
    per foot, the centre of pressure inside the sole rectangle (``CoP``), the moment about the
    normal bounded (``NormalTorque``), the friction cone on the force and at least 4 x F_MIN
    of normal force per foot (x = 35 + 12 = 47 variables, placo's contact model).
    """
    if contacts not in ("points", "surface"):
        raise ValueError(f"contacts must be 'points' or 'surface', got {contacts!r}")
    surface = contacts == "surface"
    specs = [(FOOT.format(side), SOLE_CENTRE) for side in SIDES] if surface else contact_frames()
    names = [f"contact_{i}" for i in range(len(specs))]
    size = 6 if surface else 3
    variables = wbc.OptvarHelper({"qddot": model.nv, **{n: size for n in names}})
    qddot = variables.get_variable("qddot")
    forces = [variables.get_variable(n) for n in names]

    com = CoM(model, qddot)
    base = Cartesian("base", model, "pelvis", "world", qddot)
    contact_tasks = [
        Contact(n, model, frame, qddot, offset=p, surface=surface) for n, (frame, p) in zip(names, specs, strict=True)
    ]
    posture = Postural(model, qddot)
    dynamics = DynamicFeasibility("floating_base_dynamics", model, qddot, forces, specs)
    joint_limits = JointLimits(model, DT, qddot)
    velocity_limits = VelocityLimits(model, DT, qddot)
    torque_limits = TorqueLimits(model, qddot, forces=forces, contacts=specs)
    force_constraints: list[wbc.Constraint] = [
        FrictionCone(f"cone_{i}", f, model, MU, faces=faces, exact=backend == "clarabel") for i, f in enumerate(forces)
    ]
    points_per_contact = len(SOLE_POINTS) if surface else 1
    force_constraints += [
        WrenchLimits(f"pressed_{i}", f, model, f_min=points_per_contact * F_MIN) for i, f in enumerate(forces)
    ]
    if surface:
        x, y = SOLE_HALF_SIZE
        for i, (f, (frame, centre)) in enumerate(zip(forces, specs, strict=True)):
            force_constraints.append(CoP(f"cop_{i}", f, model, frame, -x, x, -y, y, offset=centre))
            force_constraints.append(NormalTorque(f"normal_torque_{i}", f, model, frame, x, y, MU, offset=centre))

    lv1 = 0.1 * com + 0.1 * (base % [3, 4, 5])
    for task in contact_tasks:
        lv1 = lv1 + 10.0 * task
    stack = (lv1 / posture) << dynamics << joint_limits << velocity_limits
    for c in force_constraints:
        stack = stack << c
    stack = stack << torque_limits
    solver = wbc.iHQP(stack, backend=backend, eps_regularisation=EPS)
    return Controller(model, solver, com, base, posture, dynamics, forces, variables)


def simulate(
    seconds: float,
    com_offset: Trajectory | None = None,
    push: tuple[float, float, np.ndarray] | None = None,
    backend: str = "active_set",
    contacts: str = "points",
) -> Log:
    """Run the G1 for ``seconds``: ``com_offset(t)`` moves the CoM reference from its start
    (with its velocity and acceleration as feed-forward); ``push = (start, duration, force)``
    applies a world force on the pelvis; ``contacts`` as in :func:`build_controller` (MuJoCo's
    feet are the same four sole spheres either way). The log's tracked quantity is the CoM.
    Raises ``wbc.SolverError`` if a QP fails."""
    model = build_model()
    mj, data = scene(model)
    q0 = initial_configuration(model)
    data.qpos[:] = q0
    model.set_state(q0, np.zeros(model.nv))
    controller = build_controller(model, backend, contacts=contacts)
    com0 = model.com()
    offset = com_offset or hold()

    def step(q: np.ndarray, v: np.ndarray, t: float) -> tuple[np.ndarray, str, np.ndarray, np.ndarray]:
        position, velocity, acceleration = offset(t)
        reference = com0 + position
        tau, _ = controller.step(q, v, (reference, velocity, acceleration))
        return tau, controller.solver.status, model.com(), reference

    feet = [FOOT.format(side) for side in SIDES]
    return run(mj, data, step, seconds, "pelvis", feet, np.asarray(model.effort_max), push)


def lateral_sinusoid(amplitude: float = 0.03, frequency: float = 0.5) -> Trajectory:
    """CoM offset ``(0, amplitude sin(2 pi f t), 0)`` (smoothly started) and its derivatives."""
    return smooth_sinusoid((0.0, amplitude, 0.0), frequency)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--amplitude", type=float, default=0.03, help="lateral CoM sinusoid (m)")
    parser.add_argument("--backend", default="active_set", choices=["active_set", "clarabel"])
    parser.add_argument(
        "--contacts",
        default="points",
        choices=["points", "surface"],
        help="a force per sole point (default) or a 6D wrench per foot with CoP",
    )
    args = parser.parse_args()
    log = simulate(args.seconds, lateral_sinusoid(args.amplitude), backend=args.backend, contacts=args.contacts)
    error = log.tracking_error()
    print(f"CoM error: max {1000 * error.max():.2f} mm, mean {1000 * error.mean():.2f} mm")
    print(
        f"max |f_t|/f_n measured in MuJoCo: per point {max(log.friction_ratio):.3f}, per foot "
        f"{max(log.foot_friction_ratio):.3f} (controller mu {MU})"
    )
    print(f"max |tau|/tau_max: {max(log.torque_ratio):.3f}; QP statuses: {sorted(log.statuses)}")
    print(f"pelvis height: {min(log.base_height):.3f}..{max(log.base_height):.3f} m")
    print(f"largest foot displacement: {1000 * max(log.foot_drift):.2f} mm")


if __name__ == "__main__":
    main()
