"""The stack algebra and the hierarchical solvers from Python, checked against numpy."""

import numpy as np
import pytest

import wbc
from wbc.constraints import Bounds, GenericConstraint
from wbc.tasks import GenericTask

RNG = np.random.default_rng(0)


def generic(name: str, rows: int, n: int = 4) -> GenericTask:
    return GenericTask(name, RNG.standard_normal((rows, n)), RNG.standard_normal(rows))


def test_sum_stacks_rows_and_block_diagonal_weights() -> None:
    a, b = generic("a", 2), generic("b", 3)
    b.set_weight(2.0)
    s = a + b
    np.testing.assert_array_equal(s.get_A(), np.vstack([a.get_A(), b.get_A()]))
    np.testing.assert_array_equal(s.get_b(), np.concatenate([a.get_b(), b.get_b()]))
    np.testing.assert_array_equal(s.get_weight(), np.diag([1.0, 1.0, 2.0, 2.0, 2.0]))
    assert s.name == "a+b"


def test_scalar_weight_scales_and_returns_the_task() -> None:
    a = generic("a", 2)
    same = 0.1 * a
    assert same is a
    np.testing.assert_allclose(a.get_weight(), 0.1 * np.eye(2))
    with pytest.raises(wbc.WbcError, match="finite and > 0"):
        _ = -1.0 * a
    with pytest.raises(wbc.WbcError, match="not positive definite"):
        a.set_weight(np.array([[1.0, 2.0], [2.0, 1.0]]))


def test_sub_task_selects_rows_in_any_order() -> None:
    t = generic("t", 6)
    s1, s2 = t % [4, 0, 2], t % [2, 4, 0]
    np.testing.assert_array_equal(s1.get_A(), t.get_A()[[0, 2, 4]])
    np.testing.assert_array_equal(s1.get_A(), s2.get_A())
    with pytest.raises(wbc.WbcError, match="out of range"):
        _ = t % [6]


def test_hard_priority_and_get_task_return_the_objects() -> None:
    a, b, c = generic("a", 2), generic("b", 2), generic("c", 2)
    stack = (a + b) / c
    assert len(stack) == 2
    assert stack.get_task("c") is c
    assert stack.get_task("a") is a
    with pytest.raises(wbc.WbcError, match="unknown task 'nope'"):
        stack.get_task("nope")


def test_ihqp_keeps_the_first_level_optimal() -> None:
    n = 4
    top = GenericTask("top", np.eye(2, n), np.array([1.0, -1.0]))
    low = GenericTask("low", np.eye(n), np.full(n, 5.0))
    stack = (top / low) << Bounds("box", -2 * np.ones(n), 2 * np.ones(n))
    solver = wbc.iHQP(stack)
    stack.update()
    x = solver.solve()
    assert solver.status == "optimal"
    np.testing.assert_allclose(x, [1.0, -1.0, 2.0, 2.0], atol=1e-7)


def test_ihqp_reports_infeasible_levels() -> None:
    n = 2
    t = GenericTask("t", np.eye(n), np.zeros(n))
    row = np.ones((1, n))
    c1 = GenericConstraint("c1", row, [1.0], [2.0])
    c2 = GenericConstraint("c2", row, [-2.0], [-1.0])
    stack = (t / GenericTask("u", np.eye(n), np.zeros(n))) << c1 << c2
    solver = wbc.iHQP(stack)
    with pytest.raises(wbc.SolverError, match="level 0"):
        solver.solve()
    assert solver.level_status[0] == "infeasible"


def test_relaxable_constraints_are_relaxed_only_when_the_level_is_infeasible() -> None:
    n = 2
    t = GenericTask("t", np.eye(n), np.ones(n))
    box = Bounds("box", -np.ones(n), np.ones(n))
    want = GenericConstraint("want", np.ones((1, n)), [3.0], [np.inf])  # the box gives at most 2
    assert not want.is_relaxable()
    want.set_relaxable()
    assert want.is_relaxable()
    solver = wbc.iHQP(t << box << want)
    x = solver.solve()
    assert solver.level_status == ["optimal"]
    assert solver.relaxation == pytest.approx([1.0], abs=1e-6)
    np.testing.assert_allclose(x, [1.0, 1.0], atol=1e-6)
    # within reach: not relaxed, the row holds
    reachable = GenericConstraint("reachable", np.ones((1, n)), [1.5], [np.inf])
    reachable.set_relaxable(True)
    solver = wbc.iHQP(GenericTask("u", np.eye(n), np.zeros(n)) << box << reachable)
    x = solver.solve()
    assert solver.relaxation == [0.0]
    assert x.sum() == pytest.approx(1.5, abs=1e-7)
    # hard again: infeasible
    want.set_relaxable(False)
    with pytest.raises(wbc.SolverError, match="level 0"):
        wbc.iHQP(t << box << want).solve()
    with pytest.raises(wbc.WbcError, match=r"'box'.*bound"):
        box.set_relaxable()


def test_ehqp_matches_least_squares_in_null_space() -> None:
    n = 4
    a1, b1 = RNG.standard_normal((2, n)), RNG.standard_normal(2)
    a2, b2 = RNG.standard_normal((3, n)), RNG.standard_normal(3)
    stack = GenericTask("one", a1, b1) / GenericTask("two", a2, b2)
    x = wbc.eHQP(stack).solve()
    x1 = np.linalg.pinv(a1) @ b1
    null = np.eye(n) - np.linalg.pinv(a1) @ a1
    expected = x1 + null @ np.linalg.pinv(a2 @ null) @ (b2 - a2 @ x1)
    np.testing.assert_allclose(x, expected, atol=1e-10)


def test_optvar_and_affine_helpers() -> None:
    vars_ = wbc.OptvarHelper([("qddot", 3), ("f", 2)])
    f = vars_.get_variable("f")
    x = np.arange(5.0)
    np.testing.assert_array_equal(f.get_value(x), [3.0, 4.0])
    both = vars_.get_variable("qddot") / f
    np.testing.assert_array_equal(both.get_value(x), x)
    np.testing.assert_array_equal((2.0 * f).get_value(x), [6.0, 8.0])
    with pytest.raises(wbc.WbcError, match="unknown variable 'g'"):
        vars_.get_variable("g")
    task = GenericTask("f", np.eye(2), np.ones(2), variable=f)
    np.testing.assert_array_equal(task.get_A(), np.hstack([np.zeros((2, 3)), np.eye(2)]))


def test_bad_input_names_the_problem() -> None:
    with pytest.raises(wbc.WbcError, match=r"b.*not finite"):
        GenericTask("t", np.eye(2), [np.nan, 0.0])
    with pytest.raises(wbc.WbcError, match="lower bound 1 > upper bound 0"):
        Bounds("b", [1.0], [0.0])
    with pytest.raises(wbc.WbcError, match="variable of task"):
        GenericTask("t", np.eye(2), np.zeros(2), variable=wbc.AffineHelper.identity(3))
    with pytest.raises(wbc.WbcError, match="unknown QP back-end"):
        wbc.iHQP(generic("a", 2), backend="nope")
