"""Other solution concepts on the Stackelberg game's cost tables: pure Nash equilibria and level-k.

Not in the paper, which solves a Stackelberg game (eq. 21-25). These are the
comparison models of the game-theoretic driving literature: simultaneous-move
Nash games (Schwarting et al., PNAS 2019) and level-k reasoning (Li et al.).
Every model reads the *same* costs as :func:`planners.stackelberg.decide`
(eq. 1-20 on predicted states, through :func:`~planners.stackelberg.stay_costs`
and :func:`~planners.stackelberg.side_cost_tables`) and returns the same
decision type, so the Fig. 7 loop and the MPC do not change.

Finite bimatrix games (Table I)
-------------------------------
:func:`pure_nash_equilibria` lists the cells where neither player can lower its
own cost by deviating alone; :func:`solve_nash_game` selects one (lowest
leader cost, then lowest row, then lowest column) or, when there is none,
falls back to the leader's security strategy; :func:`level_k_actions` runs the
level-k recursion from given level-0 actions.

The lane game
-------------
:func:`lane_game` builds a simultaneous game of up to three players from a
:class:`~planners.stackelberg.Situation`:

* the host chooses a pair (alpha, a_x): alpha in the available lanes of
  {-1, 0, +1}, a_x on ``GameConfig.host_grid()`` (rows of the tables);
* the follower of each adjacent side s in {-1, +1} chooses a_s on Phi^2,
  ``GameConfig.follower_grid()`` (columns of that side's table).

Costs. The host's cost of (0, a_x) is ``stay_costs[a_x]`` whatever the
followers do; of (s, a_x) it is ``side_cost_tables(s).leader[a_x, a_s]``,
which depends only on side s's follower. Side s's follower pays
``side_cost_tables(s).follower[a_x, a_s]`` (eq. 12 with |alpha| = 1, engaged)
when the host plays alpha = s, and otherwise its cost of staying in its lane
with nobody cutting in (eq. 12 with alpha = 0, eq. 13 against its own vehicle
ahead), which does not depend on the host. Because the host does not know
that follower's desired speed, v^max of eq. (19) for the not-engaged follower
is its current speed capped by the road's (it keeps its speed), the env's
convention for a cruising follower.

Players that are not players: a side whose follower is absent or beyond
``interaction_range`` has a single zero column (as in ``side_cost_tables``);
a side given a ``responses`` model (e.g. a learned policy) has its follower's
play fixed by that model, row by row, so it is not a strategic player.

Ties. In the Nash enumeration every tied best response is a candidate
profile. Where one response must be picked (level-k, the fallback), a
follower's ties go to the smallest |a| (as the env's style follower) and the
host's to: keep lane, then left, then right, then the lowest row (as ``decide``).

Every host model has the signature of :class:`HostDecisionModel`, so the env
swaps ``decide`` for another without changing the Fig. 7 loop or the MPC.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Mapping, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import costs
from .params import GameConfig
from .stackelberg import (
    CostTable,
    Situation,
    StackelbergDecision,
    _lane_target_speed,
    best_response_set,
    follower_cost_grid,
    side_cost_tables,
    stay_costs,
)

FloatArray = NDArray[np.float64]

__all__ = [
    "HostDecisionModel",
    "NashGameResult",
    "pure_nash_equilibria",
    "security_strategy",
    "solve_nash_game",
    "level_k_actions",
    "SideGame",
    "LaneGame",
    "lane_game",
    "LaneProfile",
    "nash_profile",
    "level_k_profile",
    "NashDecision",
    "LevelKDecision",
    "announce",
    "decide_nash",
    "decide_level_k",
    "level_k_response",
]

_ALPHA_ORDER = {0: 0, -1: 1, 1: 2}


class HostDecisionModel(Protocol):
    """What a host decision model is: ``planners.stackelberg.decide``, :func:`decide_nash`, and
    ``functools.partial(decide_level_k, k=...)`` all fit (k is keyword-only for that reason)."""

    def __call__(
        self, situation: Situation, config: GameConfig | None = None, responses: Mapping[int, ArrayLike] | None = None
    ) -> StackelbergDecision: ...


# ---------------------------------------------------------------------------
# Finite bimatrix games
# ---------------------------------------------------------------------------


def _matrices(leader_costs: ArrayLike, follower_costs: ArrayLike) -> tuple[FloatArray, FloatArray]:
    mats = []
    for name, value in (("leader_costs", leader_costs), ("follower_costs", follower_costs)):
        arr = np.asarray(value, dtype=float)
        if arr.ndim != 2 or arr.shape[0] < 1 or arr.shape[1] < 1:
            raise ValueError(f"{name} must be a non-empty 2-D array (n_leader_actions, n_follower_actions), got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} must contain only finite numbers")
        mats.append(arr)
    if mats[0].shape != mats[1].shape:
        raise ValueError(f"leader_costs and follower_costs must have the same shape, got {mats[0].shape} and {mats[1].shape}")
    return mats[0], mats[1]


def _check_tolerance(tolerance: float) -> None:
    if isinstance(tolerance, bool) or not isinstance(tolerance, (int, float)) or not 0.0 <= tolerance < math.inf:
        raise ValueError(f"tolerance must be a finite number >= 0, got {tolerance!r}")


@dataclass(frozen=True)
class NashGameResult:
    """Outcome of :func:`solve_nash_game` (row = leader, column = follower; costs are minimized).

    equilibria : every pure Nash equilibrium (row, column), row-major order
    fallback : True when there is none and the leader's security strategy was played
    """

    leader_action: int
    follower_action: int
    leader_cost: float
    follower_cost: float
    equilibria: tuple[tuple[int, int], ...]
    fallback: bool


def pure_nash_equilibria(leader_costs: ArrayLike, follower_costs: ArrayLike, tolerance: float = 1e-9) -> list[tuple[int, int]]:
    """All pure Nash equilibria of a bimatrix cost game, in row-major order.

    leader_costs, follower_costs : shape (n_rows, n_columns); entry [i, j] is the cost when the
        leader (rows) plays i and the follower (columns) plays j; both players minimize.

    (i, j) is an equilibrium when leader_costs[i, j] is a minimum of column j and
    follower_costs[i, j] a minimum of row i; "minimum" allows ``tolerance * (1 + |min|)``.
    """
    _check_tolerance(tolerance)
    leader, follower = _matrices(leader_costs, follower_costs)
    follower_best = best_response_set(follower, tolerance)
    leader_best = best_response_set(leader.T, tolerance).T
    rows, cols = np.nonzero(follower_best & leader_best)
    return [(int(i), int(j)) for i, j in zip(rows, cols)]


def security_strategy(leader_costs: ArrayLike) -> tuple[int, float]:
    """The leader's pure security (minimax) strategy: the row minimizing its worst cost over columns.

    Returns (row, worst-case cost); ties go to the lowest row.
    """
    leader = np.asarray(leader_costs, dtype=float)
    if leader.ndim != 2 or leader.size == 0 or not np.all(np.isfinite(leader)):
        raise ValueError(f"leader_costs must be a non-empty finite 2-D array, got shape {leader.shape}")
    worst = leader.max(axis=1)
    row = int(np.argmin(worst))
    return row, float(worst[row])


def solve_nash_game(leader_costs: ArrayLike, follower_costs: ArrayLike, tolerance: float = 1e-9) -> NashGameResult:
    """A pure Nash equilibrium of a bimatrix cost game, with a fixed selection rule and fallback.

    Selection among several equilibria: the lowest leader cost, then the lowest row, then the
    lowest column. Fallback when there is none (e.g. matching pennies): the leader plays its
    security strategy (:func:`security_strategy`) and the follower best-responds to it, ties to
    the lowest column; ``fallback`` is then True.
    """
    leader, follower = _matrices(leader_costs, follower_costs)
    equilibria = pure_nash_equilibria(leader, follower, tolerance)
    if equilibria:
        i, j = min(equilibria, key=lambda e: (leader[e], e[0], e[1]))
        fallback = False
    else:
        i, _ = security_strategy(leader)
        j = int(np.argmax(best_response_set(follower[i], tolerance)))
        fallback = True
    return NashGameResult(i, j, float(leader[i, j]), float(follower[i, j]), tuple(equilibria), fallback)


def _nonneg_int(name: str, value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise ValueError(f"{name} must be an integer >= 0, got {value!r}")
    return int(value)


def level_k_actions(
    leader_costs: ArrayLike, follower_costs: ArrayLike, k: int, leader_level0: int, follower_level0: int
) -> tuple[int, int]:
    """(row of a level-k leader, column of a level-k follower) of a bimatrix cost game.

    Level 0 plays the given actions. A level-k player (k >= 1) best-responds to the other
    player at level k - 1: the leader minimizes its cost over the column the level-(k-1)
    follower plays, the follower over the row of the level-(k-1) leader. Exact ties go to
    the lowest index.
    """
    leader, follower = _matrices(leader_costs, follower_costs)
    k = _nonneg_int("k", k)
    row, col = _nonneg_int("leader_level0", leader_level0), _nonneg_int("follower_level0", follower_level0)
    if row >= leader.shape[0] or col >= leader.shape[1]:
        raise ValueError(f"level-0 actions must index the game of shape {leader.shape}, got row {row}, column {col}")
    for _ in range(k):
        row, col = int(np.argmin(leader[:, col])), int(np.argmin(follower[row]))
    return row, col


# ---------------------------------------------------------------------------
# The lane game built from the Stackelberg cost tables
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class SideGame:
    """One adjacent lane's part of the lane game (see the module docstring).

    alpha : the side, -1 left or +1 right
    follower_accels : the side follower's actions [m/s^2], shape (n_f,); a single 0 when it is not a player
    leader : host cost when it plays (alpha, row) and the follower column j, shape (n_h, n_f)
    engaged : the follower's cost in the same case, shape (n_h, n_f)
    idle : the follower's cost when the host plays another alpha, shape (n_f,)
    strategic : whether the follower chooses (False: absent, out of range, or given by ``external``)
    external : the response model's acceleration per host row [m/s^2], shape (n_h,), or None
    table : the ``side_cost_tables`` result it came from (None for a game written by hand)
    """

    alpha: int
    follower_accels: FloatArray
    leader: FloatArray
    engaged: FloatArray
    idle: FloatArray
    strategic: bool
    external: FloatArray | None = None
    table: CostTable | None = None

    def __post_init__(self) -> None:
        if self.alpha not in (-1, 1):
            raise ValueError(f"SideGame.alpha must be -1 or +1, got {self.alpha!r}")
        n_f = self.follower_accels.shape[0]
        if self.leader.ndim != 2 or self.leader.shape[1] != n_f or self.engaged.shape != self.leader.shape or self.idle.shape != (n_f,):
            raise ValueError(
                f"SideGame shapes must be leader/engaged (n_h, n_f), idle (n_f,) with n_f = {n_f}; got "
                f"{self.leader.shape}, {self.engaged.shape}, {self.idle.shape}"
            )
        if not self.strategic and n_f != 1:
            raise ValueError(f"a non-strategic SideGame has exactly one follower action, got {n_f}")

    def follower_best(self, alpha: int, row: int, tolerance: float) -> list[int]:
        """Best responses (columns) to the host's (alpha, row), smallest |a| first."""
        cost = self.engaged[row] if alpha == self.alpha else self.idle
        cols = np.flatnonzero(best_response_set(cost, tolerance))
        return sorted((int(c) for c in cols), key=lambda c: (abs(float(self.follower_accels[c])), c))

    def response(self, row: int, col: int) -> float | None:
        """The follower acceleration this side reports at the host row and column (None: no follower)."""
        if self.external is not None:
            return float(self.external[row])
        return float(self.follower_accels[col]) if self.strategic else None


