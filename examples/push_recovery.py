"""Push recovery of the OpenSoT slides' inverse-dynamics stack, with the library's defaults.

The stack of the OpenSoT slides, transcribed to wbc's names, on a legged robot in MuJoCo:

    x = [qddot, f_1 ... f_k]  (a 3D force per sole point / foot)
    (0.1 com + 0.1 base%[3,4,5] + sum 10 contact_i) / posture
        << dynamics << joint_limits << velocity_limits << friction cones << torque_limits

solved by ``wbc.iHQP(stack)`` with its defaults (back-end, regularisation, fallback, failure
policy), no minimum normal force, no tuning. A horizontal force pushes the base for 0.1 s from
the front, back, side or diagonal; the robot recovers if it still stands 1.5 s later.
``python examples/push_recovery.py`` prints, per robot and direction, the largest recovered
push and how the solver did on the way (every solve optimal, or levels degraded, flagged);
``--backend clarabel`` runs the same with Clarabel. The robots: the G1 and the Go2 of
``wbc_envs.robots``, and PAL's Talos (4 points at the corners of each ``*_sole_link``).
"""

from __future__ import annotations

import argparse
from collections import Counter
from dataclasses import dataclass, field

import mujoco
import numpy as np

import wbc
from wbc.constraints.acceleration import JointLimits, TorqueLimits, VelocityLimits
from wbc.constraints.force import FrictionCone
from wbc.tasks.acceleration import Cartesian, CoM, Contact, DynamicFeasibility, Postural
from wbc_envs.core.scene import build_model, build_spec, compile_scene, home_configuration
from wbc_envs.robots.g1 import G1
from wbc_envs.robots.go2 import GO2
from wbc_envs.robots.spec import ContactSpec, RobotSpec

DT = 0.002
PUSH_START, PUSH_DURATION, SETTLE = 0.3, 0.1, 1.5
DIRECTIONS = {"front": 0.0, "back": np.pi, "side": np.pi / 2, "diagonal": np.pi / 4}
#: Talos's sole rectangle about its ``*_sole_link`` frames (x forward 0.10 / back 0.11, y 0.069).
TALOS_SOLE = ((0.10, 0.069, 0.0), (0.10, -0.069, 0.0), (-0.11, 0.069, 0.0), (-0.11, -0.069, 0.0))
#: Talos's knees bent: hip pitch, knee, ankle pitch per leg (joints 3, 4, 5).
TALOS_LEG = {"3": -0.4, "4": 0.8, "5": -0.4}


def talos() -> RobotSpec:
    """PAL's Talos (example-robot-data), feet on the four corners of each sole."""
    names = wbc.Model.from_urdf_string(wbc.robots.urdf_text("talos"), floating_base=True).joint_names
    home = tuple(TALOS_LEG.get(n.split("_")[2], 0.0) if n.startswith("leg_") else 0.0 for n in names)
    return RobotSpec(
        name="talos",
        locked_joints={},
        armature=(0.01,) * len(names),
        capsules=(),
        self_collision_pairs=(),
        home=home,
        contacts=tuple(
            ContactSpec(frame=f"{side}_sole_link", points=TALOS_SOLE, radius=0.005, mu=0.5, sphere_lift=0.005)
            for side in ("left", "right")
        ),
        base_frame="base_link",
    )


def robots() -> dict[str, RobotSpec]:
    """The robots of the suite, by name."""
    return {"g1": G1, "talos": talos(), "go2": GO2}


@dataclass
class Trial:
    """One push: did the robot stand, and how did every solve end."""

    recovered: bool
    statuses: Counter[str] = field(default_factory=Counter)
    fallback_steps: int = 0
    #: Per retry of ``level_retry`` (``"eliminated"``, ``"banded"``, ``"fallback"``), the
    #: physics steps whose last retry it was.
    retries: Counter[str] = field(default_factory=Counter)
    max_torque_ratio: float = 0.0


def slides_stack(model: wbc.Model, robot: RobotSpec, **solver_options: object) -> tuple[wbc.iHQP, DynamicFeasibility]:
    """The slides' stack at the model's current state, and its dynamics (for the torques)."""
    points = robot.contact_points
    names = [f"contact_{i}" for i in range(len(points))]
    variables = wbc.OptvarHelper({"qddot": model.nv, **{n: 3 for n in names}})
    qddot = variables.get_variable("qddot")
    forces = [variables.get_variable(n) for n in names]
    com = CoM(model, qddot)
    base = Cartesian("base", model, robot.base_frame, "world", qddot)
    contacts = [Contact(n, model, frame, qddot, offset=p) for n, (frame, p) in zip(names, points, strict=True)]
    dynamics = DynamicFeasibility("floating_base_dynamics", model, qddot, forces, points)
    lv1 = 0.1 * com + 0.1 * (base % [3, 4, 5])
    for c in contacts:
        lv1 = lv1 + 10.0 * c
    stack = (
        (lv1 / Postural(model, qddot)) << dynamics << JointLimits(model, DT, qddot) << VelocityLimits(model, DT, qddot)
    )
    backend = solver_options.get("backend", "active_set")
    mu = robot.contacts[0].mu
    for i, f in enumerate(forces):
        stack = stack << FrictionCone(f"cone_{i}", f, model, mu, exact=backend == "clarabel")
    stack = stack << TorqueLimits(model, qddot, forces=forces, contacts=points)
    return wbc.iHQP(stack, **solver_options), dynamics


