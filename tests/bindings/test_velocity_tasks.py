"""The velocity-level tasks and constraints from Python: reachable, consistent with the model,
A and b against finite differences, the operator algebra on real tasks, and bad input."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import numpy.typing as npt
import pytest

import wbc
from wbc.constraints import velocity as cv
from wbc.tasks import velocity as tv

Array = npt.NDArray[np.float64]
EE = "panda_hand_tcp"
Q0 = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
Q1 = np.array([0.3, -0.5, 0.4, -2.0, 0.2, 1.9, 0.1])
FINGERS = {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}
H = 1e-6


@pytest.fixture
def model() -> wbc.Model:
    m = wbc.Model.from_urdf_string(wbc.robots.urdf_text("panda"), locked_joints=FINGERS)
    m.set_state(Q1, np.zeros(7))
    return m


def fd(model: wbc.Model, f: Callable[[], Array], q: Array, h: float = H) -> Array:
    """Central differences of f (which reads the model's state) along every joint at q."""
    cols = []
    for j in range(len(q)):
        dq = np.zeros(len(q))
        dq[j] = h
        model.set_state(q + dq, np.zeros(len(q)))
        plus = np.atleast_1d(f())
        model.set_state(q - dq, np.zeros(len(q)))
        minus = np.atleast_1d(f())
        cols.append((plus - minus) / (2 * h))
    model.set_state(q, np.zeros(len(q)))
    return np.array(cols).T


def log_so3(r: Array) -> Array:
    """The rotation vector of a rotation matrix."""
    angle = np.arccos(np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0))
    vee = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]]) / 2.0
    return vee if angle < 1e-12 else vee * angle / np.sin(angle)


def rot_x(a: float) -> Array:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


# ----------------------------------------------------------------------------- reachability


def test_every_class_is_exported_with_a_clean_name(model: wbc.Model) -> None:
    tasks = [
        tv.Cartesian("ee", model, EE),
        tv.Postural(model),
        tv.CoM(model),
        tv.Gaze("gaze", model, EE),
        tv.AngularMomentum(model),
        tv.MinimumEffort(model),
        tv.Manipulability(model, EE),
    ]
    for t in tasks:
        cls = type(t)
        assert isinstance(t, wbc.Task)
        assert cls.__module__ == "wbc.tasks.velocity"
        assert getattr(tv, cls.__name__) is cls
        assert repr(t).startswith(f"<wbc.tasks.velocity.{cls.__name__} '{t.name}' rows=")
        assert t.get_A().shape == (len(t.get_b()), 7)
        assert cls.__doc__ and cls.set_lambda.__doc__
    constraints = [
        cv.JointLimits(model, 0.01),
        cv.VelocityLimits(model, 0.01),
        cv.CartesianPosition(model, EE, np.eye(3), np.ones(3), 0.01),
        cv.CollisionAvoidance(model),
    ]
    for c in constraints:
        cls = type(c)
        assert isinstance(c, wbc.Constraint)
        assert cls.__module__ == "wbc.constraints.velocity"
        assert getattr(cv, cls.__name__) is cls
        assert repr(c) == f"<wbc.constraints.velocity.{cls.__name__} '{c.name}'>"
        assert cls.__doc__
    names = [t.name for t in tasks]
    assert names == [
        "ee",
        "Postural",
        "CoM",
        "gaze",
        "AngularMomentum",
        "MinimumEffort",
        "Manipulability",
    ]


# ---------------------------------------------------------------------------------- Cartesian


