"""The decision game's data: what the host sees (:class:`Situation`), one option's game
(:class:`CostTable`) and what every host model returns (:class:`HostDecision`).

Lanes are numbered as the paper: 1 is the leftmost; alpha = -1 is a change to the left, +1 to the
right, 0 keeps the lane. X grows forward [m], speeds are along X [m/s].
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np
from numpy.typing import NDArray

from styles import Weights

from ..checks import finite

FloatArray = NDArray[np.float64]

__all__ = ["Car", "Follower", "Side", "Situation", "CostTable", "HostDecision", "StackelbergDecision"]


@dataclass(frozen=True)
class Car:
    """Longitudinal snapshot of a vehicle: position X [m] and speed v_x [m/s] (>= 0)."""

    x: float
    v: float

    def __post_init__(self) -> None:
        finite("Car", "x", self.x)
        finite("Car", "v", self.v, 0.0)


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
    lane_ends : ((lane offset, s of its end [m]), ...) for the host's lane (0) and the adjacent ones
        (-1, +1) that end ahead of it (issue 26, not in the paper): staying in such a lane has a
        deadline (:func:`planners.game.tables.lane_end_cost`); () on a road whose lanes go on
    """

    host: Car
    lane: int
    n_lanes: int
    v_max: float
    ahead: Car | None = None
    left: Side | None = None
    right: Side | None = None
    latched: frozenset = frozenset()
    lane_ends: tuple = ()

    def __post_init__(self) -> None:
        if not isinstance(self.latched, frozenset) or not self.latched <= {-1, 0, 1}:
            raise ValueError(f"Situation.latched must be a frozenset of lane offsets in {{-1, 0, 1}}, got {self.latched!r}")
        if isinstance(self.n_lanes, bool) or not isinstance(self.n_lanes, int) or self.n_lanes < 1:
            raise ValueError(f"Situation.n_lanes must be an integer >= 1, got {self.n_lanes!r}")
        if isinstance(self.lane, bool) or not isinstance(self.lane, int) or not 1 <= self.lane <= self.n_lanes:
            raise ValueError(f"Situation.lane must be an integer in [1, {self.n_lanes}], got {self.lane!r}")
        finite("Situation", "v_max", self.v_max, 0.0, strict=True)
        if (self.left is not None) != (self.lane > 1):
            raise ValueError(f"Situation.left must be given exactly when lane {self.lane} has a left neighbour")
        if (self.right is not None) != (self.lane < self.n_lanes):
            raise ValueError(f"Situation.right must be given exactly when lane {self.lane} has a right neighbour")

    def side(self, alpha: int) -> Side | None:
        return self.left if alpha == -1 else self.right if alpha == 1 else None

    def lane_end(self, alpha: int) -> float | None:
        """s [m] where lane ``lane + alpha`` ends ahead of the host (None: it goes on)."""
        for a, end in self.lane_ends:
            if a == alpha:
                return float(end)
        return None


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
class HostDecision:
    """What every host model returns (Stackelberg, Nash, level-k, belief, MOBIL): the Fig. 7 loop
    and the MPC read only the common fields.

    alpha : lane change chosen, -1 left, 0 keep, +1 right
    accel : host longitudinal acceleration a_x [m/s^2]
    turn_signal : preferred side (-1, 0, +1)
    intention : sides the host announces it wants to move to (what followers react to)
    leader_cost : the host's cost of (alpha, accel) under the model's solution concept
    option_costs : best cost of each available alpha under that concept (MOBIL: minus its incentive
        [m/s^2], not comparable with the game models' costs)
    responses : predicted follower response [m/s^2] per side at that side's chosen host row
    tables : the cost tables per side, for inspection (empty for a model without tables)
    model : which model decided: ``"stackelberg"``, ``"nash"``, ``"level-k"``, ``"belief"``, ``"mobil"``
    details : the model's own extras (documented by each decision function), e.g. Nash's
        ``solution`` and ``n_equilibria``, level-k's ``k``, the belief model's ``beliefs``
    """

    alpha: int
    accel: float
    turn_signal: int
    intention: tuple[int, ...]
    leader_cost: float
    option_costs: Mapping[int, float]
    responses: Mapping[int, float]
    tables: Mapping[int, CostTable] = field(default_factory=dict, repr=False)
    model: str = "stackelberg"
    details: Mapping[str, Any] = field(default_factory=dict)

    def __getattr__(self, name: str) -> Any:
        """A model's extra by its old attribute name (``d.solution``, ``d.k``, ``d.beliefs``, ...):
        before every model returned this type, each had its own subclass with these fields."""
        details = self.__dict__.get("details")
        if details is not None and name in details and not name.startswith("_"):
            return details[name]
        raise AttributeError(f"{type(self).__name__!r} has no attribute {name!r} (the model's extras are in .details: {sorted(details or {})})")


# The name of the result type before every model shared it (public code and docs use it).
StackelbergDecision = HostDecision
