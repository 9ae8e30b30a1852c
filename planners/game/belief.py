"""The belief-aware host decision: eq. (21)-(25) as a Bayesian Stackelberg game.

The model, its row cost in each mode and the departure from the paper are described in
:mod:`planners.inference` (the public path; the belief update is in :mod:`planners.beliefs`); this module decides on the
prepared tables, one table per (side, style hypothesis).
"""

from __future__ import annotations

from typing import Mapping

import numpy as np
from numpy.typing import NDArray

from ..beliefs import InferenceConfig, checked_beliefs, map_style, plausible_styles
from ..params import GameConfig
from .selection import host_decision, response_at, select_option
from .tables import PreparedTables, prepare_tables
from .types import CostTable, HostDecision, Situation

FloatArray = NDArray[np.float64]

__all__ = ["decide_with_belief"]


def _belief_rows(
    tables: PreparedTables, situation: Situation, alpha: int, p: Mapping[str, float], top: str, inference: InferenceConfig
) -> tuple[dict[str, CostTable], FloatArray]:
    """Per-hypothesis tables of side ``alpha`` and the row costs under the belief ``p``:
    the expectation of eq. (21)'s worst case over the hypotheses, or its max over the plausible ones."""
    side = situation.side(alpha)
    a_y = side.lateral_accel  # type: ignore[union-attr]
    if inference.mode == "expected":
        used = [k for k in p if p[k] > 0.0]
    else:
        used = list(plausible_styles(p, inference.plausibility_threshold))
    if side.follower is None:  # type: ignore[union-attr]  # no follower: every hypothesis gives the same table
        hyp = {top: tables.table(alpha, a_y)}
        return hyp, hyp[top].worst_case
    hyp = {k: tables.table(alpha, a_y, style=k) for k in dict.fromkeys([*used, top])}
    if inference.mode == "expected":
        cost = p[used[0]] * hyp[used[0]].worst_case
        for k in used[1:]:
            cost = cost + p[k] * hyp[k].worst_case
    else:
        cost = np.max(np.stack([hyp[k].worst_case for k in used]), axis=0)
    return hyp, cost


def _sides_under_beliefs(tables: PreparedTables, situation: Situation, checked, inference: InferenceConfig):
    """Per side: the table reported, the row costs, the hypotheses' tables, the MAP style."""
    shown: dict[int, CostTable] = {}
    row_costs: dict[int, FloatArray] = {}
    per_hypothesis: dict[int, dict[str, CostTable]] = {}
    map_styles: dict[int, tuple[str, float]] = {}
    for alpha in tables.alphas():
        if alpha not in checked:
            shown[alpha] = tables.table(alpha, situation.side(alpha).lateral_accel)  # type: ignore[union-attr]
            row_costs[alpha] = shown[alpha].worst_case
            continue
        top, top_p = map_style(checked[alpha])
        map_styles[alpha] = (top, top_p)
        hyp, cost = _belief_rows(tables, situation, alpha, checked[alpha], top, inference)
        per_hypothesis[alpha], row_costs[alpha] = hyp, cost
        t = hyp[top]
        shown[alpha] = CostTable(t.alpha, t.host_accels, t.follower_accels, t.leader, t.follower, cost, t.response_index)
    return shown, row_costs, per_hypothesis, map_styles


def decide_with_belief(
    situation: Situation,
    beliefs: Mapping[int, Mapping[str, float]],
    config: GameConfig | None = None,
    inference: InferenceConfig | None = None,
    memo: "dict | None" = None,
    *,
    tables: PreparedTables | None = None,
) -> HostDecision:
    """The host's decision (alpha*, a_x*) under style beliefs: eq. (21)-(25) as a Bayesian
    Stackelberg game (see :mod:`planners.inference` for the row cost of each mode).

    beliefs : ``{alpha: {style name: probability}}`` for alpha in {-1 (left), +1 (right)}; the
        follower of a side with a belief is evaluated under each hypothesis' Table II weights
        and its ``Follower.weights`` are ignored. Sides without a belief use their weights as
        :func:`~planners.game.stackelberg.decide` does.
    config : the game (default ``GameConfig()``)
    inference : mode and plausibility threshold (default ``InferenceConfig()``); sigma, floor
        and prior play no part here
    tables : the step's :class:`~planners.game.tables.PreparedTables` (the Fig. 7 loop passes one
        to every round): what does not depend on the a_y feedback is then computed once
    memo : the older form of ``tables``: an empty dict kept for one host step (the prepared tables
        are kept in it)

    In the result (``model == "belief"``), for a side with a belief, ``option_costs`` and
    ``leader_cost`` are the belief-aggregated costs; ``tables[alpha]`` is the MAP hypothesis' table
    whose ``worst_case`` holds the aggregated row costs; ``responses[alpha]`` is the MAP
    hypothesis' response at the chosen row. ``details``: ``beliefs`` (validated copies),
    ``map_styles`` ``{alpha: (style, probability)}``, ``hypothesis_responses``
    ``{alpha: {style: response at that side's best row}}`` and ``mode``.
    Hypotheses with probability 0 are skipped in ``"expected"`` mode (they contribute nothing).
    A belief with probability 1 on the follower's true style gives ``decide(situation, config)``.
    """
    config = config or GameConfig()
    inference = inference or InferenceConfig()
    checked = checked_beliefs(situation, beliefs)
    if tables is None:
        tables = memo.get("tables") if memo is not None else None
        if tables is None:
            tables = prepare_tables(situation, config)
            if memo is not None:
                memo["tables"] = tables
    shown, row_costs, per_hypothesis, map_styles = _sides_under_beliefs(tables, situation, checked, inference)
    sel = select_option(tables.stay, row_costs)
    predicted = {a: r for a, t in shown.items() if (r := response_at(t, sel.best_row[a])) is not None}
    by_hypothesis = {
        a: {k: r for k, t in hyp.items() if (r := response_at(t, sel.best_row[a])) is not None} for a, hyp in per_hypothesis.items()
    }
    row = sel.best_row[sel.alpha]
    choice = (sel.alpha, float(tables.host_grid[row]), sel.option_costs[sel.alpha])
    details = {"beliefs": checked, "map_styles": map_styles, "hypothesis_responses": by_hypothesis, "mode": inference.mode}
    return host_decision(situation, config, choice, sel.option_costs, predicted, shown, "belief", details)
