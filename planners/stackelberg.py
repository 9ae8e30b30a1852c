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

Gap-aware eq. (10). Eq. (10) lets any vehicle ahead bound the host's desired speed v_bar, however
far. With ``GameConfig.target_gap_time`` (default 1.5 s, ``target_gap_min`` 2 m) a leader in the
current or the target lane bounds v_bar only at the prediction instants where its gap to the host
(holding its current speed) is below ``target_gap_min + target_gap_time * v_host``; the turn signal's
lane speeds use the lowest v_bar within the horizon. ``target_gap_time = inf`` gives eq. (10)
exactly. Without it, Case 2's host braked to V3's speed as soon as V3 came within ``ahead_range``
(48 m ahead, at t = 13 s), while it was passing V1, and returned at X = 447 m (paper: ~320 m).
Hysteresis (``GameConfig.target_gap_hysteresis``, :func:`bounding_lanes`): the current lane's
leader, once it bounds v_bar, keeps bounding it until its gap exceeds the desired gap by
``target_gap_hysteresis * v_host``; without it a host following at about the desired gap chattered
(Case 1 with an aggressive V2: a_x -0.5 / 0 / +0.5 every step from 7 to 14 s, spikes to +2).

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
from functools import lru_cache
from typing import Mapping, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from styles import Weights

from . import costs, kernels
from .params import GameConfig, _finite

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


@dataclass(frozen=True)
class Car:
    """Longitudinal snapshot of a vehicle: position X [m] and speed v_x [m/s] (>= 0)."""

    x: float
    v: float

    def __post_init__(self) -> None:
        _finite("Car", "x", self.x)
        _finite("Car", "v", self.v, 0.0)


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
    latched : lanes (0 current, -1 left, +1 right) whose vehicle ahead bounded the host's gap-aware
        eq. (10) at the previous decision; it keeps bounding until its gap exceeds the desired gap by
        ``GameConfig.target_gap_hysteresis`` (see :func:`bounding_lanes`)
    """

    host: Car
    lane: int
    n_lanes: int
    v_max: float
    ahead: Car | None = None
    left: Side | None = None
    right: Side | None = None
    latched: frozenset = frozenset()

    def __post_init__(self) -> None:
        if not isinstance(self.latched, frozenset) or not self.latched <= {-1, 0, 1}:
            raise ValueError(f"Situation.latched must be a frozenset of lane offsets in {{-1, 0, 1}}, got {self.latched!r}")
        if isinstance(self.n_lanes, bool) or not isinstance(self.n_lanes, int) or self.n_lanes < 1:
            raise ValueError(f"Situation.n_lanes must be an integer >= 1, got {self.n_lanes!r}")
        if isinstance(self.lane, bool) or not isinstance(self.lane, int) or not 1 <= self.lane <= self.n_lanes:
            raise ValueError(f"Situation.lane must be an integer in [1, {self.n_lanes}], got {self.lane!r}")
        _finite("Situation", "v_max", self.v_max, 0.0, strict=True)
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


def _const_speed(car: Car | None, t: FloatArray) -> tuple[FloatArray, FloatArray] | None:
    """Eq. (23) at zero acceleration, X = X_0 + v_x t and v_x constant [m, m/s].

    The same numbers :func:`~planners.costs.predict_longitudinal` gives for ``accel = 0``
    (no saturation can occur), without its saturation bookkeeping.
    """
    if car is None:
        return None
    return car.x + car.v * t, np.full_like(t, car.v)


def _lane_leader_speed(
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
    return _const_speed(_within(car, situation.host, config.ahead_range), t)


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
    t = _grids(config)[0]
    out = set()
    for alpha in LATCHED_LANES:
        if alpha != 0 and situation.side(alpha) is None:
            continue
        leader = _lane_leader(situation, alpha, config, t)
        if leader is not None and np.isfinite(_lane_leader_speed(leader, situation.host, config, t, alpha in situation.latched)).any():
            out.add(alpha)
    return frozenset(out)


def _frozen(*arrays: FloatArray) -> None:
    for a in arrays:
        a.flags.writeable = False


@dataclass(frozen=True)
class _Predictions:
    """Eq. (23) predictions one decision needs, from one batched evaluation.

    host : (X, v_x) of the host grid, shape (n_h, n_t); followers : alpha -> (X, v_x) of that
    side's follower over Phi^2, shape (n_f, n_t) (only sides whose follower is in range).
    """

    t: FloatArray
    host_grid: FloatArray
    follower_grid: FloatArray
    host: tuple[FloatArray, FloatArray]
    followers: Mapping[int, tuple[FloatArray, FloatArray]]


def _engaged_follower(situation: Situation, alpha: int, config: GameConfig) -> Follower | None:
    side = situation.side(alpha)
    follower = None if side is None else side.follower
    if follower is None or abs(follower.car.x - situation.host.x) > config.interaction_range:
        return None
    return follower


@lru_cache(maxsize=8)
def _grids(config: GameConfig) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(prediction instants, host grid, Phi^2) of ``config``, read-only (a pure function's memo)."""
    out = (config.sample_times(), config.host_grid(), config.follower_grid())
    _frozen(*out)
    return out