def test_cartesian_world_matches_the_model(model: wbc.Model) -> None:
    t = tv.Cartesian("ee", model, EE)
    np.testing.assert_allclose(t.get_A(), model.frame_jacobian(EE), atol=1e-14)
    np.testing.assert_allclose(t.get_b(), np.zeros(6), atol=1e-12)
    p, r = model.frame_pose(EE)
    ap, ar = t.get_actual_pose()
    np.testing.assert_allclose(ap, p, atol=1e-14)
    np.testing.assert_allclose(ar, r, atol=1e-12)
    assert t.distal_link == EE and t.base_link == "world"

    # a reference as a tuple, then as a 4x4 matrix: the same error
    p_ref, r_ref = p + [0.01, -0.02, 0.03], rot_x(0.2) @ r
    t.set_lambda(3.0)
    for ref in [(p_ref, r_ref), tv.homogeneous((p_ref, r_ref))]:
        t.set_reference(ref)
        t.update()
        gp, gr = t.get_reference()
        np.testing.assert_allclose(gp, p_ref, atol=1e-15)
        np.testing.assert_allclose(gr, r_ref, atol=1e-12)
        expected = np.concatenate([p_ref - p, log_so3(r_ref @ r.T)])
        np.testing.assert_allclose(t.get_error(), expected, atol=1e-12)
        np.testing.assert_allclose(t.get_position_error(), expected[:3], atol=1e-12)
        np.testing.assert_allclose(t.get_orientation_error(), expected[3:], atol=1e-12)
        np.testing.assert_allclose(t.get_b(), 3.0 * expected, atol=1e-11)

    twist = np.arange(6.0)
    t.set_reference((p_ref, r_ref), twist)
    t.update()
    np.testing.assert_array_equal(t.get_reference_twist(), twist)
    np.testing.assert_allclose(t.get_b(), 3.0 * expected + twist, atol=1e-11)
    t.set_reference((p_ref, r_ref))
    np.testing.assert_array_equal(t.get_reference_twist(), np.zeros(6))


def test_cartesian_a_and_b_vs_finite_differences_with_a_base_link(
    model: wbc.Model,
) -> None:
    base = "panda_link2"
    t = tv.Cartesian("rel", model, EE, base_link=base)

    def rel_pose() -> tuple[Array, Array]:
        pb, rb = model.frame_pose(base)
        pd, rd = model.frame_pose(EE)
        return rb.T @ (pd - pb), rb.T @ rd

    p, r = rel_pose()
    ap, ar = t.get_actual_pose()
    np.testing.assert_allclose(ap, p, atol=1e-14)
    np.testing.assert_allclose(ar, r, atol=1e-12)

    # A: linear rows are d p_rel / dq, angular rows the rotation rate (base axes)
    lin = fd(model, lambda: rel_pose()[0], Q1)
    ang = []
    for j in range(7):
        dq = np.zeros(7)
        dq[j] = H
        model.set_state(Q1 + dq, np.zeros(7))
        r_plus = rel_pose()[1]
        model.set_state(Q1 - dq, np.zeros(7))
        r_minus = rel_pose()[1]
        ang.append(log_so3(r_plus @ r_minus.T) / (2 * H))
    model.set_state(Q1, np.zeros(7))
    t.update()
    np.testing.assert_allclose(t.get_A()[:3], lin, atol=1e-8)
    np.testing.assert_allclose(t.get_A()[3:], np.array(ang).T, atol=1e-8)

    # b = lambda e; at a reference equal to the pose, e(q) is -A to first order
    t.set_lambda(2.0)
    t.set_reference((p, r))

    def err() -> Array:
        t.update()
        return t.get_error()

    np.testing.assert_allclose(fd(model, err, Q1), -t.get_A(), atol=1e-7)
    p_ref = p + [0.0, 0.05, 0.0]
    t.set_reference((p_ref, r))
    t.update()
    np.testing.assert_allclose(t.get_b()[:3], 2.0 * (p_ref - p), atol=1e-12)


def test_cartesian_on_an_affine_variable(model: wbc.Model) -> None:
    x = wbc.OptvarHelper([("qdot", 7), ("slack", 2)])
    t = tv.Cartesian("ee", model, EE, variable=x.get_variable("qdot"))
    np.testing.assert_allclose(t.get_A()[:, :7], model.frame_jacobian(EE), atol=1e-14)
    np.testing.assert_array_equal(t.get_A()[:, 7:], np.zeros((6, 2)))


