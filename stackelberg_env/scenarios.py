"""Scenarios: the paper's Cases 1-3 (Section VI, Fig. 8) and a seeded random generator.

Positions: ``x`` is the longitudinal position of the vehicle's centre [m]. The
paper's "gap" between two vehicles is read as the difference of their X
positions (the quantity its eq. (3), (6), (14) use). Lanes follow the paper:
1 is the leftmost.

The first vehicle of a scenario is the host (HV); the others are obstacle
vehicles named as in the paper (V1, V2, ...). ``reactive=False`` marks the
vehicles the paper says keep a constant speed (Case 1's V1, Case 2's V3).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Mapping

import numpy as np

from styles import DrivingStyle, resolve_style

__all__ = ["VehicleSpec", "Scenario", "case1", "case2", "case3", "CASES", "random_scenario", "load_scenario", "get_scenario", "with_styles"]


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

    def __post_init__(self) -> None:
        owner = f"vehicle {self.name!r}"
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


@dataclass(frozen=True)
class Scenario:
    """A road and its vehicles; ``vehicles[0]`` is the host.

    name : label used in reports
    vehicles : VehicleSpec tuple, host first
    n_lanes : number of lanes (1..5)
    duration_s : episode length before truncation [s]
    dt : sampling time Delta T [s]
    lane_width : [m]
    speed_limit : v^max of eq. (10), (19), (23) for every lane [m/s]
    min_headway : smallest bumper-to-bumper gap between two vehicles in one lane [m]
    """

    name: str
    n_lanes: int
    vehicles: tuple[VehicleSpec, ...]
    duration_s: float = 15.0
    dt: float = 0.1
    lane_width: float = 3.5
    speed_limit: float = 20.0
    min_headway: float = 2.0

    def __post_init__(self) -> None:
        owner = f"scenario {self.name!r}"
        if isinstance(self.n_lanes, bool) or not isinstance(self.n_lanes, int) or not 1 <= self.n_lanes <= 5:
            raise ValueError(f"{owner}: n_lanes must be an integer in [1, 5], got {self.n_lanes!r}")
        object.__setattr__(self, "vehicles", tuple(self.vehicles))
        if len(self.vehicles) < 1:
            raise ValueError(f"{owner}: vehicles must hold at least the host")
        _num(owner, "duration_s", self.duration_s, 0.0, strict=True)
        _num(owner, "dt", self.dt, 0.0, strict=True)
        _num(owner, "lane_width", self.lane_width, 0.0, strict=True)
        _num(owner, "speed_limit", self.speed_limit, 0.0, strict=True)
        _num(owner, "min_headway", self.min_headway, 0.0)
        names = [v.name for v in self.vehicles]
        if len(set(names)) != len(names):
            raise ValueError(f"{owner}: vehicle names must be unique, got {names}")
        for v in self.vehicles:
            if not isinstance(v, VehicleSpec):
                raise ValueError(f"{owner}: vehicles must be VehicleSpec, got {type(v).__name__}")
            if not 1 <= v.lane <= self.n_lanes:
                raise ValueError(f"{owner}: vehicle {v.name!r} lane must lie in [1, {self.n_lanes}] (else it is off the road), got {v.lane}")
            if v.width >= self.lane_width:
                raise ValueError(f"{owner}: vehicle {v.name!r} width must be < lane_width {self.lane_width}, got {v.width}")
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
        return self.vehicles[0]

    @property
    def n_steps(self) -> int:
        return int(round(self.duration_s / self.dt))

    def vehicle(self, name: str) -> VehicleSpec:
        for v in self.vehicles:
            if v.name == name:
                return v
        raise ValueError(f"scenario {self.name!r} has no vehicle {name!r}; it has {[v.name for v in self.vehicles]}")


def with_styles(scenario: Scenario, styles: Mapping[str, str | DrivingStyle] | None) -> Scenario:
    """Copy of ``scenario`` with the named vehicles' styles replaced, e.g. ``{"V2": "aggressive"}``."""
    if not styles:
        return scenario
    names = {v.name for v in scenario.vehicles}
    for key in styles:
        if key not in names:
            raise ValueError(f"styles: scenario {scenario.name!r} has no vehicle {key!r}; it has {sorted(names)}")
    vehicles = tuple(replace(v, style=styles[v.name]) if v.name in styles else v for v in scenario.vehicles)
    return replace(scenario, vehicles=vehicles)


def case1(v2: str | DrivingStyle = "normal") -> Scenario:
    """Case 1, Section VI.A: single lane change on two lanes.

    HV (lane 2, 20 m/s) 50 m behind V1 (15 m/s, constant speed); V2 in lane 1 at
    12 m/s, 2 m behind HV.
    """
    return Scenario(
        "case1",
        n_lanes=2,
        vehicles=(
            VehicleSpec("HV", 2, 0.0, 20.0),
            VehicleSpec("V1", 2, 50.0, 15.0, reactive=False),
            VehicleSpec("V2", 1, -2.0, 12.0, style=v2),
        ),
        duration_s=15.0,
    )