@dataclass(frozen=True)
class LaneGame:
    """The simultaneous lane game: host rows, its stay costs and the adjacent sides."""

    host_accels: FloatArray
    stay: FloatArray
    sides: Mapping[int, SideGame]
    tolerance: float = 1e-9

    def __post_init__(self) -> None:
        if self.host_accels.ndim != 1 or self.stay.shape != self.host_accels.shape:
            raise ValueError(f"LaneGame.stay must have the shape of host_accels, got {self.stay.shape} and {self.host_accels.shape}")
        for side in self.sides.values():
            if side.leader.shape[0] != self.host_accels.size:
                raise ValueError(f"SideGame {side.alpha} has {side.leader.shape[0]} host rows, expected {self.host_accels.size}")

    def alphas(self) -> list[int]:
        return [a for a in (0, -1, 1) if a == 0 or a in self.sides]

    def host_cost(self, alpha: int, row: int, cols: Mapping[int, int]) -> float:
        if alpha == 0:
            return float(self.stay[row])
        return float(self.sides[alpha].leader[row, cols[alpha]])

    def block_costs(self, alpha: int, cols: Mapping[int, int]) -> FloatArray:
        """Host cost of every row of block alpha against the followers' columns."""
        return self.stay if alpha == 0 else self.sides[alpha].leader[:, cols[alpha]]

    def host_best(self, cols: Mapping[int, int]) -> tuple[int, int, float]:
        """The host's best response (alpha, row, cost) to fixed follower columns."""
        best: tuple[int, int, float] | None = None
        for alpha in self.alphas():
            block = self.block_costs(alpha, cols)
            row = int(np.argmin(block))
            if best is None or block[row] < best[2]:
                best = (alpha, row, float(block[row]))
        assert best is not None
        return best

    def zero_row(self) -> int:
        return int(np.argmin(np.abs(self.host_accels)))


