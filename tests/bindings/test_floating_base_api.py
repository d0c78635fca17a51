"""The floating-base Python API: acceleration Contact and AngularMomentum tasks, the force
constraints, exact cones with Clarabel and their refusal by active_set, and bad input."""

from __future__ import annotations

import numpy as np
import pytest

import wbc
from wbc import robots
from wbc.constraints import acceleration as ca
from wbc.constraints.force import CoP, FrictionCone, NormalTorque, WrenchLimits
from wbc.tasks import acceleration as ta

FEET = ("FL_foot", "FR_foot", "RL_foot", "RR_foot")


@pytest.fixture
def go2() -> wbc.Model:
    model = wbc.Model.from_urdf_string(robots.urdf_text("go2"), floating_base=True)
    rng = np.random.default_rng(1)
    q = model.neutral_configuration()
    q[7:] = rng.uniform(-0.5, 0.5, len(model.joint_names))
    model.set_state(q, rng.normal(size=model.nv))
    return model


def test_dynamic_feasibility_is_one_class_in_both_modules() -> None:
    assert ta.DynamicFeasibility is ca.DynamicFeasibility
    assert issubclass(ta.DynamicFeasibility, wbc.Constraint)


def test_angular_momentum_rows_are_the_centroidal_matrix(go2: wbc.Model) -> None:
    task = ta.AngularMomentum(go2)
    assert np.allclose(task.get_A(), go2.centroidal_momentum_matrix()[3:], atol=1e-12)
    assert np.allclose(task.get_momentum(), go2.centroidal_momentum()[3:], atol=1e-12)
    assert np.allclose(task.get_kd(), 10.0 * np.eye(3))
    b0 = task.get_b()
    task.set_reference([0.1, 0.2, 0.3], rate=[1.0, 0.0, 0.0])
    task.update()
    expected = b0 + np.array([1.0, 0.0, 0.0]) + 10.0 * np.array([0.1, 0.2, 0.3])
    assert np.allclose(task.get_b(), expected, atol=1e-10)
    assert np.allclose(task.get_reference(), [0.1, 0.2, 0.3])
    with pytest.raises(wbc.WbcError, match="3 entries"):
        task.set_reference([1.0, 2.0])


def test_contact_rows_are_the_point_jacobian(go2: wbc.Model) -> None:
    point = ta.Contact("c", go2, "FL_calf", offset=[0.0, 0.0, -0.2])
    assert point.get_A().shape == (3, go2.nv) and point.frame == "FL_calf"
    _, rot = go2.frame_pose("FL_calf")
    j = go2.frame_jacobian("FL_calf")
    arm = rot @ np.array([0.0, 0.0, -0.2])
    skew = np.array([[0, -arm[2], arm[1]], [arm[2], 0, -arm[0]], [-arm[1], arm[0], 0]])
    assert np.allclose(point.get_A(), j[:3] - skew @ j[3:], atol=1e-12)
    surface = ta.Contact("s", go2, "FL_foot", surface=True)
    assert np.allclose(surface.get_A(), go2.frame_jacobian("FL_foot"), atol=1e-12)
    assert np.allclose(surface.get_b(), -go2.frame_jdot_v("FL_foot"), atol=1e-12)
    assert np.allclose(surface.get_velocity(), go2.frame_velocity("FL_foot"), atol=1e-12)
    surface.set_kd(5.0)
    surface.update()
    assert np.allclose(surface.get_b(), -go2.frame_jdot_v("FL_foot") - 5.0 * go2.frame_velocity("FL_foot"))
    surface.reset_reference()
    with pytest.raises(wbc.WbcError, match="FL_fot"):
        ta.Contact("c", go2, "FL_fot")
    with pytest.raises(wbc.WbcError, match="3 entries"):
        ta.Contact("c", go2, "FL_foot", offset=[0.0, 1.0])


