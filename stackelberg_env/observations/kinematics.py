"""The "kinematics" observation: own state, a table of neighbours, the host's commitment.

Layout of :class:`KinematicsObserver` (F = len(features), N = 6 lane slots or vehicles_count):

===========  =====================================================  ==========================
block        entries                                                bounds [unit]
===========  =====================================================  ==========================
own          v_x [m/s], phi [rad], lateral offset from own lane     [0, 60], [-pi, pi], [-5, 5],
             centre [m], lane (1 = leftmost), number of lanes,      [1, 5], [1, 5], [0, 1]
             is the host
own_position (absolute=True only) own X [m], own Y [m]              [-1000, 10000], [-10, 30]
neighbours   N rows x F features (row-major), see below; an empty   per feature (table below)
             row is all zeros
commitment   host wants left, host wants right, host a_x [m/s^2],   [0, 1], [0, 1], [-10, 10],
             host a_y [m/s^2], engaged (the host announces a change  [-10, 10], [0, 1]
             into this agent's lane and it is that side's follower)
host         the host's features without presence (zeros for the    per feature
             host itself)
===========  =====================================================  ==========================

Features (relative: the neighbour's minus own; absolute: the neighbour's own value):

=========  ======  =====================  =======================  ==============================
feature    unit    relative bounds        absolute bounds          meaning
=========  ======  =====================  =======================  ==============================
presence   -       [0, 1]                 [0, 1]                   1 for a vehicle in the row
x          m       [-200, 200] (clipped)  [-1000, 10000] (clipped)  longitudinal position X
y          m       [-20, 20] (clipped)    [-10, 30] (clipped)      lateral position Y
vx         m/s     [-60, 60]              [0, 60]                  speed along the heading (v_x)
vy         m/s     [-120, 120]            [-60, 60]                v sin(phi)
heading    rad     [-pi, pi] (wrapped)    [-pi, pi] (clipped)      phi
lane       -       [-4, 4]                [0, 5] (0: empty row)    lane (1 = leftmost)
length     m       [0, 25]                [0, 25]                  always absolute (clipped)
width      m       [0, 5]                 [0, 5]                   always absolute (clipped)
style      -       [-1, 1]                [-1, 1]                  efficiency minus safety weight
                                                                   of Table II, always absolute
=========  ======  =====================  =======================  ==============================

Rows: with ``vehicles_count=None`` (default) the six lane slots of the default table: own lane
ahead, own lane behind, left lane ahead, left lane behind, right lane ahead, right lane behind
(nearest in X in that lane); with ``vehicles_count=N`` the N other vehicles nearest by Euclidean
distance of the centres, nearest first (ties: scenario order). The default spec is exactly the
38 floats of :mod:`stackelberg_env.observations.default` (built by :func:`build_observation` itself).
``normalize=True`` maps every entry linearly from its bounds onto [-1, 1] (so an empty row reads
-1 for presence and the bounds' midpoint for the others).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from planners.params import GameConfig

from stackelberg_env.observations.default import NEIGHBOUR_SLOTS, build_observation, build_observations
from stackelberg_env.observations.base import (
    COMMITMENT_HIGH,
    COMMITMENT_LOW,
    FEATURES,
    OWN_HIGH,
    OWN_LOW,
    Observer,
    check_flag,
    check_names,
    commitment_block,
    commitment_blocks,
    feature_table,
    feature_values,
    own_block,
    own_blocks,
)
from stackelberg_env.sim.perception import lane_neighbours, nearest_ahead, nearest_behind
from stackelberg_env.sim.world import World

__all__ = ["KinematicsObservation", "KinematicsObserver", "DEFAULT_FEATURES", "MAX_VEHICLES_COUNT"]

DEFAULT_FEATURES = ("presence", "x", "y", "vx")
MAX_VEHICLES_COUNT = 100


@dataclass(frozen=True)
class KinematicsObservation:
    """Spec of the "kinematics" layout (see the module docstring for the table).

    vehicles_count : None (the six lane slots) or the number of nearest vehicles, 1..100
    features : per-vehicle features, a non-empty sequence of distinct names of ``FEATURES``
    absolute : neighbours' features absolute instead of relative (adds own X, Y)
    normalize : map every entry onto [-1, 1]
    """

    vehicles_count: int | None = None
    features: tuple[str, ...] = DEFAULT_FEATURES
    absolute: bool = False
    normalize: bool = False

    def __post_init__(self) -> None:
        owner = "observation (kinematics)"
        n = self.vehicles_count
        if n is not None and (isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 1 <= n <= MAX_VEHICLES_COUNT):
            raise ValueError(f"{owner}.vehicles_count must be None or an integer in [1, {MAX_VEHICLES_COUNT}], got {n!r}")
        features = check_names(owner, "features", self.features, FEATURES)
        object.__setattr__(self, "features", features)
        if n is not None:
            object.__setattr__(self, "vehicles_count", int(n))
        object.__setattr__(self, "absolute", check_flag(owner, "absolute", self.absolute))
        object.__setattr__(self, "normalize", check_flag(owner, "normalize", self.normalize))

    @property
    def is_default(self) -> bool:
        return self == KinematicsObservation()


@lru_cache(maxsize=128)
def _others(n: int) -> np.ndarray:
    """(n, n - 1) indices: row i lists every vehicle but i, ascending; read-only."""
    step = np.arange(n - 1)
    out = step[None, :] + (step[None, :] >= np.arange(n)[:, None])
    out.flags.writeable = False
    return out


class KinematicsObserver(Observer):
    """Builds the "kinematics" layout of a :class:`KinematicsObservation` (table in the module docstring)."""

    type_name = "kinematics"

    def __init__(self, spec: KinematicsObservation | None = None) -> None:
        self.spec = spec if spec is not None else KinematicsObservation()
        super().__init__(self.spec.normalize)
        self.features = self.spec.features
        self.rows = len(NEIGHBOUR_SLOTS) if self.spec.vehicles_count is None else self.spec.vehicles_count
        absolute = self.spec.absolute
        bounds = [FEATURES[f].bounds(absolute) for f in self.features]
        row_low = [b[0] for b in bounds]
        row_high = [b[1] for b in bounds]
        host_features = tuple(f for f in self.features if f != "presence")
        host_bounds = [FEATURES[f].bounds(absolute) for f in host_features]
        self.host_features = host_features
        self._add_block("own", OWN_LOW, OWN_HIGH)
        if absolute:
            self._add_block("own_position", [FEATURES["x"].abs_low, FEATURES["y"].abs_low], [FEATURES["x"].abs_high, FEATURES["y"].abs_high])
        self._add_block("neighbours", row_low * self.rows, row_high * self.rows)
        self._add_block("commitment", COMMITMENT_LOW, COMMITMENT_HIGH)
        self._add_block("host", [b[0] for b in host_bounds], [b[1] for b in host_bounds])
        self._finish()
        self._legacy = self.spec.is_default

    def neighbour_rows(self, world: World, index: int) -> list[int | None]:
        """Vehicle index in each neighbour row (None: empty), in row order."""
        if self.spec.vehicles_count is None:
            lane = int(world.lanes()[index])
            x = float(world.x[index])
            rows: list[int | None] = []
            for offset, where in NEIGHBOUR_SLOTS:
                target = lane + offset
                finder = nearest_ahead if where == "ahead" else nearest_behind
                rows.append(finder(world, target, x, exclude=(index,)) if 1 <= target <= world.road.n_lanes else None)
            return rows
        others = [j for j in range(world.n) if j != index]
        d2 = [(world.x[j] - world.x[index]) ** 2 + (world.y[j] - world.y[index]) ** 2 for j in others]
        ranked = [others[k] for k in sorted(range(len(others)), key=lambda k: (d2[k], others[k]))]
        ranked = ranked[: self.rows]
        return ranked + [None] * (self.rows - len(ranked))

    def _raw(self, world: World, index: int, intention: tuple[int, ...], a_x: float, a_y: float, game: GameConfig) -> np.ndarray:
        absolute = self.spec.absolute
        parts = [own_block(world, index)]
        if absolute:
            parts.append(np.array([world.x[index], world.y[index]], dtype=np.float64))
        table = np.zeros((self.rows, len(self.features)))
        for r, j in enumerate(self.neighbour_rows(world, index)):
            if j is not None:
                table[r] = feature_values(world, index, j, self.features, absolute)
        parts.append(table.reshape(-1))
        parts.append(commitment_block(world, index, intention, a_x, a_y, game))
        host = np.zeros(len(self.host_features))
        if index != 0:
            host[:] = feature_values(world, index, 0, self.host_features, absolute)
        parts.append(host)
        return np.concatenate(parts)

    def build(self, world: World, index: int, intention: tuple[int, ...], a_x: float, a_y: float, game: GameConfig) -> np.ndarray:
        if self._legacy:  # the default: today's 38 floats, from the function that defines them
            return build_observation(world, index, intention, a_x, a_y, game)
        return super().build(world, index, intention, a_x, a_y, game)

    def all_neighbour_rows(self, world: World) -> np.ndarray:
        """:meth:`neighbour_rows` of every vehicle, (n, rows) vehicle indices, -1 for an empty row."""
        n = world.n
        if self.spec.vehicles_count is None:
            return lane_neighbours(world, NEIGHBOUR_SLOTS)
        out = np.full((n, self.rows), -1, dtype=np.int64)
        if n < 2:
            return out
        others = _others(n)  # row i: every j != i, ascending
        dx = world.x[others] - world.x[:, None]
        dy = world.y[others] - world.y[:, None]
        d2 = dx * dx + dy * dy
        order = d2.argsort(axis=1, kind="stable")  # ties: the lower index, as the reference's sort
        rows = np.arange(n)[:, None]
        kept = min(self.rows, n - 1)
        out[:, :kept] = others[rows, order[:, :kept]]
        # The reference squares with ``**`` on numpy scalars (libm pow), which can differ from x * x
        # in the last bit; ranks whose squared distances lie within 1e-12 (relative) of each other
        # could then swap, so those vehicles' rows are ranked by the reference itself.
        head = d2[rows, order[:, : min(kept + 1, n - 1)]]
        clear = (head[:, 1:] > head[:, :-1] * (1.0 + 1e-12) + 1e-300).all(axis=1) & (head[:, -1] < 1e300)
        if not clear.all():
            for i in np.flatnonzero(~clear):
                out[i] = [-1 if j is None else j for j in self.neighbour_rows(world, int(i))]
        return out

    def build_all(self, world: World, intention: tuple[int, ...], a_x: float, a_y: float, game: GameConfig) -> np.ndarray:
        """Every vehicle's observation, (world.n, size) float32, row i bit for bit ``build(world, i, ...)``."""
        if self._legacy:
            return build_observations(world, intention, a_x, a_y, game)
        n = world.n
        absolute = self.spec.absolute
        everyone = np.arange(n)
        columns: dict[str, np.ndarray] = {}
        parts = [own_blocks(world)]
        if absolute:
            parts.append(np.array((world.x, world.y), dtype=np.float64).T)
        table = feature_table(world, everyone, self.all_neighbour_rows(world), self.features, absolute, columns)
        parts.append(table.reshape(n, -1))
        parts.append(commitment_blocks(world, intention, a_x, a_y, game))
        host = feature_table(world, everyone, np.zeros((n, 1), dtype=np.int64), self.host_features, absolute, columns).reshape(n, -1)
        host[:1] = 0.0  # the host's own view of itself: zeros
        parts.append(host)
        return self.finish_raw(np.concatenate(parts, axis=1))
