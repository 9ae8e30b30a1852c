"""Stackelberg decision game of the host (leader) and obstacle vehicles (followers), Section III.D.

* :func:`solve_matrix_game`: finite bimatrix games, eq. (21)-(22), as Table I.
* :func:`decide`: the host's lane-change decision alpha and acceleration a_x,
  eq. (21)-(25), with each relevant obstacle vehicle best-responding over its
  acceleration grid Phi^2 and costs evaluated on states predicted over a
  decision horizon (:class:`~planners.params.GameConfig`).

Both are *pessimistic* Stackelberg solutions: when the follower is indifferent
between several responses (its best-response set gamma^2 has ties), the leader
assumes the one that is worst for itself, as the max in eq. (21) says.

Longitudinal safety during a lane change. Eq. (1) drops the longitudinal term
the instant |alpha| = 1, yet the host stays behind its leader for the first
part of the manoeuvre and ends behind the target lane's leader. Taken
literally, a host that has decided to change lanes ignores the car in front
of it (in our runs it drove into Case 3's V1 while waiting for a gap). With
``GameConfig.keep_longitudinal_safety`` (default) the |alpha| = 1 safety is
eq. (5) plus eq. (2) against the vehicle ahead in the current lane at the
prediction instants before ``lane_exit_time`` and against the target lane's
vehicle ahead after it.

Lane-change intention. Section III.A describes the interaction as: the host
signals, the obstacle vehicle reacts, the host continues or stays. We model the
announcement explicitly: the host's ``intention`` holds every adjacent lane
that is faster (eq. (10) target speed above the current lane's by
``desire_margin``) while the game still says "stay", and only the chosen side
once the game says go. The followers of the intended lanes respond (eq. 22;
see ``stackelberg_env.policies``), which is how both of Case 3's V2 and V4
(lov and rov of eq. 24-25) react to a host in the middle lane.
``turn_signal`` is the preferred side (the chosen one, else the cheapest
intended one).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from styles import Weights

from . import costs
from .params import GameConfig

FloatArray = NDArray[np.float64]

__all__ = [
    "MatrixGameResult",
    "solve_matrix_game",
    "best_response_set",
    "Car",
    "Follower",
    "Side",
    "Situation",
    "CostTable",
    "StackelbergDecision",
    "side_cost_tables",
    "stay_costs",
    "follower_cost_grid",
    "decide",
]


# ---------------------------------------------------------------------------
# Finite games (Table I)
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class MatrixGameResult:
    """Pessimistic Stackelberg equilibrium of a bimatrix game (row = leader, column = follower)."""

    leader_action: int
    follower_action: int
    leader_cost: float
    follower_cost: float


def _as_cost_matrix(name: str, value: ArrayLike) -> FloatArray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim != 2 or arr.shape[0] < 1 or arr.shape[1] < 1:
        raise ValueError(f"{name} must be a non-empty 2-D array (n_leader_actions, n_follower_actions), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must contain only finite numbers")
    return arr


def best_response_set(follower_costs: ArrayLike, tolerance: float = 1e-9) -> NDArray[np.bool_]:
    """gamma^2 of eq. (22), row by row: True where a column attains the row's minimum.

    Ties are costs within ``tolerance * (1 + |min|)`` of the minimum.
    """
    f = np.asarray(follower_costs, dtype=float)
    row_min = f.min(axis=-1, keepdims=True)
    return f <= row_min + tolerance * (1.0 + np.abs(row_min))


def _pessimistic_rows(leader: FloatArray, follower: FloatArray, tolerance: float) -> tuple[FloatArray, NDArray[np.int64]]:
    """Per leader row: worst leader cost over the follower's best responses, and that column."""
    mask = best_response_set(follower, tolerance)
    masked = np.where(mask, leader, -np.inf)
    cols = np.argmax(masked, axis=-1)
    worst = np.take_along_axis(masked, cols[..., None], axis=-1)[..., 0]
    return worst, cols