# ------------------------------------------------------------------------- CoM, Postural, ...


def test_com_a_and_b_vs_finite_differences(model: wbc.Model) -> None:
    t = tv.CoM(model)
    np.testing.assert_allclose(t.get_A(), model.com_jacobian(), atol=1e-14)
    np.testing.assert_allclose(t.get_A(), fd(model, model.com, Q1), atol=1e-8)
    np.testing.assert_allclose(t.get_actual_position(), model.com(), atol=1e-15)
    ref, vel = model.com() + [0.02, 0.0, -0.01], np.array([0.1, 0.2, 0.3])
    t.set_lambda(4.0)
    t.set_reference(ref, vel)
    t.update()
    np.testing.assert_allclose(t.get_reference(), ref)
    np.testing.assert_allclose(t.get_error(), ref - model.com(), atol=1e-15)
    np.testing.assert_allclose(t.get_b(), 4.0 * (ref - model.com()) + vel, atol=1e-14)


def test_postural_b_is_lambda_times_the_error(model: wbc.Model) -> None:
    t = tv.Postural(model)
    np.testing.assert_array_equal(t.get_A(), np.eye(7))
    np.testing.assert_allclose(t.get_reference(), Q1)
    t.set_lambda(5.0)
    t.set_reference(Q0)
    t.update()
    np.testing.assert_allclose(t.get_b(), 5.0 * (Q0 - Q1), atol=1e-14)
    np.testing.assert_allclose(t.get_error(), Q0 - Q1, atol=1e-15)
    ff = np.linspace(-1, 1, 7)
    t.set_reference(Q0, ff)
    t.update()
    np.testing.assert_allclose(t.get_b(), 5.0 * (Q0 - Q1) + ff, atol=1e-14)


def test_gaze_a_vs_finite_differences_of_its_error(model: wbc.Model) -> None:
    t = tv.Gaze("gaze", model, EE, axis=[0, 0, 1])
    np.testing.assert_allclose(t.get_error(), np.zeros(2), atol=1e-12)
    np.testing.assert_allclose(t.axis, [0, 0, 1])
    target = model.frame_pose(EE)[0] + [0.3, 0.2, -0.4]
    t.set_reference(target)
    t.set_lambda(2.0)
    np.testing.assert_allclose(t.get_reference(), target)

    def err() -> Array:
        t.update()
        return t.get_error()

    a = fd(model, err, Q1)
    t.update()
    np.testing.assert_allclose(t.get_A(), a, atol=1e-7)
    np.testing.assert_allclose(t.get_b(), -2.0 * t.get_error(), atol=1e-14)
    assert np.linalg.norm(t.get_error()) > 0.1


def test_angular_momentum_rows_are_the_centroidal_matrix(model: wbc.Model) -> None:
    t = tv.AngularMomentum(model)
    np.testing.assert_allclose(t.get_A(), model.centroidal_momentum_matrix()[3:], atol=1e-14)
    t.set_reference([0.1, 0.2, 0.3])
    t.update()
    np.testing.assert_array_equal(t.get_b(), [0.1, 0.2, 0.3])
    np.testing.assert_array_equal(t.get_reference(), [0.1, 0.2, 0.3])


