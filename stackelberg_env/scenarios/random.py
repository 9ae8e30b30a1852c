"""Seeded random scenes whose every start is avoidable by braking."""

from __future__ import annotations

import numpy as np

from planners.safety import SafetyRule, is_admissible

from stackelberg_env.scenarios.spec import BRAKING_BOUND, Scenario, VehicleSpec, check_seed

# the safety rule whose safe set every random start lies in (both vehicles braking at the bound)
START_RULE = SafetyRule(brake=BRAKING_BOUND, dt=0.1)

__all__ = ["random_scenario", "random_road", "LANES_RANGE", "VEHICLES_RANGE", "RANDOM_ROADS"]

# The road kinds a random scene may draw (random_road); "straight" draws nothing more
RANDOM_ROADS = ("straight", "curve", "lane_drop", "any")

# Inclusive ranges of a random scene's size: lanes, and vehicles with the host
LANES_RANGE = (2, 5)
VEHICLES_RANGE = (2, 100)


def _avoidable(rear_x: float, rear_v: float, front_x: float, front_v: float, length: float, headway: float) -> bool:
    """True when the rear vehicle avoids its leader by braking at :data:`BRAKING_BOUND` from t = 0,
    both while the leader keeps its speed (the bumper gap exceeds ``headway`` plus the distance
    (v_rear - v_front)^2 / (2 b) that the closing speed eats before it is gone) and while the
    leader brakes at the same bound from t = 0 (braking is admissible under the built-in drivers'
    safety rule, :func:`planners.safety.is_admissible`: a rear vehicle that then brakes can still
    stop behind it). The second condition makes a chain of vehicles safe: a leader that must brake
    at the bound for its own leader never makes its follower's collision unavoidable."""
    gap = front_x - rear_x - length
    closing = max(rear_v - front_v, 0.0)
    if gap < headway + closing**2 / (2.0 * BRAKING_BOUND):
        return False
    return is_admissible(-BRAKING_BOUND, gap, rear_v, front_v, START_RULE.dt, START_RULE)


def _with_hosts(vehicles: list[VehicleSpec], n_hosts: int) -> list[VehicleSpec]:
    """The first ``n_hosts`` vehicles marked as hosts ("HV", "HV1", ...; the host's normal style),
    at their drawn lanes, positions and speeds; unchanged for one host."""
    if n_hosts == 1:
        return vehicles
    hosts = [VehicleSpec("HV" if k == 0 else f"HV{k}", v.lane, v.x, v.speed, host=True) for k, v in enumerate(vehicles[:n_hosts])]
    return hosts + vehicles[n_hosts:]


def _check_sizes(n_lanes: int, n_vehicles: int, n_hosts: int, road: str) -> None:
    """The size and road arguments of :func:`random_scenario`, each named with its range."""
    for name, value, (lo, hi) in (("n_lanes", n_lanes, LANES_RANGE), ("n_vehicles", n_vehicles, VEHICLES_RANGE)):
        if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
            raise ValueError(f"random_scenario: {name} must be an integer in [{lo}, {hi}], got {value!r}")
    if isinstance(n_hosts, bool) or not isinstance(n_hosts, int) or not 1 <= n_hosts <= n_vehicles:
        raise ValueError(f"random_scenario: n_hosts must be an integer in [1, n_vehicles = {n_vehicles}], got {n_hosts!r}")
    if road not in RANDOM_ROADS:
        raise ValueError(f"random_scenario: road must be one of {list(RANDOM_ROADS)}, got {road!r}")


def random_scenario(seed: int, n_lanes: int = 3, n_vehicles: int = 6, duration_s: float = 20.0, n_hosts: int = 1, road: str = "straight") -> Scenario:
    """A valid random scene: host at X = 0 plus ``n_vehicles - 1`` obstacle vehicles.

    Lanes, positions, speeds (8..20 m/s) and styles (the three presets) are drawn from
    ``numpy.random.default_rng(seed)``. Positions span [-80, -80 + L] m with
    L = max(240, 45 * n_vehicles / n_lanes) m, so dense scenes get a longer road.

    Start rule (every start is avoidable): a vehicle is re-drawn until, with every vehicle of its
    lane, the rear one of the pair can avoid the front one by braking at ``BRAKING_BOUND``
    (4 m/s^2, the bound of the acceleration grids) from t = 0, both while the front one keeps its
    speed (bumper gap >= 2 m + max(v_rear - v_front, 0)^2 / (2 * 4 m/s^2)) and while it brakes at
    the same bound (the pair is in the safe set of the built-in drivers' safety rule,
    :mod:`planners.safety`, with its 0.5 m margin): in a chain of vehicles a leader that brakes
    hard for its own leader never makes a collision behind it unavoidable.

    seed : non-negative integer
    n_lanes : 2..5
    n_vehicles : 2..100, host included
    duration_s : the scene's episode length [s], in [dt, MAX_DURATION_S] = [0.1, 3600] s (see
        :class:`~stackelberg_env.scenarios.spec.Scenario`)
    n_hosts : hosts, 1..n_vehicles (default 1): the scene of one host (the same draws), with
        V1 .. V(n_hosts - 1) made the hosts "HV1" .. (:func:`_with_hosts`; the start rule holds)
    road : one of RANDOM_ROADS, the road drawn for the scene (:func:`random_road`); "straight"
        (default) draws nothing more, so a seed gives the scene it always gave
    """
    seed = check_seed(seed, "random_scenario: seed", allow_none=False)
    _check_sizes(n_lanes, n_vehicles, n_hosts, road)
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
    vehicles = _with_hosts(vehicles, n_hosts)
    spec = None if road == "straight" else random_road(np.random.default_rng([seed, 26]), road, n_lanes, [(v.lane, v.x) for v in vehicles])
    return Scenario(f"random_{seed}" + ("" if n_hosts == 1 else f"_h{n_hosts}"), n_lanes, tuple(vehicles), duration_s=duration_s, min_headway=headway, road=spec)


def random_road(rng: np.random.Generator, kind: str, n_lanes: int, starts: "list[tuple[int, float]]") -> "dict | None":
    """A road of kind ``kind`` (RANDOM_ROADS) drawn from ``rng`` (its own stream, so the vehicles of
    a seed stay those of the straight road): "curve" one arc of curvature +-[1/1000, 1/300] 1/m;
    "lane_drop" the rightmost lane ending 60-200 m beyond the vehicle farthest ahead in it (a road
    of one lane keeps it); "any" one of these or straight. ``starts`` : (lane, x) of every vehicle."""
    if kind == "any":
        kind = ("straight", "curve", "lane_drop")[int(rng.integers(0, 3))]
    if kind == "straight":
        return None
    if kind == "curve":
        return {"curvature": float(rng.choice([-1.0, 1.0]) * rng.uniform(1.0 / 1000.0, 1.0 / 300.0))}
    if n_lanes < 2:
        return None
    front = max([x for lane, x in starts if lane == n_lanes], default=0.0)
    return {"lanes": [{"lane": n_lanes, "end": float(max(front, 0.0) + rng.uniform(60.0, 200.0))}]}

