"""The vector environment's state: K scenes as a struct of arrays (:class:`Fleet`).

Every per-vehicle quantity is one array of shape (K, N), N the largest scene's vehicle count
(host in column 0, followers in scenario order), with ``present`` (K, N) marking the columns that
hold a vehicle: a smaller scene's tail columns, and a follower removed after its crash (the
single-scene env drops its row from the World; here its column is masked), are absent. Absent
columns hold finite placeholders and never take part in any computation.

:meth:`Fleet.world` gives scene k as the :class:`~stackelberg_env.sim.world.World` the single-scene
env would hold (its present columns, in order): the code paths the vector env does not vectorize
(the host models, lane changes under way, crashes) run the single-scene functions on it, so they
are the same by construction.

What the vector env supports (:func:`check_supported`): scenarios and vehicles whose fields are
the ones of today's straight one-host road. A scenario field, a vehicle field or a field of the
scene's starting World that is not one of those and differs from its default, say a future road
curvature or a second host, is refused with a ValueError naming it, rather than simulated wrongly
(a new field left at its default is accepted: the scene is today's).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from stackelberg_env.scenarios import Scenario
from stackelberg_env.sim.world import World, world_from_scenario

__all__ = ["Fleet", "FleetBlock", "BLOCK", "check_supported", "SCENARIO_FIELDS", "VEHICLE_FIELDS"]

# the fields of today's straight road with one host (what the vector env simulates)
SCENARIO_FIELDS = frozenset({"name", "n_lanes", "vehicles", "duration_s", "dt", "lane_width", "speed_limit", "min_headway"})
VEHICLE_FIELDS = frozenset({"name", "lane", "x", "speed", "style", "reactive", "desired_speed", "length", "width"})
WORLD_FIELDS = frozenset({"t", "x", "y", "v", "phi", "length", "width", "names", "styles", "reactive", "cruise_speed", "road", "speed_limit", "maneuvers"})


def _non_default(obj: object, known: frozenset) -> list[str]:
    """Fields of the dataclass ``obj`` outside ``known`` whose value is not the field's default."""
    out = []
    for f in dataclasses.fields(obj):
        if f.name in known:
            continue
        if f.default is not dataclasses.MISSING:
            default = f.default
        elif f.default_factory is not dataclasses.MISSING:  # type: ignore[misc]
            default = f.default_factory()  # type: ignore[misc]
        else:
            out.append(f.name)
            continue
        if getattr(obj, f.name) != default:
            out.append(f.name)
    return out


def check_supported(scenario: Scenario) -> None:
    """Refuse a scene the vector env cannot simulate yet (module docstring), naming what is unsupported."""
    extra = _non_default(scenario, SCENARIO_FIELDS)
    if extra:
        raise ValueError(
            f"vector_env does not support scenario {scenario.name!r}: Scenario field(s) {extra} are not the defaults "
            f"(the vector env simulates the fields {sorted(SCENARIO_FIELDS)} only); run it with the single-scene env()"
        )
    for v in scenario.vehicles:
        bad = _non_default(v, VEHICLE_FIELDS)
        if bad:
            raise ValueError(
                f"vector_env does not support scenario {scenario.name!r}: vehicle {v.name!r} sets VehicleSpec field(s) {bad} "
                f"(supported: {sorted(VEHICLE_FIELDS)}); run it with the single-scene env()"
            )
    extra = _non_default(world_from_scenario(scenario), WORLD_FIELDS)
    if extra:
        raise ValueError(
            f"vector_env does not support scenario {scenario.name!r}: its World sets field(s) {extra} that the vector env "
            f"does not simulate yet (it holds {sorted(WORLD_FIELDS)}); run it with the single-scene env()"
        )


_FLOATS = ("x", "y", "v", "phi", "length", "width", "cruise_speed")


class FleetBlock:
    """Scenes ``lo:hi`` of a :class:`Fleet` as views (no copies) under the same names, for the
    batched functions (:mod:`stackelberg_env.vector.batched`), which run block by block so that
    their (scenes, N, N) temporaries stay small (cache-sized) whatever K is."""

    def __init__(self, fleet: "Fleet", lo: int, hi: int) -> None:
        self.k, self.n = hi - lo, fleet.n
        for name in _FLOATS + ("reactive", "present", "weights", "t", "dt", "speed_limit", "lane_width", "n_lanes"):
            setattr(self, name, getattr(fleet, name)[lo:hi])


BLOCK = 64  # scenes per block of the batched functions (measured: 32-128 run alike, 1000 at once 2-3x slower per scene)


