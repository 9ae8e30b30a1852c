"""Eq. (23) predictions of one decision and the lane speeds of eq. (10) they give.

* :func:`predict` : every accelerated prediction a decision needs (the host grid and each engaged
  follower's Phi^2) in one stacked evaluation of eq. (23), :func:`planners.costs.predict_rows`;
* :func:`const_speed` : eq. (23) at zero acceleration, for the vehicles that do not play;
* :func:`lane_leader_speed`, :func:`bounding_lanes`, :func:`lane_target_speed` : the gap-aware
  eq. (10) and its hysteresis (see :mod:`planners.game` for the departures from the paper).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Mapping

import numpy as np
from numpy.typing import NDArray

from .. import costs
from ..params import GameConfig
from .types import Car, Follower, Situation

FloatArray = NDArray[np.float64]

__all__ = [
    "Predictions",
    "predict",
    "grids",
    "within",
    "const_speed",
    "engaged_follower",
    "lane_leader_speed",
    "bounding_lanes",
    "lane_target_speed",
    "frozen",
]


def within(car: Car | None, host: Car, max_ahead: float) -> Car | None:
    if car is None or car.x - host.x > max_ahead:
        return None
    return car


def const_speed(car: Car | None, t: FloatArray) -> tuple[FloatArray, FloatArray] | None:
    """Eq. (23) at zero acceleration, X = X_0 + v_x t and v_x constant [m, m/s].

    The same numbers :func:`~planners.costs.predict_longitudinal` gives for ``accel = 0``
    (no saturation can occur), without its saturation bookkeeping.
    """
    if car is None:
        return None
    return car.x + car.v * t, np.full_like(t, car.v)


def lane_leader_speed(
    leader: tuple[FloatArray, FloatArray] | None, host: Car, config: GameConfig, t: FloatArray, latched: bool = False
) -> FloatArray:
    """v^ahead of eq. (10) per prediction instant, ``inf`` where the leader does not bound v_bar.

    Gap-aware eq. (10) (``GameConfig.target_gap_time``, :func:`~planners.costs.gap_bounded_leader_speed`):
    the gap is the leader's constant-speed prediction against the host holding its current speed, so
    the bound is a property of the lane at each instant, the same for every host acceleration.
    latched : the leader bounded v_bar at the previous decision; the desired gap is then longer by
    ``target_gap_hysteresis * v_host`` (hysteresis, see :func:`bounding_lanes`).
    """
    if leader is None:
        return np.full_like(t, np.inf)
    gap = leader[0] - (host.x + host.v * t) - config.cost.l_v
    min_gap = config.target_gap_min + (config.target_gap_hysteresis * host.v if latched else 0.0)
    return costs.gap_bounded_leader_speed(gap, leader[1], host.v, min_gap, config.target_gap_time)


def _lane_leader(situation: Situation, alpha: int, config: GameConfig, t: FloatArray) -> tuple[FloatArray, FloatArray] | None:
    """Constant-speed prediction of the host's vehicle ahead in lane delta + alpha (within ahead_range)."""
    car = situation.ahead if alpha == 0 else situation.side(alpha).ahead  # type: ignore[union-attr]
    return const_speed(within(car, situation.host, config.ahead_range), t)


LATCHED_LANES = (0,)


def bounding_lanes(situation: Situation, config: GameConfig) -> frozenset:
    """The lanes (0, and -1 / +1 where they exist) whose vehicle ahead bounds the host's gap-aware
    eq. (10) at some prediction instant of this decision: the ``Situation.latched`` of the next one.

    Hysteresis (not in the paper). The desired gap ``target_gap_min + target_gap_time * v_host``
    moves with the host's own speed, and a leader bounds v_bar only at the instants where the gap is
    below it. A host following at about that gap saw the number of bounded instants change from step
    to step as its speed moved by 0.05 m/s, its cost rows jumped, and its a_x chattered -0.5 / 0 /
    +0.5 every step with spikes to +2 m/s^2 (Case 1 with an aggressive V2, 7-14 s). The paper's
    eq. (10), where any leader bounds v_bar, cannot do that (its Fig. 9 is smooth). Once a leader
    bounds, it now keeps bounding until its gap exceeds the desired gap by
    ``target_gap_hysteresis * v_host``; 0 turns the hysteresis off.
    """
    t = grids(config)[0]
    out = set()
    for alpha in LATCHED_LANES:
        if alpha != 0 and situation.side(alpha) is None:
            continue
        leader = _lane_leader(situation, alpha, config, t)
        if leader is not None and np.isfinite(lane_leader_speed(leader, situation.host, config, t, alpha in situation.latched)).any():
            out.add(alpha)
    return frozenset(out)