def test_force_constraints_rows_and_errors(go2: wbc.Model) -> None:
    variables = wbc.OptvarHelper({"qddot": go2.nv, "f": 3, "w": 6})
    f, w = variables.get_variable("f"), variables.get_variable("w")
    cone = FrictionCone("cone", f, go2, 0.5, normal=[0, 0, 2], faces=6)
    assert cone.get_C().shape == (6, variables.size) and cone.mu == 0.5 and not cone.exact
    assert FrictionCone("cone", w, go2, 0.5, exact=True).get_C().shape == (0, variables.size)
    cop = CoP("cop", w, go2, "FL_foot", -0.1, 0.1, -0.05, 0.05)
    assert cop.get_C().shape == (4, variables.size)
    torque = NormalTorque("nt", w, go2, "FL_foot", 0.1, 0.05, 0.5)
    assert torque.get_C().shape == (8, variables.size)
    limits = WrenchLimits("lim", f, go2, f_min=2.0, f_max=100.0)
    assert limits.get_lower_bound()[0] == 2.0 and limits.get_upper_bound()[0] == 100.0
    limits.set_released(True)
    limits.update()
    assert limits.released
    assert np.array_equal(limits.get_C()[:, go2.nv : go2.nv + 3], np.eye(3))
    assert np.all(limits.get_lower_bound() == 0.0) and np.all(limits.get_upper_bound() == 0.0)
    with pytest.raises(wbc.WbcError, match="friction coefficient"):
        FrictionCone("cone", f, go2, 0.0)
    with pytest.raises(wbc.WbcError, match="at least 3"):
        FrictionCone("cone", f, go2, 0.5, faces=2)
    with pytest.raises(wbc.WbcError, match="normal"):
        FrictionCone("cone", f, go2, 0.5, normal=[0, 0, 0])
    with pytest.raises(wbc.WbcError, match="size 3, expected 6"):
        CoP("cop", f, go2, "FL_foot", -0.1, 0.1, -0.05, 0.05)
    with pytest.raises(wbc.WbcError, match="x_min"):
        CoP("cop", w, go2, "FL_foot", 0.1, -0.1, -0.05, 0.05)
    with pytest.raises(wbc.WbcError, match="half-length"):
        NormalTorque("nt", w, go2, "FL_foot", 0.0, 0.05, 0.5)
    with pytest.raises(wbc.WbcError, match="f_min"):
        WrenchLimits("lim", f, go2, f_min=10.0, f_max=1.0)


def standing_stack(model: wbc.Model, exact: bool) -> tuple[wbc.AutoStack, list[wbc.AffineHelper]]:
    variables = wbc.OptvarHelper({"qddot": model.nv, **{foot: 3 for foot in FEET}})
    qddot = variables.get_variable("qddot")
    forces = [variables.get_variable(foot) for foot in FEET]
    level = ta.Cartesian("base", model, "base", "world", qddot)
    for foot in FEET:
        level = level + 10.0 * ta.Contact(foot, model, foot, qddot)
    stack = (level / ta.Postural(model, qddot)) << ta.DynamicFeasibility("dyn", model, qddot, forces, list(FEET))
    for i, force in enumerate(forces):
        stack = stack << FrictionCone(f"cone{i}", force, model, 0.3, exact=exact)
    return stack << ca.TorqueLimits(model, qddot, forces=forces, contacts=list(FEET)), forces


def test_exact_cones_need_clarabel() -> None:
    model = wbc.Model.from_urdf_string(robots.urdf_text("go2"), floating_base=True)
    q = model.neutral_configuration()
    q[7:] = np.tile([0.0, 0.9, -1.8], 4)
    model.set_state(q, np.zeros(model.nv))
    stack, forces = standing_stack(model, exact=True)
    stack.update()
    with pytest.raises(wbc.WbcError, match="active_set back-end does not support"):
        wbc.iHQP(stack).solve()
    x = wbc.iHQP(stack, backend="clarabel").solve()
    for force in forces:
        f = force.get_value(x)
        assert f[2] > 0.0 and np.hypot(f[0], f[1]) <= 0.3 * f[2] + 1e-7
    pyramid, forces = standing_stack(model, exact=False)
    pyramid.update()
    y = wbc.iHQP(pyramid).solve()
    total = sum(force.get_value(y) for force in forces)
    assert total[2] == pytest.approx(model.total_mass * 9.81, rel=0.05)
