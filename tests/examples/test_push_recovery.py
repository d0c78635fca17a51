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


def test_before_the_fix_this_push_failed_the_posture_level() -> None:
    """The G1 at 80 N from the front: the posture level's QP fails with its levels above kept
    exactly (what every solve was before the band and the fallback), and is solved with them."""
    trial = push_recovery.push(ROBOTS["g1"], 80.0, 0.0)
    assert trial.fallback_steps > 0
    assert set(trial.statuses) == {"optimal"}


def test_past_what_the_robot_holds_no_nan_and_no_torque_beyond_its_limit() -> None:
    trial = push_recovery.push(ROBOTS["g1"], 300.0, np.pi)
    assert not trial.recovered
    assert trial.max_torque_ratio <= 1.0 + 1e-6
