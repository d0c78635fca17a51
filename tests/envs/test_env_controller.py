"""The reaching controller: relaxed collision rows, and its fallback chain (upper levels, Clarabel,
slack QP, damping).

The chain is exercised on the controller alone (a ``wbc.Model`` of the Panda, no simulation):
a solver whose levels fail on demand stands in for the hierarchical QP, and a state that no
acceleration can keep clear of an obstacle makes the QP truly infeasible.
"""

from __future__ import annotations

import numpy as np
import pytest

import wbc
from wbc_envs.controllers.reach import ControllerParams, ReachController, braking_accelerations
from wbc_envs.core.scene import build_model
from wbc_envs.robots.panda import PANDA

DT = 0.002
HOME = np.asarray(PANDA.home)


class FailingSolver:
    """Stands in for ``wbc.iHQP``: raises ``SolverError`` with the given level statuses."""

    def __init__(self, level_status: list[str | None], last_solution: np.ndarray) -> None:
        self.level_status = level_status
        self.last_solution = last_solution
        self.status = "priority level could not be solved"

    def solve(self, update: bool = False) -> np.ndarray:
        raise wbc.SolverError(self.status)


def controller_at(q: np.ndarray, v: np.ndarray, obstacle: tuple[np.ndarray, float] | None = None) -> ReachController:
    model = build_model(PANDA)
    ctl = ReachController(model, PANDA, dt=DT, n_obstacles=1)
    model.set_state(q, v)
    position, rotation = model.frame_pose(PANDA.end_effector)
    obstacles = [] if obstacle is None else [(obstacle[0], obstacle[0], obstacle[1])]
    ctl.reset(obstacles=obstacles, hand_rotation=rotation, posture=HOME, command=position)
    return ctl


def test_braking_accelerations_leave_torque_for_gravity():
    model = build_model(PANDA)
    a = braking_accelerations(model, 0.5)
    assert a.shape == (7,) and np.all(a > 0)
    model.set_state(HOME, np.zeros(7))
    # braking one joint at a_max at home needs at most half its torque beyond gravity
    m, g = model.mass_matrix(), model.gravity_forces()
    assert np.all(np.diag(m) * a + np.abs(g) <= model.effort_max)


def test_optimal_step_is_the_hierarchical_solution():
    ctl = controller_at(HOME, np.zeros(7))
    result = ctl.compute(HOME, np.zeros(7))
    assert result.status == "optimal" and not result.fallback and result.solve_us > 0
    # holding the start pose at rest: gravity compensation
    np.testing.assert_allclose(result.torque, ctl.model.gravity_forces(), atol=1e-6)


def test_lower_level_failure_uses_the_upper_levels():
    ctl = controller_at(HOME, np.zeros(7))
    upper = np.linspace(-0.1, 0.1, 7)
    ctl.solver = FailingSolver(["optimal", "infeasible"], upper)
    result = ctl.compute(HOME, np.zeros(7))
    assert result.status == "upper_levels" and result.fallback
    np.testing.assert_allclose(result.torque, wbc.computed_torque(ctl.model, upper))


def test_active_set_failure_falls_back_to_clarabel():
    ctl = controller_at(HOME, np.linspace(-0.3, 0.3, 7))
    ctl.solver = FailingSolver(["numerical_failure", None], np.zeros(7))
    result = ctl.compute(HOME, np.linspace(-0.3, 0.3, 7))
    assert result.status == "clarabel" and result.fallback
    reference = wbc.iHQP(ctl.stack, backend="clarabel", eps_regularisation=ctl.params.eps_regularisation)
    expected = wbc.computed_torque(ctl.model, reference.solve())
    np.testing.assert_allclose(result.torque, expected, rtol=1e-6, atol=1e-6)


