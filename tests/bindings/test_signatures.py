"""The one signature rule of the task and constraint constructors:
``Class(model, required..., optional..., variable=None, ..., name=None)``, OpenSoT's positional
order (name first) accepted too, and a wrong argument named in the error."""

from __future__ import annotations

import inspect

import numpy as np
import pytest

import wbc
from wbc.constraints import Bounds, GenericConstraint
from wbc.constraints import acceleration as ca
from wbc.constraints import force as cf
from wbc.tasks import GenericTask
from wbc.tasks import acceleration as ta
from wbc.tasks import velocity as tv

EE = "panda_hand"
FOOT = "FL_foot"


@pytest.fixture(scope="module")
def panda() -> wbc.Model:
    model = wbc.Model.from_urdf_string(wbc.robots.urdf_text("panda"))
    model.set_state(model.neutral_configuration(), np.zeros(model.nv))
    return model


@pytest.fixture(scope="module")
def go2() -> wbc.Model:
    model = wbc.Model.from_urdf_string(wbc.robots.urdf_text("go2"), floating_base=True)
    model.set_state(model.neutral_configuration(), np.zeros(model.nv))
    return model


def rows(obj: wbc.Task | wbc.Constraint) -> list[np.ndarray]:
    if isinstance(obj, wbc.Task):
        return [obj.get_A(), obj.get_b()]
    return [obj.get_C(), obj.get_lower_bound(), obj.get_upper_bound()]


def same(a: wbc.Task | wbc.Constraint, b: wbc.Task | wbc.Constraint) -> None:
    assert a.name == b.name
    for x, y in zip(rows(a), rows(b), strict=True):
        np.testing.assert_array_equal(x, y)


def test_every_constructor_follows_the_rule() -> None:
    """model first (or the model-free data), variable before name, name last with None."""
    classes = [
        GenericTask, GenericConstraint, Bounds,
        tv.Cartesian, tv.Postural, tv.CoM, tv.Gaze, tv.AngularMomentum, tv.MinimumEffort, tv.Manipulability,
        ta.Cartesian, ta.Postural, ta.CoM, ta.AngularMomentum, ta.Contact,
        wbc.constraints.velocity.JointLimits, wbc.constraints.velocity.VelocityLimits,
        wbc.constraints.velocity.CartesianPosition, wbc.constraints.velocity.CollisionAvoidance,
        ca.JointLimits, ca.VelocityLimits, ca.TorqueLimits, ca.DynamicFeasibility, ca.CollisionAvoidance,
        cf.FrictionCone, cf.CoP, cf.NormalTorque, cf.WrenchLimits,
    ]  # fmt: skip
    model_free = {GenericTask, GenericConstraint, Bounds}
    for cls in classes:
        params = list(inspect.signature(cls).parameters.values())
        names = [p.name for p in params]
        assert names[-1] == "name" and params[-1].default is None, cls
        assert (names[0] == "model") != (cls in model_free), cls
        if "variable" in names:
            assert names.index("variable") < names.index("name")


def test_opensot_order_gives_the_same_object(panda: wbc.Model, go2: wbc.Model) -> None:
    same(tv.Cartesian("ee", panda, EE, "world"), tv.Cartesian(panda, EE, "world", name="ee"))
    same(ta.Cartesian("ee", panda, EE), ta.Cartesian(panda, EE, name="ee"))
    same(tv.Gaze("g", panda, EE, [0, 0, 1]), tv.Gaze(panda, EE, [0, 0, 1], name="g"))
    same(ta.Contact("c", go2, FOOT, None, [0, 0, -0.01]), ta.Contact(go2, FOOT, offset=[0, 0, -0.01], name="c"))
    a, b = np.eye(2), np.ones(2)
    same(GenericTask("t", a, b), GenericTask(a, b, name="t"))
    same(GenericConstraint("c", a, -b, b), GenericConstraint(a, -b, b, name="c"))
    same(Bounds("b", -b, b), Bounds(-b, b, name="b"))
    x = wbc.OptvarHelper({"qddot": go2.nv, "f": 3})
    qddot, f = x.get_variable("qddot"), x.get_variable("f")
    same(cf.FrictionCone("cone", f, go2, 0.5, faces=8), cf.FrictionCone(go2, f, 0.5, faces=8, name="cone"))
    same(cf.WrenchLimits("w", f, go2, 1.0, 10.0), cf.WrenchLimits(go2, f, 1.0, 10.0, name="w"))
    w = wbc.OptvarHelper({"w": 6}).get_variable("w")
    same(cf.CoP("cop", w, go2, FOOT, -0.1, 0.1, -0.05, 0.05), cf.CoP(go2, w, FOOT, -0.1, 0.1, -0.05, 0.05, name="cop"))
    same(cf.NormalTorque("n", w, go2, FOOT, 0.1, 0.05, 0.5), cf.NormalTorque(go2, w, FOOT, 0.1, 0.05, 0.5, name="n"))
    same(
        ca.DynamicFeasibility("dyn", go2, qddot, [f], [FOOT]),
        ca.DynamicFeasibility(go2, qddot, [f], [FOOT], name="dyn"),
    )


def test_default_names(panda: wbc.Model, go2: wbc.Model) -> None:
    assert tv.Cartesian(panda, EE).name == f"Cartesian_{EE}"
    assert ta.Contact(go2, FOOT).name == f"Contact_{FOOT}"
    assert tv.Gaze(panda, EE).name == f"Gaze_{EE}"
    assert tv.Postural(panda).name == "Postural"
    assert GenericTask(np.eye(2), np.zeros(2)).name == "GenericTask"
    assert ca.JointLimits(panda, 0.01).name == "JointLimits"
    f = wbc.OptvarHelper({"f": 3}).get_variable("f")
    assert cf.FrictionCone(go2, f, 0.5).name == "FrictionCone"


def test_a_wrong_argument_is_named(panda: wbc.Model) -> None:
    f = wbc.OptvarHelper({"f": 3}).get_variable("f")
    with pytest.raises(TypeError, match=r"FrictionCone\(\): argument 'variable' cannot be a float"):
        cf.FrictionCone(panda, 0.5, f)  # variable and mu swapped
    with pytest.raises(TypeError, match=r"argument 'model' must be a wbc\.Model.*OpenSoT's order"):
        cf.FrictionCone("cone", panda, f, 0.5)  # OpenSoT order with model and variable swapped
    with pytest.raises(TypeError, match="argument 'distal_link' cannot be a"):
        tv.Cartesian(panda, 3)
    with pytest.raises(TypeError, match="unexpected keyword argument 'base'"):
        tv.Cartesian(panda, EE, base="world")
    with pytest.raises(TypeError, match="missing the required argument 'dt'"):
        ca.JointLimits(panda)
    with pytest.raises(TypeError, match="multiple values for argument 'name'"):
        tv.Cartesian("ee", panda, EE, name="other")
    with pytest.raises(TypeError, match="at most 5 positional arguments"):
        tv.Cartesian(panda, EE, "world", None, "ee", "extra")


def test_autostack_from_a_task() -> None:
    top = GenericTask(np.eye(2, 3), np.array([1.0, -1.0]))
    low = GenericTask(np.eye(3), np.full(3, 5.0))
    stack = wbc.AutoStack(top) / low
    assert len(stack) == 2 and stack.levels[0] is top
    np.testing.assert_allclose(wbc.iHQP(stack).solve(), wbc.iHQP(top / low).solve(), atol=0)
    with pytest.raises(TypeError, match=r"AutoStack\(task\): task must be a wbc\.Task"):
        wbc.AutoStack(3)
