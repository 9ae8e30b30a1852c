"""From row costs to a :class:`~planners.game.types.HostDecision`: the one option selection and
announcement every host model shares.

* :func:`select_option` : the lowest row of each lane-change block, then :func:`choose_alpha`;
* :func:`announce` : the lane-change intention and turn signal (see :mod:`planners.game`);
* :func:`response_at` : the follower response a table predicts at a host row;
* :func:`host_decision` : the decision's fields from the chosen option.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np
from numpy.typing import NDArray

from ..params import GameConfig
from .predictions import lane_target_speed
from .types import CostTable, HostDecision, Situation

FloatArray = NDArray[np.float64]

__all__ = ["choose_alpha", "announce", "Selection", "select_option", "response_at", "host_decision"]


def choose_alpha(option_costs: Mapping[int, float]) -> int:
    """The lane-change option with the lowest cost, eq. (21); exact ties keep the lane, then go left."""
    alpha_star = 0
    for alpha in (-1, 1):
        if alpha in option_costs and option_costs[alpha] < option_costs[alpha_star]:
            alpha_star = alpha
    return alpha_star


def announce(situation: Situation, config: GameConfig, alpha: int, option_costs: Mapping[int, float]) -> tuple[int, tuple[int, ...]]:
    """(turn_signal, intention) of a decision (the lane-change intention, see :mod:`planners.game`).

    A chosen change is signalled and intended alone; while keeping the lane, the host intends every
    available side whose eq. (10) speed beats the current lane's by ``desire_margin`` and signals
    the cheapest of those (ties to the left). In a lane that ends (``Situation.lane_ends``) every
    side that goes on further is wanted too.
    """
    if alpha != 0:
        return alpha, (alpha,)
    current = lane_target_speed(situation, 0, config)
    wanted = [a for a in (-1, 1) if a in option_costs and lane_target_speed(situation, a, config) > current + config.desire_margin]
    end = situation.lane_end(0) if situation.lane_ends else None
    if end is not None:  # a lane that ends: every side that goes on further is wanted (issue 26)
        wanted = [a for a in (-1, 1) if a in option_costs and (a in wanted or (situation.lane_end(a) or math.inf) > end)]
    if not wanted:
        return 0, ()
    return min(wanted, key=lambda a: (option_costs[a], a)), tuple(wanted)


@dataclass(frozen=True)
class Selection:
    """The chosen option: alpha, each block's lowest row and each block's cost."""

    alpha: int
    best_row: Mapping[int, int]
    option_costs: Mapping[int, float]


def select_option(stay: FloatArray, row_costs: Mapping[int, FloatArray]) -> Selection:
    """Eq. (21) on per-row leader costs: the lowest row of the stay block and of each side's block
    (``row_costs[alpha]``, first row on ties), then :func:`choose_alpha`."""
    best_row = {0: int(np.argmin(stay))}
    option_costs = {0: float(stay[best_row[0]])}
    for alpha in (-1, 1):
        if alpha in row_costs:
            row = best_row[alpha] = int(np.argmin(row_costs[alpha]))
            option_costs[alpha] = float(row_costs[alpha][row])
    return Selection(choose_alpha(option_costs), best_row, option_costs)


def response_at(table: CostTable, row: int, external: bool = False) -> "float | None":
    """The follower response [m/s^2] ``table`` predicts at host row ``row``: the external model's
    (one column per row) or the pessimistic best response's; None when the side has no follower."""
    if external and table.leader.shape[1] == 1 and table.follower_accels.size == table.host_accels.size:
        return float(table.follower_accels[row])
    if table.follower_accels.size > 1:
        return float(table.follower_accels[table.response_index[row]])
    return None


def host_decision(
    situation: Situation,
    config: GameConfig,
    choice: "tuple[int, float, float]",
    option_costs: Mapping[int, float],
    responses: Mapping[int, float],
    tables: Mapping[int, CostTable],
    model: str,
    details: "Mapping[str, Any] | None" = None,
) -> HostDecision:
    """The decision of the option ``choice`` = (alpha, a_x [m/s^2], leader cost), announced by
    :func:`announce` on ``option_costs``."""
    alpha, accel, cost = choice
    signal, intention = announce(situation, config, alpha, option_costs)
    return HostDecision(alpha, accel, signal, intention, cost, option_costs, responses, tables, model, dict(details or {}))
