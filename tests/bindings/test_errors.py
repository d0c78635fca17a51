"""Typed Python errors: each kind of error of the crate raises its own ``wbc.WbcError``
subclass (all ``ValueError``), so that ``except wbc.WbcError`` / ``except ValueError`` keep
catching everything and callers can tell the kinds apart."""

from __future__ import annotations

import numpy as np
import pytest

import wbc
from wbc.constraints import GenericConstraint
from wbc.constraints.acceleration import DynamicFeasibility
from wbc.constraints.force import FrictionCone
from wbc.tasks import GenericTask
from wbc.tasks import velocity as tv

HIERARCHY = {
    wbc.ModelError: wbc.WbcError,
    wbc.UnknownNameError: wbc.WbcError,
    wbc.DimensionError: wbc.WbcError,
    wbc.NotFiniteError: wbc.WbcError,
    wbc.InvalidParameterError: wbc.WbcError,
    wbc.InvalidWeightError: wbc.InvalidParameterError,
    wbc.InvertedBoundsError: wbc.InvalidParameterError,
    wbc.FloatingBaseRequiredError: wbc.WbcError,
    wbc.UnsupportedError: wbc.WbcError,
    wbc.InvalidArgumentError: wbc.WbcError,
    wbc.SolverError: wbc.WbcError,
    wbc.InfeasibleError: wbc.SolverError,
    wbc.IterationLimitError: wbc.SolverError,
    wbc.NumericalFailureError: wbc.SolverError,
}


@pytest.fixture(scope="module")
def panda() -> wbc.Model:
    model = wbc.Model.from_urdf_string(wbc.robots.urdf_text("panda"))
    model.set_state(model.neutral_configuration(), np.zeros(model.nv))
    return model


def raised(call) -> type[BaseException]:  # type: ignore[no-untyped-def]
    with pytest.raises(wbc.WbcError) as info:
        call()
    return type(info.value)


def test_every_class_is_a_wbc_error_and_a_value_error() -> None:
    for cls, base in HIERARCHY.items():
        assert issubclass(cls, base), cls
        assert issubclass(cls, ValueError), cls
    assert issubclass(wbc.WbcError, ValueError)
    # the classes are distinct (one per kind)
    assert len(set(HIERARCHY)) == len(HIERARCHY)


def test_model_errors(panda: wbc.Model) -> None:
    assert raised(lambda: wbc.Model.from_urdf_string("<robot name='r'><link")) is wbc.ModelError
    assert raised(lambda: wbc.Model.from_urdf("/nonexistent/robot.urdf")) is wbc.ModelError
    q = panda.neutral_configuration()
    assert raised(lambda: panda.set_state(q[:3], np.zeros(panda.nv))) is wbc.DimensionError
    assert raised(lambda: panda.set_state(np.full(panda.nq, np.nan), np.zeros(panda.nv))) is wbc.NotFiniteError
    assert raised(lambda: panda.set_armature(-np.ones(len(panda.joint_names)))) is wbc.InvalidParameterError


def test_name_lookups(panda: wbc.Model) -> None:
    assert raised(lambda: panda.frame_pose("no_such_frame")) is wbc.UnknownNameError
    assert raised(lambda: tv.Cartesian(panda, "no_such_frame")) is wbc.UnknownNameError
    urdf = wbc.robots.urdf_text("panda")
    assert raised(lambda: wbc.Model.from_urdf_string(urdf, locked_joints={"nope": 0.0})) is wbc.UnknownNameError
    assert raised(lambda: wbc.OptvarHelper({"qddot": 3}).get_variable("f")) is wbc.UnknownNameError
    assert raised(lambda: wbc.QP(2, 0, backend="nope")) is wbc.UnknownNameError
    stack = wbc.AutoStack(GenericTask(np.eye(2), np.zeros(2)))
    assert raised(lambda: stack.get_task("nope")) is wbc.UnknownNameError


def test_dimensions_and_finiteness(panda: wbc.Model) -> None:
    assert raised(lambda: GenericTask(np.eye(2), np.zeros(3))) is wbc.DimensionError
    assert raised(lambda: GenericTask(np.eye(2), [np.nan, 0.0])) is wbc.NotFiniteError
    assert raised(lambda: tv.CoM(panda).set_reference([0.0, 1.0])) is wbc.DimensionError
    qp = wbc.QP(2, 0)
    assert raised(lambda: qp.solve(np.eye(3), np.zeros(3))) is wbc.DimensionError
    assert raised(lambda: qp.solve(np.eye(2), np.array([np.inf, 0.0]))) is wbc.NotFiniteError


def test_parameters_weights_and_bounds(panda: wbc.Model) -> None:
    f = wbc.OptvarHelper({"f": 3}).get_variable("f")
    assert raised(lambda: FrictionCone(panda, f, -0.5)) is wbc.InvalidParameterError
    assert raised(lambda: GenericTask(np.eye(2), np.zeros(2)).set_weight(-1.0)) is wbc.InvalidWeightError
    qp = wbc.QP(1, 1)
    inverted = lambda: qp.solve(np.eye(1), np.zeros(1), np.eye(1), np.ones(1), -np.ones(1))  # noqa: E731
    assert raised(inverted) is wbc.InvertedBoundsError


def test_floating_base_and_backend_support(panda: wbc.Model) -> None:
    x = wbc.OptvarHelper({"qddot": panda.nv, "f": 3})
    qddot, f = x.get_variable("qddot"), x.get_variable("f")
    dynamics = lambda: DynamicFeasibility(panda, qddot, [f], ["panda_hand"])  # noqa: E731
    assert raised(dynamics) is wbc.FloatingBaseRequiredError
    task = GenericTask(np.eye(3), np.ones(3), f) << FrictionCone(panda, f, 0.5, exact=True)
    assert raised(lambda: wbc.iHQP(task).solve()) is wbc.UnsupportedError


def test_invalid_arguments(panda: wbc.Model) -> None:
    assert raised(lambda: wbc.AffineHelper("abc")) is wbc.InvalidArgumentError
    assert raised(lambda: wbc.OptvarHelper({})) is wbc.InvalidArgumentError
    x = wbc.OptvarHelper({"qddot": panda.nv, "f": 3})
    forces = [x.get_variable("f")]
    bad_contact = lambda: DynamicFeasibility(panda, x.get_variable("qddot"), forces, [42])  # noqa: E731
    assert raised(bad_contact) is wbc.InvalidArgumentError


def test_a_failed_level_raises_the_error_of_its_status() -> None:
    n = 2
    row = np.ones((1, n))
    t = GenericTask(np.eye(n), np.zeros(n))
    stack = (t / GenericTask(np.eye(n), np.zeros(n))) << GenericConstraint(row, [1.0], [2.0])
    stack = stack << GenericConstraint(row, [-2.0], [-1.0])
    solver = wbc.iHQP(stack)
    with pytest.raises(wbc.InfeasibleError, match="level 0") as info:
        solver.solve()
    assert isinstance(info.value, wbc.SolverError)
    assert info.value.level == 0
    assert info.value.status == "infeasible"
    assert solver.level_status[0] == "infeasible"


def test_the_classes_live_in_wbc() -> None:
    """Tracebacks and pickles name them ``wbc.<Class>`` (importable)."""
    import pickle

    for cls in HIERARCHY:
        assert cls.__module__ == "wbc" and getattr(wbc, cls.__name__) is cls
    error = pickle.loads(pickle.dumps(wbc.DimensionError("x has size 2, expected 3")))
    assert type(error) is wbc.DimensionError and str(error) == "x has size 2, expected 3"