def infeasible_controller(speed_fraction: float = 0.9) -> tuple[ReachController, np.ndarray]:
    """The hand rushing towards a sphere 3 cm ahead, the fastest joint at ``speed_fraction`` of
    its limit: no torque can stop it before the safety distance."""
    model = build_model(PANDA)
    model.set_state(HOME, np.zeros(7))
    jac = model.frame_jacobian(PANDA.end_effector)[:3]
    v = np.linalg.pinv(jac) @ np.array([1.0, 0.0, 0.0])
    v *= speed_fraction / np.max(np.abs(v) / model.v_max)
    position, _ = model.frame_pose(PANDA.end_effector)
    radius = 0.03
    # the fingertips' capsules reach ~2 cm past the tcp: put the sphere's surface ~3 cm ahead
    ctl = controller_at(HOME, v, (position + np.array([0.05 + radius, 0.0, 0.0]), radius))
    return ctl, v


def test_unattainable_collision_rows_are_relaxed_by_the_hierarchical_qp():
    ctl, v = infeasible_controller()
    result = ctl.compute(HOME, v)
    assert result.status == "collision_relaxed" and not result.fallback
    assert ctl.solver.level_status == ["optimal", "optimal"]
    assert ctl.solver.relaxation[0] > 0.0
    assert np.all(np.isfinite(result.torque))
    assert np.all(np.abs(result.torque) <= ctl.effort_max * (1 + 1e-9))
    # the joint (and velocity) limits stayed hard: the acceleration is within their bounds
    qddot = np.linalg.solve(ctl.model.mass_matrix(), result.torque - ctl.model.bias_forces())
    lo = np.maximum(ctl.joint_limits.get_lower_bound(), ctl.velocity_limits.get_lower_bound())
    hi = np.minimum(ctl.joint_limits.get_upper_bound(), ctl.velocity_limits.get_upper_bound())
    assert np.all(qddot >= lo - 1e-6) and np.all(qddot <= hi + 1e-6)
    # the hand still brakes as hard as the torques allow
    jac = ctl.model.frame_jacobian(PANDA.end_effector)[:3]
    assert (jac @ qddot)[0] < -1.0
    # the collision rows are met up to the relaxation the solver reports, no further
    c, low = ctl.collision.get_C(), ctl.collision.get_lower_bound()
    active = np.isfinite(low)
    assert np.max(low[active] - c[active] @ qddot) <= ctl.solver.relaxation[0] + 1e-6


def test_the_slack_qp_keeps_torque_limits_when_the_joint_limits_cannot_hold():
    ctl, _ = infeasible_controller()
    qddot = ctl._relaxed_qddot()
    assert qddot is not None
    torque = wbc.computed_torque(ctl.model, qddot)
    assert np.all(np.abs(torque) <= ctl.effort_max * (1 + 1e-9))


def test_a_state_beyond_the_velocity_limits_still_gets_a_safe_torque():
    ctl, v = infeasible_controller(speed_fraction=1.5)
    result = ctl.compute(HOME, v)
    assert result.fallback and result.status in ("relaxed", "damping")
    assert np.all(np.isfinite(result.torque))
    assert np.all(np.abs(result.torque) <= ctl.effort_max * (1 + 1e-9))


def test_last_resort_is_damping_and_gravity_compensation(monkeypatch):
    ctl, v = infeasible_controller(speed_fraction=1.5)
    monkeypatch.setattr(ctl, "_relaxed_qddot", lambda: None)
    result = ctl.compute(HOME, v)
    assert result.status == "damping" and result.fallback
    inertia = np.diag(ctl.model.mass_matrix())
    expected = np.clip(ctl.model.gravity_forces() - 20.0 * inertia * v, -ctl.effort_max, ctl.effort_max)
    np.testing.assert_allclose(result.torque, expected)


def test_params_and_reset_checks():
    ctl = controller_at(HOME, np.zeros(7))
    assert ctl.params == ControllerParams()
    with pytest.raises(ValueError, match="slots"):
        ctl.reset(
            obstacles=[(np.zeros(3), np.zeros(3), 0.1)] * 2,
            hand_rotation=np.eye(3),
            posture=HOME,
            command=np.zeros(3),
        )