@lru_cache(maxsize=16)
def _stacked_accels(config: GameConfig, n_followers: int) -> FloatArray:
    """Column of accelerations of :func:`_predict`: the host grid, then Phi^2 once per follower; read-only."""
    _, host_grid, follower_grid = _grids(config)
    column = np.concatenate([host_grid] + [follower_grid] * n_followers)[:, None]
    _frozen(column)
    return column


def _predict(situation: Situation, config: GameConfig) -> _Predictions:
    """All accelerated predictions of a decision (host grid and both sides' followers over Phi^2) in
    one call of eq. (23): rows are stacked, so every entry is computed as a separate call would."""
    t, host_grid, follower_grid = _grids(config)
    cars = [situation.host]
    sides = []
    for alpha in (-1, 1):
        follower = _engaged_follower(situation, alpha, config)
        if follower is not None:
            sides.append(alpha)
            cars.append(follower.car)
    n_h, n_f = host_grid.size, follower_grid.size
    counts = [n_h] + [n_f] * len(sides)
    x0 = np.repeat([float(c.x) for c in cars], counts)
    v0 = np.repeat([float(c.v) for c in cars], counts)
    accels = _stacked_accels(config, len(sides))
    fast = kernels.predict_rows(x0, v0, accels[:, 0], t, situation.v_max)  # the same numbers, one call
    x, v = fast if fast is not None else costs.predict_longitudinal(x0[:, None], v0[:, None], accels, t[None, :], situation.v_max)
    followers = {a: (x[n_h + k * n_f : n_h + (k + 1) * n_f], v[n_h + k * n_f : n_h + (k + 1) * n_f]) for k, a in enumerate(sides)}
    return _Predictions(t, host_grid, follower_grid, (x[:n_h], v[:n_h]), followers)


def _stay_from(situation: Situation, config: GameConfig, pred: _Predictions) -> FloatArray:
    p = config.cost
    xh, vh = pred.host
    ahead = _const_speed(_within(situation.ahead, situation.host, config.ahead_range), pred.t)
    if ahead is None:
        longitudinal = np.zeros_like(xh)
        v_bar = np.full_like(vh, situation.v_max)
    else:
        longitudinal = costs.host_longitudinal_safety(xh, vh, ahead[0], ahead[1], p)
        v_bar = np.broadcast_to(costs.target_speed(situation.v_max, _lane_leader_speed(ahead, situation.host, config, pred.t, 0 in situation.latched)), vh.shape)
    safety = costs.host_safety(0, longitudinal, 0.0)
    comfort = costs.host_comfort(0, pred.host_grid[:, None], 0.0, p)
    efficiency = costs.efficiency_cost(vh, v_bar) + config.lane_speed_weight * costs.lane_speed_deficit(situation.v_max, v_bar)
    return costs.host_cost(safety, comfort, efficiency, config.host_weights).mean(axis=-1)


def stay_costs(situation: Situation, config: GameConfig) -> FloatArray:
    """Host cost of alpha = 0 for every host acceleration, eq. (1)-(4), (8)-(11), averaged over the horizon."""
    return _stay_from(situation, config, _predict(situation, config))


def _engaged_case(engaged: "bool | NDArray[np.bool_]") -> "bool | None":
    """True / False when ``engaged`` is (or is all) one value, None when it is mixed."""
    if engaged is True or engaged is False:
        return engaged
    e = np.asarray(engaged, dtype=bool)
    return True if e.all() else (False if not e.any() else None)


