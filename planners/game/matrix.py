"""Finite bimatrix games such as Table I (row = leader, column = follower; both minimize cost).

* :func:`solve_matrix_game` : the pessimistic Stackelberg equilibrium of eq. (21)-(22), as Table I;
* :func:`solve_nash_game`, :func:`pure_nash_equilibria`, :func:`security_strategy` : the
  simultaneous-move comparison (not in the paper; Schwarting et al., PNAS 2019);
* :func:`level_k_actions` : level-k reasoning (not in the paper; e.g. Li et al.).

Every solver checks its matrices with :func:`cost_matrices` (one validator).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..checks import nonneg_int, tolerance as check_tolerance
from .ties import best_response_set

FloatArray = NDArray[np.float64]

__all__ = [
    "MatrixGameResult",
    "solve_matrix_game",
    "cost_matrix",
    "cost_matrices",
    "NashGameResult",
    "pure_nash_equilibria",
    "security_strategy",
    "solve_nash_game",
    "level_k_actions",
]


def cost_matrix(name: str, value: ArrayLike) -> FloatArray:
    """``value`` as a non-empty, finite 2-D float array (n_leader_actions, n_follower_actions)."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim != 2 or arr.shape[0] < 1 or arr.shape[1] < 1:
        raise ValueError(f"{name} must be a non-empty 2-D array (n_leader_actions, n_follower_actions), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must contain only finite numbers")
    return arr


def cost_matrices(leader_costs: ArrayLike, follower_costs: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Both players' cost matrices, checked by :func:`cost_matrix` and of one shape."""
    leader, follower = cost_matrix("leader_costs", leader_costs), cost_matrix("follower_costs", follower_costs)
    if leader.shape != follower.shape:
        raise ValueError(f"leader_costs and follower_costs must have the same shape, got {leader.shape} and {follower.shape}")
    return leader, follower


@dataclass(frozen=True)
class MatrixGameResult:
    """Pessimistic Stackelberg equilibrium of a bimatrix game (row = leader, column = follower)."""

    leader_action: int
    follower_action: int
    leader_cost: float
    follower_cost: float


def _pessimistic_rows(leader: FloatArray, follower: FloatArray, tolerance: float) -> tuple[FloatArray, NDArray[np.int64]]:
    """Per leader row: worst leader cost over the follower's best responses, and that column."""
    mask = best_response_set(follower, tolerance)
    masked = np.where(mask, leader, -np.inf)
    cols = np.argmax(masked, axis=-1)
    worst = np.take_along_axis(masked, cols[..., None], axis=-1)[..., 0]
    return worst, cols


def solve_matrix_game(leader_costs: ArrayLike, follower_costs: ArrayLike, tolerance: float = 1e-9) -> MatrixGameResult:
    """Pessimistic Stackelberg equilibrium, eq. (21)-(22), of a finite game.

    leader_costs, follower_costs : array-likes of shape (n_leader_actions, n_follower_actions);
        entry [i, j] is the cost when the leader plays i and the follower j.

    The leader picks the row minimizing the worst of its costs over the
    follower's best-response set for that row. Ties between rows go to the
    lowest index; ties inside the worst case to the lowest column.
    """
    leader, follower = cost_matrices(leader_costs, follower_costs)
    worst, cols = _pessimistic_rows(leader, follower, tolerance)
    row = int(np.argmin(worst))
    col = int(cols[row])
    return MatrixGameResult(row, col, float(leader[row, col]), float(follower[row, col]))


@dataclass(frozen=True)
class NashGameResult:
    """Outcome of :func:`solve_nash_game` (row = leader, column = follower; costs are minimized).

    equilibria : every pure Nash equilibrium (row, column), row-major order
    fallback : True when there is none and the leader's security strategy was played
    """

    leader_action: int
    follower_action: int
    leader_cost: float
    follower_cost: float
    equilibria: tuple[tuple[int, int], ...]
    fallback: bool


def pure_nash_equilibria(leader_costs: ArrayLike, follower_costs: ArrayLike, tolerance: float = 1e-9) -> list[tuple[int, int]]:
    """All pure Nash equilibria of a bimatrix cost game, in row-major order.

    leader_costs, follower_costs : shape (n_rows, n_columns); entry [i, j] is the cost when the
        leader (rows) plays i and the follower (columns) plays j; both players minimize.

    (i, j) is an equilibrium when leader_costs[i, j] is a minimum of column j and
    follower_costs[i, j] a minimum of row i; "minimum" allows ``tolerance * (1 + |min|)``.
    """
    check_tolerance(tolerance)
    leader, follower = cost_matrices(leader_costs, follower_costs)
    follower_best = best_response_set(follower, tolerance)
    leader_best = best_response_set(leader.T, tolerance).T
    rows, cols = np.nonzero(follower_best & leader_best)
    return [(int(i), int(j)) for i, j in zip(rows, cols)]


def security_strategy(leader_costs: ArrayLike) -> tuple[int, float]:
    """The leader's pure security (minimax) strategy: the row minimizing its worst cost over columns.

    Returns (row, worst-case cost); ties go to the lowest row.
    """
    leader = cost_matrix("leader_costs", leader_costs)
    worst = leader.max(axis=1)
    row = int(np.argmin(worst))
    return row, float(worst[row])


def solve_nash_game(leader_costs: ArrayLike, follower_costs: ArrayLike, tolerance: float = 1e-9) -> NashGameResult:
    """A pure Nash equilibrium of a bimatrix cost game, with a fixed selection rule and fallback.

    Selection among several equilibria: the lowest leader cost, then the lowest row, then the
    lowest column. Fallback when there is none (e.g. matching pennies): the leader plays its
    security strategy (:func:`security_strategy`) and the follower best-responds to it, ties to
    the lowest column; ``fallback`` is then True.
    """
    leader, follower = cost_matrices(leader_costs, follower_costs)
    equilibria = pure_nash_equilibria(leader, follower, tolerance)
    if equilibria:
        i, j = min(equilibria, key=lambda e: (leader[e], e[0], e[1]))
        fallback = False
    else:
        i, _ = security_strategy(leader)
        j = int(np.argmax(best_response_set(follower[i], tolerance)))
        fallback = True
    return NashGameResult(i, j, float(leader[i, j]), float(follower[i, j]), tuple(equilibria), fallback)


def level_k_actions(
    leader_costs: ArrayLike, follower_costs: ArrayLike, k: int, leader_level0: int, follower_level0: int
) -> tuple[int, int]:
    """(row of a level-k leader, column of a level-k follower) of a bimatrix cost game.

    Level 0 plays the given actions. A level-k player (k >= 1) best-responds to the other
    player at level k - 1: the leader minimizes its cost over the column the level-(k-1)
    follower plays, the follower over the row of the level-(k-1) leader. Exact ties go to
    the lowest index.
    """
    leader, follower = cost_matrices(leader_costs, follower_costs)
    k = nonneg_int("k", k)
    row, col = nonneg_int("leader_level0", leader_level0), nonneg_int("follower_level0", follower_level0)
    if row >= leader.shape[0] or col >= leader.shape[1]:
        raise ValueError(f"level-0 actions must index the game of shape {leader.shape}, got row {row}, column {col}")
    for _ in range(k):
        row, col = int(np.argmin(leader[:, col])), int(np.argmin(follower[row]))
    return row, col
