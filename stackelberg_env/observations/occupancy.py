"""The "occupancy_grid" observation: lanes x cells around the agent, with chosen channels.

Layout of :class:`OccupancyGridObserver` (C channels, R = 2 * lanes_around + 1 lanes, K cells):

==========  ======================================================  =============================
block       entries                                                 bounds [unit]
==========  ======================================================  =============================
own         v_x [m/s], phi [rad], lateral offset from own lane      [0, 60], [-pi, pi], [-5, 5],
            centre [m], lane (1 = leftmost), number of lanes,       [1, 5], [1, 5], [0, 1]
            is the host
commitment  host wants left, host wants right, host a_x [m/s^2],    [0, 1], [0, 1], [-10, 10],
            host a_y [m/s^2], engaged (the host announces a change   [-10, 10], [0, 1]
            into this agent's lane and it is that side's follower)
host        the host's dX [m], dY [m], dv [m/s] relative to this    [-200, 200], [-20, 20],
            agent (zeros for the host itself; dX, dY clipped)       [-60, 60]
grid        C x R x K values, channel-major then lane then cell     per channel (table below)
            (``observer.grid_view(obs)`` reshapes to (C, R, K))
==========  ======================================================  =============================

Grid geometry: lane row r is the lane ``own lane + r - lanes_around`` (row 0 the leftmost, the
agent's lane in the middle); cell k covers dX in [(k - cells_behind) L, (k - cells_behind + 1) L)
with L = ``cell_length`` [m] and dX the other vehicle's X minus the agent's (so the agent's own
position is the left edge of cell ``cells_behind``). A vehicle occupies the cell holding its
centre, in the lane of its centre, and while it straddles two lanes (the lateral motion of a lane
change, ``World.other_lanes``) the same cell in the other lane too (its "lateral" value there is
measured from that lane's centre line); the agent itself is not drawn. When several vehicles share a
cell, the value channels describe the one nearest in |dX| (ties: scenario order).

=========  ======  ==========================  ==================================================
channel    unit    bounds                      value of a cell
=========  ======  ==========================  ==================================================
presence   -       [0, 1]                      1 if a vehicle occupies the cell
speed      m/s     [-60, 60] (absolute [0,60])  its speed minus the agent's (absolute: its speed);
                                               0 when empty
style      -       [-1, 1]                     its Table II efficiency minus safety weight; 0 empty
lateral    m       [-5, 5] (clipped)           its Y minus its lane's centre line; 0 empty
host       -       [0, 1]                      1 if the host is in the cell (the leader, for
                                               followers; never set in the host's own grid)
road       -       [0, 1]                      1 for every cell of a lane that exists
=========  ======  ==========================  ==================================================

``normalize=True`` maps every entry linearly from its bounds onto [-1, 1].
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType
from typing import Mapping

import numpy as np

from planners.params import GameConfig

from stackelberg_env.observations.base import (
    COMMITMENT_HIGH,
    COMMITMENT_LOW,
    OWN_HIGH,
    OWN_LOW,
    Observer,
    aggressiveness,
    check_flag,
    check_names,
    commitment_block,
    commitment_blocks,
    own_block,
    own_blocks,
)
from stackelberg_env.observations.default import OBS_HIGH, OBS_LOW, Obs
from stackelberg_env.sim.world import World

__all__ = ["OccupancyGridObservation", "OccupancyGridObserver", "GRID_CHANNELS", "MAX_CELLS", "MAX_LANES_AROUND"]

# channel -> (low, high) relative; "speed" has its own absolute bounds
GRID_CHANNELS: Mapping[str, tuple[float, float]] = MappingProxyType(
    {"presence": (0.0, 1.0), "speed": (-60.0, 60.0), "style": (-1.0, 1.0), "lateral": (-5.0, 5.0), "host": (0.0, 1.0), "road": (0.0, 1.0)}
)
ABSOLUTE_SPEED = (0.0, 60.0)
MAX_CELLS = 400
MAX_LANES_AROUND = 4
HOST_LOW = OBS_LOW[Obs.HOST_DX : Obs.HOST_DV + 1].astype(np.float64)
HOST_HIGH = OBS_HIGH[Obs.HOST_DX : Obs.HOST_DV + 1].astype(np.float64)


@dataclass(frozen=True)
class OccupancyGridObservation:
    """Spec of the "occupancy_grid" layout (see the module docstring for the table).

    cells : number of cells along the road, 1..400
    cell_length : length of a cell [m], finite and > 0
    cells_behind : cells behind the agent, 0..cells (None: cells // 2)
    lanes_around : lanes shown on each side of the agent's lane, 0..4
    channels : non-empty sequence of distinct names of ``GRID_CHANNELS``
    absolute : the speed channel holds speeds instead of speed differences
    normalize : map every entry onto [-1, 1]
    """

    cells: int = 10
    cell_length: float = 5.0
    cells_behind: int | None = None
    lanes_around: int = 1
    channels: tuple[str, ...] = ("presence", "speed", "style")
    absolute: bool = False
    normalize: bool = False

    def __post_init__(self) -> None:
        owner = "observation (occupancy_grid)"

        def integer(name: str, value: object, lo: int, hi: int) -> int:
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not lo <= value <= hi:
                raise ValueError(f"{owner}.{name} must be an integer in [{lo}, {hi}], got {value!r}")
            return int(value)

        object.__setattr__(self, "cells", integer("cells", self.cells, 1, MAX_CELLS))
        length = self.cell_length
        if isinstance(length, bool) or not isinstance(length, (int, float, np.floating, np.integer)) or not math.isfinite(length) or length <= 0:
            raise ValueError(f"{owner}.cell_length must be a finite number > 0 [m], got {length!r}")
        object.__setattr__(self, "cell_length", float(length))
        behind = self.cells // 2 if self.cells_behind is None else integer("cells_behind", self.cells_behind, 0, self.cells)
        object.__setattr__(self, "cells_behind", behind)
        object.__setattr__(self, "lanes_around", integer("lanes_around", self.lanes_around, 0, MAX_LANES_AROUND))
        channels = check_names(owner, "channels", self.channels, GRID_CHANNELS)
        object.__setattr__(self, "channels", channels)
        object.__setattr__(self, "absolute", check_flag(owner, "absolute", self.absolute))
        object.__setattr__(self, "normalize", check_flag(owner, "normalize", self.normalize))


class OccupancyGridObserver(Observer):
    """Builds the "occupancy_grid" layout of an :class:`OccupancyGridObservation`."""

    type_name = "occupancy_grid"

    def __init__(self, spec: OccupancyGridObservation | None = None) -> None:
        self.spec = spec if spec is not None else OccupancyGridObservation()
        super().__init__(self.spec.normalize)
        s = self.spec
        self.channels = s.channels
        self.grid_shape = (len(s.channels), 2 * s.lanes_around + 1, s.cells)
        per_channel = self.grid_shape[1] * self.grid_shape[2]
        lows, highs = [], []
        for c in s.channels:
            lo, hi = ABSOLUTE_SPEED if (c == "speed" and s.absolute) else GRID_CHANNELS[c]
            lows += [lo] * per_channel
            highs += [hi] * per_channel
        self._add_block("own", OWN_LOW, OWN_HIGH)
        self._add_block("commitment", COMMITMENT_LOW, COMMITMENT_HIGH)
        self._add_block("host", HOST_LOW, HOST_HIGH)
        self._add_block("grid", lows, highs)
        self._finish()

    def grid_view(self, obs: np.ndarray) -> np.ndarray:
        """The grid block of one observation (C, R, K) or of a batch (n, C, R, K)."""
        obs = np.asarray(obs)
        return obs[..., self.slices["grid"]].reshape(obs.shape[:-1] + self.grid_shape)

    def cell_of(self, world: World, index: int, j: int) -> tuple[int, int] | None:
        """(lane row, cell) of vehicle ``j`` in the grid of vehicle ``index``, or None outside it."""
        s = self.spec
        lanes = world.lanes()
        row = int(lanes[j]) - int(lanes[index]) + s.lanes_around
        cell = math.floor((world.x[j] - world.x[index]) / s.cell_length) + s.cells_behind
        if 0 <= row < self.grid_shape[1] and 0 <= cell < s.cells:
            return row, cell
        return None

    def cells_of(self, world: World, index: int, j: int) -> list[tuple[int, int, int]]:
        """(lane row, cell, lane) of every cell vehicle ``j`` occupies in the grid of ``index``: the
        :meth:`cell_of` of its centre, and while it straddles two lanes that cell's twin in the
        other lane (module docstring)."""
        where = self.cell_of(world, index, j)
        if where is None:
            return []
        lanes = world.lanes()
        out = [(where[0], where[1], int(lanes[j]))]
        other = world.other_lanes()[j] if world.changing else int(lanes[j])
        row = other - int(lanes[index]) + self.spec.lanes_around
        if other != int(lanes[j]) and 0 <= row < self.grid_shape[1]:
            out.append((row, where[1], int(other)))
        return out

    def _raw(self, world: World, index: int, intention: tuple[int, ...], a_x: float, a_y: float, game: GameConfig) -> np.ndarray:
        s = self.spec
        grid = np.zeros(self.grid_shape)
        ch = {c: k for k, c in enumerate(s.channels)}
        winner: dict[tuple[int, int], tuple[float, int, int]] = {}
        for j in range(world.n):
            if j == index:
                continue
            for row, cell, lane in self.cells_of(world, index, j):
                if j == 0 and "host" in ch:
                    grid[ch["host"], row, cell] = 1.0
                key = (abs(float(world.x[j] - world.x[index])), j, lane)
                if (row, cell) not in winner or key < winner[(row, cell)]:
                    winner[(row, cell)] = key
        for (row, cell), (_, j, lane) in winner.items():
            values = {
                "presence": 1.0,
                "speed": float(world.v[j]) if s.absolute else float(world.v[j] - world.v[index]),
                "style": aggressiveness(world, j),
                "lateral": float(world.y[j] - world.road.lane_center(lane)),
            }
            for name, value in values.items():
                if name in ch:
                    grid[ch[name], row, cell] = value
        if "road" in ch:
            lane = int(world.lanes()[index])
            for row in range(self.grid_shape[1]):
                if 1 <= lane + row - s.lanes_around <= world.road.n_lanes:
                    grid[ch["road"], row, :] = 1.0
        host = np.zeros(3)
        if index != 0:
            host[:] = (world.x[0] - world.x[index], world.y[0] - world.y[index], world.v[0] - world.v[index])
        return np.concatenate([own_block(world, index), commitment_block(world, index, intention, a_x, a_y, game), host, grid.reshape(-1)])

    def build_all(self, world: World, intention: tuple[int, ...], a_x: float, a_y: float, game: GameConfig) -> np.ndarray:
        """Every vehicle's observation, (world.n, size) float32, row i bit for bit ``build(world, i, ...)``.

        One pass over the (n, n) pairs: the cell of every other vehicle in every agent's grid, then
        the winner of each occupied cell, the nearest in |dX| (ties: the lower index), as in ``_raw``.
        (Where ``build`` raises on a non-finite gap, math.floor's error, this leaves the vehicle out.)
        """
        s = self.spec
        n = world.n
        _, rows, cells = self.grid_shape
        ch = {c: k for k, c in enumerate(s.channels)}
        lanes = world.lanes()
        grid = np.zeros((n,) + self.grid_shape)
        dx = world.x[None, :] - world.x[:, None]  # [i, j]: X_j - X_i
        cell = np.floor(dx / s.cell_length) + s.cells_behind
        agent, other, pair_row, pair_cell, pair_lane = _pairs(lanes, lanes, cell, rows, cells, s.lanes_around, n)
        if world.changing:  # a vehicle straddling two lanes also occupies its cell in the other one
            others = np.asarray(world.other_lanes(), dtype=np.int64)
            extra = _pairs(lanes, others, cell, rows, cells, s.lanes_around, n, only=others != lanes)
            agent, other, pair_row, pair_cell, pair_lane = (np.concatenate(ab) for ab in zip((agent, other, pair_row, pair_cell, pair_lane), extra))
        if "host" in ch:
            hosts = other == 0
            grid[agent[hosts], ch["host"], pair_row[hosts], pair_cell[hosts]] = 1.0
        key = (agent * rows + pair_row) * cells + pair_cell
        order = np.lexsort((other, np.abs(dx[agent, other]), key))  # by cell, then |dX|, then index
        first = np.ones(order.size, dtype=bool)
        first[1:] = key[order[1:]] != key[order[:-1]]
        win = order[first]
        i, j, r, c, lane_won = agent[win], other[win], pair_row[win], pair_cell[win], pair_lane[win]
        if "presence" in ch:
            grid[i, ch["presence"], r, c] = 1.0
        if "speed" in ch:
            grid[i, ch["speed"], r, c] = world.v[j] if s.absolute else world.v[j] - world.v[i]
        if "style" in ch:
            style = np.array([aggressiveness(world, k) for k in range(n)], dtype=np.float64)
            grid[i, ch["style"], r, c] = style[j]
        if "lateral" in ch:
            grid[i, ch["lateral"], r, c] = world.y[j] - world.road.lane_center(lane_won)
        if "road" in ch:
            shown = lanes[:, None] + np.arange(rows)[None, :] - s.lanes_around  # (agent, row): its lane
            grid[:, ch["road"]] = ((shown >= 1) & (shown <= world.road.n_lanes))[:, :, None]
        host = np.zeros((n, 3))
        host[1:] = np.array((world.x[0] - world.x[1:], world.y[0] - world.y[1:], world.v[0] - world.v[1:])).T
        raw = np.concatenate([own_blocks(world), commitment_blocks(world, intention, a_x, a_y, game), host, grid.reshape(n, -1)], axis=1)
        return self.finish_raw(raw)


def _pairs(lanes: np.ndarray, of: np.ndarray, cell: np.ndarray, rows: int, cells: int, around: int, n: int, only: "np.ndarray | None" = None) -> tuple:
    """(agent, other, row, cell, lane) of every pair whose other vehicle, counted in its lane ``of``,
    falls inside the agent's grid (``only``: the other vehicles that count), in (agent, other) order."""
    row = of[None, :] - lanes[:, None] + around
    inside = (row >= 0) & (row < rows) & (cell >= 0) & (cell < cells)
    inside.flat[:: n + 1] = False  # the agent itself is not drawn
    if only is not None:
        inside &= only[None, :]
    agent, other = np.nonzero(inside)
    return agent, other, row[agent, other], cell[agent, other].astype(np.int64), of[other]
