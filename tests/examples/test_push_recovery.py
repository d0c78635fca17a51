"""The OpenSoT slides' inverse-dynamics stack with wbc's defaults holds under pushes
(issue 21): up to pushes the robots recover from, every solve of every level is optimal; past
what they can hold, no NaN and no torque beyond its limit (``examples/push_recovery.py``)."""

from __future__ import annotations

import numpy as np
import push_recovery
import pytest

ROBOTS = push_recovery.robots()


@pytest.mark.parametrize(
    ("robot", "force", "directions"),
    [
        ("g1", 80.0, ["front", "back", "side", "diagonal"]),
        ("g1", 120.0, ["front", "side"]),
        ("talos", 150.0, ["front", "back", "side", "diagonal"]),
        ("go2", 60.0, ["front", "back", "side", "diagonal"]),
    ],
)
def test_every_solve_is_optimal_up_to_a_recovered_push(robot: str, force: float, directions: list[str]) -> None:
    for direction in directions:
        trial = push_recovery.push(ROBOTS[robot], force, push_recovery.DIRECTIONS[direction])
        assert trial.recovered, f"{robot} fell after {force} N from the {direction}"
        assert set(trial.statuses) == {"optimal"}, f"{robot} {force} N {direction}: {dict(trial.statuses)}"
        assert trial.max_torque_ratio <= 1.0 + 1e-6


def test_the_posture_level_active_set_fails_is_solved_with_its_equalities_eliminated() -> None:
    """The G1 at 120 N from the front: on some steps ``active_set`` fails the posture level
    with the levels above kept exactly (all of them did before issue 21); the elimination of
    its equalities solves most of those exactly, and every step ends optimal."""
    trial = push_recovery.push(ROBOTS["g1"], 120.0, 0.0)
    assert trial.fallback_steps > 0
    assert set(trial.statuses) == {"optimal"}
    assert trial.retries["eliminated"] > trial.retries["banded"] + trial.retries["fallback"], trial.retries


def test_with_clarabel_and_exact_cones_the_band_retries_what_clarabel_fails() -> None:
    """The Clarabel back-end with exact (second-order) friction cones, which the elimination
    does not take: a failed level is retried in the band on Clarabel itself."""
    trial = push_recovery.push(ROBOTS["g1"], 80.0, 0.0, backend="clarabel")
    assert trial.recovered
    assert set(trial.statuses) == {"optimal"}, dict(trial.statuses)
    assert set(trial.retries) <= {"banded", "fallback"}, trial.retries


def test_past_what_the_robot_holds_no_nan_and_no_torque_beyond_its_limit() -> None:
    trial = push_recovery.push(ROBOTS["g1"], 300.0, np.pi)
    assert not trial.recovered
    assert trial.max_torque_ratio <= 1.0 + 1e-6
