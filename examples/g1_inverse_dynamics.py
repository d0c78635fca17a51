"""Whole-body inverse dynamics of the Unitree G1 humanoid in MuJoCo, by torques only.

The stack of the OpenSoT inverse-dynamics example (Mingo Hoffman, ICRA 2017 / the OpenSoT
slides), on the G1 of example-robot-data (29 joints, free-floating base, no weld, no root
actuation), four contact points per foot (the sole spheres of the URDF):

    x = [qddot (35), f_0 … f_7 (3 each)]
    (0.1*com + 0.1*(base % [3, 4, 5]) + Σ 10*contact_i) / posture
        << dynamics << joint_limits << velocity_limits << friction cones << torque_limits

solved by ``wbc.iHQP`` at every physics step (2 ms); the torques ``dynamics.computed_torque(x)``
go to MuJoCo's motors. The robot (``wbc_envs.robots.g1``), the scene (``wbc_envs.core.scene``)
and the controller (``wbc_envs.controllers.stance``) are the ``wbc/G1Stand-v0`` environment's.
The loop moves the CoM reference (a lateral sinusoid by default) and can push the pelvis.
``python examples/g1_inverse_dynamics.py`` runs 10 s and prints the tracking error, the
contact forces' friction use and the torques' share of their limits; with
``--contacts surface`` each foot is one 6D wrench about the sole's centre with CoP and
normal-torque constraints instead (placo's contact model, 47 variables).
"""

from __future__ import annotations

import argparse
import dataclasses

import mujoco
import numpy as np

import wbc
from wbc_envs.controllers.stance import StanceController, StanceParams
from wbc_envs.core.rollout import Log, Trajectory, hold, run, smooth_sinusoid
from wbc_envs.core.scene import build_model, build_spec, compile_scene, home_configuration
from wbc_envs.robots.g1 import G1

DT = 0.002
#: The environments' G1 without self contacts (as this example always ran): under the 150 N
#: push the left hand's capsule swings into the thigh's, a contact the controller does not
#: model (``wbc/G1Stand-v0`` keeps it, and counts it as a violation).
ROBOT = dataclasses.replace(G1, self_collision_pairs=())
#: Friction coefficient of the controller's cones (MuJoCo's floor and soles: 1.0).
MU = G1.contacts[0].mu
#: iHQP regularisation eps ||x||^2: it also spreads the contact forces (they appear in no task).
EPS = StanceParams().eps_regularisation
FEET = G1.feet


def scene() -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The MuJoCo G1 of the environments' scene builder (``wbc_envs.core.scene``): the sole
    spheres of the URDF (four per foot, radius 5 mm) and the link capsules collide with the
    floor, not with each other (:data:`ROBOT`)."""
    return compile_scene(build_spec(ROBOT, timestep=DT, floor_size=5.0), 640, 480)


def build_controller(model: wbc.Model, backend: str = "active_set", contacts: str = "points") -> StanceController:
    """The inverse-dynamics stack (``wbc_envs.controllers.stance``) at the model's current
    state (which it holds); ``contacts`` as in :class:`StanceParams`."""
    return StanceController(model, ROBOT, dt=DT, backend=backend, params=StanceParams(contacts=contacts))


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
    feet are the same four sole spheres either way). The log's tracked quantity is the CoM;
    its statuses are the controller's (``"optimal"`` unless a QP failed)."""
    model = build_model(ROBOT)
    mj, data = scene()
    q0 = home_configuration(ROBOT, model)
    data.qpos[:] = q0
    controller = build_controller(model, backend, contacts=contacts)
    com0 = model.com()
    offset = com_offset or hold()
    rotation = controller.base_home[1]
    weights = (controller.params.com_weight or 0.0, controller.params.base_weight, 1.0)

    def step(q: np.ndarray, v: np.ndarray, t: float) -> tuple[np.ndarray, str, np.ndarray, np.ndarray]:
        position, velocity, acceleration = offset(t)
        reference = com0 + position
        controller.set_references(
            com=reference,
            com_velocity=velocity,
            com_acceleration=acceleration,
            base_rotation=rotation,
            weights=weights,
            stiffness=controller.params.kp,
        )
        result = controller.compute(q, v)
        return result.torque, result.status, model.com(), reference

    return run(mj, data, step, seconds, ROBOT.base_frame, FEET, np.asarray(model.effort_max), push)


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
