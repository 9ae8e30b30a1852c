"""The lane game: the Stackelberg game's cost tables as a simultaneous game, shared by the other host models.

Not in the paper, which solves a Stackelberg game (eq. 21-25). These are the
comparison models of the game-theoretic driving literature: simultaneous-move
Nash games (Schwarting et al., PNAS 2019) and level-k reasoning (Li et al.).
Every model reads the *same* costs as :func:`planners.game.stackelberg.decide`
(eq. 1-20 on predicted states: the stay costs and side tables of one
:class:`~planners.game.tables.PreparedTables`) and returns the same
:class:`~planners.game.types.HostDecision`, so the Fig. 7 loop and the MPC do not change.

The finite bimatrix games such as Table I are in :mod:`planners.game.matrix`.

The lane game
-------------
:func:`lane_game` builds a simultaneous game of up to three players from a
:class:`~planners.game.types.Situation`:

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

from dataclasses import dataclass
from typing import Any, Mapping, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import costs
from ..params import GameConfig
from .followers import follower_cost_grid
from .selection import host_decision
from .tables import PreparedTables, prepare_tables
from .ties import ranked_best_responses
from .types import CostTable, HostDecision, Situation

FloatArray = NDArray[np.float64]

__all__ = ["HostDecisionModel", "SideGame", "LaneGame", "lane_game", "LaneProfile", "profile_decision", "profile_key"]

_ALPHA_ORDER = {0: 0, -1: 1, 1: 2}


class HostDecisionModel(Protocol):
    """What a host decision model is: :func:`planners.game.stackelberg.decide`,
    :func:`planners.game.nash.decide_nash` and ``functools.partial(decide_level_k, k=...)`` all fit
    (k is keyword-only for that reason). ``tables`` is the step's prepared tables (the Fig. 7 loop
    passes the same one to every round of a step); None: the model prepares its own."""

    def __call__(
        self,
        situation: Situation,
        config: GameConfig | None = None,
        responses: Mapping[int, ArrayLike] | None = None,
        *,
        tables: PreparedTables | None = None,
    ) -> HostDecision: ...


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
        return ranked_best_responses(cost, self.follower_accels, tolerance)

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


def lane_game(
    situation: Situation,
    config: GameConfig | None = None,
    responses: Mapping[int, ArrayLike] | None = None,
    *,
    tables: PreparedTables | None = None,
) -> LaneGame:
    """The simultaneous lane game of a situation, on ``decide``'s cost tables (see the module docstring).

    responses : optional ``{alpha: acceleration per host row}``, as for :func:`planners.game.stackelberg.decide`;
    tables : the prepared tables to read them from (see :class:`HostDecisionModel`).
    """
    config = config or GameConfig()
    if tables is None:
        tables = prepare_tables(situation, config, responses)
    sides = {a: _side_game(situation, a, tables) for a in tables.alphas()}
    return LaneGame(tables.host_grid, tables.stay, sides, config.tie_tolerance)


def _side_game(situation: Situation, alpha: int, tables: PreparedTables) -> "SideGame":
    table = tables.table(alpha, situation.side(alpha).lateral_accel)  # type: ignore[union-attr]
    host = tables.host_grid
    external = alpha in tables.external and table.leader.shape[1] == 1 and table.follower_accels.size == host.size
    if not external and table.follower_accels.size > 1:
        idle = _idle_costs(situation, alpha, tables.config)
        return SideGame(alpha, table.follower_accels, table.leader, table.follower, idle, True, table=table)
    return SideGame(
        alpha, np.zeros(1), table.leader, np.zeros_like(table.leader), np.zeros(1), False,
        external=table.follower_accels if external else None, table=table,
    )


@dataclass(frozen=True)
class LaneProfile:
    """A pure strategy profile of the lane game: host (alpha, row) and each side's follower column."""

    alpha: int
    row: int
    cols: Mapping[int, int]
    host_cost: float


def profile_key(game: LaneGame, p: LaneProfile) -> tuple:
    """The order among several equilibria: lowest host cost, then keep lane / left / right, then
    the lowest host a_x row, then the followers' columns."""
    return (p.host_cost, _ALPHA_ORDER[p.alpha], p.row, tuple(p.cols[s] for s in sorted(game.sides)))


def profile_decision(
    situation: Situation,
    config: GameConfig,
    game: LaneGame,
    profile: LaneProfile,
    option_costs: dict[int, float],
    model: str,
    details: "Mapping[str, Any] | None" = None,
) -> HostDecision:
    """The :class:`~planners.game.types.HostDecision` of a lane-game profile (responses: each
    side's follower action in the profile, where it has a follower)."""
    responses: dict[int, float] = {}
    for s, side in game.sides.items():
        r = side.response(profile.row, profile.cols[s])
        if r is not None:
            responses[s] = r
    tables = {s: side.table for s, side in game.sides.items() if side.table is not None}
    choice = (profile.alpha, float(game.host_accels[profile.row]), profile.host_cost)
    return host_decision(situation, config, choice, option_costs, responses, tables, model, details)
