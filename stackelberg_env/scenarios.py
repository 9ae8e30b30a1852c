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

__all__ = [
    "VehicleSpec",
    "Scenario",
    "case1",
    "case2",
    "case3",
    "CASES",
    "random_scenario",
    "load_scenario",
    "get_scenario",
    "with_styles",
    "check_seed",
    "BRAKING_BOUND",
]

# Deceleration every vehicle can apply [m/s^2]: the magnitude of the lower bound of the host's and
# the followers' acceleration grids (GameConfig.host_accel_min = follower_accel_min = -4).
BRAKING_BOUND = 4.0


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
        if isinstance(self.vehicles, (str, bytes)) or not hasattr(self.vehicles, "__iter__"):
            raise ValueError(f"{owner}: vehicles must be a sequence of VehicleSpec (or mappings of its fields), host first")
        object.__setattr__(self, "vehicles", tuple(_vehicle_spec(owner, i, v) for i, v in enumerate(self.vehicles)))
        if len(self.vehicles) < 1:
            raise ValueError(f"{owner}: vehicles must hold at least the host")
        host = self.vehicles[0]
        if resolve_style(host.style).name != "normal" or not host.reactive:
            raise ValueError(
                f"{owner}: vehicle {host.name!r} is the host; its cost weights are GameConfig.host_weights (eq. 11), "
                "not a driving style, and it always reacts: remove its style/reactive fields, or pass "
                "game_config=GameConfig(host_weights=Weights(...))"
            )
        _num(owner, "duration_s", self.duration_s, 0.0, strict=True)
        _num(owner, "dt", self.dt, 0.0, strict=True)
        _num(owner, "lane_width", self.lane_width, 0.0, strict=True)
        _num(owner, "speed_limit", self.speed_limit, 0.0, strict=True)
        _num(owner, "min_headway", self.min_headway, 0.0)
        names = [v.name for v in self.vehicles]
        if len(set(names)) != len(names):
            raise ValueError(f"{owner}: vehicle names must be unique, got {names}")
        for v in self.vehicles:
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
        if key == scenario.host.name:
            raise ValueError(
                f"styles: {key!r} is the host of scenario {scenario.name!r}; its cost weights are GameConfig.host_weights "
                "(eq. 11), not a driving style: pass game_config=GameConfig(host_weights=Weights(...)) instead"
            )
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


def _avoidable(rear_x: float, rear_v: float, front_x: float, front_v: float, length: float, headway: float) -> bool:
    """True when the rear vehicle avoids its leader by braking at :data:`BRAKING_BOUND` from t = 0
    while the leader keeps its speed: the bumper gap exceeds ``headway`` plus the distance
    (v_rear - v_front)^2 / (2 b) that the closing speed eats before it is gone."""
    closing = max(rear_v - front_v, 0.0)
    return front_x - rear_x - length >= headway + closing**2 / (2.0 * BRAKING_BOUND)