def _idle_costs(situation: Situation, alpha: int, config: GameConfig) -> FloatArray:
    """Side follower's eq. (12)-(20) cost when the host stays out of its lane, per Phi^2 action."""
    side = situation.side(alpha)
    assert side is not None and side.follower is not None
    t = config.sample_times()
    hx, hv = costs.predict_longitudinal(situation.host.x, situation.host.v, 0.0, t, situation.v_max)
    v_keep = float(min(max(side.follower.car.v, 1e-6), situation.v_max))
    total, _ = follower_cost_grid(
        side.follower, hx, hv, t, config.follower_grid(), v_keep, config, engaged=False, v_cap=situation.v_max
    )
    return total.mean(axis=-1)


def lane_game(situation: Situation, config: GameConfig | None = None, responses: Mapping[int, ArrayLike] | None = None) -> LaneGame:
    """The simultaneous lane game of a situation, on ``decide``'s cost tables (see the module docstring).

    responses : optional ``{alpha: acceleration per host row}``, as for ``planners.stackelberg.decide``.
    """
    config = config or GameConfig()
    responses = responses or {}
    host = config.host_grid()
    sides: dict[int, SideGame] = {}
    for alpha in (-1, 1):
        if situation.side(alpha) is None:
            continue
        table = side_cost_tables(situation, alpha, config, responses.get(alpha))
        external = alpha in responses and table.leader.shape[1] == 1 and table.follower_accels.size == host.size
        strategic = not external and table.follower_accels.size > 1
        if strategic:
            sides[alpha] = SideGame(
                alpha, table.follower_accels, table.leader, table.follower, _idle_costs(situation, alpha, config), True, table=table
            )
        else:
            sides[alpha] = SideGame(
                alpha, np.zeros(1), table.leader, np.zeros_like(table.leader), np.zeros(1), False,
                external=table.follower_accels if external else None, table=table,
            )
    return LaneGame(host, stay_costs(situation, config), sides, config.tie_tolerance)