def _follower_terms(
    hx: FloatArray,
    hv: FloatArray,
    fx: FloatArray,
    fv: FloatArray,
    own: tuple[FloatArray, FloatArray] | None,
    engaged: "bool | NDArray[np.bool_]",
    accels: FloatArray,
    v_limit: ArrayLike,
    weights: Weights,
    p,
    lateral_wanted: bool = True,
) -> tuple[FloatArray, "FloatArray | None"]:
    """Eq. (12)-(20), element by element, on predicted host (hx, hv) and follower (fx, fv) states.

    own : (X, v_x) of the follower's own vehicle ahead, or None (an infinitely far leader gives the
        same numbers: eq. (13) is then exactly 0 and eq. (19) takes v^max); engaged : |alpha| of
        eq. (12), a bool or a bool array broadcasting against the result (then both branches are
        computed and each element takes its own). ``weights`` may hold arrays (one per follower).
    lateral_wanted : also return the lateral term eq. (16) (else None is returned in its place).
    """
    own_v = np.inf if own is None else own[1]
    comfort = costs.obstacle_comfort(accels, p)
    case = _engaged_case(engaged)
    lateral = None
    # eq. (12) with |alpha| in {0, 1} and the other term 0 is the remaining term itself (both are >= 0,
    # so obstacle_safety's 0 * x + 1 * y gives exactly y); it is taken directly
    if case is True:
        lateral = costs.lateral_safety(hx, hv, fx, fv, p)
        v_ahead = np.where(hx > fx, hv, own_v)
        safety = lateral
    else:
        longitudinal = np.zeros_like(fx) if own is None else costs.host_longitudinal_safety(fx, fv, own[0], own[1], p)
        if case is False:
            v_ahead, safety = own_v, longitudinal
        else:
            lateral_all = costs.lateral_safety(hx, hv, fx, fv, p)
            safety = np.where(engaged, lateral_all, longitudinal)
            v_ahead = np.where(engaged, np.where(hx > fx, hv, own_v), own_v)
            lateral = np.where(engaged, lateral_all, 0.0)
    v_bar = costs.target_speed(v_limit, v_ahead)
    efficiency = costs.efficiency_cost(fv, v_bar)
    total = costs.obstacle_cost(safety, comfort, efficiency, weights)
    if not lateral_wanted:
        return total, None
    shape = np.broadcast_shapes(hx.shape, fx.shape, total.shape)
    lateral = np.zeros(shape) if lateral is None else lateral
    return (total if total.shape == shape else np.broadcast_to(total, shape)), lateral


def _follower_costs(
    follower: Follower,
    hx: FloatArray,
    hv: FloatArray,
    follower_traj: tuple[FloatArray, FloatArray],
    t: FloatArray,
    follower_accels: FloatArray,
    v_limit: float,
    config: GameConfig,
    engaged: bool,
) -> tuple[FloatArray, FloatArray]:
    """Eq. (12)-(20) given the follower's predicted (X, v_x) over its grid; see :func:`follower_cost_grid`."""
    fx, fv = follower_traj
    own = _const_speed(follower.ahead, t)
    return _follower_terms(hx[..., None, :], hv[..., None, :], fx, fv, own, bool(engaged), follower_accels[:, None], v_limit, follower.weights, config.cost)


class _WeightArrays(NamedTuple):
    """Table II weights as arrays (one per follower); eq. (20) reads them as it reads a Weights."""

    safety: FloatArray
    comfort: FloatArray
    efficiency: FloatArray


