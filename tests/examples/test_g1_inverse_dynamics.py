"""examples/g1_inverse_dynamics.py: the MuJoCo G1 balances on the WBC's torques alone.

Closed loop, 2 ms physics steps, free-floating base (no weld, no root actuation): it stands
10 s, tracks a lateral CoM sinusoid (±3 cm, 0.5 Hz) within 1 cm, recovers from 0.1 s lateral
pushes on the pelvis (55 N within every criterion, 150 N with corners lifting for a moment);
MuJoCo's contact forces stay in the controller's friction cones,
the torques within the effort limits, and every QP solves (``wbc.SolverError`` otherwise).
"""

from __future__ import annotations

import subprocess
import sys
from types import ModuleType

import g1_inverse_dynamics
import numpy as np
import pytest

from wbc_envs.core.scene import build_model, home_configuration
from wbc_envs.robots.g1 import G1

EXAMPLE = g1_inverse_dynamics.__file__
#: The largest push the README states under every criterion below: 55 N for 0.1 s (5.5 N s)
#: on the pelvis, lateral (at 60 N a foot's measured resultant leaves the cone: 0.507 > MU).
PUSH_N = 55.0
#: The largest push the README states the G1 recovers from with sole corners lifting and
#: slipping for a moment (beyond the friction criterion).
HARD_PUSH_N = 150.0
#: A sole point moves less than this (MuJoCo's soft contacts sink and creep by ~1 mm).
FOOT_DRIFT_M = 2e-3


@pytest.fixture(scope="module")
def g1() -> ModuleType:
    return g1_inverse_dynamics


def check_common(g1: ModuleType, log, height: float) -> None:
    assert log.statuses == {"optimal"}
    assert max(log.torque_ratio) <= 1.0 + 1e-9, "torques within the effort limits"
    assert max(log.foot_drift) < FOOT_DRIFT_M, f"feet moved {max(log.foot_drift) * 1e3:.2f} mm"
    assert np.ptp(log.base_height) < 0.01 and abs(log.base_height[-1] - height) < 0.005


def test_stands_for_ten_seconds(g1: ModuleType) -> None:
    log = g1.simulate(10.0)
    check_common(g1, log, log.base_height[0])
    assert log.tracking_error().max() < 0.01
    assert min(log.contacts) == 8, "every sole point stays in contact"
    assert max(log.friction_ratio) <= g1.MU, "MuJoCo's contact forces inside the friction cones"


def test_tracks_a_lateral_com_sinusoid(g1: ModuleType) -> None:
    log = g1.simulate(10.0, g1.lateral_sinusoid(0.03, 0.5))
    check_common(g1, log, log.base_height[0])
    error = log.tracking_error()
    assert error.max() < 0.01, f"CoM error {error.max() * 1e3:.2f} mm"
    swing = np.asarray(log.tracked)[:, 1]
    assert np.ptp(swing) > 0.055, "the CoM really moves ±3 cm"
    assert min(log.contacts) == 8
    assert max(log.friction_ratio) <= g1.MU, "MuJoCo's contact forces inside the friction cones"


def test_recovers_from_a_lateral_push(g1: ModuleType) -> None:
    push = (1.0, 0.1, np.array([0.0, PUSH_N, 0.0]))
    log = g1.simulate(4.0, push=push)
    check_common(g1, log, log.base_height[0])
    error = log.tracking_error()
    assert error.max() > 0.003, "the push moved the CoM"
    assert log.tracking_error(after=3.0).max() < 0.001, "back on the reference"
    assert min(log.contacts) == 8, "no sole point lifts"
    # each foot's measured resultant (single points: MuJoCo's own share of a foot's load)
    assert max(log.foot_friction_ratio) <= g1.MU, "MuJoCo's foot forces inside the friction cones"