def case2(v1: str | DrivingStyle = "normal") -> Scenario:
    """Case 2, Section VI.B: double lane change on two lanes.

    Case 1's start (V2 normal) plus V3 in lane 1 at 15 m/s (constant speed),
    105 m ahead of V2. V1 reacts to the host's second lane change.
    """
    return Scenario(
        "case2",
        n_lanes=2,
        vehicles=(
            VehicleSpec("HV", 2, 0.0, 20.0),
            VehicleSpec("V1", 2, 50.0, 15.0, style=v1),
            VehicleSpec("V2", 1, -2.0, 12.0, style="normal"),
            VehicleSpec("V3", 1, 103.0, 15.0, reactive=False),
        ),
        duration_s=30.0,
    )


def case3(v2: str | DrivingStyle = "normal", v4: str | DrivingStyle = "normal") -> Scenario:
    """Case 3, Section VI.C: three lanes, host in the middle.

    HV (lane 2, 20 m/s), V1 30 m ahead (15 m/s, constant speed); V2 in lane 1 at
    12 m/s, 2 m behind HV; V4 in lane 3 at 13 m/s, 3 m ahead of HV.
    """
    return Scenario(
        "case3",
        n_lanes=3,
        vehicles=(
            VehicleSpec("HV", 2, 0.0, 20.0),
            VehicleSpec("V1", 2, 30.0, 15.0, reactive=False),
            VehicleSpec("V2", 1, -2.0, 12.0, style=v2),
            VehicleSpec("V4", 3, 3.0, 13.0, style=v4),
        ),
        duration_s=10.0,
    )


CASES = {"case1": case1, "case2": case2, "case3": case3}


def random_scenario(seed: int, n_lanes: int = 3, n_vehicles: int = 6, duration_s: float = 20.0) -> Scenario:
    """A valid random scene: host at X = 0 plus ``n_vehicles - 1`` obstacle vehicles.

    Lanes, positions (-80..160 m), speeds (8..20 m/s) and styles (the three
    presets) are drawn from ``numpy.random.default_rng(seed)``; positions are
    re-drawn until no two vehicles of a lane are closer than the headway.
    """
    if isinstance(n_lanes, bool) or not isinstance(n_lanes, int) or not 2 <= n_lanes <= 5:
        raise ValueError(f"random_scenario: n_lanes must be an integer in [2, 5], got {n_lanes!r}")
    if isinstance(n_vehicles, bool) or not isinstance(n_vehicles, int) or not 2 <= n_vehicles <= 12:
        raise ValueError(f"random_scenario: n_vehicles must be an integer in [2, 12], got {n_vehicles!r}")
    rng = np.random.default_rng(seed)
    styles = ("aggressive", "normal", "cautious")
    length, headway = 4.8, 6.0
    host_lane = int(rng.integers(1, n_lanes + 1))
    vehicles = [VehicleSpec("HV", host_lane, 0.0, float(np.round(rng.uniform(14.0, 20.0), 2)))]
    placed: list[tuple[int, float]] = [(host_lane, 0.0)]
    for k in range(1, n_vehicles):
        for _ in range(1000):
            lane = int(rng.integers(1, n_lanes + 1))
            x = float(np.round(rng.uniform(-80.0, 160.0), 2))
            if all(l != lane or abs(x - px) - length >= headway for l, px in placed):
                break
        else:  # pragma: no cover - 12 vehicles on >= 2 lanes over 240 m always fit
            raise RuntimeError("random_scenario could not place the vehicles")
        placed.append((lane, x))
        vehicles.append(
            VehicleSpec(f"V{k}", lane, x, float(np.round(rng.uniform(8.0, 20.0), 2)), style=styles[int(rng.integers(0, 3))])
        )
    return Scenario(f"random_{seed}", n_lanes, tuple(vehicles), duration_s=duration_s, min_headway=2.0)


def load_scenario(path: str | Path) -> Scenario:
    """Read a scenario from TOML: top-level Scenario fields and a ``[[vehicles]]`` array (host first)."""
    p = Path(path)
    with p.open("rb") as fh:
        raw = tomllib.load(fh)
    if "vehicles" not in raw or not isinstance(raw["vehicles"], list):
        raise ValueError(f"{p}: needs a [[vehicles]] array, host first")
    allowed_v = set(VehicleSpec.__dataclass_fields__)
    vehicles = []
    for i, entry in enumerate(raw.pop("vehicles")):
        unknown = set(entry) - allowed_v
        if unknown:
            raise ValueError(f"{p}: vehicles[{i}] has unknown fields {sorted(unknown)}; allowed: {sorted(allowed_v)}")
        vehicles.append(VehicleSpec(**entry))
    allowed = set(Scenario.__dataclass_fields__) - {"vehicles"}
    unknown = set(raw) - allowed
    if unknown:
        raise ValueError(f"{p}: unknown scenario fields {sorted(unknown)}; allowed: {sorted(allowed)}")
    raw.setdefault("name", p.stem)
    return Scenario(vehicles=tuple(vehicles), **raw)


def get_scenario(scenario: "str | Scenario | Path", styles: Mapping[str, str | DrivingStyle] | None = None) -> Scenario:
    """A Scenario from a case name ("case1".."case3"), a TOML path or a Scenario, with styles applied."""
    if isinstance(scenario, Scenario):
        base = scenario
    elif isinstance(scenario, Path) or (isinstance(scenario, str) and scenario.endswith(".toml")):
        base = load_scenario(scenario)
    elif isinstance(scenario, str) and scenario in CASES:
        base = CASES[scenario]()
    else:
        raise ValueError(f"scenario must be one of {sorted(CASES)}, a .toml path or a Scenario, got {scenario!r}")
    return with_styles(base, styles)