def test_minimum_effort_gradient_vs_finite_differences(model: wbc.Model) -> None:
    t = tv.MinimumEffort(model)
    w = 1.0 / model.effort_max**2

    def effort() -> float:
        return float(np.sum(w * model.gravity_forces() ** 2))

    grad = fd(model, effort, Q1, h=1e-5)[0]
    t.set_lambda(0.5)
    t.update()
    assert t.get_effort() == pytest.approx(effort(), rel=1e-12)
    np.testing.assert_allclose(t.get_gradient(), grad, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(t.get_b(), -0.5 * grad, rtol=1e-6, atol=1e-9)
    np.testing.assert_array_equal(t.get_A(), np.eye(7))


def test_manipulability_gradient_vs_finite_differences(model: wbc.Model) -> None:
    t = tv.Manipulability(model, EE)

    def w() -> float:
        j = model.frame_jacobian(EE)
        return float(np.sqrt(np.linalg.det(j @ j.T)))

    grad = fd(model, w, Q1, h=1e-5)[0]
    t.update()
    assert t.get_manipulability() == pytest.approx(w(), rel=1e-10)
    np.testing.assert_allclose(t.get_gradient(), grad, rtol=1e-5, atol=1e-9)
    np.testing.assert_allclose(t.get_b(), grad, rtol=1e-5, atol=1e-9)
    assert t.frame == EE


# -------------------------------------------------------------------------------- constraints


def test_joint_and_velocity_limits_are_bounds(model: wbc.Model) -> None:
    jl = cv.JointLimits(model, 0.01)
    assert jl.is_bound()
    np.testing.assert_allclose(jl.get_lower_bound(), (model.q_min - Q1) / 0.01)
    np.testing.assert_allclose(jl.get_upper_bound(), (model.q_max - Q1) / 0.01)
    jl.set_gain(0.5)
    jl.set_dt(0.02)
    jl.update()
    np.testing.assert_allclose(jl.get_upper_bound(), 0.5 * (model.q_max - Q1) / 0.02)
    lo, hi = model.q_min + 0.1, model.q_max - 0.1
    narrow = cv.JointLimits(model, 0.01, q_min=lo, q_max=hi)
    np.testing.assert_allclose(narrow.q_min, lo)
    np.testing.assert_allclose(narrow.get_lower_bound(), (lo - Q1) / 0.01)
    only_max = cv.JointLimits(model, 0.01, q_max=hi)
    np.testing.assert_allclose(only_max.q_min, model.q_min)

    vl = cv.VelocityLimits(model, 0.01)
    assert vl.is_bound() and vl.dt == 0.01
    np.testing.assert_allclose(vl.get_upper_bound(), model.v_max)
    np.testing.assert_allclose(vl.get_lower_bound(), -model.v_max)
    vl = cv.VelocityLimits(model, v_max=1.5)
    np.testing.assert_allclose(vl.v_max, np.full(7, 1.5))
    vl.scale_limits(0.5)
    vl.update()
    np.testing.assert_allclose(vl.get_upper_bound(), np.full(7, 0.75))
    vl.set_limits(np.arange(7.0))
    np.testing.assert_allclose(vl.v_max, np.arange(7.0))


def test_cartesian_position_rows(model: wbc.Model) -> None:
    a = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -2.0]])
    p = model.frame_pose(EE)[0]
    b = np.array([p[0] + 0.05, -2.0 * (p[2] - 0.1)])
    c = cv.CartesianPosition(model, EE, a, b, 0.01)
    assert not c.is_bound() and c.frame == EE
    np.testing.assert_allclose(c.get_C(), a @ model.frame_jacobian(EE)[:3], atol=1e-14)
    np.testing.assert_allclose(c.get_upper_bound(), (b - a @ p) / 0.01, atol=1e-12)
    assert np.all(np.isneginf(c.get_lower_bound()))
    np.testing.assert_allclose(c.get_slack(), b - a @ p, atol=1e-14)
    c.set_offset([0.0, 0.0, 0.1])
    c.update()
    r = model.frame_pose(EE)[1]
    np.testing.assert_allclose(c.get_slack(), b - a @ (p + r @ [0.0, 0.0, 0.1]), atol=1e-14)


