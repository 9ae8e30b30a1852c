"""The Stackelberg decision game, Section III.D: the names of :mod:`planners.game` it always had.

The game lives in :mod:`planners.game` (its package docstring has the map and the departures from
the paper). This module keeps the public names importable: the data types, the Table I solver,
the predictions' lane bound, the follower costs, the tables and ``decide``.
``PreparedDecision`` / ``prepare_decision`` are the older names of
:class:`~planners.game.tables.PreparedTables` / :func:`~planners.game.tables.prepare_tables`
(``PreparedDecision.decide(situation)`` is :func:`~planners.game.stackelberg.decide_on`).
"""

from __future__ import annotations

from .game.followers import FollowerBatch, follower_cost_batch, follower_cost_batch_after, follower_cost_grid, follower_cost_now
from .game.matrix import MatrixGameResult, solve_matrix_game
from .game.predictions import bounding_lanes
from .game.selection import announce, choose_alpha
from .game.stackelberg import decide, decide_on
from .game.tables import PreparedTables, prepare_tables, side_cost_tables, stay_costs
from .game.ties import best_response_set
from .game.types import Car, CostTable, Follower, HostDecision, Side, Situation, StackelbergDecision

__all__ = [
    "MatrixGameResult",
    "solve_matrix_game",
    "best_response_set",
    "Car",
    "Follower",
    "Side",
    "Situation",
    "CostTable",
    "HostDecision",
    "StackelbergDecision",
    "side_cost_tables",
    "stay_costs",
    "follower_cost_grid",
    "choose_alpha",
    "announce",
    "FollowerBatch",
    "follower_cost_batch",
    "follower_cost_batch_after",
    "follower_cost_now",
    "decide",
    "PreparedDecision",
    "prepare_decision",
    "bounding_lanes",
]

PreparedDecision = PreparedTables
prepare_decision = prepare_tables