@dataclass(frozen=True)
class LaneProfile:
    """A pure strategy profile of the lane game: host (alpha, row) and each side's follower column."""

    alpha: int
    row: int
    cols: Mapping[int, int]
    host_cost: float


def _profile_key(game: LaneGame, p: LaneProfile) -> tuple:
    return (p.host_cost, _ALPHA_ORDER[p.alpha], p.row, tuple(p.cols[s] for s in sorted(game.sides)))


def nash_profile(game: LaneGame) -> tuple[LaneProfile, int, bool]:
    """A pure Nash equilibrium of the lane game: (profile, number of equilibria, fallback).

    Enumeration: for every host strategy (alpha, row), every combination of the followers' best
    responses to it is a candidate; it is an equilibrium when (alpha, row) is also a best
    response of the host to those columns (within ``game.tolerance``, relative as eq. 22's ties).

    Selection among several: the lowest host cost, then keep lane over left over right, then
    the lowest row, then the lowest follower columns (left side first).

    Fallback when there is none: the host's security strategy, the (alpha, row) minimizing its
    worst cost over all follower actions (keep lane: ``stay``; side s: max over that row of the
    side's leader costs), same tie order; the followers best-respond to it. ``fallback`` is True.
    """
    tol = game.tolerance
    found: list[LaneProfile] = []
    for alpha in game.alphas():
        for row in range(game.host_accels.size):
            options = [game.sides[s].follower_best(alpha, row, tol) for s in sorted(game.sides)]
            for combo in itertools.product(*options):
                cols = dict(zip(sorted(game.sides), combo))
                _, _, best = game.host_best(cols)
                cost = game.host_cost(alpha, row, cols)
                if cost <= best + tol * (1.0 + abs(best)):
                    found.append(LaneProfile(alpha, row, cols, cost))
    if found:
        return min(found, key=lambda p: _profile_key(game, p)), len(found), False
    security: LaneProfile | None = None
    for alpha in game.alphas():
        worst = game.stay if alpha == 0 else game.sides[alpha].leader.max(axis=1)
        row = int(np.argmin(worst))
        if security is None or worst[row] < security.host_cost:
            cols = {s: game.sides[s].follower_best(alpha, row, tol)[0] for s in sorted(game.sides)}
            security = LaneProfile(alpha, row, cols, float(worst[row]))
    assert security is not None
    return security, 0, True


