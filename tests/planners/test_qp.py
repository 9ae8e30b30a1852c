"""The condensed MPC QP (planners.qp): Clarabel data path vs cvxpy's canonical data, solutions, failures."""

import cvxpy as cp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planners.qp import ClarabelQP, CvxpyQP, clarabel_data


def _random_qp(seed: int, n: int = 6):
    rng = np.random.default_rng(seed)
    j = rng.normal(size=(n + 3, n))
    hessian = j.T @ j + 0.5 * np.eye(n)
    linear = rng.normal(size=n) * 3
    lower = -rng.uniform(0.1, 1.0, n)
    upper = rng.uniform(0.1, 1.0, n)
    return hessian, linear, lower, upper


def _dense(m):
    return m.toarray() if hasattr(m, "toarray") else np.asarray(m)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_clarabel_data_is_what_cvxpy_hands_clarabel(seed):
    hessian, linear, lower, upper = _random_qp(seed)
    ref = CvxpyQP(hessian.shape[0])
    ref.set(hessian, linear, lower, upper)
    data, _, _ = ref.problem.get_problem_data(cp.CLARABEL)
    p, q, a, b = clarabel_data(hessian, linear, lower, upper)
    np.testing.assert_allclose(_dense(p), np.triu(_dense(data["P"])), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(q, data["c"], rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(_dense(a), _dense(data["A"]))
    np.testing.assert_allclose(b, data["b"], rtol=1e-12, atol=1e-12)
    assert data["dims"].nonneg == 2 * hessian.shape[0] and data["dims"].zero == 0


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(0.1, 10), min_size=4, max_size=4), st.lists(st.floats(-10, 10), min_size=4, max_size=4), st.floats(0.05, 2))
def test_diagonal_qp_is_clipped_newton_step(diag, linear, half_width):
    """With H diagonal the QP separates: d_i = clip(g_i / h_i, lower_i, upper_i) (hand derivation)."""
    h, g = np.array(diag), np.array(linear)
    lower, upper = np.full(4, -half_width), np.full(4, half_width)
    sol = ClarabelQP(4).solve(np.diag(h), g, lower, upper)
    assert sol.status == "optimal"
    best = np.clip(g / h, lower, upper)
    objective = lambda d: 0.5 * np.sum(h * d**2) - g @ d  # noqa: E731
    # the interior-point tolerances bound the objective gap; at a degenerate optimum (unconstrained
    # minimizer exactly on a bound) the point itself is only sqrt(tolerance)-accurate
    assert objective(sol.increment) <= objective(best) + 1e-7 * (1 + abs(objective(best)))
    np.testing.assert_allclose(sol.increment, best, atol=1e-3)
    assert np.all(sol.increment >= lower - 1e-8) and np.all(sol.increment <= upper + 1e-8)


def test_persistent_solver_updates_match_fresh_solvers_and_cvxpy():
    persistent = ClarabelQP(6)
    ref = CvxpyQP(6)
    for seed in range(5):
        qp = _random_qp(seed)
        a = persistent.solve(*qp)
        b = ClarabelQP(6).solve(*qp)
        c = ref.solve(*qp)
        assert a.status == b.status == c.status == "optimal"
        np.testing.assert_allclose(a.increment, b.increment, atol=1e-6)  # both to the solver tolerance
        np.testing.assert_allclose(a.increment, c.increment, atol=1e-6)
        assert a.solve_s >= 0.0 and a.iterations > 0


def test_kkt_conditions_hold_at_the_solution():
    hessian, linear, lower, upper = _random_qp(4)
    d = ClarabelQP(6).solve(hessian, linear, lower, upper).increment
    grad = hessian @ d - linear  # gradient of 0.5 d'Hd - g'd
    free = (d > lower + 1e-6) & (d < upper - 1e-6)
    np.testing.assert_allclose(grad[free], 0.0, atol=1e-5)
    assert np.all(grad[d <= lower + 1e-6] >= -1e-5) and np.all(grad[d >= upper - 1e-6] <= 1e-5)


def test_infeasible_bounds_are_a_status_not_a_crash():
    hessian, linear, _, _ = _random_qp(0, 3)
    sol = ClarabelQP(3).solve(hessian, linear, np.ones(3), -np.ones(3))
    assert sol.status not in ("optimal", "optimal_inaccurate")


@pytest.mark.parametrize("cls", [ClarabelQP, CvxpyQP])
def test_bad_sizes(cls):
    with pytest.raises(ValueError, match=f"{cls.__name__}.n must be an integer >= 1"):
        cls(0)
    with pytest.raises(ValueError, match="QP data must be hessian"):
        cls(3).solve(np.eye(2), np.zeros(3), np.zeros(3), np.ones(3))


def test_scipy_fallback_when_clarabel_rejects_the_plain_container(monkeypatch):
    import clarabel

    import planners.qp as qp_module

    real = clarabel.DefaultSolver

    def picky(p, q, a, b, cones, settings):
        if isinstance(p, qp_module.CSCMatrix):
            raise TypeError("scipy.sparse matrix required")
        return real(p, q, a, b, cones, settings)

    qp = _random_qp(3)
    expected = ClarabelQP(6).solve(*qp)
    monkeypatch.setattr(qp_module.clarabel, "DefaultSolver", picky)
    got = ClarabelQP(6).solve(*qp)
    assert got.status == expected.status == "optimal"
    np.testing.assert_allclose(got.increment, expected.increment, atol=1e-9)