@dataclass(frozen=True)
class FollowerBatch:
    """m followers as arrays of shape (m,), for :func:`follower_cost_batch`.

    x, v : position [m] and speed [m/s]; safety, comfort, efficiency : Table II weights;
    ahead_x, ahead_v : the follower's own vehicle ahead (``inf`` where there is none) [m, m/s];
    engaged : the host announces a change into its lane and it is that side's follower (eq. 12);
    v_limit : v^max of eq. (19) [m/s]; v_cap : speed bound of its predictions, eq. (23) [m/s].
    The arrays are read, never written (what is derived from them is kept with the batch).
    """

    x: FloatArray
    v: FloatArray
    safety: FloatArray
    comfort: FloatArray
    efficiency: FloatArray
    ahead_x: FloatArray
    ahead_v: FloatArray
    engaged: NDArray[np.bool_]
    v_limit: FloatArray
    v_cap: FloatArray

    @property
    def parts(self) -> "_BatchParts":
        """What every evaluation of this batch derives from it: kept by a batch made with
        :meth:`from_rows` (whose arrays are read-only; derived on first use), derived afresh for
        any other (whose arrays its owner may change between uses)."""
        kept = self.__dict__.get("_parts")
        if kept is not None:
            return kept
        made = self.__dict__.get("_table")
        if made is None:
            return _BatchParts.of(self)
        kept = self.__dict__["_parts"] = _BatchParts.of_table(*made)  # frozen: no attribute to set
        return kept

    @property
    def kernel_arrays(self) -> "tuple[FloatArray, NDArray[np.bool_]] | None":
        """(rows (m, 11), engaged (m,)), C-ordered and read-only, as the compiled kernels take them
        (:mod:`planners._numba_kernels`): kept by a batch made with :meth:`from_rows`, derived
        afresh for any other; None when the fields are not all arrays of one shape (m,) (float,
        and bool for ``engaged``), which only the numpy path takes."""
        kept = self.__dict__.get("_kernel_arrays")
        return kept if kept is not None else _kernel_arrays_of(self)

    def __getstate__(self) -> dict:
        # a pickled or copied batch travels without what it keeps: its arrays come back writable,
        # so it derives its parts at each use, as a batch built from its fields does
        return {k: v for k, v in self.__dict__.items() if k not in ("_parts", "_table", "_kernel_arrays")}

    @classmethod
    def from_rows(cls, rows: "list[tuple[float, ...]]", engaged: "list[bool]") -> "FollowerBatch":
        """A batch from one tuple per follower, (x, v, safety, comfort, efficiency, ahead_x, ahead_v,
        v_limit, v_cap) in the units of the fields, and its engaged flags: every field is a row of
        one array, and the leader's columns of :attr:`parts` are derived in plain floats on the way
        (same values as :meth:`_BatchParts.of`). The arrays are read-only."""
        full = []
        for r in rows:
            has = math.isfinite(r[5])
            v0 = r[6] if has else 0.0
            full.append((*r, v0, v0 if has else math.inf))
        by_row = np.array(full, dtype=float).reshape(-1, 11)
        by_row.flags.writeable = False  # the batch keeps what it derives from them: they must not change
        table = by_row.T
        flags = np.array(engaged, dtype=bool).reshape(-1)
        flags.flags.writeable = False
        batch = cls(x=table[0], v=table[1], safety=table[2], comfort=table[3], efficiency=table[4], ahead_x=table[5], ahead_v=table[6], engaged=flags, v_limit=table[7], v_cap=table[8])
        case = True if all(engaged) else (False if not any(engaged) else None)
        batch.__dict__["_table"] = (table, flags, case)  # kept with the batch (frozen: no attribute to set)
        batch.__dict__["_kernel_arrays"] = (by_row, flags)
        return batch


def _kernel_arrays_of(batch: FollowerBatch) -> "tuple[FloatArray, NDArray[np.bool_]] | None":
    fields_in = (batch.x, batch.v, batch.safety, batch.comfort, batch.efficiency, batch.ahead_x, batch.ahead_v, batch.v_limit, batch.v_cap)
    shape = np.shape(batch.x)
    if len(shape) != 1 or not all(isinstance(c, np.ndarray) and c.dtype == np.float64 and c.shape == shape for c in fields_in):
        return None
    if not (isinstance(batch.engaged, np.ndarray) and batch.engaged.dtype == np.bool_ and batch.engaged.shape == shape):
        return None
    has = np.isfinite(batch.ahead_x)
    v0 = np.where(has, batch.ahead_v, 0.0)
    rows = np.stack([*fields_in, v0, np.where(has, v0, np.inf)], axis=1)
    flags = batch.engaged.copy()
    rows.flags.writeable = False
    flags.flags.writeable = False
    return rows, flags


