"""Pure Nash equilibria of the simultaneous lane game (not in the paper).

The simultaneous-move comparison of the game-theoretic driving literature (Schwarting et al.,
PNAS 2019): host and followers choose at once, none sees the other's choice, on the same costs as
:func:`planners.game.stackelberg.decide` (:mod:`planners.game.lane`). Bimatrix games such as Table I:
:func:`planners.game.matrix.solve_nash_game`.

Selection among several pure equilibria: the lowest host (leader) cost, then the same tie order as
``decide``. Fallback when there is none: the host's security strategy, flagged in the result
(``details["solution"] == "security"``).
"""

from __future__ import annotations

import itertools
from typing import Mapping

import numpy as np
from numpy.typing import ArrayLike

from ..params import GameConfig
from .lane import LaneGame, LaneProfile, profile_key, lane_game, profile_decision
from .tables import PreparedTables
from .types import HostDecision, Situation
from .ties import tie_bound

__all__ = ["nash_profile", "decide_nash"]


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
                if cost <= tie_bound(best, tol):
                    found.append(LaneProfile(alpha, row, cols, cost))
    if found:
        return min(found, key=lambda p: profile_key(game, p)), len(found), False
    security: LaneProfile | None = None
    for alpha in game.alphas():
        worst = game.stay if alpha == 0 else game.sides[alpha].leader.max(axis=1)
        row = int(np.argmin(worst))
        if security is None or worst[row] < security.host_cost:
            cols = {s: game.sides[s].follower_best(alpha, row, tol)[0] for s in sorted(game.sides)}
            security = LaneProfile(alpha, row, cols, float(worst[row]))
    assert security is not None
    return security, 0, True


def decide_nash(
    situation: Situation,
    config: GameConfig | None = None,
    responses: Mapping[int, ArrayLike] | None = None,
    *,
    tables: PreparedTables | None = None,
) -> HostDecision:
    """The host's decision as one pure Nash equilibrium of the simultaneous lane game.

    See :func:`~planners.game.lane.lane_game` for how the game is formed and :func:`nash_profile`
    for the selection rule and the fallback. In the result (``model == "nash"``):

    * ``option_costs[alpha]``: the host's best cost in block alpha against the selected
      equilibrium's follower actions (with the fallback: the block's security value);
    * ``responses[s]``: side s's follower action in that profile (for the side the host does not
      choose, its best response to the host staying out of its lane);
    * ``leader_cost``: the host's cost in the profile (fallback: its security value);
    * ``turn_signal`` and ``intention``: as ``decide`` (:func:`~planners.game.selection.announce`);
    * ``details``: ``solution`` ("pure_nash", or "security" when the game has no pure equilibrium)
      and ``n_equilibria`` (the number of pure Nash equilibria found).
    """
    config = config or GameConfig()
    game = lane_game(situation, config, responses, tables=tables)
    profile, count, fallback = nash_profile(game)
    if fallback:
        option_costs = {
            a: float((game.stay if a == 0 else game.sides[a].leader.max(axis=1)).min()) for a in game.alphas()
        }
    else:
        option_costs = {a: float(game.block_costs(a, profile.cols).min()) for a in game.alphas()}
    details = {"solution": "security" if fallback else "pure_nash", "n_equilibria": count}
    return profile_decision(situation, config, game, profile, option_costs, "nash", details)
