"""examples/go2_stand.py: the MuJoCo Go2 stands on the WBC's torques alone.

Closed loop, 2 ms physics steps, free-floating base: it stands 10 s while its base height
follows a ±3 cm sinusoid at 0.5 Hz (within 1 cm), reaches a tilted base orientation, and
recovers from a 0.1 s lateral push on the trunk; MuJoCo's contact forces stay inside the
controller's friction cones, the torques within the effort limits, and every QP solves.
"""

from __future__ import annotations

import subprocess
import sys
from types import ModuleType

import go2_stand
import numpy as np
import pytest

EXAMPLE = go2_stand.__file__
#: The largest push the README states under every criterion of ``check_common``: 40 N for
#: 0.1 s (4 N s) on the trunk, lateral (feet 4.97 mm; at 50 N 6.6 mm: MuJoCo's soft contacts
#: creep under the tangential load; at 60 N the friction use reaches 0.506 > MU).
PUSH_N = 40.0
#: A foot sphere's centre moves less than this (the spheres roll a little: the controller
#: holds their centres and leaves out the moment of the tangential force about them).
FOOT_DRIFT_M = 5e-3


@pytest.fixture(scope="module")
def go2() -> ModuleType:
    return go2_stand


def check_common(go2: ModuleType, log) -> None:
    assert log.statuses == {"optimal"}
    assert max(log.torque_ratio) <= 1.0 + 1e-9, "torques within the effort limits"
    assert min(log.contacts) == 4, "every foot stays on the floor"
    assert max(log.friction_ratio) <= go2.MU, "MuJoCo's contact forces inside the friction cones"
    assert max(log.foot_drift) < FOOT_DRIFT_M, f"feet moved {max(log.foot_drift) * 1e3:.2f} mm"


def test_stands_ten_seconds_tracking_a_base_height_sinusoid(go2: ModuleType) -> None:
    log = go2.simulate(10.0, go2.smooth_sinusoid((0.0, 0.0, 0.03), 0.5))
    check_common(go2, log)
    tracked, reference = np.asarray(log.tracked), np.asarray(log.reference)
    error = np.linalg.norm(tracked[:, :3] - reference[:, :3], axis=1)
    assert error.max() < 0.01, f"base position error {error.max() * 1e3:.2f} mm"
    assert np.ptp(tracked[:, 2]) > 0.055, "the base really moves ±3 cm"
    assert np.max(np.linalg.norm(tracked[:, 3:], axis=1)) < 0.01, "orientation held"


def test_reaches_a_tilted_base_orientation(go2: ModuleType) -> None:
    log = go2.simulate(3.0, pitch=0.1)
    check_common(go2, log)
    angle = np.linalg.norm(np.asarray(log.tracked)[:, 3:], axis=1)
    t = np.asarray(log.time)
    assert angle[0] > 0.09 and angle[t >= 2.0].max() < 1e-3


def test_recovers_from_a_lateral_push(go2: ModuleType) -> None:
    log = go2.simulate(3.0, push=(1.0, 0.1, np.array([0.0, PUSH_N, 0.0])))
    check_common(go2, log)
    error = log.tracking_error()
    assert error.max() > 0.003, "the push moved the base"
    assert log.tracking_error(after=2.5).max() < 0.001, "back on the reference"


def test_the_script_prints_a_summary() -> None:
    out = subprocess.run(
        [sys.executable, str(EXAMPLE), "--seconds", "0.2"], capture_output=True, text=True, check=True
    ).stdout
    assert out.startswith("base position error: max")
    assert "QP statuses: ['optimal']" in out