def level_k_profile(game: LaneGame, k: int) -> tuple[LaneProfile, dict[int, int]]:
    """The level-k host's strategy and the level-(k-1) follower columns it best-responds to.

    Level 0 keeps its lane and speed: the host plays (alpha = 0, a_x = 0), each follower a = 0
    (both grids always hold 0; a non-strategic side plays its only column). A level-k player,
    k >= 1, best-responds to level-(k-1) others on the same costs: the host to the followers'
    level-(k-1) columns (ties: keep, left, right, lowest row), each follower to the level-(k-1)
    host's (alpha, row) (engaged costs if that alpha is its side, else its idle costs; ties to
    the smallest |a|).

    Returns (host profile at level k, {side: column at level k}) where ``profile.cols`` holds the
    followers' level-(k-1) columns the host assumed (level 0 for k = 0). For k = 0, the profile's
    host_cost is the cost of (0, a_x = 0).
    """
    k = _nonneg_int("k", k)
    tol = game.tolerance

    def level0_col(side: SideGame) -> int:
        return int(np.argmin(np.abs(side.follower_accels))) if side.strategic else 0

    host = (0, game.zero_row())
    cols = {s: level0_col(side) for s, side in game.sides.items()}
    assumed = dict(cols)
    for _ in range(k):
        assumed = cols
        next_cols = {s: side.follower_best(host[0], host[1], tol)[0] for s, side in game.sides.items()}
        alpha, row, _ = game.host_best(cols)
        host, cols = (alpha, row), next_cols
    profile = LaneProfile(host[0], host[1], assumed, game.host_cost(host[0], host[1], assumed))
    return profile, cols


# ---------------------------------------------------------------------------
# Host decisions in the common StackelbergDecision form
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class NashDecision(StackelbergDecision):
    """:class:`~planners.stackelberg.StackelbergDecision` of the simultaneous lane game.

    solution : "pure_nash", or "security" when the game has no pure equilibrium (fallback)
    n_equilibria : number of pure Nash equilibria found
    """

    solution: str = "pure_nash"
    n_equilibria: int = 0


@dataclass(frozen=True)
class LevelKDecision(StackelbergDecision):
    """:class:`~planners.stackelberg.StackelbergDecision` of a level-k host; ``k`` its level."""

    k: int = 2


def announce(situation: Situation, config: GameConfig, alpha: int, option_costs: Mapping[int, float]) -> tuple[int, tuple[int, ...]]:
    """(turn_signal, intention) exactly as ``planners.stackelberg.decide`` derives them.

    A chosen change is signalled and intended alone; while keeping the lane, the host intends
    every available side whose eq. (10) speed beats the current lane's by ``desire_margin``
    and signals the cheapest of those (ties to the left).
    """
    if alpha != 0:
        return alpha, (alpha,)
    current = _lane_target_speed(situation, 0, config)
    wanted = [a for a in (-1, 1) if a in option_costs and _lane_target_speed(situation, a, config) > current + config.desire_margin]
    if not wanted:
        return 0, ()
    return min(wanted, key=lambda a: (option_costs[a], a)), tuple(wanted)


