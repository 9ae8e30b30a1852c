"""Level-k reasoning on the lane game (not in the paper).

The bounded-rationality comparison of the game-theoretic driving literature (level-k, e.g. Li et
al.). Level 0 keeps its lane and speed; a level-k agent (k >= 1) best-responds to level-(k-1)
others on the same costs as :func:`planners.game.stackelberg.decide` (:mod:`planners.game.lane`).
Bimatrix games such as Table I: :func:`planners.game.matrix.level_k_actions`.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np
from numpy.typing import ArrayLike

from ..checks import nonneg_int
from ..params import GameConfig
from .lane import LaneGame, LaneProfile, SideGame, lane_game, profile_decision
from .tables import PreparedTables
from .types import HostDecision, Situation

__all__ = ["level_k_profile", "decide_level_k", "level_k_response"]


def level_k_profile(game: LaneGame, k: int) -> tuple[LaneProfile, dict[int, int]]:
    """The level-k host's strategy and the level-(k-1) follower columns it best-responds to.

    Level 0 keeps its lane and speed: the host plays (alpha = 0, a_x = 0), each follower a = 0
    (both grids always hold 0; a non-strategic side plays its only column). A level-k player,
    k >= 1, best-responds to level-(k-1) others on the same costs: the host to the followers'
    level-(k-1) columns (ties: keep, left, right, lowest row), each follower to the level-(k-1)
    host's (alpha, row) (engaged costs if that alpha is its side, else its idle costs; ties to
    the smallest |a|).

    Returns (host profile at level k, {side: column at level k}) where ``profile.cols`` holds the
    followers' level-(k-1) columns the host assumed (level 0 for k = 0). For k = 0, the profile's
    host_cost is the cost of (0, a_x = 0).
    """
    k = nonneg_int("k", k)
    tol = game.tolerance

    def level0_col(side: SideGame) -> int:
        return int(np.argmin(np.abs(side.follower_accels))) if side.strategic else 0

    host = (0, game.zero_row())
    cols = {s: level0_col(side) for s, side in game.sides.items()}
    assumed = dict(cols)
    for _ in range(k):
        assumed = cols
        next_cols = {s: side.follower_best(host[0], host[1], tol)[0] for s, side in game.sides.items()}
        alpha, row, _ = game.host_best(cols)
        host, cols = (alpha, row), next_cols
    profile = LaneProfile(host[0], host[1], assumed, game.host_cost(host[0], host[1], assumed))
    return profile, cols


def decide_level_k(
    situation: Situation,
    config: GameConfig | None = None,
    responses: Mapping[int, ArrayLike] | None = None,
    *,
    k: int = 2,
    tables: PreparedTables | None = None,
) -> HostDecision:
    """The decision of a level-k host (default k = 2) on the lane game (:func:`level_k_profile`).

    ``option_costs[alpha]`` is the host's best cost in block alpha against the level-(k-1)
    followers (k = 0: each block's cost at a_x = 0 against level-0 followers);
    ``responses[s]`` is the level-(k-1) action the host assumed for side s's follower;
    ``model == "level-k"`` and ``details["k"]`` is the level.
    """
    config = config or GameConfig()
    game = lane_game(situation, config, responses, tables=tables)
    profile, _ = level_k_profile(game, k)
    if k == 0:
        option_costs = {a: float(game.block_costs(a, profile.cols)[profile.row]) for a in game.alphas()}
    else:
        option_costs = {a: float(game.block_costs(a, profile.cols).min()) for a in game.alphas()}
    return profile_decision(situation, config, game, profile, option_costs, "level-k", {"k": int(k)})


def level_k_response(
    situation: Situation,
    alpha: int,
    config: GameConfig | None = None,
    responses: Mapping[int, ArrayLike] | None = None,
    *,
    k: int = 2,
    tables: PreparedTables | None = None,
) -> float:
    """Acceleration [m/s^2] of side alpha's follower reasoning at level k (default 2).

    It best-responds to the level-(k-1) host (:func:`level_k_profile`), not to the host's
    announcement; level 0 keeps its speed (0).
    """
    if alpha not in (-1, 1):
        raise ValueError(f"alpha must be -1 (left) or +1 (right), got {alpha!r}")
    game = lane_game(situation, config, responses, tables=tables)
    side = game.sides.get(alpha)
    if side is None or not side.strategic:
        raise ValueError(f"side alpha={alpha} has no strategic follower in this situation")
    _, cols = level_k_profile(game, k)
    return float(side.follower_accels[cols[alpha]])