class _BatchParts(NamedTuple):
    """A batch's arrays as they enter eq. (12)-(20): (m,) and (m, 1, 1) columns, the own leader."""

    weights: "_WeightArrays"  # (m,)
    columns: "_WeightArrays"  # (m, 1, 1)
    x: FloatArray  # (m, 1, 1) ...
    v: FloatArray
    v_cap: FloatArray
    v_limit: FloatArray
    engaged: "bool | NDArray[np.bool_]"  # True / False when all alike, else the (m, 1, 1) flags
    engaged_now: "bool | NDArray[np.bool_]"  # the same, (m,)
    has_leader: NDArray[np.bool_]  # (m,)
    leader_x: FloatArray  # (m,), inf where there is none
    leader_v0: FloatArray  # (m,) its speed, 0 where there is none
    leader_v: FloatArray  # (m,) its speed, inf where there is none

    @classmethod
    def of_table(cls, table: FloatArray, flags: NDArray[np.bool_], case: "bool | None") -> "_BatchParts":
        """The parts of a batch made by :meth:`FollowerBatch.from_rows` from its (11, m) table."""
        weights = _WeightArrays(table[2], table[3], table[4])
        return cls(
            weights=weights, columns=_WeightArrays(*(w[:, None, None] for w in weights)),
            x=table[0][:, None, None], v=table[1][:, None, None], v_cap=table[8][:, None, None], v_limit=table[7][:, None, None],
            engaged=flags[:, None, None] if case is None else case, engaged_now=flags if case is None else case,
            has_leader=np.isfinite(table[5]), leader_x=table[5], leader_v0=table[9], leader_v=table[10],
        )

    @classmethod
    def of(cls, batch: FollowerBatch) -> "_BatchParts":
        # a missing leader (ahead_x = inf) is infinitely far and fast: eq. (13) is then exactly 0 and
        # eq. (19) takes v^max
        has = np.isfinite(batch.ahead_x)
        v0 = np.where(has, batch.ahead_v, 0.0)
        engaged = np.asarray(batch.engaged, dtype=bool)
        case = _engaged_case(engaged)
        weights = _WeightArrays(*(np.asarray(w, dtype=float) for w in (batch.safety, batch.comfort, batch.efficiency)))
        return cls(
            weights=weights, columns=_WeightArrays(*(_column(w) for w in weights)),
            x=_column(batch.x), v=_column(batch.v), v_cap=_column(batch.v_cap), v_limit=_column(batch.v_limit),
            engaged=engaged[:, None, None] if case is None else case, engaged_now=engaged if case is None else case,
            has_leader=has, leader_x=np.asarray(batch.ahead_x, dtype=float), leader_v0=v0, leader_v=np.where(has, v0, np.inf),
        )


def _column(a: ArrayLike) -> FloatArray:
    """(m,) -> (m, 1, 1): one value per follower, broadcast over its grid and horizon."""
    return np.asarray(a, dtype=float)[:, None, None]


def follower_cost_batch(batch: FollowerBatch, host_x: ArrayLike, host_v: ArrayLike, t: FloatArray, accels: ArrayLike, config: GameConfig) -> FloatArray:
    """:func:`follower_cost_grid` for m followers at once (one vectorized evaluation), shape (m, n_a, n_t).

    host_x, host_v : the host's predicted trajectory at ``t``, shape (n_t,), shared by every follower;
    accels : candidate accelerations, (n_a,) shared or (m, n_a) per follower [m/s^2].
    Every element equals what :func:`follower_cost_grid` gives for that follower alone.
    """
    q = batch.parts
    t = np.asarray(t, dtype=float)[None, None, :]
    a = np.asarray(accels, dtype=float)
    a = a[None, :, None] if a.ndim == 1 else a[:, :, None]
    fx, fv = costs.predict_longitudinal(q.x, q.v, a, t, q.v_cap)
    hx = np.asarray(host_x, dtype=float)[None, None, :]
    hv = np.asarray(host_v, dtype=float)[None, None, :]
    return _batch_terms(q, fx, fv, hx, hv, t, a, config)


