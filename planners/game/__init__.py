"""The host's decision game, Section III.D: one home for its data, costs, tables and models.

Package map (each module imports only those above it):

* :mod:`~planners.game.types` : Car, Follower, Side, Situation, CostTable, and HostDecision, the
  result every host model returns (``StackelbergDecision`` is its older name);
* :mod:`~planners.game.ties` : the follower's tie rule of eq. (22), written once;
* :mod:`~planners.game.matrix` : finite bimatrix games (Table I): Stackelberg, Nash, level-k;
* :mod:`~planners.game.predictions` : eq. (23) predictions and the gap-aware eq. (10);
* :mod:`~planners.game.followers` : the followers' costs eq. (12)-(20), FollowerBatch, their best responses;
* :mod:`~planners.game.tables` : the host's stay and side tables, and PreparedTables, the one memo
  of a host step that every model decides on;
* :mod:`~planners.game.selection` : the one option selection and announcement;
* :mod:`~planners.game.stackelberg`, :mod:`~planners.game.nash`, :mod:`~planners.game.level_k`,
  :mod:`~planners.game.belief` : the decision models, thin functions on the prepared tables
  (:mod:`~planners.game.lane` : the simultaneous lane game Nash and level-k share).

To add a host decision model: write ``decide_x(situation, config=None, responses=None, *,
tables=None) -> HostDecision`` in a new module here (read the costs from
``tables or prepare_tables(...)``, finish with :func:`~planners.game.selection.host_decision`
and ``model="x"``, extras in ``details``), then register it in ``stackelberg_env/agents/host/``.

The decision. :func:`~planners.game.stackelberg.decide` gives the host's lane-change decision alpha
and acceleration a_x, eq. (21)-(25), with each relevant obstacle vehicle best-responding over its
acceleration grid Phi^2 and costs evaluated on states predicted over a decision horizon
(:class:`~planners.params.GameConfig`). Both it and the Table I solver are *pessimistic*
Stackelberg solutions: when the follower is indifferent between several responses (its
best-response set gamma^2 has ties), the leader assumes the one that is worst for itself, as the
max in eq. (21) says.

Departures from the paper.

Longitudinal safety during a lane change. Eq. (1) drops the longitudinal term the instant
|alpha| = 1, yet the host stays behind its leader for the first part of the manoeuvre and ends
behind the target lane's leader. Taken literally, a host that has decided to change lanes ignores
the car in front of it (in our runs it drove into Case 3's V1 while waiting for a gap). With
``GameConfig.keep_longitudinal_safety`` (default) the |alpha| = 1 safety is eq. (5) plus eq. (2)
against the vehicle ahead in the current lane at the prediction instants before
``lane_exit_time`` and against the target lane's vehicle ahead after it.

Gap-aware eq. (10). Eq. (10) lets any vehicle ahead bound the host's desired speed v_bar, however
far. With ``GameConfig.target_gap_time`` (default 1.8 s, ``target_gap_min`` 2 m) a leader in the
current or the target lane bounds v_bar only at the prediction instants where its gap to the host
(holding its current speed) is below ``target_gap_min + target_gap_time * v_host``; the turn
signal's lane speeds use the lowest v_bar within the horizon. ``target_gap_time = inf`` gives
eq. (10) exactly. Without it, Case 2's host braked to V3's speed as soon as V3 came within
``ahead_range`` (48 m ahead, at t = 13 s), while it was passing V1, and returned at X = 447 m (paper: ~320 m).
Hysteresis (``GameConfig.target_gap_hysteresis``, :func:`~planners.game.predictions.bounding_lanes`):
the current lane's leader, once it bounds v_bar, keeps bounding it until its gap exceeds the
desired gap by ``target_gap_hysteresis * v_host``; without it a host following at about the
desired gap chattered (Case 1 with an aggressive V2: a_x -0.5 / 0 / +0.5 every step from 7 to
14 s, spikes to +2).

Lane-change intention. Section III.A describes the interaction as: the host signals, the obstacle
vehicle reacts, the host continues or stays. We model the announcement explicitly
(:func:`~planners.game.selection.announce`): the host's ``intention`` holds every adjacent lane that
is faster (eq. (10) target speed above the current lane's by ``desire_margin``) while the game
still says "stay", and only the chosen side once the game says go. The followers of the intended
lanes respond (eq. 22; see :mod:`stackelberg_env.agents.followers.style`), which is how both of
Case 3's V2 and V4 (lov and rov of eq. 24-25) react to a host in the middle lane.
``turn_signal`` is the preferred side (the chosen one, else the cheapest intended one).
"""

from __future__ import annotations

from .types import Car, CostTable, Follower, HostDecision, Side, Situation, StackelbergDecision
from .ties import best_response_set, ranked_best_responses, smallest_best_response, smallest_best_responses
from .matrix import (
    MatrixGameResult,
    NashGameResult,
    cost_matrices,
    level_k_actions,
    pure_nash_equilibria,
    security_strategy,
    solve_matrix_game,
    solve_nash_game,
)
from .predictions import bounding_lanes
from .followers import (
    FollowerBatch,
    best_responses_after,
    follower_cost_batch,
    follower_cost_batch_after,
    follower_cost_grid,
    follower_cost_now,
)
from .tables import PreparedTables, prepare_tables, side_cost_tables, stay_costs
from .selection import announce, choose_alpha, host_decision, select_option
from .stackelberg import decide, decide_on
from .lane import HostDecisionModel, LaneGame, LaneProfile, SideGame, lane_game
from .nash import decide_nash, nash_profile
from .level_k import decide_level_k, level_k_profile, level_k_response
from .belief import decide_with_belief

__all__ = [
    "Car", "Follower", "Side", "Situation", "CostTable", "HostDecision", "StackelbergDecision",
    "best_response_set", "smallest_best_responses", "smallest_best_response", "ranked_best_responses",
    "MatrixGameResult", "solve_matrix_game", "cost_matrices", "NashGameResult", "pure_nash_equilibria",
    "security_strategy", "solve_nash_game", "level_k_actions",
    "bounding_lanes",
    "FollowerBatch", "follower_cost_grid", "follower_cost_batch", "follower_cost_batch_after", "follower_cost_now", "best_responses_after",
    "stay_costs", "side_cost_tables", "PreparedTables", "prepare_tables",
    "choose_alpha", "announce", "select_option", "host_decision",
    "decide", "decide_on", "HostDecisionModel", "SideGame", "LaneGame", "LaneProfile", "lane_game",
    "decide_nash", "nash_profile", "decide_level_k", "level_k_profile", "level_k_response",
    "decide_with_belief",
]
