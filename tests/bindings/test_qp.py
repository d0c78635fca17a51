"""wbc.QP from Python: solutions, multipliers, statuses and errors."""

import numpy as np
import pytest

import wbc


def small():
    H = np.array([[2.0, 0.5], [0.5, 1.0]])
    g = np.array([-1.0, -1.0])
    A = np.array([[1.0, 1.0]])
    return H, g, A, np.array([-np.inf]), np.array([0.5]), np.array([-1.0, -1.0]), np.array([1.0, 1.0])


@pytest.mark.parametrize("backend", ["active_set", "clarabel"])
def test_solve_matches_kkt(backend):
    H, g, A, l, u, lb, ub = small()
    qp = wbc.QP(2, 1, backend=backend)
    x = qp.solve(H, g, A, l, u, lb, ub)
    assert qp.status == "optimal"
    assert qp.backend == backend
    assert isinstance(qp.iterations, int)
    assert A @ x <= u + 1e-8
    r = H @ x + g + A.T @ qp.y + qp.z
    assert np.abs(r).max() < 1e-7
    assert qp.y[0] > 0  # the row is at its upper limit


def test_backends_agree_and_warm_start():
    rng = np.random.default_rng(3)
    n, m = 20, 15
    J = rng.standard_normal((n + 5, n))
    H = J.T @ J + 0.1 * np.eye(n)
    A = rng.standard_normal((m, n))
    qa, qc = wbc.QP(n, m), wbc.QP(n, m, "clarabel")
    for _ in range(5):
        g = rng.standard_normal(n) * 3
        l, u = -np.ones(m), np.ones(m)
        xa = qa.solve(H, g, A, l, u, -np.ones(n), np.ones(n))
        xc = qc.solve(H, g, A, l, u, -np.ones(n), np.ones(n))
        assert qa.status == qc.status == "optimal"
        assert np.abs(xa - xc).max() < 1e-6


def test_optional_arguments_and_unconstrained():
    qp = wbc.QP(2, 0)
    x = qp.solve(np.eye(2), np.array([1.0, -2.0]))
    assert qp.status == "optimal"
    np.testing.assert_allclose(x, [-1.0, 2.0])


def test_infeasible_status():
    qp = wbc.QP(1, 2)
    A = np.array([[1.0], [1.0]])
    qp.solve(np.eye(1), np.zeros(1), A, np.array([-np.inf, 1.0]), np.array([0.0, np.inf]))
    assert qp.status == "infeasible"


@pytest.mark.parametrize("backend", ["active_set", "clarabel"])
@pytest.mark.parametrize(
    "field,value,msg",
    [("H", np.nan, "H"), ("H", np.inf, "H"), ("g", np.nan, "g"), ("g", -np.inf, "g")],
)
def test_non_finite_input_raises(backend, field, value, msg):
    H, g, A, l, u, lb, ub = small()
    H, g = H.copy(), g.copy()
    if field == "H":
        H[0, 1] = value
    else:
        g[1] = value
    qp = wbc.QP(2, 1, backend)
    with pytest.raises(wbc.WbcError, match=f"{msg}.*not finite"):
        qp.solve(H, g, A, l, u, lb, ub)


def test_wrong_sizes_and_inverted_limits_raise():
    H, g, A, l, u, lb, ub = small()
    qp = wbc.QP(2, 1)
    with pytest.raises(wbc.WbcError, match="g has size 3, expected 2"):
        qp.solve(H, np.zeros(3), A, l, u, lb, ub)
    with pytest.raises(wbc.WbcError, match="A has size 1x3"):
        qp.solve(H, g, np.zeros((1, 3)), l, u, lb, ub)
    with pytest.raises(wbc.WbcError, match="lower bound 2 > upper bound 1"):
        qp.solve(H, g, A, np.array([2.0]), np.array([1.0]), lb, ub)
    with pytest.raises(wbc.WbcError, match="lb/ub"):
        qp.solve(H, g, A, l, u, np.array([0.0, 2.0]), np.array([1.0, 1.0]))
    with pytest.raises(ValueError):  # WbcError is a ValueError
        qp.solve(H, g, A, np.array([np.nan]), u, lb, ub)


def test_unknown_backend_lists_known_ones():
    with pytest.raises(wbc.WbcError, match="active_set, clarabel"):
        wbc.QP(2, 1, backend="osqp")


def test_status_before_solve_and_repr():
    qp = wbc.QP(3, 2)
    assert qp.status == "numerical_failure"
    assert "QP(n=3, m=2" in repr(qp)
    assert qp.n == 3 and qp.m == 2
    qp.reset()


@pytest.mark.parametrize("backend", ["active_set", "clarabel"])
def test_only_the_symmetric_part_of_h_matters(backend):
    rng = np.random.default_rng(5)
    n, m = 6, 4
    J = rng.standard_normal((n, n))
    H = J.T @ J + np.eye(n)
    K = rng.standard_normal((n, n))
    skew = K - K.T
    g = rng.standard_normal(n)
    A = rng.standard_normal((m, n))
    l, u = -np.ones(m), np.ones(m)
    qp = wbc.QP(n, m, backend)
    x1 = qp.solve(H, g, A, l, u)
    x2 = qp.solve(H + skew, g, A, l, u)
    x3 = qp.solve(np.asfortranarray(H + skew), g, np.asfortranarray(A), l, u)
    assert qp.status == "optimal"
    np.testing.assert_allclose(x1, x2, atol=1e-7)
    np.testing.assert_allclose(x1, x3, atol=1e-7)
