"""Python API of the acceleration library: wbc.tasks.acceleration, wbc.constraints.acceleration,
wbc.computed_torque. Rows are checked against the model's own quantities (the Rust tests check
the kernels against finite differences); errors are WbcError with the offending name.
"""

from __future__ import annotations

import numpy as np
import pytest

import wbc
from wbc.constraints.acceleration import CollisionAvoidance, JointLimits, TorqueLimits, VelocityLimits
from wbc.tasks.acceleration import Cartesian, CoM, Postural

DT = 0.002
HOME = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])


@pytest.fixture
def model() -> wbc.Model:
    m = wbc.Model.from_urdf_string(
        wbc.robots.urdf_text("panda"), locked_joints={"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}
    )
    m.set_armature(np.full(7, 0.1))
    m.set_state(HOME, np.linspace(-0.5, 0.5, 7))
    return m


def test_computed_torque_is_m_qddot_plus_h(model):
    qddot = np.linspace(1.0, -2.0, 7)
    expected = model.mass_matrix() @ qddot + model.bias_forces()
    np.testing.assert_allclose(wbc.computed_torque(model, qddot), expected, atol=1e-10)
    with pytest.raises(wbc.WbcError, match=r"qddot\[2\]"):
        wbc.computed_torque(model, [0, 0, np.nan, 0, 0, 0, 0])


def test_cartesian_rows_are_the_pd_law(model):
    task = Cartesian("hand", model, "panda_hand_tcp")
    position, rotation = model.frame_pose("panda_hand_tcp")
    offset = np.array([0.01, -0.02, 0.03])
    task.set_reference((position + offset, rotation))
    task.set_kp(64.0)
    task.update()
    jac = model.frame_jacobian("panda_hand_tcp")
    twist = model.frame_velocity("panda_hand_tcp")
    drift = model.frame_jdot_v("panda_hand_tcp")
    np.testing.assert_allclose(task.get_A(), jac, atol=1e-12)
    error = np.concatenate([offset, np.zeros(3)])
    np.testing.assert_allclose(task.get_error(), error, atol=1e-12)
    np.testing.assert_allclose(task.get_b(), 64.0 * error - 16.0 * twist - drift, atol=1e-9)
    np.testing.assert_allclose(task.get_reference()[0], position + offset)
    task.set_position_reference(position)
    task.update()
    np.testing.assert_allclose(task.get_error(), np.zeros(6), atol=1e-12)
    assert task.distal_link == "panda_hand_tcp" and task.base_link == "world"


def test_gains_follow_critical_damping_until_kd_is_set(model):
    task = Postural(model)
    np.testing.assert_allclose(task.get_kp(), 100.0 * np.eye(7))
    np.testing.assert_allclose(task.get_kd(), 20.0 * np.eye(7))
    task.set_kp(np.arange(1.0, 8.0) ** 2)
    np.testing.assert_allclose(np.diag(task.get_kd()), 2.0 * np.arange(1.0, 8.0))
    task.set_kd(3.0)
    task.set_kp(400.0)
    np.testing.assert_allclose(task.get_kd(), 3.0 * np.eye(7))
    task.set_critical_damping()
    np.testing.assert_allclose(task.get_kd(), 40.0 * np.eye(7))
    with pytest.raises(wbc.WbcError):
        task.set_kp(-1.0)


def test_postural_and_com_rows(model):
    posture = Postural(model)
    reference = HOME + 0.1
    posture.set_reference(reference)
    posture.update()
    q, v = model.state()
    np.testing.assert_allclose(posture.get_A(), np.eye(7))
    np.testing.assert_allclose(posture.get_b(), 100.0 * (reference - q) - 20.0 * v, atol=1e-12)
    np.testing.assert_allclose(posture.get_error(), reference - q, atol=1e-12)
    com = CoM(model)
    com.set_reference(model.com() + [0.0, 0.0, 0.01])
    com.update()
    np.testing.assert_allclose(com.get_A(), model.com_jacobian(), atol=1e-12)
    expected = 100.0 * np.array([0.0, 0.0, 0.01]) - 20.0 * model.com_jacobian() @ v - model.com_jdot_v()
    np.testing.assert_allclose(com.get_b(), expected, atol=1e-9)


def test_tasks_reject_bad_input(model):
    task = Cartesian("hand", model, "panda_hand_tcp")
    position, rotation = model.frame_pose("panda_hand_tcp")
    with pytest.raises(wbc.WbcError, match="twist"):
        task.set_reference((position, rotation), twist=[0, 0, np.inf, 0, 0, 0])
    with pytest.raises(wbc.WbcError, match="rotation"):
        task.set_reference((position, 2.0 * rotation))
    with pytest.raises(wbc.WbcError, match=r"panda_hand_tcq|closest|frame"):
        Cartesian("x", model, "panda_hand_tcq")
    with pytest.raises(wbc.WbcError, match="Postural reference"):
        Postural(model).set_reference(np.zeros(3))


def test_limits_are_bounds_for_semi_implicit_euler(model):
    q, v = model.state()
    velocity = VelocityLimits(model, DT)
    velocity.update()
    assert velocity.is_bound()
    np.testing.assert_allclose(velocity.get_lower_bound(), (-model.v_max - v) / DT)
    np.testing.assert_allclose(velocity.get_upper_bound(), (model.v_max - v) / DT)
    a_max = np.full(7, 10.0)
    joints = JointLimits(model, DT, a_max=a_max)
    joints.update()
    lo, hi = joints.get_lower_bound(), joints.get_upper_bound()
    assert np.all(lo <= hi) and np.all(hi <= a_max) and np.all(lo >= -a_max)
    np.testing.assert_allclose(joints.a_max, a_max)
    # every admissible acceleration keeps the next step within the position limits
    for qdd in (lo, hi):
        v_next = v + DT * qdd
        assert np.all(q + DT * v_next <= model.q_max) and np.all(q + DT * v_next >= model.q_min)
        assert np.all(np.abs(v_next) <= model.v_max + 1e-12)
    assert joints.is_viable(0, 0.0, 0.0)
    assert not joints.is_viable(0, model.q_max[0], 1.0)
    with pytest.raises(wbc.WbcError):
        JointLimits(model, -1.0)


def test_torque_limits_rows(model):
    torque = TorqueLimits(model)
    torque.update()
    h = model.bias_forces()
    np.testing.assert_allclose(torque.get_C(), model.mass_matrix(), atol=1e-12)
    np.testing.assert_allclose(torque.get_lower_bound(), -model.effort_max - h, atol=1e-12)
    np.testing.assert_allclose(torque.get_upper_bound(), model.effort_max - h, atol=1e-12)
    np.testing.assert_allclose(torque.tau_max, model.effort_max)
    with pytest.raises(wbc.WbcError, match="contacts"):
        TorqueLimits(model, contacts=[("panda_hand_tcp", 3)])


def test_collision_avoidance_rows_and_obstacles(model):
    position, _ = model.frame_pose("panda_hand_tcp")
    capsules = [("hand", "panda_hand_tcp", [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], 0.02)]
    obstacles = [
        ("ball", ("sphere", position + [0.1, 0.0, 0.0], 0.03)),
        ("wall", ("box", np.zeros(3), np.eye(3), [0.1, 0.1, 0.1])),
    ]
    ca = CollisionAvoidance(model, DT, capsules, obstacles, [("hand", "ball")], influence_distance=0.2)
    ca.update()
    assert ca.pairs == [("hand", "ball")]
    np.testing.assert_allclose(ca.distances(), [0.1 - 0.05], atol=1e-12)
    assert np.isfinite(ca.get_lower_bound()[0])  # within the influence distance: active
    ca.set_obstacle("ball", ("sphere", position + [1.0, 0.0, 0.0], 0.03))
    ca.update()
    np.testing.assert_allclose(ca.distances(), [0.95], atol=1e-12)
    assert ca.get_lower_bound()[0] == -np.inf and np.all(ca.get_C() == 0.0)
    params = ca.parameters
    assert params["kd"] == pytest.approx(2.0 * np.sqrt(params["kp"])) and params["dt"] == DT
    with pytest.raises(wbc.WbcError, match="obstacle 'ball'"):
        ca.set_obstacle("ball", ("cone", position, 0.1))
    with pytest.raises(wbc.WbcError, match="obstacle 'ball'"):
        ca.set_obstacle("ball", ("sphere", [0.0, np.nan, 0.0], 0.1))
    with pytest.raises(wbc.WbcError):
        CollisionAvoidance(model, DT, capsules, obstacles, [("hand", "nothing")])


def test_acceleration_stack_solves_and_the_torque_holds_the_limits(model):
    hand = Cartesian("hand", model, "panda_hand_tcp")
    position, rotation = model.frame_pose("panda_hand_tcp")
    hand.set_reference((position + [0.3, 0.0, 0.0], rotation))
    hand.set_kp(2500.0)  # far and stiff: the torque limits bind
    torque = TorqueLimits(model)
    # no deceleration cap in the joint limits (a_max = inf): the torque rows are what binds
    joints = JointLimits(model, DT, a_max=np.full(7, np.inf))
    stack = hand / Postural(model) << joints << VelocityLimits(model, DT) << torque
    solver = wbc.iHQP(stack)
    stack.update()
    qddot = solver.solve()
    tau = wbc.computed_torque(model, qddot)
    assert np.all(np.abs(tau) <= model.effort_max * (1 + 1e-9))
    assert np.any(np.abs(tau) >= model.effort_max * (1 - 1e-6))  # at least one at its limit
