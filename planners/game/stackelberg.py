"""The paper's host: the pessimistic Stackelberg decision of eq. (21)-(25) on the prepared tables."""

from __future__ import annotations

from typing import Mapping

from numpy.typing import ArrayLike

from ..params import GameConfig
from .selection import host_decision, response_at, select_option
from .tables import PreparedTables, prepare_tables
from .types import CostTable, HostDecision, Situation

__all__ = ["decide", "decide_on"]


def decide_on(tables: PreparedTables, situation: Situation | None = None) -> HostDecision:
    """:func:`decide` on prepared tables, for ``situation`` (default: the prepared one), which may
    differ from the prepared one only in the sides' ``lateral_accel``. The same feedback gives the
    same numbers (kept with the tables; each call returns its own decision with its own dicts)."""
    situation = situation or tables.situation
    kept = tables.kept("stackelberg")
    key = tuple(None if situation.side(a) is None else situation.side(a).lateral_accel for a in (-1, 1))  # type: ignore[union-attr]
    d = kept.get(key)
    if d is None:
        d = kept[key] = _solve(tables, situation)
    return HostDecision(d.alpha, d.accel, d.turn_signal, d.intention, d.leader_cost, dict(d.option_costs), dict(d.responses), dict(d.tables), d.model)


def _solve(tables: PreparedTables, situation: Situation) -> HostDecision:
    side_tables: dict[int, CostTable] = {}
    for alpha in (-1, 1):
        side = situation.side(alpha)
        if side is not None:
            side_tables[alpha] = tables.table(alpha, side.lateral_accel)
    sel = select_option(tables.stay, {a: t.worst_case for a, t in side_tables.items()})
    predicted = {}
    for alpha, table in side_tables.items():
        r = response_at(table, sel.best_row[alpha], alpha in tables.external)
        if r is not None:
            predicted[alpha] = r
    row = sel.best_row[sel.alpha]
    choice = (sel.alpha, float(tables.pred.host_grid[row]), sel.option_costs[sel.alpha])
    return host_decision(situation, tables.config, choice, sel.option_costs, predicted, side_tables, "stackelberg")


def decide(
    situation: Situation,
    config: GameConfig | None = None,
    responses: Mapping[int, ArrayLike] | None = None,
    *,
    tables: PreparedTables | None = None,
) -> HostDecision:
    """The host's decision (alpha*, a_x*), eq. (21)-(25).

    Every available alpha is a block of leader rows; within each block the
    follower of that side best-responds over Phi^2, the leader keeps the worst
    case over ties, and the decision is the overall minimum. On exact ties,
    keeping the lane wins over changing, and left over right.

    responses : optional ``{alpha: accelerations per host row}`` replacing the
        style best response of that side's follower (see :func:`~planners.game.tables.side_cost_tables`).
    tables : the :func:`~planners.game.tables.prepare_tables` of this situation (up to the sides'
        ``lateral_accel``), config and responses, kept by a caller that re-decides with new a_y
        feedback (the Fig. 7 loop): the same numbers, without recomputing what the feedback does not change.
    """
    if tables is None:
        tables = prepare_tables(situation, config or GameConfig(), responses)
    return decide_on(tables, situation)