def solve_matrix_game(leader_costs: ArrayLike, follower_costs: ArrayLike, tolerance: float = 1e-9) -> MatrixGameResult:
    """Pessimistic Stackelberg equilibrium, eq. (21)-(22), of a finite game.

    leader_costs, follower_costs : array-likes of shape (n_leader_actions, n_follower_actions);
        entry [i, j] is the cost when the leader plays i and the follower j.

    The leader picks the row minimizing the worst of its costs over the
    follower's best-response set for that row. Ties between rows go to the
    lowest index; ties inside the worst case to the lowest column.
    """
    leader = _as_cost_matrix("leader_costs", leader_costs)
    follower = _as_cost_matrix("follower_costs", follower_costs)
    if leader.shape != follower.shape:
        raise ValueError(
            f"leader_costs and follower_costs must have the same shape, got {leader.shape} and {follower.shape}"
        )
    worst, cols = _pessimistic_rows(leader, follower, tolerance)
    row = int(np.argmin(worst))
    col = int(cols[row])
    return MatrixGameResult(row, col, float(leader[row, col]), float(follower[row, col]))


# ---------------------------------------------------------------------------
# The continuous-space decision of eq. (21)-(25)
# ---------------------------------------------------------------------------


def _check_number(owner: str, name: str, value: float, low: float | None = None) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{owner}.{name} must be a finite number, got {value!r}")
    if low is not None and value < low:
        raise ValueError(f"{owner}.{name} must be >= {low}, got {value!r}")


@dataclass(frozen=True)
class Car:
    """Longitudinal snapshot of a vehicle: position X [m] and speed v_x [m/s] (>= 0)."""

    x: float
    v: float

    def __post_init__(self) -> None:
        _check_number("Car", "x", self.x)
        _check_number("Car", "v", self.v, 0.0)


@dataclass(frozen=True)
class Follower:
    """An obstacle vehicle in a target lane: its state, Table II weights and its own vehicle ahead."""

    car: Car
    weights: Weights
    ahead: Car | None = None
    name: str = ""


@dataclass(frozen=True)
class Side:
    """What the host sees in one adjacent lane.

    follower : the obstacle vehicle that plays the follower for this side (nearest by |dX|)
    ahead : the host's vehicle ahead in that lane, other than the follower
    lateral_accel : |a_y| of the lane change from the last MPC plan (eq. (8)); None = nominal
    """

    follower: Follower | None = None
    ahead: Car | None = None
    lateral_accel: float | None = None


@dataclass(frozen=True)
class Situation:
    """Input of :func:`decide`. Lanes are numbered as the paper: 1 is the leftmost.

    ``left`` / ``right`` must be given exactly when that lane exists.
    """

    host: Car
    lane: int
    n_lanes: int
    v_max: float
    ahead: Car | None = None
    left: Side | None = None
    right: Side | None = None

    def __post_init__(self) -> None:
        if isinstance(self.n_lanes, bool) or not isinstance(self.n_lanes, int) or self.n_lanes < 1:
            raise ValueError(f"Situation.n_lanes must be an integer >= 1, got {self.n_lanes!r}")
        if isinstance(self.lane, bool) or not isinstance(self.lane, int) or not 1 <= self.lane <= self.n_lanes:
            raise ValueError(f"Situation.lane must be an integer in [1, {self.n_lanes}], got {self.lane!r}")
        _check_number("Situation", "v_max", self.v_max, 0.0)
        if self.v_max <= 0:
            raise ValueError(f"Situation.v_max must be > 0, got {self.v_max!r}")
        if (self.left is not None) != (self.lane > 1):
            raise ValueError(f"Situation.left must be given exactly when lane {self.lane} has a left neighbour")
        if (self.right is not None) != (self.lane < self.n_lanes):
            raise ValueError(f"Situation.right must be given exactly when lane {self.lane} has a right neighbour")

    def side(self, alpha: int) -> Side | None:
        return self.left if alpha == -1 else self.right if alpha == 1 else None


@dataclass(frozen=True)
class CostTable:
    """The game of one lane-change option: leader and follower costs on the host x follower grid."""

    alpha: int
    host_accels: FloatArray
    follower_accels: FloatArray
    leader: FloatArray
    follower: FloatArray
    worst_case: FloatArray
    response_index: NDArray[np.int64]


