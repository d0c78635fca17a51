"""The locomotion controller (``wbc_envs.controllers.locomotion``) on the Go2: a foot switched to
swing has zero force and follows its swing task, a switch back restores the stance solution,
and the walker's weights reach the tasks the first level holds."""

from __future__ import annotations

import numpy as np
import pytest

from wbc_envs.controllers.locomotion import LocomotionController, Walker, WalkModifiers
from wbc_envs.core.scene import build_model, home_configuration
from wbc_envs.robots.go2 import GO2

DT = 0.002


@pytest.fixture
def home():
    model = build_model(GO2)
    q = home_configuration(GO2, model)
    model.set_state(q, np.zeros(model.nv))
    return model, q, np.zeros(model.nv)


def forces(controller: LocomotionController) -> np.ndarray:
    """The four foot forces (rows) of the last solution."""
    return np.asarray(controller.solver.last_solution)[controller.model.nv :].reshape(4, 3)


def test_a_swinging_foot_has_no_force_and_follows_its_task(home):
    model, q, v = home
    controller = LocomotionController(model, GO2, dt=DT)
    stand = controller.compute(q, v)
    assert stand.status == "optimal" and np.all(forces(controller)[:, 2] > 1.0)
    standing_solution = np.asarray(controller.solver.last_solution).copy()

    controller.set_stance([False, True, True, False])  # the FL + RR pair lifts off
    for foot in (0, 3):
        p = model.frame_pose(GO2.feet[foot])[0]
        controller.set_swing_reference(foot, p + [0.0, 0.0, 0.05], np.zeros(3), np.zeros(3))
    swing = controller.compute(q, v)
    f = forces(controller)
    assert swing.status == "optimal"
    np.testing.assert_allclose(f[[0, 3]], 0.0, atol=1e-12)  # released: zero to rounding
    assert np.all(f[[1, 2], 2] > 1.0)
    # The swinging feet accelerate upwards (their tasks); the standing ones hardly (their contact
    # tasks are soft: weight 10 in the first level, against the base and swing tasks).
    qddot = np.asarray(controller.solver.last_solution)[: model.nv]
    for foot, up in ((0, True), (3, True), (1, False), (2, False)):
        a = model.frame_jacobian(GO2.feet[foot])[:3] @ qddot + model.frame_jdot_v(GO2.feet[foot])[:3]
        assert (a[2] > 1.0) if up else np.abs(a).max() < 1e-3, (foot, a)

    controller.set_stance([True] * 4)
    controller.compute(q, v)
    np.testing.assert_allclose(controller.solver.last_solution, standing_solution, atol=1e-9)


def test_the_walkers_foot_weight_reaches_the_swing_rows(home):
    model, q, v = home
    walker = Walker(model, GO2, dt=DT)
    walker.set_command([0.5, 0.0, 0.0])
    for _ in range(60):  # into the first swing of FR and RL
        walker.compute(q, v)
    assert not walker.scheduler.stance[1]
    rows = walker.controller.swing_rows[1]
    walker.compute(q, v, modifiers=WalkModifiers(weights=(1.0, 10.0, 1.0)))
    np.testing.assert_allclose(np.diag(rows.get_weight()), 10.0)
    walker.compute(q, v)
    np.testing.assert_allclose(np.diag(rows.get_weight()), walker.params.foot_weight)


def test_bad_stance_is_a_clear_error(home):
    model, _, _ = home
    controller = LocomotionController(model, GO2, dt=DT)
    with pytest.raises(ValueError, match="one entry per foot"):
        controller.set_stance([True, False])
    with pytest.raises(ValueError, match="command must be 3 finite numbers"):
        Walker(model, GO2, dt=DT).set_command([0.5, np.nan, 0.0])
