"""Time one whole inverse-dynamics control step of the G1 from Python (set_state +
set_reference + stack update + iHQP solve + computed torque), in the closed loop of
``examples/g1_inverse_dynamics.py`` (CoM sinusoid), 59 QP variables.

    OMP_NUM_THREADS=1 .venv/bin/python bench/g1_id_step.py --steps 3000
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
import g1_inverse_dynamics as g1


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--backend", default="active_set")
    args = parser.parse_args()
    model = g1.build_model()
    mj, data = g1.scene(model)
    q0 = g1.initial_configuration(model)
    data.qpos[:] = q0
    model.set_state(q0, np.zeros(model.nv))
    controller = g1.build_controller(model, args.backend)
    com0, trajectory = model.com(), g1.lateral_sinusoid()
    mujoco.mj_forward(mj, data)
    times = []
    for k in range(args.steps):
        offset, velocity, acceleration = trajectory(k * g1.DT)
        q, v = data.qpos.copy(), data.qvel.copy()
        start = time.perf_counter()
        tau, _ = controller.step(q, v, (com0 + offset, velocity, acceleration))
        times.append(time.perf_counter() - start)
        data.ctrl[:] = tau
        mujoco.mj_step(mj, data)
    t = np.array(times[args.steps // 6 :]) * 1e6
    print(
        f"G1 inverse-dynamics step from Python, {controller.variables.size} variables, {args.backend}: "
        f"median {np.median(t):.0f} us, p90 {np.percentile(t, 90):.0f} us, min {t.min():.0f} us"
    )


if __name__ == "__main__":
    main()