class Fleet:
    """K scenes of at most N vehicles as (K, N) arrays (module docstring).

    x, y, v, phi, length, width, cruise_speed : float64 (K, N); reactive, present : bool (K, N);
    weights : (K, N, 3) Table II (safety, comfort, efficiency); t, dt, speed_limit, lane_width :
    float64 (K,); n_lanes : int64 (K,); per scene (lists): scenario, road, names, styles (tuples of
    N, None where absent), maneuvers (a tuple of N, None where no change is under way).
    """

    def __init__(self, k: int, n: int) -> None:
        self.k, self.n = k, n
        for name in _FLOATS:
            setattr(self, name, np.zeros((k, n)))
        self.length[:] = 1.0
        self.width[:] = 1.0
        self.x[:] = -1e9  # placeholders of absent columns: finite, far behind everyone
        self.reactive = np.zeros((k, n), dtype=bool)
        self.present = np.zeros((k, n), dtype=bool)
        self.weights = np.zeros((k, n, 3))
        self.t, self.dt, self.speed_limit, self.lane_width = (np.zeros(k) for _ in range(4))
        self.n_lanes = np.ones(k, dtype=np.int64)
        self.scenario: list = [None] * k
        self.road: list = [None] * k
        self.names: list = [None] * k
        self.styles: list = [None] * k
        self.maneuvers: list = [(None,) * n for _ in range(k)]
        self.moving = np.zeros(k, dtype=bool)  # scene k has a lane change under way
        self._trig: "tuple | None" = None  # (phi's bits, cos, sin): see trig()

    def load(self, k: int, scenario: Scenario) -> None:
        """Put ``scenario``'s starting state (:func:`~stackelberg_env.sim.world.world_from_scenario`) in row k."""
        check_supported(scenario)
        w = world_from_scenario(scenario)
        m, n = w.n, self.n
        if m > n:
            raise ValueError(f"scene {scenario.name!r} has {m} vehicles, more than the vector env's {n} columns")
        for name in _FLOATS:
            row = getattr(self, name)[k]
            row[:] = 0.0 if name not in ("x", "length", "width") else (-1e9 if name == "x" else 1.0)
            row[:m] = getattr(w, name)
        self.reactive[k] = False
        self.reactive[k, :m] = w.reactive
        self.present[k] = False
        self.present[k, :m] = True
        self.weights[k] = 0.0
        self.weights[k, :m] = [(s.weights.safety, s.weights.comfort, s.weights.efficiency) for s in w.styles]
        self.t[k], self.dt[k], self.speed_limit[k] = w.t, scenario.dt, w.speed_limit
        self.lane_width[k], self.n_lanes[k] = w.road.lane_width, w.road.n_lanes
        self.scenario[k], self.road[k] = scenario, w.road
        self.names[k] = w.names + (None,) * (n - m)
        self.styles[k] = w.styles + (None,) * (n - m)
        self.maneuvers[k] = (None,) * n
        self.moving[k] = False

    def trig(self) -> tuple[np.ndarray, np.ndarray]:
        """(cos, sin) of ``phi`` (numpy's, read-only), kept while ``phi`` holds the same bits: the
        safety cap, eq. (35) and the collision broad phase of one state share one evaluation."""
        kept = self._trig
        bits = self.phi.view(np.int64)
        if kept is None or not np.array_equal(kept[0], bits):
            cos, sin = np.cos(self.phi), np.sin(self.phi)
            cos.flags.writeable = sin.flags.writeable = False
            kept = self._trig = (bits.copy(), cos, sin)
        return kept[1], kept[2]

    def blocks(self, size: int = BLOCK) -> "list[tuple[slice, FleetBlock]]":
        """(scene slice, :class:`FleetBlock`) of consecutive blocks of ``size`` scenes."""
        return [(slice(lo, min(lo + size, self.k)), FleetBlock(self, lo, min(lo + size, self.k))) for lo in range(0, self.k, size)]

    def rows(self, k: int) -> np.ndarray:
        """The present columns of scene k, in order (the rows of its World)."""
        return self.present[k].nonzero()[0]

    def world(self, k: int) -> World:
        """Scene k as the single-scene env's :class:`~stackelberg_env.sim.world.World` (read-only arrays)."""
        cols = self.rows(k)
        arrays = {}
        for name in _FLOATS:
            a = getattr(self, name)[k, cols]
            a.flags.writeable = False
            arrays[name] = a
        idx = cols.tolist()
        names, styles, man = self.names[k], self.styles[k], self.maneuvers[k]
        return World(
            t=float(self.t[k]), names=tuple(names[i] for i in idx), styles=tuple(styles[i] for i in idx),
            reactive=tuple(bool(r) for r in self.reactive[k, cols]), road=self.road[k], speed_limit=self.scenario[k].speed_limit,
            maneuvers=tuple(man[i] for i in idx), **arrays,
        )

    def store(self, k: int, world: World) -> None:
        """Write ``world`` (scene k after a step of the single-scene functions) back into row k;
        its rows are scene k's present columns, in order."""
        cols = self.rows(k)
        for name in ("x", "y", "v", "phi"):
            getattr(self, name)[k, cols] = getattr(world, name)
        self.t[k] = world.t
        man = [None] * self.n
        for i, m in zip(cols.tolist(), world.maneuvers or (None,) * world.n):
            man[i] = m
        self.maneuvers[k] = tuple(man)
        self.moving[k] = any(m is not None for m in man)

    def remove(self, k: int, columns: np.ndarray) -> None:
        """The vehicles of ``columns`` (bool (N,)) leave scene k (the AEC env drops a crashed follower)."""
        self.present[k] &= ~columns
        self.maneuvers[k] = tuple(None if gone else m for gone, m in zip(columns.tolist(), self.maneuvers[k]))
        self.moving[k] = any(m is not None for m in self.maneuvers[k])

    def changing(self) -> np.ndarray:
        """(K,) bool: scene k has a lane change under way."""
        return self.moving.copy()

    def nbytes(self) -> int:
        """Bytes of the (K, N) arrays (the per-scene Python objects left out)."""
        arrays = [getattr(self, name) for name in _FLOATS] + [self.reactive, self.present, self.weights, self.t, self.dt, self.speed_limit, self.lane_width, self.n_lanes]
        return int(sum(a.nbytes for a in arrays))

