"""The host's cost tables of one decision, and the one memo every host model decides on.

* :func:`stay_costs` : the host's cost of alpha = 0 per host acceleration, eq. (1)-(4), (8)-(11);
* :func:`side_cost_tables` : the game of changing to an adjacent lane, the host's eq. (5)-(11)
  against the follower's eq. (12)-(20) on the host x follower grid, with the pessimistic rows of
  eq. (21);
* :class:`PreparedTables` (:func:`prepare_tables`) : everything of these that does not depend on the
  MPC's a_y feedback, computed once per host step; the Fig. 7 loop re-decides on it with a new
  |a_y| in eq. (8) only. Every model (Stackelberg, Nash, level-k, belief) reads its tables from it.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from styles import get_style

from .. import costs
from ..params import GameConfig
from .followers import follower_costs_on_track
from .predictions import Predictions, const_speed, engaged_follower, frozen, lane_leader_speed, predict, within
from .ties import best_response_set
from .types import CostTable, Side, Situation

FloatArray = NDArray[np.float64]

__all__ = ["stay_costs", "side_cost_tables", "PreparedTables", "prepare_tables", "lane_end_cost"]


@dataclass(frozen=True)
class _SideParts:
    """The a_y-independent part of one side's game: everything but the comfort term eq. (8).

    safety, efficiency : host terms of eq. (11) on the (n_h, n_f, n_t) grid; follower : the
    horizon-averaged follower costs (n_h, n_f); mask : the follower's best-response set, eq. (22).
    """

    alpha: int
    follower_grid: FloatArray
    safety: FloatArray
    efficiency: FloatArray
    follower: FloatArray
    mask: NDArray[np.bool_]


def _host_longitudinal(situation: Situation, side: Side, config: GameConfig, pred: Predictions) -> FloatArray:
    """Eq. (2) during a lane change (``keep_longitudinal_safety``, module docstring), (n_h, 1, n_t)."""
    xh, vh = pred.host
    longitudinal = np.zeros_like(xh)
    if config.keep_longitudinal_safety:
        ahead = const_speed(within(side.ahead, situation.host, config.ahead_range), pred.t)
        current = const_speed(within(situation.ahead, situation.host, config.ahead_range), pred.t)
        before_exit = pred.t < config.lane_exit_time
        for leader_traj, mask in ((current, before_exit), (ahead, ~before_exit)):
            if leader_traj is not None:
                term = costs.host_longitudinal_safety(xh, vh, leader_traj[0], leader_traj[1], config.cost)
                longitudinal = longitudinal + np.where(mask, term, 0.0)
    return longitudinal[:, None, :]


def _side_parts(situation: Situation, alpha: int, config: GameConfig, pred: Predictions, responses: ArrayLike | None) -> _SideParts:
    side = situation.side(alpha)
    if side is None:
        raise ValueError(f"alpha={alpha} leads off the road from lane {situation.lane} of {situation.n_lanes}")
    p, t = config.cost, pred.t
    xh, vh = pred.host
    ahead = const_speed(within(side.ahead, situation.host, config.ahead_range), t)
    v_ahead_lane = lane_leader_speed(ahead, situation.host, config, t, alpha in situation.latched)
    longitudinal = _host_longitudinal(situation, side, config, pred)
    follower = engaged_follower(situation, alpha, config)
    if follower is None:
        follower_grid = np.zeros(1)
        lateral = np.zeros((pred.host_grid.size, 1, t.size))
        v_bar = costs.target_speed(situation.v_max, v_ahead_lane)[None, None, :]
        f_mean = np.zeros((pred.host_grid.size, 1))
    else:
        if responses is None:
            follower_grid = pred.follower_grid
            fx, fv = pred.followers[alpha]
            f_total, lateral = follower_costs_on_track(follower, xh, vh, (fx, fv), t, follower_grid, situation.v_max, config, engaged=True)
            fx, fv = fx[None], fv[None]  # (1, n_f, n_t)
        else:
            follower_grid = np.asarray(responses, dtype=float).reshape(pred.host_grid.size)
            if not np.all(np.isfinite(follower_grid)):
                raise ValueError("responses must be finite accelerations, one per host acceleration")
            fx, fv = costs.predict_longitudinal(follower.car.x, follower.car.v, follower_grid[:, None], t[None, :], situation.v_max)
            fx, fv = fx[:, None, :], fv[:, None, :]  # (n_h, 1, n_t): row i meets its own response
            lateral = costs.lateral_safety(xh[:, None, :], vh[:, None, :], fx, fv, p)
            f_total = np.zeros_like(lateral)  # the follower's own cost is not the model here
        # A follower clearly ahead of the host bounds the host's eq. (10) speed in that lane.
        follower_ahead = (fx - xh[:, None, :]) >= p.l_v
        v_bar = costs.target_speed(situation.v_max, np.minimum(v_ahead_lane[None, None, :], np.where(follower_ahead, fv, np.inf)))
        f_mean = f_total.mean(axis=-1)
    efficiency = costs.efficiency_cost(vh[:, None, :], v_bar) + config.lane_speed_weight * costs.lane_speed_deficit(situation.v_max, v_bar)
    safety = lateral + longitudinal  # eq. (1) at |alpha| = 1 (host_safety(alpha, 0.0, lateral) is lateral exactly)
    if situation.lane_ends:  # the deadline of a lane that ends: the current one before the exit, the target one after
        before_exit = t < config.lane_exit_time
        for a, mask in ((0, before_exit), (alpha, ~before_exit)):
            end = situation.lane_end(a)
            if end is not None:
                safety = safety + np.where(mask, lane_end_cost(xh, end, situation.v_max, config), 0.0)[:, None, :]
    return _SideParts(alpha, follower_grid, safety, efficiency, f_mean, best_response_set(f_mean, config.tie_tolerance))


def _side_table(parts: _SideParts, lateral_accel: float | None, config: GameConfig, host_grid: FloatArray) -> CostTable:
    """Add the comfort term eq. (8) at |a_y| = ``lateral_accel`` and solve the pessimistic rows, eq. (21)."""
    a_y = config.nominal_lateral_accel if lateral_accel is None else lateral_accel
    comfort = costs.host_comfort(parts.alpha, host_grid[:, None, None], a_y, config.cost)
    total = costs.host_cost(parts.safety, comfort, parts.efficiency, config.host_weights)
    leader = total.sum(axis=-1) / total.shape[-1]  # what .mean(axis=-1) computes, without its wrapper
    masked = np.where(parts.mask, leader, -np.inf)
    cols = np.argmax(masked, axis=-1)
    worst = masked[np.arange(masked.shape[0]), cols]
    return CostTable(parts.alpha, host_grid, parts.follower_grid, leader, parts.follower, worst, cols)


def side_cost_tables(situation: Situation, alpha: int, config: GameConfig, responses: ArrayLike | None = None) -> CostTable:
    """The game of changing to lane delta + alpha: eq. (5)-(11) for the host, (12)-(20) for the follower.

    Rows are host accelerations, columns follower accelerations (one column
    when the target lane has no follower). Costs are averaged over the
    decision horizon's prediction instants.

    responses : optional predicted follower acceleration for every host row, shape (n_host,),
        from a response model other than the style best response (e.g. a learned policy queried
        on counterfactual observations). The table then has one column per row holding that
        response: ``follower_accels`` has shape (n_host,), ``leader`` and ``follower`` (n_host, 1).
    """
    side = situation.side(alpha)
    if side is None:
        raise ValueError(f"alpha={alpha} leads off the road from lane {situation.lane} of {situation.n_lanes}")
    pred = predict(situation, config)
    return _side_table(_side_parts(situation, alpha, config, pred, responses), side.lateral_accel, config, pred.host_grid)



def _stay_from(situation: Situation, config: GameConfig, pred: Predictions) -> FloatArray:
    p = config.cost
    xh, vh = pred.host
    ahead = const_speed(within(situation.ahead, situation.host, config.ahead_range), pred.t)
    if ahead is None:
        longitudinal = np.zeros_like(xh)
        v_bar = np.full_like(vh, situation.v_max)
    else:
        longitudinal = costs.host_longitudinal_safety(xh, vh, ahead[0], ahead[1], p)
        v_bar = np.broadcast_to(costs.target_speed(situation.v_max, lane_leader_speed(ahead, situation.host, config, pred.t, 0 in situation.latched)), vh.shape)
    safety = costs.host_safety(0, longitudinal, 0.0)
    end = situation.lane_end(0) if situation.lane_ends else None
    if end is not None:
        safety = safety + lane_end_cost(xh, end, situation.v_max, config)
    comfort = costs.host_comfort(0, pred.host_grid[:, None], 0.0, p)
    efficiency = costs.efficiency_cost(vh, v_bar) + config.lane_speed_weight * costs.lane_speed_deficit(situation.v_max, v_bar)
    return costs.host_cost(safety, comfort, efficiency, config.host_weights).mean(axis=-1)


def lane_end_cost(xh: FloatArray, end: float, v_max: float, config: GameConfig) -> FloatArray:
    """The deadline of a lane that ends at s = ``end`` (issue 26; not in the paper, whose lanes go on),
    at predicted host positions ``xh``: lane_end_weight * max(0, 1 - tau / T)^2 with
    tau = (end - X) / v_max the time to the end at the speed limit and T = ``lane_end_time``; it
    grows to lane_end_weight as the end comes near. Added to eq. (1)'s safety term where the host
    is in that lane."""
    short = np.maximum(1.0 - (end - xh) / (v_max * config.lane_end_time), 0.0)
    return config.lane_end_weight * short * short


def stay_costs(situation: Situation, config: GameConfig) -> FloatArray:
    """Host cost of alpha = 0 for every host acceleration, eq. (1)-(4), (8)-(11), averaged over the horizon."""
    return _stay_from(situation, config, predict(situation, config))



def _with_style(situation: Situation, alpha: int, style: str) -> Situation:
    """``situation`` with side ``alpha``'s follower weighted by ``style``'s Table II weights."""
    side = situation.side(alpha)
    assert side is not None and side.follower is not None
    follower = replace(side.follower, weights=get_style(style).weights)
    new_side = replace(side, follower=follower)
    return replace(situation, left=new_side) if alpha == -1 else replace(situation, right=new_side)


@dataclass(frozen=True, eq=False)
class PreparedTables:
    """What the decisions of one host step share, before the MPC's a_y feedback enters (Fig. 7).

    Within one host step the Fig. 7 loop re-decides with a new |a_y| in eq. (8) only; everything
    else (predictions eq. (23), safety and efficiency terms, follower costs and best-response sets
    eq. (22), the stay costs) is the same and is computed once here, on first use (memoized: the
    same a_y gives the same table, and a model's decision may be kept with :meth:`kept`).
    Decisions on it give exactly the numbers of deciding on the full situation.

    situation : the situation prepared (its sides' ``lateral_accel`` are not read)
    responses : ``{alpha: accelerations per host row}`` replacing that side's style best response
    external : the sides whose follower plays ``responses`` (a side that exists)
    """

    situation: Situation
    config: GameConfig
    pred: Predictions
    stay: FloatArray
    responses: Mapping[int, ArrayLike]
    external: frozenset[int]
    _memo: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def host_grid(self) -> FloatArray:
        return self.pred.host_grid

    def alphas(self) -> tuple[int, ...]:
        """The sides that exist (-1 left, +1 right), in that order."""
        return tuple(a for a in (-1, 1) if self.situation.side(a) is not None)

    def parts(self, alpha: int, style: "str | None" = None) -> "_SideParts":
        """Side ``alpha``'s a_y-independent game; ``style``: its follower weighted by that style's
        Table II weights (None: as given, with ``responses`` if any)."""
        key = ("parts", alpha, style)
        parts = self._memo.get(key)
        if parts is None:
            situation = self.situation if style is None else _with_style(self.situation, alpha, style)
            parts = _side_parts(situation, alpha, self.config, self.pred, self.responses.get(alpha) if style is None else None)
            frozen(parts.safety, parts.efficiency, parts.follower, parts.mask)
            self._memo[key] = parts
        return parts

    @property
    def sides(self) -> Mapping[int, "_SideParts"]:
        """``{alpha: parts(alpha)}`` of every side that exists."""
        return {a: self.parts(a) for a in self.alphas()}

    def table(self, alpha: int, lateral_accel: float | None, style: "str | None" = None) -> CostTable:
        """The side's :class:`CostTable` at |a_y| = ``lateral_accel`` (None: nominal)."""
        key = ("table", alpha, lateral_accel, style)
        table = self._memo.get(key)
        if table is None:
            table = _side_table(self.parts(alpha, style), lateral_accel, self.config, self.host_grid)
            frozen(table.leader, table.worst_case, table.response_index)
            self._memo[key] = table
        return table

    def kept(self, name: str) -> dict:
        """A dict the model ``name`` keeps its own results in for this step (e.g. its decision per
        a_y); the tables' own entries have tuple keys, so a model's name cannot clash with them."""
        return self._memo.setdefault(name, {})


def prepare_tables(situation: Situation, config: GameConfig | None = None, responses: Mapping[int, ArrayLike] | None = None) -> PreparedTables:
    """The :class:`PreparedTables` of ``situation``: its predictions and stay costs now, each side's
    tables when first asked for."""
    config = config or GameConfig()
    responses = dict(responses or {})
    pred = predict(situation, config)
    stay = _stay_from(situation, config, pred)
    frozen(stay)
    external = frozenset(a for a in responses if a in (-1, 1) and situation.side(a) is not None) if responses else frozenset()
    return PreparedTables(situation, config, pred, stay, responses, external)