@dataclass(frozen=True)
class StackelbergDecision:
    """Outcome of :func:`decide`.

    alpha : lane change chosen, -1 left, 0 keep, +1 right
    accel : host longitudinal acceleration a_x [m/s^2]
    turn_signal : preferred side (-1, 0, +1)
    intention : sides the host announces it wants to move to (what followers react to)
    leader_cost : the host's worst-case cost of (alpha, accel)
    option_costs : best worst-case cost of each available alpha
    responses : predicted follower response [m/s^2] per side at that side's best host row
    tables : the full cost tables per side, for inspection
    """

    alpha: int
    accel: float
    turn_signal: int
    intention: tuple[int, ...]
    leader_cost: float
    option_costs: Mapping[int, float]
    responses: Mapping[int, float]
    tables: Mapping[int, CostTable] = field(repr=False)


def _within(car: Car | None, host: Car, max_ahead: float) -> Car | None:
    if car is None or car.x - host.x > max_ahead:
        return None
    return car


def _const_speed(car: Car | None, t: FloatArray, v_max: float) -> tuple[FloatArray, FloatArray] | None:
    if car is None:
        return None
    return costs.predict_longitudinal(car.x, car.v, 0.0, t, max(v_max, car.v))


def stay_costs(situation: Situation, config: GameConfig) -> FloatArray:
    """Host cost of alpha = 0 for every host acceleration, eq. (1)-(4), (8)-(11), averaged over the horizon."""
    p = config.cost
    t = config.sample_times()
    grid = config.host_grid()
    xh, vh = costs.predict_longitudinal(situation.host.x, situation.host.v, grid[:, None], t[None, :], situation.v_max)
    ahead = _const_speed(_within(situation.ahead, situation.host, config.ahead_range), t, situation.v_max)
    if ahead is None:
        longitudinal = np.zeros_like(xh)
        v_bar = np.full_like(vh, situation.v_max)
    else:
        longitudinal = costs.host_longitudinal_safety(xh, vh, ahead[0], ahead[1], p)
        v_bar = costs.target_speed(situation.v_max, ahead[1])
    safety = costs.host_safety(0, longitudinal, 0.0)
    comfort = costs.host_comfort(0, grid[:, None], 0.0, p)
    efficiency = costs.efficiency_cost(vh, v_bar) + config.lane_speed_weight * costs.lane_speed_deficit(situation.v_max, v_bar)
    return costs.host_cost(safety, comfort, efficiency, config.host_weights).mean(axis=-1)


