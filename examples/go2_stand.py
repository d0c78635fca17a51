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

import mujoco
import numpy as np

import wbc
from wbc_envs.controllers.stance import StanceController, StanceParams
from wbc_envs.core.rollout import Log, Trajectory, hold, run, smooth_sinusoid
from wbc_envs.core.scene import build_model, build_spec, compile_scene, home_configuration
from wbc_envs.robots.go2 import GO2

DT = 0.002
MU = GO2.contacts[0].mu
#: The controller: the base's whole pose (weight 1) and the feet (weight 10) over the posture.
PARAMS = StanceParams(com_weight=None, base_task="pose", base_weight=1.0)


def scene() -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The MuJoCo Go2 of the environments' scene builder (``wbc_envs.core.scene``): a sphere per
    foot and the link capsules collide."""
    return compile_scene(build_spec(GO2, timestep=DT, floor_size=5.0), 640, 480)


def build_controller(model: wbc.Model, backend: str = "active_set") -> StanceController:
    """The standing stack (``wbc_envs.controllers.stance``) at the model's current state."""
    return StanceController(model, GO2, dt=DT, backend=backend, params=PARAMS)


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
    its reference (reference: zero); its statuses are the controller's."""
    model = build_model(GO2)
    mj, data = scene()
    q0 = home_configuration(GO2, model)
    data.qpos[:] = q0
    controller = build_controller(model, backend)
    p0, r0 = controller.base_home
    c, s = np.cos(pitch), np.sin(pitch)
    rotation = r0 @ np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    offset = height or hold()

    def step(q: np.ndarray, v: np.ndarray, t: float) -> tuple[np.ndarray, str, np.ndarray, np.ndarray]:
        dp, dv, da = offset(t)
        reference = p0 + dp
        twist, acc = np.concatenate([dv, np.zeros(3)]), np.concatenate([da, np.zeros(3)])
        controller.base.set_reference((reference, rotation), twist, acc)
        result = controller.compute(q, v)
        position, actual = model.frame_pose(GO2.base_frame)
        error = np.zeros(3)
        mujoco.mju_mat2Quat(quat := np.zeros(4), (rotation @ actual.T).ravel())
        mujoco.mju_quat2Vel(error, quat, 1.0)
        return (
            result.torque,
            result.status,
            np.concatenate([position, error]),
            np.concatenate([reference, np.zeros(3)]),
        )

    return run(mj, data, step, seconds, GO2.base_frame, GO2.feet, np.asarray(model.effort_max), push)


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