def test_collision_avoidance_distance_and_rows(model: wbc.Model) -> None:
    ca = cv.CollisionAvoidance(model, influence_distance=0.2, safety_distance=0.02, gain=0.5)
    ca.add_link_capsule("hand", "panda_hand", [0, 0, 0], [0, 0, 0.1], 0.04)
    p, r = model.frame_pose("panda_hand")
    centre = p + r @ [0.0, 0.0, 0.05] + r @ [0.15, 0.0, 0.0]
    ca.add_sphere("ball", centre, 0.03)
    ca.add_box("table", (np.array([0.0, 0.0, -0.5]), np.eye(3)), [1.0, 1.0, 0.05])
    ca.add_capsule("pole", [2.0, 0.0, 0.0], [2.0, 0.0, 1.0], 0.05)
    ca.add_pair("hand", "ball")
    ca.add_pair("hand", "table")
    ca.add_pair("hand", "pole")
    assert ca.get_pairs() == [("hand", "ball"), ("hand", "table"), ("hand", "pole")]
    assert ca.get_parameters() == {
        "influence_distance": 0.2,
        "safety_distance": 0.02,
        "gain": 0.5,
    }
    d = ca.get_distances()
    assert d[0] == pytest.approx(0.15 - 0.04 - 0.03, abs=1e-12)
    assert ca.get_C().shape == (3, 7)
    on_a, on_b, dist, normal = ca.get_closest_points(0)
    # the points are on the shapes' cores (segment, sphere centre): radii 0.04 + 0.03 apart
    assert dist == pytest.approx(d[0])
    assert np.linalg.norm(on_a - on_b) == pytest.approx(dist + 0.07)
    np.testing.assert_allclose(on_b, centre, atol=1e-12)
    np.testing.assert_allclose(normal, -r[:, 0], atol=1e-12)
    # row 0: d(distance)/dq, bound -gain (d - ds) / (di - ds); far pairs are inactive
    grad = fd(model, lambda: ca.get_closest_points(0)[2], Q1)
    ca.update()
    np.testing.assert_allclose(ca.get_C()[0], grad[0], atol=1e-7)
    assert ca.get_lower_bound()[0] == pytest.approx(-0.5 * (d[0] - 0.02) / 0.18)
    assert np.isneginf(ca.get_lower_bound()[2]) and np.all(ca.get_C()[2] == 0.0)
    # obstacles move at any time; pairs only before the constraint is used
    ca.set_obstacle_pose("ball", (centre + [0.05, 0.0, 0.0], np.eye(3)))
    ca.set_parameters(gain=1.0)
    ca.update()
    assert ca.get_distances()[0] > d[0]
    _ = tv.Postural(model) << ca
    with pytest.raises(wbc.WbcError, match="pairs cannot be added once"):
        ca.add_pair("hand", "pole")
    with pytest.raises(wbc.WbcError, match="unknown obstacle 'nope'"):
        ca.set_obstacle_pose("nope", np.eye(4))


# ---------------------------------------------------------------------------------- algebra


def test_operator_algebra_on_real_tasks(model: wbc.Model) -> None:
    com, ee, post = tv.CoM(model), tv.Cartesian("ee", model, EE), tv.Postural(model)
    s = 0.1 * com + 0.1 * (ee % [3, 4, 5])
    np.testing.assert_allclose(s.get_A(), np.vstack([com.get_A(), ee.get_A()[3:]]))
    np.testing.assert_allclose(s.get_weight(), 0.1 * np.eye(6))
    stack = (s / post) << cv.JointLimits(model, 0.01) << cv.VelocityLimits(model)
    assert stack.get_task("ee") is ee
    assert stack.get_task("CoM") is com
    assert stack.get_task("Postural") is post
    assert isinstance(stack.get_task("ee"), tv.Cartesian)

    # the stack re-reads the model object after set_state
    model.set_state(Q0, np.zeros(7))
    stack.update()
    np.testing.assert_allclose(ee.get_A(), model.frame_jacobian(EE), atol=1e-14)
    np.testing.assert_allclose(s.get_A()[:3], model.com_jacobian(), atol=1e-14)

    # one solve moves the CoM and the hand orientation towards their references
    ee.set_reference((model.frame_pose(EE)[0], rot_x(0.1) @ model.frame_pose(EE)[1]))
    com.set_reference(model.com() + [0.01, 0.0, 0.0])
    stack.update()
    x = wbc.iHQP(stack).solve()
    assert s.get_b() @ (s.get_A() @ x) > 0.0


