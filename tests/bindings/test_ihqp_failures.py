"""iHQP when a level cannot be solved: ``on_failure`` ("degrade" by default, or "raise"), the
fallback back-end, ``degraded_level`` / ``level_status`` / ``level_fallback``, and
``level_problem`` (the QP a level was handed, solvable again by ``wbc.QP``)."""

from __future__ import annotations

import numpy as np
import pytest

import wbc
from wbc.constraints import Bounds, GenericConstraint
from wbc.tasks import GenericTask


def two_levels(level1_lower: float) -> wbc.AutoStack:
    """Level 0: x -> (0.5, 0.25); level 1: x0 -> 1 under its own x0 + x1 >= level1_lower;
    both in the unit box."""
    top = GenericTask("top", np.eye(2), [0.5, 0.25])
    low = GenericTask("low", [[1.0, 0.0]], [1.0]) << GenericConstraint("sum", [[1.0, 1.0]], [level1_lower], [np.inf])
    return (top / low) << Bounds("box", [-1.0, -1.0], [1.0, 1.0])


def test_a_lower_level_failure_returns_the_levels_above_by_default() -> None:
    solver = wbc.iHQP(two_levels(3.0))
    assert solver.on_failure == "degrade"
    x = solver.solve()
    np.testing.assert_allclose(x, [0.5, 0.25], atol=1e-6)
    assert solver.degraded_level == 1
    assert solver.level_status == ["optimal", "infeasible"]
    assert solver.status == "degraded: level 1 infeasible"
    # the fallback (Clarabel) was asked too, and agreed
    assert solver.level_fallback == [False, True]
    solver.stack.update()
    ok = wbc.iHQP(two_levels(0.0))
    ok.solve()
    assert ok.status == "optimal" and ok.degraded_level is None


def test_raise_keeps_the_exception() -> None:
    solver = wbc.iHQP(two_levels(3.0), on_failure="raise")
    with pytest.raises(wbc.SolverError, match="priority level 1 could not be solved: Infeasible"):
        solver.solve()
    np.testing.assert_allclose(solver.last_solution, [0.5, 0.25], atol=1e-6)
    assert solver.degraded_level is None


def test_bad_options_are_named() -> None:
    with pytest.raises(wbc.WbcError, match="on_failure must be 'degrade' or 'raise', got 'ignore'"):
        wbc.iHQP(two_levels(0.0), on_failure="ignore")
    with pytest.raises(wbc.WbcError, match="unknown"):
        wbc.iHQP(two_levels(0.0), fallback="osqp")


def test_level_problem_is_the_qp_the_level_solved() -> None:
    solver = wbc.iHQP(two_levels(0.0), fallback=None)
    x = solver.solve()
    assert solver.level_fallback == [False, False]
    qp = solver.level_problem(1)
    assert set(qp) == {"h", "g", "a", "l", "u", "lb", "ub"}
    n, m = qp["h"].shape[0], qp["a"].shape[0]
    again = wbc.QP(n, m, "clarabel")
    np.testing.assert_allclose(again.solve(**qp), x, atol=1e-6)
    with pytest.raises(wbc.WbcError, match="level 2 does not exist; the stack has 2 levels"):
        solver.level_problem(2)