def push(robot: RobotSpec, force: float, direction: float, **solver_options: object) -> Trial:
    """Push the standing robot's base with ``force`` N at ``direction`` (rad, from +x) for
    0.1 s; returns whether it stands at the end and what every solve returned."""
    model = build_model(robot)
    mj, data = compile_scene(build_spec(robot, timestep=DT), 64, 64)
    data.qpos[:] = home_configuration(robot, model)
    mujoco.mj_forward(mj, data)
    solver, dynamics = slides_stack(model, robot, **solver_options)
    base = mj.body(robot.base_frame).id
    height0 = float(data.xpos[base, 2])
    limits = np.asarray(model.effort_max)
    trial = Trial(recovered=False)
    kick = force * np.array([np.cos(direction), np.sin(direction), 0.0])
    for k in range(round((PUSH_START + PUSH_DURATION + SETTLE) / DT)):
        t = k * DT
        model.set_state(data.qpos, data.qvel)
        solver.stack.update()
        try:
            x = solver.solve()
            trial.statuses[solver.status] += 1
        except wbc.SolverError as e:
            trial.statuses[str(e)] += 1
            x = None
        trial.fallback_steps += any(solver.level_fallback)
        last = [r for r in solver.level_retry if r is not None]
        if last:
            trial.retries[last[-1]] += 1
        tau = np.zeros(len(limits)) if x is None else dynamics.computed_torque(x)
        if not np.all(np.isfinite(tau)):
            raise RuntimeError(f"non-finite torque at step {k}")
        trial.max_torque_ratio = max(trial.max_torque_ratio, float(np.max(np.abs(tau) / limits)))
        data.ctrl[:] = tau
        data.xfrc_applied[base, :3] = kick if PUSH_START <= t < PUSH_START + PUSH_DURATION else 0.0
        mujoco.mj_step(mj, data)
    trial.recovered = bool(data.xpos[base, 2] > 0.8 * height0)
    return trial


@dataclass
class Sweep:
    """Pushes of increasing force from one direction, up to the first the robot falls from."""

    largest_recovered: float
    #: The smallest force at which a solve was not optimal (``None``: none was).
    first_non_optimal: float | None
    #: Every non-optimal outcome over the recovered pushes, with its count of physics steps.
    non_optimal: Counter[str]
    fallback_steps: int
    retries: Counter[str]


def sweep(robot: RobotSpec, direction: float, forces: list[float], **solver_options: object) -> Sweep:
    """Push with each of ``forces`` (increasing) until the robot falls."""
    result = Sweep(0.0, None, Counter(), 0, Counter())
    for f in forces:
        trial = push(robot, f, direction, **solver_options)
        if not trial.recovered:
            break
        result.largest_recovered = f
        result.fallback_steps += trial.fallback_steps
        result.retries.update(trial.retries)
        bad = {k: v for k, v in trial.statuses.items() if k != "optimal"}
        if bad and result.first_non_optimal is None:
            result.first_non_optimal = f
        result.non_optimal.update(bad)
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--robots", nargs="+", default=["g1", "talos", "go2"])
    parser.add_argument("--backend", default="active_set", choices=["active_set", "clarabel"])
    parser.add_argument("--step", type=float, default=20.0, help="force increment (N)")
    parser.add_argument("--max-force", type=float, default=600.0)
    args = parser.parse_args()
    forces = [float(f) for f in np.arange(args.step, args.max_force + 1e-9, args.step)]
    specs = robots()
    print(f"backend {args.backend}, pushes of 0.1 s in steps of {args.step:g} N")
    columns = [
        "robot",
        "direction",
        "largest recovered push (N)",
        "first non-optimal solve at (N)",
        "non-optimal physics steps up to it",
        "retried steps: eliminated / banded / fallback",
    ]
    print("| " + " | ".join(columns) + " |")
    print("|---|---|---:|---:|---|---:|")
    for name in args.robots:
        for label, direction in DIRECTIONS.items():
            r = sweep(specs[name], direction, forces, backend=args.backend)
            first = "-" if r.first_non_optimal is None else f"{r.first_non_optimal:.0f}"
            bad = ", ".join(f"{k}: {v}" for k, v in sorted(r.non_optimal.items())) or "none"
            retried = " / ".join(str(r.retries[k]) for k in ("eliminated", "banded", "fallback"))
            print(f"| {name} | {label} | {r.largest_recovered:.0f} | {first} | {bad} | {retried} |", flush=True)


if __name__ == "__main__":
    main()