def _decision_fields(situation: Situation, config: GameConfig, game: LaneGame, profile: LaneProfile, option_costs: dict[int, float]) -> dict:
    signal, intention = announce(situation, config, profile.alpha, option_costs)
    responses: dict[int, float] = {}
    for s, side in game.sides.items():
        r = side.response(profile.row, profile.cols[s])
        if r is not None:
            responses[s] = r
    tables = {s: side.table for s, side in game.sides.items() if side.table is not None}
    return dict(
        alpha=profile.alpha,
        accel=float(game.host_accels[profile.row]),
        turn_signal=signal,
        intention=intention,
        leader_cost=profile.host_cost,
        option_costs=option_costs,
        responses=responses,
        tables=tables,
    )


def decide_nash(
    situation: Situation, config: GameConfig | None = None, responses: Mapping[int, ArrayLike] | None = None
) -> NashDecision:
    """The host's decision as one pure Nash equilibrium of the simultaneous lane game.

    See :func:`lane_game` for how the game is formed and :func:`nash_profile` for the selection
    rule and the fallback. In the result:

    * ``option_costs[alpha]``: the host's best cost in block alpha against the selected
      equilibrium's follower actions (with the fallback: the block's security value);
    * ``responses[s]``: side s's follower action in that profile (for the side the host does not
      choose, its best response to the host staying out of its lane);
    * ``leader_cost``: the host's cost in the profile (fallback: its security value);
    * ``turn_signal`` and ``intention``: as ``decide`` (:func:`announce`).
    """
    config = config or GameConfig()
    game = lane_game(situation, config, responses)
    profile, count, fallback = nash_profile(game)
    if fallback:
        option_costs = {
            a: float((game.stay if a == 0 else game.sides[a].leader.max(axis=1)).min()) for a in game.alphas()
        }
    else:
        option_costs = {a: float(game.block_costs(a, profile.cols).min()) for a in game.alphas()}
    fields = _decision_fields(situation, config, game, profile, option_costs)
    return NashDecision(**fields, solution="security" if fallback else "pure_nash", n_equilibria=count)


def decide_level_k(
    situation: Situation, config: GameConfig | None = None, responses: Mapping[int, ArrayLike] | None = None, *, k: int = 2
) -> LevelKDecision:
    """The decision of a level-k host (default k = 2) on the lane game (:func:`level_k_profile`).

    ``option_costs[alpha]`` is the host's best cost in block alpha against the level-(k-1)
    followers (k = 0: each block's cost at a_x = 0 against level-0 followers);
    ``responses[s]`` is the level-(k-1) action the host assumed for side s's follower.
    """
    config = config or GameConfig()
    game = lane_game(situation, config, responses)
    profile, _ = level_k_profile(game, k)
    if k == 0:
        option_costs = {a: float(game.block_costs(a, profile.cols)[profile.row]) for a in game.alphas()}
    else:
        option_costs = {a: float(game.block_costs(a, profile.cols).min()) for a in game.alphas()}
    return LevelKDecision(**_decision_fields(situation, config, game, profile, option_costs), k=int(k))


def level_k_response(
    situation: Situation, alpha: int, config: GameConfig | None = None, responses: Mapping[int, ArrayLike] | None = None, *, k: int = 2
) -> float:
    """Acceleration [m/s^2] of side alpha's follower reasoning at level k (default 2).

    It best-responds to the level-(k-1) host (:func:`level_k_profile`), not to the host's
    announcement; level 0 keeps its speed (0).
    """
    if alpha not in (-1, 1):
        raise ValueError(f"alpha must be -1 (left) or +1 (right), got {alpha!r}")
    game = lane_game(situation, config, responses)
    side = game.sides.get(alpha)
    if side is None or not side.strategic:
        raise ValueError(f"side alpha={alpha} has no strategic follower in this situation")
    _, cols = level_k_profile(game, k)
    return float(side.follower_accels[cols[alpha]])