def follower_cost_grid(
    follower: Follower,
    host_x: ArrayLike,
    host_v: ArrayLike,
    t: FloatArray,
    follower_accels: FloatArray,
    v_limit: float,
    config: GameConfig,
    engaged: bool,
    v_cap: float | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Follower cost eq. (12)-(20) on a grid, before averaging over the horizon.

    host_x, host_v : predicted host trajectory, shape (..., n_t) (broadcast against the follower grid
        on a new second-to-last axis: the result has shape (..., n_f, n_t))
    engaged : True when the host signals a change into this follower's lane (|alpha| = 1 in eq. (12)):
        safety is the lateral cost eq. (16); otherwise eq. (13) against the follower's vehicle ahead
        (the host counts as that vehicle while it is in front in the same lane, which callers arrange
        by passing the host as ``follower.ahead``).
    v_limit : v^max of eq. (19) [m/s]
    v_cap : physical speed bound of the predictions, eq. (23) (default ``v_limit``) [m/s]

    Returns (total cost, lateral safety term) with shape (..., n_f, n_t); the lateral term is
    the host's eq. (5) as well (eq. (16)), so the caller need not recompute it.
    """
    p = config.cost
    hx = np.asarray(host_x, dtype=float)[..., None, :]
    hv = np.asarray(host_v, dtype=float)[..., None, :]
    cap = v_limit if v_cap is None else v_cap
    fx, fv = costs.predict_longitudinal(follower.car.x, follower.car.v, follower_accels[:, None], t[None, :], cap)
    own = _const_speed(follower.ahead, t, cap)
    own_v = np.full_like(t, np.inf) if own is None else own[1]
    comfort = costs.obstacle_comfort(follower_accels[:, None], p)
    if engaged:
        lateral = costs.lateral_safety(hx, hv, fx, fv, p)
        host_in_front = hx > fx
        v_ahead = np.where(host_in_front, hv, own_v)
        safety = costs.obstacle_safety(1, 0.0, lateral)
    else:
        lateral = np.zeros(np.broadcast_shapes(hx.shape, fx.shape))
        if own is None:
            longitudinal = np.zeros_like(fx)
        else:
            longitudinal = costs.host_longitudinal_safety(fx, fv, own[0], own[1], p)
        v_ahead = own_v
        safety = costs.obstacle_safety(0, longitudinal, 0.0)
    v_bar = costs.target_speed(v_limit, v_ahead)
    efficiency = costs.efficiency_cost(fv, v_bar)
    total = costs.obstacle_cost(safety, comfort, efficiency, follower.weights)
    return np.broadcast_to(total, np.broadcast_shapes(total.shape, lateral.shape)), lateral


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
    p = config.cost
    t = config.sample_times()
    host_grid = config.host_grid()
    xh, vh = costs.predict_longitudinal(situation.host.x, situation.host.v, host_grid[:, None], t[None, :], situation.v_max)
    a_y = config.nominal_lateral_accel if side.lateral_accel is None else side.lateral_accel
    comfort = costs.host_comfort(alpha, host_grid[:, None, None], a_y, p)
    ahead = _const_speed(_within(side.ahead, situation.host, config.ahead_range), t, situation.v_max)
    v_ahead_lane = np.full_like(t, np.inf) if ahead is None else ahead[1]
    longitudinal = np.zeros_like(xh)
    if config.keep_longitudinal_safety:
        current = _const_speed(_within(situation.ahead, situation.host, config.ahead_range), t, situation.v_max)
        before_exit = t < config.lane_exit_time
        for leader_traj, mask in ((current, before_exit), (ahead, ~before_exit)):
            if leader_traj is not None:
                term = costs.host_longitudinal_safety(xh, vh, leader_traj[0], leader_traj[1], p)
                longitudinal = longitudinal + np.where(mask, term, 0.0)
    longitudinal = longitudinal[:, None, :]

    follower = side.follower
    if follower is None or abs(follower.car.x - situation.host.x) > config.interaction_range:
        follower_grid = np.zeros(1)
        lateral = np.zeros((host_grid.size, 1, t.size))
        v_bar = costs.target_speed(situation.v_max, v_ahead_lane)[None, None, :]
        efficiency = costs.efficiency_cost(vh[:, None, :], v_bar) + config.lane_speed_weight * costs.lane_speed_deficit(situation.v_max, v_bar)
        leader = costs.host_cost(costs.host_safety(alpha, 0.0, lateral) + longitudinal, comfort, efficiency, config.host_weights)
        leader = leader.mean(axis=-1)
        follower_costs = np.zeros_like(leader)
    else:
        if responses is None:
            follower_grid = config.follower_grid()
            f_total, lateral = follower_cost_grid(follower, xh, vh, t, follower_grid, situation.v_max, config, engaged=True)
            fx, fv = costs.predict_longitudinal(follower.car.x, follower.car.v, follower_grid[:, None], t[None, :], situation.v_max)
            fx, fv = fx[None], fv[None]  # (1, n_f, n_t)
        else:
            follower_grid = np.asarray(responses, dtype=float).reshape(host_grid.size)
            if not np.all(np.isfinite(follower_grid)):
                raise ValueError("responses must be finite accelerations, one per host acceleration")
            fx, fv = costs.predict_longitudinal(follower.car.x, follower.car.v, follower_grid[:, None], t[None, :], situation.v_max)
            fx, fv = fx[:, None, :], fv[:, None, :]  # (n_h, 1, n_t): row i meets its own response
            lateral = costs.lateral_safety(xh[:, None, :], vh[:, None, :], fx, fv, p)
            f_total = np.zeros_like(lateral)  # the follower's own cost is not the model here
        # A follower clearly ahead of the host bounds the host's eq. (10) speed in that lane.
        follower_ahead = (fx - xh[:, None, :]) >= p.l_v
        v_ahead = np.minimum(v_ahead_lane[None, None, :], np.where(follower_ahead, fv, np.inf))
        v_bar = costs.target_speed(situation.v_max, v_ahead)
        efficiency = costs.efficiency_cost(vh[:, None, :], v_bar) + config.lane_speed_weight * costs.lane_speed_deficit(situation.v_max, v_bar)
        safety = costs.host_safety(alpha, 0.0, lateral) + longitudinal
        leader = costs.host_cost(safety, comfort, efficiency, config.host_weights).mean(axis=-1)
        follower_costs = f_total.mean(axis=-1)
    worst, cols = _pessimistic_rows(leader, follower_costs, config.tie_tolerance)
    return CostTable(alpha, host_grid, follower_grid, leader, follower_costs, worst, cols)


def _lane_target_speed(situation: Situation, alpha: int, config: GameConfig) -> float:
    """eq. (10) at the current instant for lane delta + alpha (used for the turn signal)."""
    v = situation.v_max
    if alpha == 0:
        ahead = _within(situation.ahead, situation.host, config.ahead_range)
        return min(v, ahead.v) if ahead is not None else v
    side = situation.side(alpha)
    assert side is not None
    ahead = _within(side.ahead, situation.host, config.ahead_range)
    if ahead is not None:
        v = min(v, ahead.v)
    f = side.follower
    if f is not None and f.car.x - situation.host.x >= config.cost.l_v and f.car.x - situation.host.x <= config.ahead_range:
        v = min(v, f.car.v)
    return v


def decide(
    situation: Situation, config: GameConfig | None = None, responses: Mapping[int, ArrayLike] | None = None
) -> StackelbergDecision:
    """The host's decision (alpha*, a_x*), eq. (21)-(25).

    Every available alpha is a block of leader rows; within each block the
    follower of that side best-responds over Phi^2, the leader keeps the worst
    case over ties, and the decision is the overall minimum. On exact ties,
    keeping the lane wins over changing, and left over right.

    responses : optional ``{alpha: accelerations per host row}`` replacing the
        style best response of that side's follower (see :func:`side_cost_tables`).
    """
    config = config or GameConfig()
    responses = responses or {}
    stay = stay_costs(situation, config)
    grid = config.host_grid()
    best_row = {0: int(np.argmin(stay))}
    option_costs = {0: float(stay[best_row[0]])}
    tables: dict[int, CostTable] = {}
    predicted: dict[int, float] = {}
    for alpha in (-1, 1):
        if situation.side(alpha) is None:
            continue
        table = side_cost_tables(situation, alpha, config, responses.get(alpha))
        tables[alpha] = table
        row = int(np.argmin(table.worst_case))
        best_row[alpha] = row
        option_costs[alpha] = float(table.worst_case[row])
        external = alpha in responses and table.leader.shape[1] == 1 and table.follower_accels.size == grid.size
        if external:
            predicted[alpha] = float(table.follower_accels[row])
        elif table.follower_accels.size > 1:
            predicted[alpha] = float(table.follower_accels[table.response_index[row]])
    alpha_star = 0
    for alpha in (-1, 1):
        if alpha in option_costs and option_costs[alpha] < option_costs[alpha_star]:
            alpha_star = alpha
    accel = float(grid[best_row[alpha_star]])

    signal = alpha_star
    intention: tuple[int, ...] = (alpha_star,) if alpha_star != 0 else ()
    if alpha_star == 0:
        current = _lane_target_speed(situation, 0, config)
        wanted = [a for a in (-1, 1) if a in option_costs and _lane_target_speed(situation, a, config) > current + config.desire_margin]
        if wanted:
            signal = min(wanted, key=lambda a: (option_costs[a], a))
            intention = tuple(wanted)
    return StackelbergDecision(
        alpha=alpha_star,
        accel=accel,
        turn_signal=signal,
        intention=intention,
        leader_cost=option_costs[alpha_star],
        option_costs=option_costs,
        responses=predicted,
        tables=tables,
    )
