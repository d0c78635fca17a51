"""wbc.Model vs Pinocchio, side by side in one run, per call from Python.

    OMP_NUM_THREADS=1 .venv/bin/python bench/model_vs_pinocchio.py

Needs Pinocchio (``pip install pin``; optional, not a test dependency). Both libraries read the
same example-robot-data URDF: panda (fixed base, fingers locked) and g1 (floating base). The
timed pairs, each from Python with a fresh state every call:

- ``set_state(q, v)`` + ``mass_matrix()``   vs ``pin.crba(model, data, q)``
- ``set_state(q, v)`` + ``bias_forces()``   vs ``pin.nonLinearEffects(model, data, q, v)``
- ``frame_jacobian(f)`` (state already set) vs ``pin.computeFrameJacobian(model, data, q, f, LOCAL_WORLD_ALIGNED)``

and, for transparency, ``set_state`` + ``frame_jacobian`` against ``computeFrameJacobian`` (which
only updates the kinematics of the frame's support chain, while ``set_state`` computes every
body's pose and velocity) and against ``computeJointJacobians`` + ``getFrameJacobian`` (which, like
``set_state``, updates every body).

The two sides alternate in rounds and the best (minimum) per-call time of each over the rounds
is reported: on a shared machine noise only ever adds time, and alternating exposes both sides
to the same conditions. Ratio = wbc / Pinocchio (below 1: wbc is faster).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np

import wbc
from wbc import robots

try:
    import pinocchio as pin
except ImportError as error:  # pragma: no cover - optional dependency
    raise SystemExit("Pinocchio is needed for this benchmark: pip install pin") from error

PANDA_LOCKED = {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}
CASES = [
    # name, floating base, locked joints, frame for the Jacobian
    ("panda", False, PANDA_LOCKED, "panda_hand_tcp"),
    ("g1", True, {}, "left_rubber_hand"),
]


def pinocchio_model(name: str, floating: bool, locked: dict[str, float]) -> pin.Model:
    path = str(robots.urdf_path(name))
    model = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer()) if floating else pin.buildModelFromUrdf(path)
    if locked:
        ids = [model.getJointId(j) for j in locked]
        model = pin.buildReducedModel(model, ids, pin.neutral(model))
    return model


def states(model: wbc.Model, count: int, rng: np.random.Generator) -> list[tuple[np.ndarray, np.ndarray]]:
    """Random states in wbc's (MuJoCo's) convention."""
    out = []
    for _ in range(count):
        q = model.neutral_configuration()
        lo = np.where(np.isfinite(model.q_min), model.q_min, -np.pi)
        hi = np.where(np.isfinite(model.q_max), model.q_max, np.pi)
        joints = rng.uniform(lo, hi)
        if model.floating_base:
            quat = rng.normal(size=4)
            q[:7] = np.r_[rng.uniform(-1, 1, 3), quat / np.linalg.norm(quat)]
            q[7:] = joints
        else:
            q[:] = joints
        out.append((q, rng.normal(size=model.nv)))
    return out


def to_pinocchio(q: np.ndarray, floating: bool) -> np.ndarray:
    """MuJoCo's quaternion (w, x, y, z) -> Pinocchio's (x, y, z, w)."""
    if not floating:
        return q.copy()
    return np.r_[q[:3], q[4:7], q[3], q[7:]]


def per_call(fn: Callable[[int], object], calls: int) -> float:
    start = time.perf_counter_ns()
    for i in range(calls):
        fn(i)
    return (time.perf_counter_ns() - start) / calls / 1000.0


def side_by_side(
    ours: Callable[[int], object], theirs: Callable[[int], object], calls: int, rounds: int
) -> tuple[float, float]:
    a, b = [], []
    for _ in range(rounds):
        a.append(per_call(ours, calls))
        b.append(per_call(theirs, calls))
    return min(a), min(b)


def case_rows(
    name: str, floating: bool, locked: dict, frame: str, rng: np.random.Generator, calls: int, rounds: int
) -> list[tuple[str, str, str, float, float]]:
    """The timed pairs of one robot: (robot, wbc call, Pinocchio call, wbc µs, Pinocchio µs)."""
    rows = []
    ours = wbc.Model.from_urdf(robots.urdf_path(name), floating_base=floating, locked_joints=locked)
    pm = pinocchio_model(name, floating, locked)
    pd = pm.createData()
    assert pm.nv == ours.nv, (pm.nv, ours.nv)
    fid = pm.getFrameId(frame)
    ss = states(ours, 64, rng)
    qs = [s[0] for s in ss]
    vs = [s[1] for s in ss]
    pqs = [to_pinocchio(q, floating) for q in qs]
    k = len(ss) - 1
    world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

    def crba(i: int) -> None:
        ours.set_state(qs[i & k], vs[i & k])
        ours.mass_matrix()

    def bias(i: int) -> None:
        ours.set_state(qs[i & k], vs[i & k])
        ours.bias_forces()

    def state_and_jacobian(i: int) -> None:
        ours.set_state(qs[i & k], vs[i & k])
        ours.frame_jacobian(frame)

    def pin_joint_jacobians_and_frame(i: int) -> None:
        pin.computeJointJacobians(pm, pd, pqs[i & k])
        pin.getFrameJacobian(pm, pd, fid, world)

    pairs = [
        ("set_state + mass_matrix", crba, "crba", lambda i: pin.crba(pm, pd, pqs[i & k])),
        (
            "set_state + bias_forces",
            bias,
            "nonLinearEffects",
            lambda i: pin.nonLinearEffects(pm, pd, pqs[i & k], vs[i & k]),
        ),
        (
            "frame_jacobian (state set)",
            lambda i: ours.frame_jacobian(frame),
            "computeFrameJacobian",
            lambda i: pin.computeFrameJacobian(pm, pd, pqs[i & k], fid, world),
        ),
        (
            "set_state + frame_jacobian",
            state_and_jacobian,
            "computeFrameJacobian",
            lambda i: pin.computeFrameJacobian(pm, pd, pqs[i & k], fid, world),
        ),
        (
            "set_state + frame_jacobian",
            state_and_jacobian,
            "computeJointJacobians + getFrameJacobian",
            pin_joint_jacobians_and_frame,
        ),
    ]
    for label, fn, pin_label, pin_fn in pairs:
        t_ours, t_pin = side_by_side(fn, pin_fn, calls, rounds)
        rows.append((f"{name} (nv={ours.nv})", label, pin_label, t_ours, t_pin))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--calls", type=int, default=2000, help="calls per timing round")
    parser.add_argument("--rounds", type=int, default=15, help="alternating rounds per pair")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    rows = []
    for name, floating, locked, frame in CASES:
        rows += case_rows(name, floating, locked, frame, rng, args.calls, args.rounds)
    print(f"| robot | wbc | Pinocchio {pin.__version__} | wbc µs | Pinocchio µs | ratio |")
    print("|---|---|---|---:|---:|---:|")
    for robot, label, pin_label, t_ours, t_pin in rows:
        print(f"| {robot} | {label} | {pin_label} | {t_ours:.2f} | {t_pin:.2f} | {t_ours / t_pin:.2f} |")


if __name__ == "__main__":
    main()
