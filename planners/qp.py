"""The MPC's convex subproblem and its Clarabel data path, Section IV.C (convexified eq. (40)-(42)).

Each SCP iteration of :class:`~planners.mpc.MPCPlanner` solves, in the control
increment d (n = N_c variables), the box-constrained QP

    minimize 0.5 d^T H d - g^T d    subject to  lower <= d <= upper,

with H the Hessian of the linearized eq. (40) (positive definite because
r_control > 0), g minus its gradient, and the bounds the trust region
intersected with |u| <= a_y_max of eq. (41).

This is the *condensed* form: n variables and 2n inequality rows. (The
previous least-squares form ||L^T d - L^{-1} g||^2 made cvxpy add n auxiliary
variables and n equality rows: 2n variables; Clarabel's solve() took about
twice as long.)

Two solvers of the same problem (same :class:`QPSolution`):

* :class:`CvxpyQP`: the formulation of record, a cvxpy Problem with
  Parameters, solved by ``problem.solve(solver=cp.CLARABEL)``. ``quad_form``
  with a parametric matrix is not DPP, so cvxpy canonicalizes on every solve:
  this is the slow reference. cvxpy is imported only when it is built.
* :class:`ClarabelQP`: a persistent ``clarabel.DefaultSolver`` that receives
  only numeric updates. Its data is what cvxpy hands Clarabel for the
  problem above (``tests/planners/test_qp.py`` checks it against
  ``get_problem_data``): P = upper triangle of H (dense, CSC), q = -g,
  A = [-I; I], b = [-lower; upper], one nonnegative cone of size 2n.

Timing: ``QPSolution.solve_s`` is the wall time of Clarabel's ``solve()``
measured with ``time.perf_counter`` [s]. Clarabel's own ``solve_time`` is not
used: on a persistent solver it reads tens of microseconds above the clock and
drifts upward with the number of solves.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import clarabel
import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

__all__ = ["QPSolution", "CSCMatrix", "ClarabelQP", "CvxpyQP", "CLARABEL_STATUS", "clarabel_data"]

CLARABEL_STATUS = {
    "Solved": "optimal",
    "AlmostSolved": "optimal_inaccurate",
    "PrimalInfeasible": "infeasible",
    "DualInfeasible": "unbounded",
    "AlmostPrimalInfeasible": "infeasible_inaccurate",
    "AlmostDualInfeasible": "unbounded_inaccurate",
    "MaxIterations": "user_limit",
    "MaxTime": "user_limit",
    "NumericalError": "solver_error",
    "InsufficientProgress": "solver_error",
    "Unsolved": "solver_error",
}


@dataclass(frozen=True)
class QPSolution:
    """Outcome of one QP solve.

    increment : the minimizer d, shape (n,), or None when the solver returned none
    status : cvxpy-style status string ("optimal", "optimal_inaccurate", "infeasible", ...)
    solve_s : wall time of the solver call, by ``time.perf_counter`` [s] (for :class:`CvxpyQP`
        the whole ``problem.solve``, canonicalization included)
    iterations : interior-point iterations (0 when unknown)
    """

    increment: FloatArray | None
    status: str
    solve_s: float
    iterations: int = 0


def _check(n: int, hessian: FloatArray, linear: FloatArray, lower: FloatArray, upper: FloatArray) -> None:
    if hessian.shape != (n, n) or linear.shape != (n,) or lower.shape != (n,) or upper.shape != (n,):
        raise ValueError(
            f"QP data must be hessian (n, n) and vectors (n,) with n={n}, got {hessian.shape}, {linear.shape}, {lower.shape}, {upper.shape}"
        )


def _upper_pattern(n: int) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """(row, column) of every entry of the dense upper triangle of an n x n matrix, in CSC order."""
    cols = np.concatenate([np.full(j + 1, j) for j in range(n)])
    rows = np.concatenate([np.arange(j + 1) for j in range(n)])
    return rows, cols


@dataclass(frozen=True)
class CSCMatrix:
    """A compressed-sparse-column matrix as Clarabel reads it (``data``, ``indices``, ``indptr``, ``shape``).

    Clarabel's Python API takes its matrices through these attributes; handing it this container
    instead of a ``scipy.sparse`` matrix keeps scipy (about 0.3 s of import) out of every process
    that only plans. Indices are sorted and unique (canonical format), explicit zeros are kept.
    """

    data: FloatArray
    indices: NDArray[np.int64]
    indptr: NDArray[np.int64]
    shape: tuple[int, int]
    has_canonical_format = True
    has_sorted_indices = True
    format = "csc"

    @property
    def nnz(self) -> int:
        return int(self.data.size)

    def toarray(self) -> FloatArray:
        out = np.zeros(self.shape)
        for j in range(self.shape[1]):
            rows = self.indices[self.indptr[j] : self.indptr[j + 1]]
            out[rows, j] = self.data[self.indptr[j] : self.indptr[j + 1]]
        return out


def _upper_csc(values: FloatArray, rows: NDArray[np.int64], n: int) -> CSCMatrix:
    """CSC matrix with exactly the dense upper-triangle pattern (explicit zeros kept, so updates fit)."""
    indptr = np.concatenate([[0], np.cumsum(np.arange(1, n + 1))]).astype(np.int64)
    return CSCMatrix(np.asarray(values, dtype=float), rows.astype(np.int64), indptr, (n, n))


def _box_rows(n: int) -> CSCMatrix:
    """A = [-I; I] (2n x n): column j holds -1 in row j and +1 in row n + j."""
    indices = np.stack([np.arange(n), n + np.arange(n)], axis=1).ravel().astype(np.int64)
    data = np.tile([-1.0, 1.0], n)
    return CSCMatrix(data, indices, 2 * np.arange(n + 1, dtype=np.int64), (2 * n, n))


def clarabel_data(hessian: FloatArray, linear: FloatArray, lower: FloatArray, upper: FloatArray) -> tuple[CSCMatrix, FloatArray, CSCMatrix, FloatArray]:
    """(P, q, A, b) of Clarabel's ``min 0.5 x'Px + q'x, A x + s = b, s >= 0`` for the QP of this module.

    hessian H (n, n) symmetric, linear g (n,) as in ``0.5 d'Hd - g'd``, bounds (n,).
    """
    n = linear.size
    rows, cols = _upper_pattern(n)
    return _upper_csc(hessian[rows, cols], rows, n), -linear, _box_rows(n), np.concatenate([-lower, upper])


def _new_solver(p: CSCMatrix, q: FloatArray, a: CSCMatrix, b: FloatArray, cones: list, settings: Any) -> Any:
    try:
        return clarabel.DefaultSolver(p, q, a, b, cones, settings)
    except (AttributeError, TypeError):  # a Clarabel that insists on scipy matrices
        import scipy.sparse as sp

        def to_scipy(m: CSCMatrix) -> Any:
            return sp.csc_matrix((m.data, m.indices, m.indptr), shape=m.shape)

        return clarabel.DefaultSolver(to_scipy(p), q, to_scipy(a), b, cones, settings)


class ClarabelQP:
    """Persistent Clarabel solver of the condensed QP; only numeric data changes between solves.

    n : number of variables (N_c)
    max_iter : Clarabel's interior-point iteration cap (its ``max_iter`` setting); a solve that
        reaches it ends with status ``user_limit``, which the SCP treats as a failed step
    """

    def __init__(self, n: int, max_iter: int = 50) -> None:
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ValueError(f"ClarabelQP.n must be an integer >= 1, got {n!r}")
        self.n = n
        self._rows, self._cols = _upper_pattern(n)
        self._b = np.empty(2 * n)
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        settings.presolve_enable = False  # keeps the 2n rows, so updates keep their layout
        settings.input_sparse_dropzeros = False
        settings.chordal_decomposition_enable = False
        settings.max_iter = max_iter
        self._settings = settings
        self._cones = [clarabel.NonnegativeConeT(2 * n)]
        self._solver: Any = None

    def solve(self, hessian: FloatArray, linear: FloatArray, lower: FloatArray, upper: FloatArray) -> QPSolution:
        """Solve ``min 0.5 d'Hd - g'd, lower <= d <= upper`` (H = ``hessian``, g = ``linear``)."""
        _check(self.n, hessian, linear, lower, upper)
        n = self.n
        self._b[:n] = -lower
        self._b[n:] = upper
        if self._solver is None:
            p, q, a, b = clarabel_data(hessian, linear, lower, upper)
            self._solver = _new_solver(p, q, a, b, self._cones, self._settings)
        else:
            self._solver.update(P=hessian[self._rows, self._cols], q=-linear, b=self._b)
        start = time.perf_counter()
        sol = self._solver.solve()
        elapsed = time.perf_counter() - start
        status = CLARABEL_STATUS.get(str(sol.status), str(sol.status))
        x = np.asarray(sol.x, dtype=float)
        return QPSolution(x if x.shape == (n,) else None, status, elapsed, int(sol.iterations))


class CvxpyQP:
    """The QP as a cvxpy Problem with Parameters, solved by ``problem.solve(solver=cp.CLARABEL)``.

    n : number of variables (N_c). ``problem``, ``increment`` (the Variable) and ``hessian``,
    ``linear``, ``lower``, ``upper`` (the Parameters) are attributes.
    """

    def __init__(self, n: int, max_iter: int = 50) -> None:
        import cvxpy as cp  # only the reference backend needs cvxpy (its import takes ~0.6 s)

        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ValueError(f"CvxpyQP.n must be an integer >= 1, got {n!r}")
        self.n = n
        self._cp = cp
        self._max_iter = max_iter
        self.increment = cp.Variable(n, name="delta")
        self.hessian = cp.Parameter((n, n), PSD=True, name="hessian")
        self.linear = cp.Parameter(n, name="linear")
        self.lower = cp.Parameter(n, name="lower")
        self.upper = cp.Parameter(n, name="upper")
        objective = cp.Minimize(0.5 * cp.quad_form(self.increment, self.hessian) - self.linear @ self.increment)
        self.problem = cp.Problem(objective, [self.increment >= self.lower, self.increment <= self.upper])

    def set(self, hessian: FloatArray, linear: FloatArray, lower: FloatArray, upper: FloatArray) -> None:
        """Load parameter values (H is symmetrized exactly, as cvxpy's PSD check requires)."""
        _check(self.n, hessian, linear, lower, upper)
        self.hessian.value = 0.5 * (hessian + hessian.T)
        self.linear.value = linear
        self.lower.value = lower
        self.upper.value = upper

    def solve(self, hessian: FloatArray, linear: FloatArray, lower: FloatArray, upper: FloatArray) -> QPSolution:
        self.set(hessian, linear, lower, upper)
        start = time.perf_counter()
        self.problem.solve(solver=self._cp.CLARABEL, max_iter=self._max_iter)
        elapsed = time.perf_counter() - start
        value = self.increment.value
        stats = self.problem.solver_stats
        iterations = int(stats.num_iters or 0) if stats is not None else 0
        return QPSolution(None if value is None else np.array(value, dtype=float), str(self.problem.status), elapsed, iterations)