def test_recovers_from_the_hardest_push(g1: ModuleType) -> None:
    log = g1.simulate(4.0, push=(1.0, 0.1, np.array([0.0, HARD_PUSH_N, 0.0])))
    assert log.statuses == {"optimal"}, "every QP solved through the push"
    assert max(log.torque_ratio) <= 1.0 + 1e-9, "torques within the effort limits"
    assert log.tracking_error().max() > 0.02, "the push moved the CoM by centimetres"
    assert log.tracking_error(after=3.0).max() < 0.001, "back on the reference"
    assert min(log.contacts) < 8 and log.contacts[-1] == 8, "corners lifted, and came down again"
    assert max(log.foot_drift) < 0.01, f"feet moved {max(log.foot_drift) * 1e3:.2f} mm"


def test_surface_contacts_track_the_sinusoid(g1: ModuleType) -> None:
    """One 6D wrench per foot with CoP and normal-torque constraints (47 variables)."""
    log = g1.simulate(10.0, g1.lateral_sinusoid(0.03, 0.5), contacts="surface")
    check_common(g1, log, log.base_height[0])
    error = log.tracking_error()
    assert error.max() < 0.01, f"CoM error {error.max() * 1e3:.2f} mm"
    assert np.ptp(np.asarray(log.tracked)[:, 1]) > 0.055, "the CoM really moves ±3 cm"
    assert min(log.contacts) == 8, "the CoP margin keeps every sole corner loaded"
    assert max(log.friction_ratio) <= g1.MU, "MuJoCo's contact forces inside the friction cones"


def test_surface_contacts_recover_from_the_push(g1: ModuleType) -> None:
    log = g1.simulate(4.0, push=(1.0, 0.1, np.array([0.0, PUSH_N, 0.0])), contacts="surface")
    check_common(g1, log, log.base_height[0])
    assert log.tracking_error().max() > 0.003, "the push moved the CoM"
    assert log.tracking_error(after=3.0).max() < 0.001, "back on the reference"
    assert min(log.contacts) == 8
    assert max(log.foot_friction_ratio) <= g1.MU, "MuJoCo's foot forces inside the friction cones"


@pytest.mark.parametrize(("contacts", "carriers"), [("points", 8), ("surface", 2)])
def test_steady_com_offset_is_the_force_regularisation(g1: ModuleType, contacts: str, carriers: int) -> None:
    """Standing, the CoM settles below its reference by eps m² g / (k w Kp), whatever MuJoCo
    does: the QP's regularisation eps |x|² on the k force variables that share the weight m g
    trades a little upward CoM acceleration (weight w = 0.1, Kp = 100) against the force it
    costs; at rest the two balance (planned and measured accelerations are ~1e-7)."""
    com_weight, com_kp, gravity = 0.1, 100.0, 9.81
    mass = build_model(G1).total_mass
    expected = g1.EPS * mass**2 * gravity / (carriers * com_weight * com_kp)
    log = g1.simulate(1.5, contacts=contacts)
    offset = np.asarray(log.tracked[-1]) - np.asarray(log.reference[-1])
    assert abs(-offset[2] - expected) <= 0.01 * expected, f"{-offset[2] * 1e3:.4f} mm vs {expected * 1e3:.4f} mm"
    assert np.linalg.norm(offset[:2]) <= 0.1 * expected, "the offset is vertical"


def test_unknown_contact_model_is_refused(g1: ModuleType) -> None:
    model = build_model(G1)
    home_configuration(G1, model)
    with pytest.raises(ValueError, match="'points' or 'surface'"):
        g1.build_controller(model, contacts="plane")


def test_the_script_prints_a_summary() -> None:
    out = subprocess.run(
        [sys.executable, str(EXAMPLE), "--seconds", "0.2"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert out.startswith("CoM error: max")
    assert "QP statuses: ['optimal']" in out


def test_stands_with_exact_cones_on_clarabel(g1: ModuleType) -> None:
    """The same stack with exact second-order friction cones, solved by Clarabel."""
    log = g1.simulate(0.5, backend="clarabel")
    check_common(g1, log, log.base_height[0])
    assert log.tracking_error().max() < 0.01
    assert min(log.contacts) == 8
    assert max(log.friction_ratio) <= g1.MU
