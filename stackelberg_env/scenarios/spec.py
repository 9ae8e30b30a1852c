"""Scenarios: the paper's Cases 1-3 (Section VI, Fig. 8) and a seeded random generator.

Positions: ``x`` is the longitudinal position of the vehicle's centre [m]. The
paper's "gap" between two vehicles is read as the difference of their X
positions (the quantity its eq. (3), (6), (14) use). Lanes follow the paper:
1 is the leftmost.

The first vehicle of a scenario is the host (HV); the others are obstacle
vehicles named as in the paper (V1, V2, ...). Several hosts (not in the paper, issue 25): mark them
``host=True`` (``host = true`` in TOML); the scenario then lists them first, in the order given,
and the first vehicle is a host only when marked. With none marked the first vehicle is the one host. ``reactive=False`` marks the
vehicles the paper says keep a constant speed (Case 1's V1, Case 2's V3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import cached_property
from typing import Mapping

import numpy as np

from planners.road import RoadGeometry, road_from_spec
from styles import DrivingStyle, resolve_style

__all__ = ["VehicleSpec", "Scenario", "with_styles", "with_road", "check_seed", "BRAKING_BOUND", "MAX_DURATION_S"]


# Deceleration every vehicle can apply [m/s^2]: the magnitude of the lower bound of the host's and
# the followers' acceleration grids (GameConfig.host_accel_min = follower_accel_min = -4).
BRAKING_BOUND = 4.0

# Longest episode a scenario may ask for [s]: one hour of simulated driving (36 000 cycles at the
# default dt = 0.1 s), far beyond any manoeuvre of the paper (its cases last 10-30 s); a longer one
# (e.g. duration_s=1e9 by mistake) would make a run effectively endless.
MAX_DURATION_S = 3600.0


def check_seed(seed: object, owner: str = "seed", allow_none: bool = True) -> int | None:
    """A seed as a non-negative Python int (numpy integers accepted), or None when allowed.

    Floats, bools, strings and negative numbers are refused: ``reset(seed=1.7)`` silently
    becoming 1 would make two "different" seeds give the same run.
    """
    if seed is None and allow_none:
        return None
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or seed < 0:
        allowed = "a non-negative integer" + (" or None" if allow_none else "")
        raise ValueError(f"{owner} must be {allowed}, got {seed!r}")
    return int(seed)


def _num(owner: str, name: str, value: object, low: float | None = None, strict: bool = False) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{owner}: {name} must be a finite number, got {value!r}")
    if low is not None and (value <= low if strict else value < low):
        raise ValueError(f"{owner}: {name} must be {'>' if strict else '>='} {low}, got {value!r}")


@dataclass(frozen=True)
class VehicleSpec:
    """Initial condition of one vehicle.

    name : label, e.g. "HV", "V1"
    lane : lane index (1 = leftmost)
    x : longitudinal position of the centre [m]
    speed : initial longitudinal speed [m/s] (>= 0)
    style : driving style name (Table II preset or registered) or a DrivingStyle
    reactive : False for vehicles that keep a constant speed whatever happens
    desired_speed : the speed it cruises at when not interacting [m/s]; None = initial speed
    length, width : footprint [m]
    host : True marks a host (a leader of its own game, :mod:`stackelberg_env.sim.hosts`); when no
        vehicle of a scenario is marked, its first vehicle is the one host
    """

    name: str
    lane: int
    x: float
    speed: float
    style: str | DrivingStyle = "normal"
    reactive: bool = True
    desired_speed: float | None = None
    length: float = 4.8
    width: float = 1.8
    host: bool = False

    def __post_init__(self) -> None:
        owner = f"vehicle {self.name!r}"
        if not isinstance(self.host, (bool, np.bool_)):
            raise ValueError(f"{owner}: host must be True or False, got {self.host!r}")
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"vehicle name must be a non-empty string, got {self.name!r}")
        if isinstance(self.lane, bool) or not isinstance(self.lane, int):
            raise ValueError(f"{owner}: lane must be an integer, got {self.lane!r}")
        _num(owner, "x", self.x)
        _num(owner, "speed", self.speed, 0.0)
        _num(owner, "length", self.length, 0.0, strict=True)
        _num(owner, "width", self.width, 0.0, strict=True)
        if self.desired_speed is not None:
            _num(owner, "desired_speed", self.desired_speed, 0.0)
        try:
            resolve_style(self.style)
        except ValueError as exc:
            raise ValueError(f"{owner}: style: {exc}") from None

    @property
    def driving_style(self) -> DrivingStyle:
        return resolve_style(self.style)

    @property
    def cruise_speed(self) -> float:
        return self.speed if self.desired_speed is None else float(self.desired_speed)


_REQUIRED_VEHICLE_FIELDS = ("name", "lane", "x", "speed")


def _vehicle_spec(owner: str, i: int, value: object) -> VehicleSpec:
    """``vehicles[i]`` as a VehicleSpec: a VehicleSpec, or a mapping of its fields."""
    if isinstance(value, VehicleSpec):
        return value
    if not isinstance(value, Mapping):
        raise ValueError(f"{owner}: vehicles[{i}] must be a VehicleSpec or a mapping of its fields, got {type(value).__name__} {value!r}")
    allowed = set(VehicleSpec.__dataclass_fields__)
    unknown = sorted(set(value) - allowed)
    if unknown:
        raise ValueError(f"{owner}: vehicles[{i}] has unknown fields {unknown}; allowed: {sorted(allowed)}")
    missing = [k for k in _REQUIRED_VEHICLE_FIELDS if k not in value]
    if missing:
        raise ValueError(f"{owner}: vehicles[{i}] is missing required fields {missing} (required: {list(_REQUIRED_VEHICLE_FIELDS)})")
    try:
        return VehicleSpec(**value)
    except ValueError as exc:
        raise ValueError(f"{owner}: vehicles[{i}]: {exc}") from None


@dataclass(frozen=True)
class Scenario:
    """A road and its vehicles; ``vehicles[0]`` is the host.

    name : label used in reports
    vehicles : VehicleSpec tuple, host first
    n_lanes : number of lanes (1..5)
    duration_s : episode length before truncation [s], in [dt, MAX_DURATION_S = 3600 s]: at least
        one sampling period (the episode has ``n_steps = round(duration_s / dt)`` >= 1 cycles), at
        most one hour
    dt : sampling time Delta T [s]
    lane_width : [m]
    speed_limit : v^max of eq. (10), (19), (23) for every lane [m/s]
    min_headway : smallest bumper-to-bumper gap between two vehicles in one lane at t = 0 [m], > 0:
        footprints that touch already count as a collision (see ``sim.world.collisions``), so two
        vehicles of one lane must start strictly apart
    road : the road's shape and where its lanes exist (:func:`planners.road.road_from_spec`: a
        mapping such as ``{"curvature": 1/500}`` or ``{"lanes": [{"lane": 3, "end": 200}]}``, or a
        :class:`~planners.road.RoadGeometry`; kept as a RoadGeometry); None (default): the straight
        road of ``n_lanes`` lanes, as the paper's. Every vehicle starts in a lane that exists at its x
    """

    name: str
    n_lanes: int
    vehicles: tuple[VehicleSpec, ...]
    duration_s: float = 15.0
    dt: float = 0.1
    lane_width: float = 3.5
    speed_limit: float = 20.0
    min_headway: float = 2.0
    road: "RoadGeometry | None" = None

    def __post_init__(self) -> None:
        owner = f"scenario {self.name!r}"
        if isinstance(self.n_lanes, bool) or not isinstance(self.n_lanes, int) or not 1 <= self.n_lanes <= 5:
            raise ValueError(f"{owner}: n_lanes must be an integer in [1, 5], got {self.n_lanes!r}")
        if isinstance(self.vehicles, (str, bytes)) or not hasattr(self.vehicles, "__iter__"):
            raise ValueError(f"{owner}: vehicles must be a sequence of VehicleSpec (or mappings of its fields), host first")
        object.__setattr__(self, "vehicles", tuple(_vehicle_spec(owner, i, v) for i, v in enumerate(self.vehicles)))
        if len(self.vehicles) < 1:
            raise ValueError(f"{owner}: vehicles must hold at least the host")
        object.__setattr__(self, "vehicles", _hosts_first(self.vehicles))
        for host in self.vehicles[: self.n_hosts]:
            if resolve_style(host.style).name != "normal" or not host.reactive:
                raise ValueError(
                    f"{owner}: vehicle {host.name!r} is a host; its cost weights are GameConfig.host_weights (eq. 11), "
                    "not a driving style, and it always reacts: remove its style/reactive fields, or pass "
                    "game_config=GameConfig(host_weights=Weights(...))"
                )
        _num(owner, "dt", self.dt, 0.0, strict=True)
        _num(owner, "duration_s", self.duration_s)
        if not self.dt <= self.duration_s <= MAX_DURATION_S:
            raise ValueError(
                f"{owner}: duration_s must lie in [dt, {MAX_DURATION_S:g}] s = [{self.dt:g}, {MAX_DURATION_S:g}] s "
                f"(at least one sampling period, at most an hour), got {self.duration_s!r}"
            )
        _num(owner, "lane_width", self.lane_width, 0.0, strict=True)
        _num(owner, "speed_limit", self.speed_limit, 0.0, strict=True)
        if isinstance(self.min_headway, bool) or not isinstance(self.min_headway, (int, float)) or not (math.isfinite(self.min_headway) and self.min_headway > 0):
            raise ValueError(
                f"{owner}: min_headway must be a finite number > 0 [m] (vehicles sharing a lane must not touch at t = 0: "
                f"touching footprints count as a collision), got {self.min_headway!r}"
            )
        try:
            object.__setattr__(self, "road", road_from_spec(self.road, self.n_lanes, float(self.lane_width)))
        except ValueError as exc:
            raise ValueError(f"{owner}: {exc}") from None
        names = [v.name for v in self.vehicles]
        if len(set(names)) != len(names):
            raise ValueError(f"{owner}: vehicle names must be unique, got {names}")
        for v in self.vehicles:
            if not 1 <= v.lane <= self.n_lanes:
                raise ValueError(f"{owner}: vehicle {v.name!r} lane must lie in [1, {self.n_lanes}] (else it is off the road), got {v.lane}")
            if v.width >= self.lane_width:
                raise ValueError(f"{owner}: vehicle {v.name!r} width must be < lane_width {self.lane_width}, got {v.width}")
            if self.road is not None and not self.road.lane_exists(v.lane, v.x):
                span = self.road.span(v.lane)
                raise ValueError(f"{owner}: vehicle {v.name!r} starts in lane {v.lane} at x = {v.x}, where that lane does not exist (it exists for {span.begin} <= s <= {span.end})")
            if v.speed > self.speed_limit:
                raise ValueError(f"{owner}: vehicle {v.name!r} speed must be <= speed_limit {self.speed_limit}, got {v.speed}")
        for i, a in enumerate(self.vehicles):
            for b in self.vehicles[i + 1 :]:
                if a.lane != b.lane:
                    continue
                gap = abs(a.x - b.x) - 0.5 * (a.length + b.length)
                if gap < self.min_headway:
                    raise ValueError(
                        f"{owner}: vehicles {a.name!r} and {b.name!r} overlap or are closer than min_headway "
                        f"{self.min_headway} m in lane {a.lane} (x gap {gap:.2f} m)"
                    )

    @property
    def host(self) -> VehicleSpec:
        """The first host (``host_0``)."""
        return self.vehicles[0]

    @cached_property
    def n_hosts(self) -> int:
        """Number of hosts: the vehicles marked ``host=True`` (1 when none is: the first vehicle).
        They are ``vehicles[:n_hosts]``."""
        return max(1, sum(1 for v in self.vehicles if v.host))

    @property
    def hosts(self) -> tuple[VehicleSpec, ...]:
        return self.vehicles[: self.n_hosts]

    @property
    def n_steps(self) -> int:
        return int(round(self.duration_s / self.dt))

    def vehicle(self, name: str) -> VehicleSpec:
        for v in self.vehicles:
            if v.name == name:
                return v
        raise ValueError(f"scenario {self.name!r} has no vehicle {name!r}; it has {[v.name for v in self.vehicles]}")


def _hosts_first(vehicles: tuple[VehicleSpec, ...]) -> tuple[VehicleSpec, ...]:
    """The vehicles with the marked hosts first (each group in the order given); unchanged when
    none or only the first one is marked."""
    if not any(v.host for v in vehicles):
        return vehicles
    return tuple(v for v in vehicles if v.host) + tuple(v for v in vehicles if not v.host)


def with_styles(scenario: Scenario, styles: Mapping[str, str | DrivingStyle] | None) -> Scenario:
    """Copy of ``scenario`` with the named vehicles' styles replaced, e.g. ``{"V2": "aggressive"}``."""
    if not styles:
        return scenario
    names = {v.name for v in scenario.vehicles}
    hosts = {v.name for v in scenario.hosts}
    for key in styles:
        if key in hosts:
            raise ValueError(
                f"styles: {key!r} is the host of scenario {scenario.name!r}; its cost weights are GameConfig.host_weights "
                "(eq. 11), not a driving style: pass game_config=GameConfig(host_weights=Weights(...)) instead"
            )
        if key not in names:
            raise ValueError(f"styles: scenario {scenario.name!r} has no vehicle {key!r}; it has {sorted(names)}")
    vehicles = tuple(replace(v, style=styles[v.name]) if v.name in styles else v for v in scenario.vehicles)
    return replace(scenario, vehicles=vehicles)



def with_road(scenario: Scenario, road: object) -> Scenario:
    """Copy of ``scenario`` on the road ``road`` (a mapping of :func:`planners.road.road_from_spec`,
    e.g. ``{"curvature": 1/500}``, or a RoadGeometry); None: ``scenario`` itself. Replaces the
    scenario's shape; a mapping without ``"lanes"`` keeps the scenario's lanes that begin or end
    (``with_road(merge(), {"curvature": 1/500})`` is the merge on a bend)."""
    if road is None:
        return scenario
    if isinstance(road, Mapping) and "lanes" not in road and scenario.road is not None and scenario.road.spans:
        road = {**road, "lanes": list(scenario.road.spans)}
    return replace(scenario, road=road)
