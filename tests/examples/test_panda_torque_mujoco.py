"""examples/panda_torque_mujoco.py: the acceleration stack drives the MuJoCo Panda by torques only.

Hard priority (``hand / posture``), 2000 physics steps of 2 ms with random references and task
weights (redrawn every 0.4 s), measured in MuJoCo: no joint position, velocity or torque limit
exceeded beyond 1e-6 relative, no contact with the ball in the hand's path (distance >= 0), and
every level of the hierarchical QP solved at every step (no fallback of any kind).

Seed 0 drives the arm into its torque limits, seed 2 brings a link to the ball's safety
distance; both reach joint position and velocity limits. Seed 1 (step 1537, the hand folded
back at the robot's base, close to the floor, joint 2 braking at its ``a_max``) reaches a
state where the joint-limit braking leaves no acceleration that meets every collision row
(the linear program of the two constraints has margin -0.69 m/s^2; Clarabel agrees): the
collision constraint is relaxable, so the iHQP widens its rows the least (1.2 m/s^2, one
step) and every level is still solved, with no contact and no limit exceeded.
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "panda_torque_mujoco.py"
STEPS = 2000
REL = 1e-6
#: Influence and safety distances of the controller's collision avoidance (its defaults).
INFLUENCE_DISTANCE = 0.15
SAFETY_DISTANCE = 0.01
SEEDS = (0, 1, 2)


def load_example() -> ModuleType:
    spec = importlib.util.spec_from_file_location("panda_torque_mujoco", EXAMPLE)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["panda_torque_mujoco"] = module
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def runs() -> dict[int, Any]:
    ex = load_example()
    return {seed: ex.run(STEPS, seed=seed) for seed in SEEDS}


@pytest.mark.parametrize("seed", SEEDS)
def test_every_level_is_solved_at_every_step(runs: dict[int, Any], seed: int) -> None:
    s = runs[seed]
    assert s.failures == [], s.failures[:3]
    # two levels (hand, posture) at every step, all optimal
    assert s.statuses == {"optimal": 2 * STEPS}


def test_collision_rows_are_relaxed_only_where_the_limits_exclude_them(runs: dict[int, Any]) -> None:
    assert runs[0].relaxed_steps == 0 and runs[2].relaxed_steps == 0
    # seed 1: the one step of the 30 seeds' 60,000 where it is needed, and by a bounded amount
    assert runs[1].relaxed_steps == 1
    assert 0.0 < runs[1].max_relaxation < 5.0


@pytest.mark.parametrize("seed", SEEDS)
def test_no_limit_is_exceeded(runs: dict[int, Any], seed: int) -> None:
    s = runs[seed]
    assert s.max_position_excess <= REL
    assert s.max_velocity_ratio <= 1.0 + REL
    assert s.max_torque_ratio <= 1.0 + REL
    assert s.max_force_ratio <= 1.0 + REL


@pytest.mark.parametrize("seed", SEEDS)
def test_no_contact_with_the_ball(runs: dict[int, Any], seed: int) -> None:
    s = runs[seed]
    assert s.ball_contacts == 0
    assert s.penetrations == 0
    assert s.min_ball_distance >= 0.0
    # the damper keeps the safety distance, up to the one-step discretisation
    assert s.min_ball_distance >= SAFETY_DISTANCE - 1e-5


def test_the_limits_were_reached(runs: dict[int, Any]) -> None:
    """The runs test the limits: each is reached (or the ball approached) in some run."""
    s0, s2 = runs[0], runs[2]
    for s in (s0, s2):
        assert s.position_limit_steps > 50
        assert s.velocity_limit_steps > 50
        assert s.max_velocity_ratio > 1.0 - 1e-9
        assert s.min_ball_distance < INFLUENCE_DISTANCE
    assert s0.torque_limit_steps > 10
    assert s0.max_torque_ratio > 1.0 - 1e-9
    assert s2.min_ball_distance < SAFETY_DISTANCE + 1e-4


def test_the_script_prints_a_summary() -> None:
    out = subprocess.run(
        [sys.executable, str(EXAMPLE), "--steps", "300", "--seed", "0"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert out.startswith(
        "panda_torque_mujoco: 300 steps of 2 ms, backend active_set, eps 1e-09: 0 QP failures, "
        "collision rows relaxed at 0 steps"
    )
    assert "closest approach to the ball" in out