def follower_cost_batch_after(
    batch: FollowerBatch, host: "tuple[float, float, float, float]", t: FloatArray, accels: ArrayLike, config: GameConfig
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """:func:`follower_cost_batch` after a host committing to constant acceleration: the host's
    track is predicted in the same eq. (23) evaluation as the followers' grids (one call for all).

    host : (X [m], v_x [m/s], a_x [m/s^2], speed bound [m/s]) of the host now.
    Returns (cost (m, n_a, n_t), host X (n_t,), host v_x (n_t,)); every element equals
    :func:`follower_cost_batch` given the host's own ``predict_longitudinal``.
    """
    q = batch.parts
    m = batch.x.size
    t = np.asarray(t, dtype=float)[None, None, :]
    grid = np.asarray(accels, dtype=float)
    a = np.empty((m + 1, grid.shape[-1], 1))
    a[:m, :, 0] = grid
    a[m] = host[2]
    rows = np.array([*batch.x.tolist(), host[0], *batch.v.tolist(), host[1], *batch.v_cap.tolist(), host[3]]).reshape(3, m + 1, 1, 1)
    x, v = costs.predict_longitudinal(rows[0], rows[1], a, t, rows[2])
    hx, hv = x[m:, :1, :], v[m:, :1, :]
    return _batch_terms(q, x[:m], v[:m], hx, hv, t, a[:m], config), hx[0, 0], hv[0, 0]


def _batch_terms(q: "_BatchParts", fx: FloatArray, fv: FloatArray, hx: FloatArray, hv: FloatArray, t: FloatArray, a: FloatArray, config: GameConfig) -> FloatArray:
    """Eq. (12)-(20) of a batch on its predicted grids (m, n_a, n_t), the host's track (1, 1, n_t)."""
    # the own leader at constant speed over the horizon
    own = (np.where(q.has_leader[:, None, None], q.leader_x[:, None, None] + q.leader_v0[:, None, None] * t, np.inf), q.leader_v[:, None, None])
    total, _ = _follower_terms(hx, hv, fx, fv, own, q.engaged, a, q.v_limit, q.columns, config.cost, lateral_wanted=False)
    return total if total.shape == fx.shape else np.array(np.broadcast_to(total, fx.shape))


def follower_cost_now(batch: FollowerBatch, host_x: float, host_v: float, accels: ArrayLike, config: GameConfig) -> FloatArray:
    """Eq. (12)-(20) of each follower at its current state having applied ``accels`` (m,), shape (m,).

    No prediction: every element equals :func:`follower_cost_batch` with the single instant t = 0
    (where eq. (23) gives back the current state exactly, and the own leader is where it is) and
    one candidate per follower. host_x [m], host_v [m/s] : the host's current state.
    With the compiled kernels (:mod:`planners.kernels`) the same numbers come from one call.
    """
    a = np.asarray(accels, dtype=float)
    fast = kernels.costs_now(batch, host_x, host_v, a, config)
    if fast is not None:
        return fast
    q = batch.parts
    fx, fv = np.asarray(batch.x, dtype=float), np.asarray(batch.v, dtype=float)
    # at t = 0 the own leader is where it is (X + v * 0 gives X back; its sign of zero cannot matter:
    # only X - X_follower - l_v enters eq. (13))
    own = (np.where(q.has_leader, q.leader_x, np.inf), q.leader_v)
    total, _ = _follower_terms(float(host_x), float(host_v), fx, fv, own, q.engaged_now, a, np.asarray(batch.v_limit, dtype=float), q.weights, config.cost, lateral_wanted=False)
    return total if total.shape == a.shape else np.array(np.broadcast_to(total, a.shape))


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
    cap = v_limit if v_cap is None else v_cap
    traj = costs.predict_longitudinal(follower.car.x, follower.car.v, follower_accels[:, None], t[None, :], cap)
    hx, hv = np.asarray(host_x, dtype=float), np.asarray(host_v, dtype=float)
    return _follower_costs(follower, hx, hv, traj, t, follower_accels, v_limit, config, engaged)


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


def _host_longitudinal(situation: Situation, side: Side, config: GameConfig, pred: _Predictions) -> FloatArray:
    """Eq. (2) during a lane change (``keep_longitudinal_safety``, module docstring), (n_h, 1, n_t)."""
    xh, vh = pred.host
    longitudinal = np.zeros_like(xh)
    if config.keep_longitudinal_safety:
        ahead = _const_speed(_within(side.ahead, situation.host, config.ahead_range), pred.t)
        current = _const_speed(_within(situation.ahead, situation.host, config.ahead_range), pred.t)
        before_exit = pred.t < config.lane_exit_time
        for leader_traj, mask in ((current, before_exit), (ahead, ~before_exit)):
            if leader_traj is not None:
                term = costs.host_longitudinal_safety(xh, vh, leader_traj[0], leader_traj[1], config.cost)
                longitudinal = longitudinal + np.where(mask, term, 0.0)
    return longitudinal[:, None, :]


def _side_parts(situation: Situation, alpha: int, config: GameConfig, pred: _Predictions, responses: ArrayLike | None) -> _SideParts:
    side = situation.side(alpha)
    if side is None:
        raise ValueError(f"alpha={alpha} leads off the road from lane {situation.lane} of {situation.n_lanes}")
    p, t = config.cost, pred.t
    xh, vh = pred.host
    ahead = _const_speed(_within(side.ahead, situation.host, config.ahead_range), t)
    v_ahead_lane = _lane_leader_speed(ahead, situation.host, config, t, alpha in situation.latched)
    longitudinal = _host_longitudinal(situation, side, config, pred)
    follower = _engaged_follower(situation, alpha, config)
    if follower is None:
        follower_grid = np.zeros(1)
        lateral = np.zeros((pred.host_grid.size, 1, t.size))
        v_bar = costs.target_speed(situation.v_max, v_ahead_lane)[None, None, :]
        f_mean = np.zeros((pred.host_grid.size, 1))
    else:
        if responses is None:
            follower_grid = pred.follower_grid
            fx, fv = pred.followers[alpha]
            f_total, lateral = _follower_costs(follower, xh, vh, (fx, fv), t, follower_grid, situation.v_max, config, engaged=True)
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
    pred = _predict(situation, config)
    return _side_table(_side_parts(situation, alpha, config, pred, responses), side.lateral_accel, config, pred.host_grid)


def _lane_target_speed(situation: Situation, alpha: int, config: GameConfig) -> float:
    """eq. (10) for lane delta + alpha (used for the turn signal): the lowest v_bar the lane's vehicle
    ahead imposes within the decision horizon (gap-aware, see :func:`_lane_leader_speed`; with
    ``target_gap_time = inf`` that is eq. (10) at the current instant)."""
    v = situation.v_max
    t = _grids(config)[0]
    if alpha == 0:
        ahead = _const_speed(_within(situation.ahead, situation.host, config.ahead_range), t)
        return min(v, float(_lane_leader_speed(ahead, situation.host, config, t, 0 in situation.latched).min()))
    side = situation.side(alpha)
    assert side is not None
    ahead = _const_speed(_within(side.ahead, situation.host, config.ahead_range), t)
    v = min(v, float(_lane_leader_speed(ahead, situation.host, config, t, alpha in situation.latched).min()))
    f = side.follower
    if f is not None and f.car.x - situation.host.x >= config.cost.l_v and f.car.x - situation.host.x <= config.ahead_range:
        v = min(v, f.car.v)
    return v


@dataclass(frozen=True)
class PreparedDecision:
    """What :func:`decide` computes before the MPC's a_y feedback enters (Fig. 7).

    Within one host step the Fig. 7 loop re-decides with a new |a_y| in eq. (8) only; everything
    else (predictions eq. (23), safety and efficiency terms, follower costs and best-response sets
    eq. (22), the stay costs) is the same and is computed once here. ``decide`` on the result
    gives exactly the numbers of :func:`decide` on the full situation.
    """

    situation: Situation
    config: GameConfig
    host_grid: FloatArray
    stay: FloatArray
    sides: Mapping[int, _SideParts]
    external: frozenset[int]
    _tables: dict = field(default_factory=dict, compare=False, repr=False)  # (alpha, a_y) -> CostTable
    _decisions: dict = field(default_factory=dict, compare=False, repr=False)  # (a_y left, a_y right) -> decision

    def table(self, alpha: int, lateral_accel: float | None) -> CostTable:
        """The side's :class:`CostTable` at |a_y| = ``lateral_accel`` (memoized: the same a_y gives the same table)."""
        key = (alpha, lateral_accel)
        table = self._tables.get(key)
        if table is None:
            table = _side_table(self.sides[alpha], lateral_accel, self.config, self.host_grid)
            _frozen(table.leader, table.worst_case, table.response_index)
            self._tables[key] = table
        return table

    def decide(self, situation: Situation | None = None) -> StackelbergDecision:
        """Decision for ``situation`` (default: the prepared one), which may differ from the prepared
        one only in the sides' ``lateral_accel``. The same feedback gives the same numbers (memoized;
        each call returns its own decision object with its own dicts)."""
        situation = situation or self.situation
        key = tuple(None if situation.side(a) is None else situation.side(a).lateral_accel for a in (-1, 1))  # type: ignore[union-attr]
        d = self._decisions.get(key)
        if d is None:
            d = self._decisions[key] = _finish(situation, self.config, self)
        return StackelbergDecision(
            d.alpha, d.accel, d.turn_signal, d.intention, d.leader_cost, dict(d.option_costs), dict(d.responses), dict(d.tables)
        )


def _strip_feedback(situation: Situation) -> Situation:
    """The situation without the MPC's a_y feedback (the part :class:`PreparedDecision` depends on)."""
    left, right = situation.left, situation.right
    if (left is None or left.lateral_accel is None) and (right is None or right.lateral_accel is None):
        return situation
    # direct construction: dataclasses.replace costs more than the whole memo lookup
    left = left if left is None or left.lateral_accel is None else Side(left.follower, left.ahead, None)
    right = right if right is None or right.lateral_accel is None else Side(right.follower, right.ahead, None)
    s = situation
    return Situation(s.host, s.lane, s.n_lanes, s.v_max, s.ahead, left, right, s.latched)


def prepare_decision(situation: Situation, config: GameConfig | None = None, responses: Mapping[int, ArrayLike] | None = None) -> PreparedDecision:
    """Everything of eq. (21)-(25) that does not depend on the MPC's a_y feedback; see :class:`PreparedDecision`."""
    config = config or GameConfig()
    responses = responses or {}
    pred = _predict(situation, config)
    stay = _stay_from(situation, config, pred)
    sides = {}
    for alpha in (-1, 1):
        if situation.side(alpha) is not None:
            sides[alpha] = _side_parts(situation, alpha, config, pred, responses.get(alpha))
            _frozen(sides[alpha].safety, sides[alpha].efficiency, sides[alpha].follower, sides[alpha].mask)
    _frozen(stay)
    return PreparedDecision(situation, config, pred.host_grid, stay, sides, frozenset(a for a in responses if a in sides))


def choose_alpha(option_costs: Mapping[int, float]) -> int:
    """The lane-change option with the lowest cost, eq. (21); exact ties keep the lane, then go left."""
    alpha_star = 0
    for alpha in (-1, 1):
        if alpha in option_costs and option_costs[alpha] < option_costs[alpha_star]:
            alpha_star = alpha
    return alpha_star


def announce(situation: Situation, config: GameConfig, alpha: int, option_costs: Mapping[int, float]) -> tuple[int, tuple[int, ...]]:
    """(turn_signal, intention) of a decision (the lane-change intention, see the module docstring).

    A chosen change is signalled and intended alone; while keeping the lane, the host intends every
    available side whose eq. (10) speed beats the current lane's by ``desire_margin`` and signals
    the cheapest of those (ties to the left).
    """
    if alpha != 0:
        return alpha, (alpha,)
    current = _lane_target_speed(situation, 0, config)
    wanted = [a for a in (-1, 1) if a in option_costs and _lane_target_speed(situation, a, config) > current + config.desire_margin]
    if not wanted:
        return 0, ()
    return min(wanted, key=lambda a: (option_costs[a], a)), tuple(wanted)


def _finish(situation: Situation, config: GameConfig, prepared: PreparedDecision) -> StackelbergDecision:
    grid = prepared.host_grid
    stay = prepared.stay
    best_row = {0: int(np.argmin(stay))}
    option_costs = {0: float(stay[best_row[0]])}
    tables: dict[int, CostTable] = {}
    predicted: dict[int, float] = {}
    for alpha in prepared.sides:
        side = situation.side(alpha)
        assert side is not None
        table = prepared.table(alpha, side.lateral_accel)
        tables[alpha] = table
        row = int(np.argmin(table.worst_case))
        best_row[alpha] = row
        option_costs[alpha] = float(table.worst_case[row])
        if alpha in prepared.external and table.leader.shape[1] == 1 and table.follower_accels.size == grid.size:
            predicted[alpha] = float(table.follower_accels[row])
        elif table.follower_accels.size > 1:
            predicted[alpha] = float(table.follower_accels[table.response_index[row]])
    alpha_star = choose_alpha(option_costs)
    signal, intention = announce(situation, config, alpha_star, option_costs)
    return StackelbergDecision(
        alpha=alpha_star,
        accel=float(grid[best_row[alpha_star]]),
        turn_signal=signal,
        intention=intention,
        leader_cost=option_costs[alpha_star],
        option_costs=option_costs,
        responses=predicted,
        tables=tables,
    )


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

    Speed: callers that re-decide the same situation with new a_y feedback (the Fig. 7 loop)
    call :func:`prepare_decision` once and ``PreparedDecision.decide`` per round, which gives
    the same numbers without recomputing what the feedback does not change.
    """
    config = config or GameConfig()
    return prepare_decision(situation, config, responses).decide(situation)
