"""Pure Nash equilibria: bimatrix games (Table I) and the simultaneous lane game.

Not in the paper, which solves a Stackelberg game (eq. 21-25): the simultaneous-move
comparison of the game-theoretic driving literature (Schwarting et al., PNAS 2019).
Host and followers choose at once, none sees the other's choice, on the same costs as
:func:`planners.stackelberg.decide` (see ``planners.games`` for how the game is formed).

Selection among several pure equilibria: the lowest host (leader) cost, then the same
tie order as ``decide``. Fallback when there is none: the host's security strategy,
flagged in the result (``fallback`` / ``NashDecision.solution == "security"``).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Mapping

import numpy as np
from numpy.typing import ArrayLike

from .games import (
    LaneGame,
    LaneProfile,
    _check_tolerance,
    _matrices,
    _profile_key,
    decision_fields,
    lane_game,
)
from .params import GameConfig
from .stackelberg import Situation, StackelbergDecision, best_response_set

__all__ = [
    "NashGameResult",
    "pure_nash_equilibria",
    "security_strategy",
    "solve_nash_game",
    "nash_profile",
    "NashDecision",
    "decide_nash",
]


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
    _check_tolerance(tolerance)
    leader, follower = _matrices(leader_costs, follower_costs)
    follower_best = best_response_set(follower, tolerance)
    leader_best = best_response_set(leader.T, tolerance).T
    rows, cols = np.nonzero(follower_best & leader_best)
    return [(int(i), int(j)) for i, j in zip(rows, cols)]


def security_strategy(leader_costs: ArrayLike) -> tuple[int, float]:
    """The leader's pure security (minimax) strategy: the row minimizing its worst cost over columns.

    Returns (row, worst-case cost); ties go to the lowest row.
    """
    leader = np.asarray(leader_costs, dtype=float)
    if leader.ndim != 2 or leader.size == 0 or not np.all(np.isfinite(leader)):
        raise ValueError(f"leader_costs must be a non-empty finite 2-D array, got shape {leader.shape}")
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
    leader, follower = _matrices(leader_costs, follower_costs)
    equilibria = pure_nash_equilibria(leader, follower, tolerance)
    if equilibria:
        i, j = min(equilibria, key=lambda e: (leader[e], e[0], e[1]))
        fallback = False
    else:
        i, _ = security_strategy(leader)
        j = int(np.argmax(best_response_set(follower[i], tolerance)))
        fallback = True
    return NashGameResult(i, j, float(leader[i, j]), float(follower[i, j]), tuple(equilibria), fallback)


def nash_profile(game: LaneGame) -> tuple[LaneProfile, int, bool]:
    """A pure Nash equilibrium of the lane game: (profile, number of equilibria, fallback).

    Enumeration: for every host strategy (alpha, row), every combination of the followers' best
    responses to it is a candidate; it is an equilibrium when (alpha, row) is also a best
    response of the host to those columns (within ``game.tolerance``, relative as eq. 22's ties).

    Selection among several: the lowest host cost, then keep lane over left over right, then
    the lowest row, then the lowest follower columns (left side first).

    Fallback when there is none: the host's security strategy, the (alpha, row) minimizing its
    worst cost over all follower actions (keep lane: ``stay``; side s: max over that row of the
    side's leader costs), same tie order; the followers best-respond to it. ``fallback`` is True.
    """
    tol = game.tolerance
    found: list[LaneProfile] = []
    for alpha in game.alphas():
        for row in range(game.host_accels.size):
            options = [game.sides[s].follower_best(alpha, row, tol) for s in sorted(game.sides)]
            for combo in itertools.product(*options):
                cols = dict(zip(sorted(game.sides), combo))
                _, _, best = game.host_best(cols)
                cost = game.host_cost(alpha, row, cols)
                if cost <= best + tol * (1.0 + abs(best)):
                    found.append(LaneProfile(alpha, row, cols, cost))
    if found:
        return min(found, key=lambda p: _profile_key(game, p)), len(found), False
    security: LaneProfile | None = None
    for alpha in game.alphas():
        worst = game.stay if alpha == 0 else game.sides[alpha].leader.max(axis=1)
        row = int(np.argmin(worst))
        if security is None or worst[row] < security.host_cost:
            cols = {s: game.sides[s].follower_best(alpha, row, tol)[0] for s in sorted(game.sides)}
            security = LaneProfile(alpha, row, cols, float(worst[row]))
    assert security is not None
    return security, 0, True


@dataclass(frozen=True)
class NashDecision(StackelbergDecision):
    """:class:`~planners.stackelberg.StackelbergDecision` of the simultaneous lane game.

    solution : "pure_nash", or "security" when the game has no pure equilibrium (fallback)
    n_equilibria : number of pure Nash equilibria found
    """

    solution: str = "pure_nash"
    n_equilibria: int = 0


def decide_nash(
    situation: Situation, config: GameConfig | None = None, responses: Mapping[int, ArrayLike] | None = None
) -> NashDecision:
    """The host's decision as one pure Nash equilibrium of the simultaneous lane game.

    See :func:`~planners.games.lane_game` for how the game is formed and :func:`nash_profile` for the selection
    rule and the fallback. In the result:

    * ``option_costs[alpha]``: the host's best cost in block alpha against the selected
      equilibrium's follower actions (with the fallback: the block's security value);
    * ``responses[s]``: side s's follower action in that profile (for the side the host does not
      choose, its best response to the host staying out of its lane);
    * ``leader_cost``: the host's cost in the profile (fallback: its security value);
    * ``turn_signal`` and ``intention``: as ``decide`` (:func:`~planners.stackelberg.announce`).
    """
    config = config or GameConfig()
    game = lane_game(situation, config, responses)
    profile, count, fallback = nash_profile(game)
    if fallback:
        option_costs = {
            a: float((game.stay if a == 0 else game.sides[a].leader.max(axis=1)).min()) for a in game.alphas()
        }
    else:
        option_costs = {a: float(game.block_costs(a, profile.cols).min()) for a in game.alphas()}
    fields = decision_fields(situation, config, game, profile, option_costs)
    return NashDecision(**fields, solution="security" if fallback else "pure_nash", n_equilibria=count)
