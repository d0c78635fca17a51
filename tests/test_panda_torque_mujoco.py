"""examples/panda_torque_mujoco.py: the acceleration stack drives the MuJoCo Panda by torques only.

Hard priority (``hand / posture``), 2000 physics steps of 2 ms with random references and task
weights (redrawn every 0.4 s), measured in MuJoCo: no joint position, velocity or torque limit
exceeded beyond 1e-6 relative, no contact with the ball in the hand's path (distance >= 0), and
every level of the hierarchical QP solved at every step (no fallback of any kind).

Seed 0 drives the arm into its torque limits, seed 2 brings a link to the ball's safety
distance; both reach joint position and velocity limits. Not every seed stays feasible: seed 1
(step 1537) reaches a state where the joint-limit constraint (braking at most ``a_max``) and
the collision damper (a required separation acceleration) exclude each other, which Clarabel
confirms: level 0 is infeasible, a limitation of these two constraints, not of the solver.
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "panda_torque_mujoco.py"
STEPS = 2000
REL = 1e-6
#: Influence and safety distances of the controller's collision avoidance (its defaults).
INFLUENCE_DISTANCE = 0.15
SAFETY_DISTANCE = 0.01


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
    return {seed: ex.run(STEPS, seed=seed) for seed in (0, 2)}


@pytest.mark.parametrize("seed", [0, 2])
def test_every_level_is_solved_at_every_step(runs: dict[int, Any], seed: int) -> None:
    s = runs[seed]
    assert s.failures == [], s.failures[:3]
    # two levels (hand, posture) at every step, all optimal
    assert s.statuses == {"optimal": 2 * STEPS}


@pytest.mark.parametrize("seed", [0, 2])
def test_no_limit_is_exceeded(runs: dict[int, Any], seed: int) -> None:
    s = runs[seed]
    assert s.max_position_excess <= REL
    assert s.max_velocity_ratio <= 1.0 + REL
    assert s.max_torque_ratio <= 1.0 + REL
    assert s.max_force_ratio <= 1.0 + REL


@pytest.mark.parametrize("seed", [0, 2])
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
    assert out.startswith("panda_torque_mujoco: 300 steps of 2 ms, backend active_set, eps 1e-09: 0 QP failures")
    assert "closest approach to the ball" in out