def frozen(*arrays: FloatArray) -> None:
    for a in arrays:
        a.flags.writeable = False


@dataclass(frozen=True)
class Predictions:
    """Eq. (23) predictions one decision needs, from one batched evaluation.

    host : (X, v_x) of the host grid, shape (n_h, n_t); followers : alpha -> (X, v_x) of that
    side's follower over Phi^2, shape (n_f, n_t) (only sides whose follower is in range).
    """

    t: FloatArray
    host_grid: FloatArray
    follower_grid: FloatArray
    host: tuple[FloatArray, FloatArray]
    followers: Mapping[int, tuple[FloatArray, FloatArray]]


def engaged_follower(situation: Situation, alpha: int, config: GameConfig) -> Follower | None:
    side = situation.side(alpha)
    follower = None if side is None else side.follower
    if follower is None or abs(follower.car.x - situation.host.x) > config.interaction_range:
        return None
    return follower


@lru_cache(maxsize=8)
def grids(config: GameConfig) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(prediction instants, host grid, Phi^2) of ``config``, read-only (a pure function's memo)."""
    out = (config.sample_times(), config.host_grid(), config.follower_grid())
    frozen(*out)
    return out


@lru_cache(maxsize=16)
def _stacked_accels(config: GameConfig, n_followers: int) -> FloatArray:
    """Column of accelerations of :func:`_predict`: the host grid, then Phi^2 once per follower; read-only."""
    _, host_grid, follower_grid = grids(config)
    column = np.concatenate([host_grid] + [follower_grid] * n_followers)[:, None]
    frozen(column)
    return column


def predict(situation: Situation, config: GameConfig) -> Predictions:
    """All accelerated predictions of a decision (host grid and both sides' followers over Phi^2) in
    one call of eq. (23): rows are stacked, so every entry is computed as a separate call would."""
    t, host_grid, follower_grid = grids(config)
    cars = [situation.host]
    sides = []
    for alpha in (-1, 1):
        follower = engaged_follower(situation, alpha, config)
        if follower is not None:
            sides.append(alpha)
            cars.append(follower.car)
    n_h, n_f = host_grid.size, follower_grid.size
    counts = [n_h] + [n_f] * len(sides)
    x0 = np.repeat([float(c.x) for c in cars], counts)
    v0 = np.repeat([float(c.v) for c in cars], counts)
    accels = _stacked_accels(config, len(sides))
    x, v = costs.predict_rows(x0, v0, accels[:, 0], t, situation.v_max)
    followers = {a: (x[n_h + k * n_f : n_h + (k + 1) * n_f], v[n_h + k * n_f : n_h + (k + 1) * n_f]) for k, a in enumerate(sides)}
    return Predictions(t, host_grid, follower_grid, (x[:n_h], v[:n_h]), followers)



def lane_target_speed(situation: Situation, alpha: int, config: GameConfig) -> float:
    """eq. (10) for lane delta + alpha (used for the turn signal): the lowest v_bar the lane's vehicle
    ahead imposes within the decision horizon (gap-aware, see :func:`_lane_leader_speed`; with
    ``target_gap_time = inf`` that is eq. (10) at the current instant)."""
    v = situation.v_max
    t = grids(config)[0]
    if alpha == 0:
        ahead = const_speed(within(situation.ahead, situation.host, config.ahead_range), t)
        return min(v, float(lane_leader_speed(ahead, situation.host, config, t, 0 in situation.latched).min()))
    side = situation.side(alpha)
    assert side is not None
    ahead = const_speed(within(side.ahead, situation.host, config.ahead_range), t)
    v = min(v, float(lane_leader_speed(ahead, situation.host, config, t, alpha in situation.latched).min()))
    f = side.follower
    if f is not None and f.car.x - situation.host.x >= config.cost.l_v and f.car.x - situation.host.x <= config.ahead_range:
        v = min(v, f.car.v)
    return v