def random_scenario(seed: int, n_lanes: int = 3, n_vehicles: int = 6, duration_s: float = 20.0) -> Scenario:
    """A valid random scene: host at X = 0 plus ``n_vehicles - 1`` obstacle vehicles.

    Lanes, positions, speeds (8..20 m/s) and styles (the three presets) are drawn from
    ``numpy.random.default_rng(seed)``. Positions span [-80, -80 + L] m with
    L = max(240, 45 * n_vehicles / n_lanes) m, so dense scenes get a longer road.

    Start rule (every start is avoidable): a vehicle is re-drawn until, with every vehicle of its
    lane, the rear one of the pair can avoid the front one by braking at ``BRAKING_BOUND``
    (4 m/s^2, the bound of the acceleration grids) from t = 0 while the front one keeps its speed:
    bumper gap >= 2 m + max(v_rear - v_front, 0)^2 / (2 * 4 m/s^2).

    seed : non-negative integer
    n_lanes : 2..5
    n_vehicles : 2..100, host included
    """
    seed = check_seed(seed, "random_scenario: seed", allow_none=False)
    if isinstance(n_lanes, bool) or not isinstance(n_lanes, int) or not 2 <= n_lanes <= 5:
        raise ValueError(f"random_scenario: n_lanes must be an integer in [2, 5], got {n_lanes!r}")
    if isinstance(n_vehicles, bool) or not isinstance(n_vehicles, int) or not 2 <= n_vehicles <= 100:
        raise ValueError(f"random_scenario: n_vehicles must be an integer in [2, 100], got {n_vehicles!r}")
    rng = np.random.default_rng(seed)
    styles = ("aggressive", "normal", "cautious")
    length, headway = 4.8, 2.0
    span = max(240.0, 45.0 * n_vehicles / n_lanes)
    host_lane = int(rng.integers(1, n_lanes + 1))
    host_speed = float(np.round(rng.uniform(14.0, 20.0), 2))
    vehicles = [VehicleSpec("HV", host_lane, 0.0, host_speed)]
    placed: list[tuple[int, float, float]] = [(host_lane, 0.0, host_speed)]

    def fits(lane: int, x: float, v: float) -> bool:
        for other_lane, ox, ov in placed:
            if other_lane != lane:
                continue
            ok = _avoidable(ox, ov, x, v, length, headway) if x >= ox else _avoidable(x, v, ox, ov, length, headway)
            if not ok:
                return False
        return True

    for k in range(1, n_vehicles):
        for _ in range(5000):
            lane = int(rng.integers(1, n_lanes + 1))
            x = float(np.round(rng.uniform(-80.0, -80.0 + span), 2))
            v = float(np.round(rng.uniform(8.0, 20.0), 2))
            if fits(lane, x, v):
                break
        else:  # pragma: no cover - the road length grows with the number of vehicles
            raise RuntimeError(f"random_scenario could not place {n_vehicles} vehicles on {n_lanes} lanes (seed {seed})")
        placed.append((lane, x, v))
        vehicles.append(VehicleSpec(f"V{k}", lane, x, v, style=styles[int(rng.integers(0, 3))]))
    return Scenario(f"random_{seed}", n_lanes, tuple(vehicles), duration_s=duration_s, min_headway=headway)


def load_scenario(path: str | Path) -> Scenario:
    """Read a scenario from TOML: top-level Scenario fields and a ``[[vehicles]]`` array (host first).

    Every problem is a ValueError that names the file: a missing file, a TOML syntax error,
    unknown or missing fields, invalid values.
    """
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"scenario file {p} does not exist")
    try:
        with p.open("rb") as fh:
            raw = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{p}: TOML syntax error: {exc}") from None
    if "vehicles" not in raw or not isinstance(raw["vehicles"], list):
        raise ValueError(f"{p}: needs a [[vehicles]] array, host first")
    vehicles = raw.pop("vehicles")
    allowed = set(Scenario.__dataclass_fields__) - {"vehicles"}
    unknown = set(raw) - allowed
    if unknown:
        raise ValueError(f"{p}: unknown scenario fields {sorted(unknown)}; allowed: {sorted(allowed)}")
    if "n_lanes" not in raw:
        raise ValueError(f"{p}: missing required scenario field 'n_lanes' (an integer in [1, 5])")
    raw.setdefault("name", p.stem)
    try:
        return Scenario(vehicles=tuple(vehicles), **raw)
    except ValueError as exc:
        raise ValueError(f"{p}: {exc}") from None


def get_scenario(scenario: "str | Scenario | Path", styles: Mapping[str, str | DrivingStyle] | None = None) -> Scenario:
    """A Scenario from a case name ("case1".."case3", "random" = ``random_scenario(0)``), a TOML path or a
    Scenario, with styles applied."""
    if isinstance(scenario, Scenario):
        base = scenario
    elif isinstance(scenario, Path) or (isinstance(scenario, str) and scenario.endswith(".toml")):
        base = load_scenario(scenario)
    elif isinstance(scenario, str) and scenario in CASES:
        base = CASES[scenario]()
    elif isinstance(scenario, str) and scenario == "random":
        base = random_scenario(0)
    else:
        raise ValueError(f"scenario must be one of {sorted(CASES) + ['random']}, a .toml path or a Scenario, got {scenario!r}")
    return with_styles(base, styles)
