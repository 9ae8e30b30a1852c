"""The lane game shared by the Nash and level-k hosts: the names it always had.

It lives in :mod:`planners.game.lane` (the simultaneous game on the Stackelberg game's tables, its
players, costs and tie rules are described there).
"""

from __future__ import annotations

from .game.lane import HostDecisionModel, LaneGame, LaneProfile, SideGame, lane_game, profile_decision
from .game.selection import announce

__all__ = ["HostDecisionModel", "SideGame", "LaneGame", "lane_game", "LaneProfile", "announce", "profile_decision", "decision_fields"]


def decision_fields(situation, config, game, profile, option_costs) -> dict:
    """The decision's fields of a lane-game profile as a dict (the name before
    :func:`profile_decision` returned a :class:`~planners.game.types.HostDecision`)."""
    d = profile_decision(situation, config, game, profile, option_costs, model="lane-game")
    return {k: getattr(d, k) for k in ("alpha", "accel", "turn_signal", "intention", "leader_cost", "option_costs", "responses", "tables")}
