"""The follower's tie rule of eq. (22), written once.

gamma^2 of eq. (22) is the set of a follower's best responses: the actions whose cost lies within
``tolerance * (1 + |min|)`` of the row's minimum (:func:`best_response_set`). The leader's
pessimism of eq. (21) reads that set whole; a follower that must *play* one of them takes the
smallest |a|, then the first on the grid (:func:`smallest_best_responses`, the built-in style
follower's rule, which the lane game's level-k and Nash fallback use as :func:`ranked_best_responses`).
The compiled copy in :mod:`planners._numba_kernels` is tested bit for bit against these.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["tie_bound", "best_response_set", "smallest_best_responses", "smallest_best_response", "ranked_best_responses"]


def tie_bound(best: "float | np.ndarray", tolerance: float) -> "float | np.ndarray":
    """The largest cost that ties with the minimum ``best``: ``best + tolerance * (1 + |best|)``
    (the one tie rule, for a follower's response set and for a host's best reply alike)."""
    return best + tolerance * (1.0 + np.abs(best))


def best_response_set(follower_costs: ArrayLike, tolerance: float = 1e-9) -> NDArray[np.bool_]:
    """gamma^2 of eq. (22), row by row: True where a column attains the row's minimum.

    Ties are costs within ``tolerance * (1 + |min|)`` of the minimum.
    """
    f = np.asarray(follower_costs, dtype=float)
    row_min = f.min(axis=-1, keepdims=True)
    return f <= tie_bound(row_min, tolerance)


def smallest_best_responses(cost: np.ndarray, grid: np.ndarray, tie_tolerance: float) -> np.ndarray:
    """Row by row, the acceleration of ``grid`` [m/s^2] with the lowest ``cost`` (m, n_a); near-ties
    (:func:`best_response_set`) go to the smallest |a|, then to the first on the grid.

    The follower's tie rule, shared with the hosts that predict it (style inference). A row with no
    cost within that bound of its minimum (a NaN in the row, or a minimum of -inf) is refused; an
    all-inf row is not (every entry ties). Neither happens with the paper's costs (gaps are clipped,
    upsilon > 0) short of degenerate parameters such as a subnormal upsilon.
    """
    cost = np.asarray(cost, dtype=float).reshape(-1, grid.size)
    ties = best_response_set(cost, tie_tolerance)
    if not ties.any(axis=1).all():
        raise ValueError(f"follower cost has no finite minimum on the grid: row minima {cost.min(axis=1).tolist()}")
    return grid[np.argmin(np.where(ties, np.abs(grid), np.inf), axis=1)]


def smallest_best_response(cost: np.ndarray, grid: np.ndarray, tie_tolerance: float) -> float:
    """:func:`smallest_best_responses` of one cost row (n_a,)."""
    return float(smallest_best_responses(cost, grid, tie_tolerance)[0])


def ranked_best_responses(cost: ArrayLike, grid: np.ndarray, tolerance: float) -> list[int]:
    """The columns of one cost row's best-response set, smallest |a| first (then the first column):
    element 0 is the column of :func:`smallest_best_response`."""
    cols = np.flatnonzero(best_response_set(cost, tolerance))
    return sorted((int(c) for c in cols), key=lambda c: (abs(float(grid[c])), c))
