"""examples/panda_ik.py: the hand tracks the circle, the joint and velocity limits hold."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

import wbc

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "panda_ik.py"

# Bound on the TCP error after each step (distance to that step's target). The Cartesian task
# is the top priority with lambda dt = 1 and the arm is redundant, so the error left after a
# step is only what the first-order (Jacobian) step misses, O(|d²p/dq²| |dq|²) with the target
# moving r w dt = 0.63 mm per step. Measured: 0.55 um max (0.49 um median) over 3500 steps at
# dt = 2 ms, 2.2 um at dt = 4 ms (x4: the error is second order in the step). The anchors
# (mink, pink, placo) report 0.567 mm: they put the posture in the same QP as a soft task,
# which pulls the hand off the target. 5 um leaves 9x margin for other platforms and back-ends.
MAX_ERROR_M = 5e-6


def load_example() -> ModuleType:
    spec = importlib.util.spec_from_file_location("panda_ik", EXAMPLE)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["panda_ik"] = module
    spec.loader.exec_module(module)
    return module


def test_tracks_the_circle_within_limits() -> None:
    ik = load_example()
    s = ik.run(steps=3500)
    assert s.max_error_m < MAX_ERROR_M, f"max error {s.max_error_m * 1e3:.4f} mm"
    assert s.max_limit_violation <= 1e-9
    assert s.min_limit_margin > 0.0
    assert s.max_speed_ratio <= 1.0 + 1e-9
    assert np.all(np.isfinite(s.errors_m))


@pytest.mark.parametrize("backend", ["active_set", "clarabel"])
def test_joint_limits_hold_when_they_bind(backend: str) -> None:
    """Limits narrowed to q0 ± 0.15 rad bind on the circle: they hold at every step."""
    ik = load_example()
    c = ik.PandaIK()
    lo, hi = ik.Q0 - 0.15, ik.Q0 + 0.15
    c.joint_limits.set_limits(lo, hi)
    c.solver = wbc.iHQP(c.stack, backend=backend)
    margin = np.inf
    for k in range(3500):
        qdot = c.step(k)
        assert np.all(c.q >= lo - 1e-9) and np.all(c.q <= hi + 1e-9)
        # 1e-6 relative: Clarabel (interior point) meets bounds to its tolerance, ~1e-8
        assert np.all(np.abs(qdot) <= c.model.v_max * (1.0 + 1e-6))
        margin = min(margin, float(np.min(np.minimum(c.q - lo, hi - c.q))))
    assert margin < 1e-6, "the narrowed limits should bind"


def test_the_script_prints_a_summary() -> None:
    out = subprocess.run(
        [sys.executable, str(EXAMPLE), "--steps", "300"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert out.startswith("panda_ik: 300 steps of 2 ms; max TCP error")