def test_tasks_of_different_models_do_not_mix(model: wbc.Model) -> None:
    other = wbc.Model.from_urdf_string(wbc.robots.urdf_text("panda"), locked_joints=FINGERS)
    with pytest.raises(wbc.WbcError, match=r"same wbc\.Model object"):
        _ = tv.CoM(model) + tv.CoM(other)


# -------------------------------------------------------------------------------- bad input


def test_bad_input_raises_wbc_errors(model: wbc.Model) -> None:
    ee = tv.Cartesian("ee", model, EE)
    with pytest.raises(
        wbc.WbcError,
        match="unknown frame `panda_hand_tpc`; closest frames: panda_hand_tcp",
    ):
        tv.Cartesian("x", model, "panda_hand_tpc")
    with pytest.raises(wbc.WbcError, match="closest frames: panda_link1"):
        tv.Cartesian("x", model, EE, base_link="panda_lnk1")
    with pytest.raises(wbc.WbcError, match="unknown frame"):
        tv.Manipulability(model, "nope")
    with pytest.raises(wbc.WbcError, match="unknown frame"):
        cv.CartesianPosition(model, "nope", np.eye(3), np.ones(3), 0.01)
    with pytest.raises(wbc.WbcError, match="variable of task 'x' has size 6, expected 7"):
        tv.Cartesian("x", model, EE, variable=wbc.AffineHelper.identity(6))
    with pytest.raises(wbc.WbcError, match="variable of task 'CoM' has size 8"):
        tv.CoM(model, variable=wbc.AffineHelper.identity(8))
    with pytest.raises(wbc.WbcError, match="variable of constraint 'JointLimits'"):
        cv.JointLimits(model, 0.01, variable=wbc.AffineHelper.identity(3))
    # weights
    for bad in [-1.0, 0.0, float("nan")]:
        with pytest.raises(wbc.WbcError, match="weight"):
            ee.set_weight(bad)
    with pytest.raises(wbc.WbcError, match="finite and > 0"):
        _ = -2.0 * ee
    with pytest.raises(wbc.WbcError, match="not finite"):
        ee.set_weight(np.diag([1.0, 1.0, np.nan, 1.0, 1.0, 1.0]))
    with pytest.raises(wbc.WbcError, match="shape 3x3, expected 6x6"):
        ee.set_weight(np.eye(3))
    with pytest.raises(wbc.WbcError, match="lambda"):
        ee.set_lambda(float("nan"))
    with pytest.raises(wbc.WbcError, match="lambda"):
        ee.set_lambda(-1.0)
    # references
    p, r = model.frame_pose(EE)
    with pytest.raises(wbc.WbcError, match=r"Cartesian reference position\[1\] is not finite"):
        ee.set_reference((np.array([0.0, np.nan, 0.0]), r))
    with pytest.raises(wbc.WbcError, match=r"Cartesian reference rotation.*not finite"):
        ee.set_reference((p, np.full((3, 3), np.nan)))
    with pytest.raises(wbc.WbcError, match="not a rotation matrix"):
        ee.set_reference((p, 2.0 * r))
    with pytest.raises(wbc.WbcError, match="position must have 3 entries, got 2"):
        ee.set_reference((p[:2], r))
    with pytest.raises(wbc.WbcError, match="4x4"):
        ee.set_reference(np.eye(3))
    with pytest.raises(wbc.WbcError, match=r"last row .* must be \[0, 0, 0, 1\]"):
        ee.set_reference(2.0 * np.eye(4))
    with pytest.raises(wbc.WbcError, match="twist must have 6 entries, got 5"):
        ee.set_reference((p, r), np.zeros(5))
    with pytest.raises(wbc.WbcError, match=r"twist.*not finite"):
        ee.set_reference((p, r), [0, 0, 0, 0, 0, np.inf])
    post = tv.Postural(model)
    with pytest.raises(wbc.WbcError, match="Postural reference has size 5, expected 7"):
        post.set_reference(np.zeros(5))
    with pytest.raises(wbc.WbcError, match=r"Postural reference\[2\] is not finite"):
        post.set_reference([0, 0, np.nan, 0, 0, 0, 0])
    with pytest.raises(wbc.WbcError, match="must be an array of numbers"):
        post.set_reference("abc")
    with pytest.raises(wbc.WbcError, match="CoM reference must have 3 entries, got 2"):
        tv.CoM(model).set_reference([0.0, 1.0])
    with pytest.raises(wbc.WbcError, match=r"CoM reference.*not finite"):
        tv.CoM(model).set_reference([0.0, np.nan, 1.0])
    with pytest.raises(wbc.WbcError, match="Gaze axis must be a non-zero vector"):
        tv.Gaze("g", model, EE, axis=[0, 0, 0])
    with pytest.raises(wbc.WbcError, match=r"active joints mask .* has size 3, expected 7"):
        ee.set_active_joints_mask([True, False, True])
    # constraints
    with pytest.raises(wbc.WbcError, match="dt must be finite and > 0"):
        cv.JointLimits(model, -0.01)
    with pytest.raises(wbc.WbcError, match=r"lower limit .* > upper limit"):
        cv.JointLimits(model, 0.01, q_min=model.q_max, q_max=model.q_min)
    with pytest.raises(wbc.WbcError, match="upper limits has size 3"):
        cv.JointLimits(model, 0.01, q_max=np.ones(3))
    with pytest.raises(wbc.WbcError, match="gain must be in"):
        cv.JointLimits(model, 0.01).set_gain(1.5)
    with pytest.raises(wbc.WbcError, match="must be >= 0"):
        cv.VelocityLimits(model, v_max=-1.0)
    with pytest.raises(wbc.WbcError, match="dt must be finite"):
        cv.VelocityLimits(model, float("nan"))
    with pytest.raises(wbc.WbcError, match=r"normal 0 .* must be a non-zero vector"):
        cv.CartesianPosition(model, EE, np.zeros((1, 3)), np.ones(1), 0.01)
    with pytest.raises(wbc.WbcError, match="half-spaces"):
        cv.CartesianPosition(model, EE, np.eye(2), np.ones(2), 0.01)
    ca = cv.CollisionAvoidance(model)
    with pytest.raises(wbc.WbcError, match="safety distance < influence distance"):
        cv.CollisionAvoidance(model, influence_distance=0.01, safety_distance=0.1)
    with pytest.raises(wbc.WbcError, match="unknown frame"):
        ca.add_link_capsule("h", "panda_hnd", [0, 0, 0], [0, 0, 1], 0.1)
    ca.add_link_capsule("h", "panda_hand", [0, 0, 0], [0, 0, 0.1], 0.04)
    with pytest.raises(wbc.WbcError, match="already used"):
        ca.add_sphere("h", [0, 0, 0], 0.1)
    with pytest.raises(wbc.WbcError, match="must be >= 0"):
        ca.add_sphere("s", [0, 0, 0], -0.1)
    with pytest.raises(wbc.WbcError, match="unknown link capsule 'x'; known: h"):
        ca.add_pair("x", "h")
    with pytest.raises(wbc.WbcError, match="unknown obstacle 'nothing'"):
        ca.add_pair("h", "nothing")
    with pytest.raises(wbc.WbcError, match="capsule with itself"):
        ca.add_pair("h", "h")
    assert ca.get_pairs() == [] and ca.get_C().shape == (0, 7)
    with pytest.raises(wbc.WbcError, match="pair 0 does not exist"):
        ca.get_closest_points(0)
    # a constraint on the wrong x
    with pytest.raises(wbc.WbcError, match="acts on an x of size 7, task 'g' on 3"):
        _ = wbc.tasks.GenericTask("g", np.eye(3), np.zeros(3)) << cv.VelocityLimits(model)
