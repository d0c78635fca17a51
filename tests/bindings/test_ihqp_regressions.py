"""QPs of `wbc/PandaReach-v0` on which the `active_set` iHQP once failed while Clarabel solved
them (tests/data/README.md): both back-ends must now solve every level, to the same costs,
within the constraints."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import wbc
from wbc.constraints import Bounds, GenericConstraint
from wbc.tasks import GenericTask

DATA = Path(__file__).parents[1] / "data"
CONSTRAINTS = ["JointLimits", "VelocityLimits", "TorqueLimits", "CollisionAvoidance"]
CASES = [
    ("ihqp_active_set_failure.npz", 1e-9),
    ("ihqp_active_set_failure_weights.npz", 1e-9),
    ("ihqp_active_set_failure_weights.npz", 1e-5),
    ("ihqp_posture_level_failure_0.npz", 1e-9),
    ("ihqp_posture_level_failure_1.npz", 1e-9),
    ("ihqp_posture_level_failure_2.npz", 1e-9),
]


def build_stack(d: dict[str, np.ndarray]) -> wbc.AutoStack:
    """hand / posture << the four constraints, as stored."""
    levels = []
    for i, name in enumerate(["hand", "posture"]):
        task = GenericTask(name, d[f"A{i}"], d[f"b{i}"])
        if f"W{i}" in d:
            task.set_weight(d[f"W{i}"])
        levels.append(task)
    stack = levels[0] / levels[1]
    for name in CONSTRAINTS:
        if name in ("JointLimits", "VelocityLimits"):
            stack = stack << Bounds(name, d[f"{name}_l"], d[f"{name}_u"])
        else:
            stack = stack << GenericConstraint(name, d[f"{name}_C"], d[f"{name}_l"], d[f"{name}_u"])
    return stack


def level_costs(d: dict[str, np.ndarray], x: np.ndarray) -> list[float]:
    """``|A_i x - b_i|²_W_i`` of the two levels (without the regularisation)."""
    costs = []
    for i in range(2):
        r = d[f"A{i}"] @ x - d[f"b{i}"]
        w = d.get(f"W{i}", np.eye(len(r)))
        costs.append(float(r @ w @ r))
    return costs


def max_violation(d: dict[str, np.ndarray], x: np.ndarray) -> float:
    """The largest constraint excess, relative to max(1, |bound|)."""
    c, lower, upper = constraint_rows(d, len(x))
    values = c @ x
    scale = np.maximum(
        1.0,
        np.maximum(np.abs(np.nan_to_num(lower, posinf=0, neginf=0)), np.abs(np.nan_to_num(upper, posinf=0, neginf=0))),
    )
    return float(np.max(np.maximum(lower - values, values - upper) / scale))


def constraint_rows(d: dict[str, np.ndarray], n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every constraint as general rows ``l <= C x <= u``."""
    rows = [d[f"{name}_C"] if name in ("TorqueLimits", "CollisionAvoidance") else np.eye(n) for name in CONSTRAINTS]
    lower = [d[f"{name}_l"] for name in CONSTRAINTS]
    upper = [d[f"{name}_u"] for name in CONSTRAINTS]
    return np.vstack(rows), np.concatenate(lower), np.concatenate(upper)


def posture_level_by_clarabel(d: dict[str, np.ndarray], x_level0: np.ndarray, eps: float) -> np.ndarray:
    """Level 1 as one Clarabel QP: the posture cost under the constraints, with the hand rows
    held at their level-0 values ``A0 x = A0 x_level0``."""
    n = len(x_level0)
    c, lower, upper = constraint_rows(d, n)
    held = d["A0"] @ x_level0
    a = np.vstack([c, d["A0"]])
    w1 = d.get("W1", np.eye(len(d["b1"])))
    h = 2.0 * d["A1"].T @ w1 @ d["A1"] + 2.0 * eps * np.eye(n)
    g = -2.0 * d["A1"].T @ w1 @ d["b1"]
    qp = wbc.QP(n, a.shape[0], "clarabel")
    free = np.full(n, np.inf)
    return np.array(qp.solve(h, g, a, np.concatenate([lower, held]), np.concatenate([upper, held]), -free, free))


@pytest.mark.parametrize(("file", "eps"), CASES)
def test_active_set_solves_every_level_as_clarabel_does(file: str, eps: float) -> None:
    """Level 0 of both back-ends has the same cost. Level 1 is compared given the same level 0:
    these levels are degenerate (the constraints leave level 1 a thin set around the held hand
    rows), so a level 0 that differs by Clarabel's tolerance (1e-7 in ``A0 x``) moves level 1's
    optimum by percents; given ``active_set``'s level 0, Clarabel's level 1 must cost the same."""
    d = dict(np.load(DATA / file))
    solutions = {}
    for backend in ["active_set", "clarabel"]:
        solver = wbc.iHQP(build_stack(d), backend=backend, eps_regularisation=eps)
        solutions[backend] = np.array(solver.solve())
        assert solver.level_status == ["optimal", "optimal"], (backend, solver.level_status)
    x = solutions["active_set"]
    ours, reference = level_costs(d, x), level_costs(d, solutions["clarabel"])
    assert abs(ours[0] - reference[0]) <= 1e-6 * max(1.0, abs(reference[0])), (ours[0], reference[0])
    level1 = level_costs(d, posture_level_by_clarabel(d, x, eps))[1]
    assert abs(ours[1] - level1) <= 1e-6 * max(1.0, abs(level1)), (ours[1], level1)
    assert max_violation(d, x) <= 1e-9
