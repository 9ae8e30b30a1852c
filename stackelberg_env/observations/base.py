"""What every observation layout shares: the agent's own state, the host's commitment, the
per-vehicle feature table, bounds, clipping and normalisation.

An *observer* turns the world into one agent's observation vector. It has

* ``space_low``, ``space_high`` : float32 arrays, the exact bounds of the vector (the env's Box);
* ``slices`` : name -> slice of the vector (``"own"``, ``"commitment"``, ``"host"``, ...);
* ``build(world, index, intention, a_x, a_y, game)`` : the float32 observation of vehicle
  ``index`` given the host's committed decision (pure: the host's response model calls it with
  counterfactual decisions);
* ``build_all(world, intention, a_x, a_y, game)`` : every vehicle's observation, (world.n, size)
  float32, row i bit for bit ``build(world, i, ...)``. :class:`Observer` stacks ``build`` rows;
  the built-in layouts override it with one vectorized pass over the (n, n) vehicle pairs.

Every layout carries the host's commitment, the block ``"commitment"`` =
[host_left, host_right, host_a_x, host_a_y, engaged] (rows 30-34 of the default table in
:mod:`stackelberg_env.observations.default`): what makes the game a Stackelberg game is that a
follower sees the leader's decision before it acts.

Values are computed in float64 raw units, clipped to their bounds (quantities that are
unbounded, such as gaps, are clipped there: see each layout's table), then, with
``normalize=True``, mapped linearly from [low, high] onto [-1, 1]; the result is float32.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from types import MappingProxyType
from typing import Mapping

import numpy as np

from planners.checks import flag
from planners.params import GameConfig

from stackelberg_env.observations.default import OBS_HIGH, OBS_LOW, Obs
from stackelberg_env.sim.perception import engaged_followers, follower_engaged
from stackelberg_env.sim.world import World

__all__ = [
    "Observer",
    "Feature",
    "FEATURES",
    "aggressiveness",
    "check_flag",
    "own_block",
    "commitment_block",
    "feature_values",
    "feature_table",
    "own_blocks",
    "commitment_blocks",
    "OWN_LOW",
    "OWN_HIGH",
    "COMMITMENT_LOW",
    "COMMITMENT_HIGH",
]

# rows 0-5 and 30-34 of the default table, as float64 (the float32 values exactly)
OWN_LOW = OBS_LOW[Obs.SPEED : Obs.IS_HOST + 1].astype(np.float64)
OWN_HIGH = OBS_HIGH[Obs.SPEED : Obs.IS_HOST + 1].astype(np.float64)
COMMITMENT_LOW = OBS_LOW[Obs.HOST_LEFT : Obs.ENGAGED + 1].astype(np.float64)
COMMITMENT_HIGH = OBS_HIGH[Obs.HOST_LEFT : Obs.ENGAGED + 1].astype(np.float64)


@dataclass(frozen=True)
class Feature:
    """One per-vehicle quantity: bounds when relative to the observer and when absolute.

    Features marked ``always_absolute`` are properties of the vehicle (size, style) and read the
    same either way.
    """

    unit: str
    rel_low: float
    rel_high: float
    abs_low: float
    abs_high: float
    always_absolute: bool = False

    def bounds(self, absolute: bool) -> tuple[float, float]:
        if absolute or self.always_absolute:
            return self.abs_low, self.abs_high
        return self.rel_low, self.rel_high


# Relative bounds of x, y are clipping ranges (gaps are unbounded); the others are exact given
# speeds in [0, 60] m/s, headings in [-pi, pi] and lanes in [1, 5]. Absolute x, y are clipped to
# [-1000, 10000] m and [-10, 30] m. A lane of 0 (absolute) marks an empty row.
FEATURES: Mapping[str, Feature] = MappingProxyType(
    {
        "presence": Feature("-", 0.0, 1.0, 0.0, 1.0, always_absolute=True),
        "x": Feature("m", -200.0, 200.0, -1000.0, 10000.0),
        "y": Feature("m", -20.0, 20.0, -10.0, 30.0),
        "vx": Feature("m/s", -60.0, 60.0, 0.0, 60.0),
        "vy": Feature("m/s", -120.0, 120.0, -60.0, 60.0),
        "heading": Feature("rad", -np.pi, np.pi, -np.pi, np.pi),
        "lane": Feature("-", -4.0, 4.0, 0.0, 5.0),
        "length": Feature("m", 0.0, 25.0, 0.0, 25.0, always_absolute=True),
        "width": Feature("m", 0.0, 5.0, 0.0, 5.0, always_absolute=True),
        "style": Feature("-", -1.0, 1.0, -1.0, 1.0, always_absolute=True),
    }
)


def aggressiveness(world: World, j: int) -> float:
    """Style of vehicle ``j`` as one number in [-1, 1]: its Table II efficiency weight minus its
    safety weight (aggressive 0.7, normal -0.3, cautious -0.6)."""
    w = world.styles[j].weights
    return float(w.efficiency - w.safety)


def check_flag(owner: str, name: str, value: object) -> bool:
    """``value`` as a bool, or ValueError naming ``owner.name`` (:func:`planners.checks.flag`)."""
    return flag(owner, name, value)


def check_names(owner: str, name: str, value: object, allowed: "tuple[str, ...]") -> tuple[str, ...]:
    """``value`` as a tuple of distinct names from ``allowed`` (at least one), or ValueError naming ``owner.name``."""
    if isinstance(value, str) or not hasattr(value, "__iter__"):
        raise ValueError(f"{owner}.{name} must be a sequence of names from {list(allowed)}, got {value!r}")
    names = tuple(value)
    unknown = [n for n in names if n not in allowed]
    if not names or unknown or len(set(names)) != len(names):
        raise ValueError(f"{owner}.{name} must be a non-empty sequence of distinct names from {list(allowed)}, got {list(names)!r}")
    return names


def _wrap(angle: float) -> float:
    """Angle in [-pi, pi) [rad]."""
    return float((angle + np.pi) % (2.0 * np.pi) - np.pi)


def feature_values(world: World, index: int, j: int, features: tuple[str, ...], absolute: bool) -> list[float]:
    """Raw (unclipped) values of ``features`` of vehicle ``j`` seen by vehicle ``index``.

    Relative features are vehicle ``j``'s minus the observer's (heading: the wrapped difference);
    vx is the speed along the heading (the paper's v_x) and vy = v sin(phi).
    """
    lanes = world.lanes()
    out = []
    for name in features:
        if name == "presence":
            out.append(1.0)
            continue
        if name == "length":
            out.append(float(world.length[j]))
            continue
        if name == "width":
            out.append(float(world.width[j]))
            continue
        if name == "style":
            out.append(aggressiveness(world, j))
            continue
        if name == "x":
            mine, theirs = world.x[index], world.x[j]
        elif name == "y":
            mine, theirs = world.y[index], world.y[j]
        elif name == "vx":
            mine, theirs = world.v[index], world.v[j]
        elif name == "vy":
            mine, theirs = world.v[index] * np.sin(world.phi[index]), world.v[j] * np.sin(world.phi[j])
        elif name == "heading":
            mine, theirs = world.phi[index], world.phi[j]
        elif name == "lane":
            mine, theirs = float(lanes[index]), float(lanes[j])
        else:  # pragma: no cover - names are validated by the specs
            raise ValueError(f"unknown feature {name!r}")
        if absolute:
            out.append(float(theirs))
        elif name == "heading":
            out.append(_wrap(float(theirs - mine)))
        else:
            out.append(float(theirs - mine))
    return out


def own_block(world: World, index: int) -> np.ndarray:
    """Rows 0-5 of the default table (own v_x, phi, lateral offset, lane, n_lanes, is_host), raw."""
    lane = int(world.lanes()[index])
    return np.array(
        [
            world.v[index],
            world.phi[index],
            world.y[index] - float(world.road.lane_center(lane)),
            lane,
            world.road.n_lanes,
            1.0 if index == 0 else 0.0,
        ],
        dtype=np.float64,
    )


def commitment_block(world: World, index: int, intention: tuple[int, ...], a_x: float, a_y: float, game: GameConfig) -> np.ndarray:
    """Rows 30-34 of the default table: [left, right, a_x, a_y, engaged] of the host's commitment, raw."""
    return np.array(
        [
            1.0 if -1 in intention else 0.0,
            1.0 if 1 in intention else 0.0,
            a_x,
            a_y,
            1.0 if follower_engaged(world, index, intention, game) else 0.0,
        ],
        dtype=np.float64,
    )


def _column(world: World, name: str) -> np.ndarray:
    """Feature ``name`` of every vehicle, (n,) float64, as :func:`feature_values` reads it."""
    if name == "presence":
        return np.ones(world.n)
    if name == "style":
        return np.array([aggressiveness(world, j) for j in range(world.n)], dtype=np.float64)
    if name == "vy":
        # np.sin of each scalar, as feature_values calls it: an array np.sin may take a SIMD path
        # that differs in the last bit on some machines
        return world.v * np.array([np.sin(phi) for phi in world.phi], dtype=np.float64)
    if name == "lane":
        return world.lanes().astype(np.float64)
    attribute = {"x": "x", "y": "y", "vx": "v", "heading": "phi", "length": "length", "width": "width"}.get(name)
    if attribute is None:  # pragma: no cover - names are validated by the specs
        raise ValueError(f"unknown feature {name!r}")
    return np.asarray(getattr(world, attribute), dtype=np.float64)


def feature_table(
    world: World,
    index: np.ndarray,
    others: np.ndarray,
    features: tuple[str, ...],
    absolute: bool,
    columns: "dict[str, np.ndarray] | None" = None,
) -> np.ndarray:
    """:func:`feature_values` for many pairs at once: (m, R, F) raw values of ``features`` of vehicle
    ``others[k, r]`` seen by vehicle ``index[k]``; a row with ``others[k, r] == -1`` is all zeros.

    columns : optional cache of per-vehicle feature columns, shared between calls on one world
    """
    index = np.asarray(index, dtype=np.int64)
    others = np.asarray(others, dtype=np.int64)
    columns = {} if columns is None else columns
    present = others >= 0
    everyone_present = bool(present.all())
    j = others if everyone_present else np.where(present, others, 0)
    out = np.empty(others.shape + (len(features),))
    for k, name in enumerate(features):
        if name not in columns:
            columns[name] = _column(world, name)
        column = columns[name]
        theirs = column[j]
        if absolute or FEATURES[name].always_absolute:
            value = theirs
        elif name == "heading":
            value = (theirs - column[index][:, None] + np.pi) % (2.0 * np.pi) - np.pi  # _wrap, elementwise
        else:
            value = theirs - column[index][:, None]
        out[..., k] = value if everyone_present else np.where(present, value, 0.0)
    return out


def own_blocks(world: World) -> np.ndarray:
    """:func:`own_block` of every vehicle, (n, 6) raw."""
    lanes = world.lanes()
    out = np.zeros((world.n, 6))
    out[:, :3] = np.array((world.v, world.phi, world.y - world.road.lane_center(lanes))).T
    out[:, 3] = lanes
    out[:, 4] = world.road.n_lanes
    out[:1, 5] = 1.0
    return out


def commitment_blocks(world: World, intention: tuple[int, ...], a_x: float, a_y: float, game: GameConfig) -> np.ndarray:
    """:func:`commitment_block` of every vehicle, (n, 5) raw."""
    out = np.zeros((world.n, 5))
    out[:, :4] = (1.0 if -1 in intention else 0.0, 1.0 if 1 in intention else 0.0, a_x, a_y)
    for j in engaged_followers(world, intention, game):  # never the host, as follower_engaged
        out[j, 4] = 1.0
    return out


class Observer(ABC):
    """Base of the built-in layouts: blocks of named entries with raw bounds.

    Subclasses call :meth:`_add_block` in order while setting up, then implement
    :meth:`_raw` (the unclipped float64 vector in raw units).
    """

    type_name = "custom"

    def __init__(self, normalize: bool) -> None:
        self.normalize = bool(normalize)
        self._lows: list[np.ndarray] = []
        self._highs: list[np.ndarray] = []
        self._slices: dict[str, slice] = {}
        self._size = 0

    def _add_block(self, name: str, low: "np.ndarray | list[float]", high: "np.ndarray | list[float]") -> None:
        low32 = np.asarray(low, dtype=np.float32)
        high32 = np.asarray(high, dtype=np.float32)
        self._slices[name] = slice(self._size, self._size + low32.size)
        self._size += low32.size
        # float64 copies of the float32 bounds: a clipped value cast to float32 stays inside them
        self._lows.append(low32.astype(np.float64))
        self._highs.append(high32.astype(np.float64))

    def _finish(self) -> None:
        self.raw_low = np.concatenate(self._lows) if self._lows else np.zeros(0)
        self.raw_high = np.concatenate(self._highs) if self._highs else np.zeros(0)
        self._span = self.raw_high - self.raw_low
        if self.normalize:
            self.space_low = np.full(self._size, -1.0, dtype=np.float32)
            self.space_high = np.full(self._size, 1.0, dtype=np.float32)
        else:
            self.space_low = self.raw_low.astype(np.float32)
            self.space_high = self.raw_high.astype(np.float32)
        self.slices: Mapping[str, slice] = MappingProxyType(dict(self._slices))

    def __getstate__(self) -> dict:
        """Picklable and deep-copyable (an env holding this observer is): ``slices`` travels as a dict."""
        state = dict(self.__dict__)
        if "slices" in state:
            state["slices"] = dict(state["slices"])
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        if "slices" in state:
            self.slices = MappingProxyType(dict(state["slices"]))

    @property
    def size(self) -> int:
        """Length of the observation vector."""
        return self._size

    @abstractmethod
    def _raw(self, world: World, index: int, intention: tuple[int, ...], a_x: float, a_y: float, game: GameConfig) -> np.ndarray:
        """The observation of vehicle ``index`` before clipping, float64 in raw units."""

    def finish_raw(self, raw: np.ndarray) -> np.ndarray:
        """Clip a raw vector to the bounds and (with ``normalize``) map it onto [-1, 1]; float32."""
        clipped = np.clip(raw, self.raw_low, self.raw_high)
        if not self.normalize:
            return clipped.astype(np.float32)
        return np.clip(2.0 * (clipped - self.raw_low) / self._span - 1.0, -1.0, 1.0).astype(np.float32)

    def to_raw(self, obs: np.ndarray) -> np.ndarray:
        """Raw units (float64) of an observation built by this observer (inverse of the normalisation)."""
        obs = np.asarray(obs, dtype=np.float64)
        return self.raw_low + 0.5 * (obs + 1.0) * self._span if self.normalize else obs

    def build(self, world: World, index: int, intention: tuple[int, ...], a_x: float, a_y: float, game: GameConfig) -> np.ndarray:
        """Observation of vehicle ``index`` given the host's committed (intention, a_x [m/s^2], a_y [m/s^2])."""
        return self.finish_raw(self._raw(world, index, intention, a_x, a_y, game))

    def build_all(self, world: World, intention: tuple[int, ...], a_x: float, a_y: float, game: GameConfig) -> np.ndarray:
        """Every vehicle's observation, (world.n, size) float32: row i is ``build(world, i, ...)``.

        This default stacks the :meth:`build` rows, so a subclass that only writes ``_raw`` (or
        ``build``) gets a correct ``build_all``; the built-in layouts override it with a vectorized
        version that gives the same bits.
        """
        rows = [self.build(world, i, intention, a_x, a_y, game) for i in range(world.n)]
        return np.stack(rows) if rows else np.zeros((0, self.size), dtype=np.float32)
