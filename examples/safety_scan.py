"""Safety scan: dense random scenes with the built-in drivers, and who caused each collision.

Runs N random scenes ``random_scenario(seed, n_lanes, n_vehicles)`` for seeds first_seed ..
first_seed + N - 1, with n_lanes in 3..5 and n_vehicles in 12..30 drawn from the seed as the
environment's ``scenario="random", random_lanes=(3, 5), random_vehicles=(12, 30)`` draws them
(:func:`stackelberg_env.envs.aec.random_size`), each with the built-in Stackelberg host and the
built-in style followers (:func:`stackelberg_env.run_episode`). Every collision is read from the
trajectory's ``events`` (the world's footprint test after each step) and attributed:

* front / rear : by X just before the collision;
* kind : "rear-end" when the two were in each other's path (lateral extents overlapping) from the
  start, or the vehicle that moved sideways into the other's path is the rear one; "cut-in" when
  the one that moved sideways is the front one;
* at fault : the rear vehicle of a rear-end, unless it braked at the bound (4 m/s^2) at every step
  since the two shared a path: then nobody's choice caused it ("unavoidable": the start left no
  braking schedule). Of a cut-in: the vehicle that cut in, unless the rear one had room when it
  did (gap >= closing^2 / (2 * 4 m/s^2) + 0.5 m with the front at constant speed) and did not brake
  at the bound throughout; then the rear one.

Usage::

    python examples/safety_scan.py                       # 500 scenes, one process
    python examples/safety_scan.py --scenes 40 --workers 2 --json scan.json
    python examples/safety_scan.py --scenes 300 --lane-changes          # lane-changing followers
    python examples/safety_scan.py --scenes 300 --lane-changes --follower-model mobil
    python examples/safety_scan.py --scenes 300 --lane-changes --hosts mixed    # one or two hosts

``--hosts`` (1, 2 or "mixed": one host for even seeds, two for odd ones) makes the scene with
``random_scenario(..., n_hosts=k)``: the same vehicles, with V1 .. V(k-1) as further hosts
(:mod:`stackelberg_env.sim.hosts`); a collision caused by any host counts as "by host".

``--road`` (straight, curve, lane_drop, any) draws the road of ``random_scenario(..., road=...)``;
reaching the end of one's lane is counted apart ("lane ends"; the env counts it as a collision).

Prints a table: scenes, collisions, caused by the host, caused by built-in followers,
unavoidable, off-road events, lane ends. The JSON (strict, via ``stackelberg_env.strict_json``) holds every
scene and event with its attribution and no timings, so it is the same on every run.
"""

from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor
from functools import partial

import numpy as np

from stackelberg_env import run_episode
from stackelberg_env.envs.aec import random_size
from stackelberg_env.scenarios import BRAKING_BOUND, random_scenario
from stackelberg_env.scenarios.random import RANDOM_ROADS
from stackelberg_env.strict_json import write_json

LANES, VEHICLES = (3, 5), (12, 30)
ROOM_MARGIN = 0.5  # [m], the cut-in room test of the module docstring


def scene_size(seed: int) -> tuple[int, int]:
    """(n_lanes, n_vehicles) of the scan's scene ``seed``."""
    return random_size((LANES, VEHICLES), seed)


def _last_row(tr, t_event: float) -> int:
    """The last recorded cycle that starts before the event's time."""
    return int(np.flatnonzero(tr.t < t_event - 1e-9)[-1])


def _path_onset(tr, a: int, b: int, k: int) -> int:
    """First cycle of the run of cycles up to ``k`` in which a and b share a path (lateral overlap)."""
    widths = [v.width for v in tr.scenario.vehicles]
    limit = 0.5 * (widths[a] + widths[b])
    onset = k
    while onset > 0 and abs(tr.y[onset - 1, a] - tr.y[onset - 1, b]) < limit:
        onset -= 1
    return onset


def _braked_at_bound(tr, i: int, k0: int, k1: int) -> bool:
    return bool(np.all(tr.a_x[k0 : k1 + 1, i] <= -BRAKING_BOUND + 1e-9))


def _had_room(tr, rear: int, front: int, k: int) -> bool:
    lengths = [v.length for v in tr.scenario.vehicles]
    gap = tr.x[k, front] - tr.x[k, rear] - 0.5 * (lengths[front] + lengths[rear])
    closing = max(tr.v[k, rear] - tr.v[k, front], 0.0)
    return bool(gap >= closing**2 / (2.0 * BRAKING_BOUND) + ROOM_MARGIN)


def attribute(tr, event: dict) -> dict:
    """The attribution of one collision event (module docstring)."""
    a, b = (tr.names.index(name) for name in event["vehicles"])
    k = _last_row(tr, event["t"])
    front, rear = (a, b) if tr.x[k, a] >= tr.x[k, b] else (b, a)
    onset = _path_onset(tr, a, b, k)
    mover = None
    if onset > 0:
        lo = max(onset - 20, 0)
        moved = {i: float(np.nanmax(tr.y[lo : k + 1, i]) - np.nanmin(tr.y[lo : k + 1, i])) for i in (a, b)}
        mover = max(moved, key=moved.get)
    kind = "cut-in" if mover == front else "rear-end"
    braked = _braked_at_bound(tr, rear, onset, k)
    if kind == "rear-end":
        fault = None if braked else rear
    else:
        fault = rear if (_had_room(tr, rear, front, onset) and not braked) else front
    return {
        "t": event["t"], "vehicles": list(event["vehicles"]), "front": tr.names[front], "rear": tr.names[rear], "kind": kind,
        "shared_path_since_s": float(tr.t[onset]), "rear_braked_at_bound": braked,
        "at_fault": None if fault is None else tr.names[fault],
        "at_fault_driver": None if fault is None else ("host" if fault < tr.scenario.n_hosts else "follower"),
        "at_fault_builtin": None if fault is None else True,
    }


def scan_run(tr) -> dict:
    """The attributed collisions and the road departures of one recorded episode."""
    collisions = [attribute(tr, e) for e in tr.events if e["kind"] == "collision"]
    off_road = [dict(e) for e in tr.events if e["kind"] == "off_road"]
    lane_end = [dict(e) for e in tr.events if e["kind"] == "lane_end"]
    return {"collisions": collisions, "off_road": off_road, "lane_end": lane_end}


def hosts_of(seed: int, hosts: "int | str") -> int:
    """The number of hosts of scene ``seed``: ``hosts``, or for "mixed" 1 (even seed) or 2 (odd)."""
    return 1 + seed % 2 if hosts == "mixed" else int(hosts)


def scan_scene(seed: int, lane_changes: bool = False, follower_model: str | None = None, hosts: "int | str" = 1, road: str = "straight") -> dict:
    """Run scene ``seed`` (``follower_lane_changes=lane_changes``, the followers' built-in model,
    ``hosts`` as :func:`hosts_of`, the road kind ``road`` of ``random_scenario``) and attribute its
    events; ``lane_changes_started`` counts the followers' lane changes."""
    from stackelberg_env.rollout.metrics import lane_changes as changes_of

    lanes, n = scene_size(seed)
    k = hosts_of(seed, hosts)
    tr = run_episode(random_scenario(seed, lanes, n, n_hosts=k, road=road), follower_lane_changes=lane_changes, follower_model=follower_model)
    started = sum(len(changes_of(tr, vehicle=name)) for name in tr.names[k:])
    host_changes = sum(len(changes_of(tr, vehicle=name)) for name in tr.names[:k])
    return {"seed": seed, "n_lanes": lanes, "n_vehicles": n, "n_hosts": k, "road": road, "lane_changes_started": started, "host_lane_changes": host_changes, **scan_run(tr)}


def summarize(scenes: list[dict]) -> dict:
    events = [c for s in scenes for c in s["collisions"]]
    return {
        "scenes": len(scenes),
        "collisions": len(events),
        "caused_by_host": sum(c["at_fault_driver"] == "host" for c in events),
        "caused_by_followers": sum(c["at_fault_driver"] == "follower" for c in events),
        "unavoidable": sum(c["at_fault"] is None for c in events),
        "off_road": sum(len(s["off_road"]) for s in scenes),
        "lane_end": sum(len(s.get("lane_end", ())) for s in scenes),
        "follower_lane_changes": sum(s.get("lane_changes_started", 0) for s in scenes),
        "two_host_scenes": sum(s.get("n_hosts", 1) == 2 for s in scenes),
        "host_lane_changes": sum(s.get("host_lane_changes", 0) for s in scenes),
    }


def _table(summary: dict) -> str:
    keys = ("scenes", "collisions", "caused_by_host", "caused_by_followers", "unavoidable", "off_road", "lane_end")
    heads = ("scenes", "collisions", "by host", "by followers", "unavoidable", "off-road", "lane ends")
    widths = [max(len(h), 6) for h in heads]
    line = "  ".join(h.rjust(w) for h, w in zip(heads, widths))
    return line + "\n" + "  ".join(str(summary[k]).rjust(w) for k, w in zip(keys, widths))


def _positive(name: str):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = 0
        if value < 1:
            raise argparse.ArgumentTypeError(f"{name} must be an integer >= 1, got {text!r}")
        return value
    return parse


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=_positive("--scenes"), default=500, help="number of scenes (default 500)")
    parser.add_argument("--first-seed", type=int, default=1000, help="seed of the first scene (default 1000)")
    parser.add_argument("--workers", type=_positive("--workers"), default=1, help="processes (default 1)")
    parser.add_argument("--json", default=None, help="write the scenes, events and summary to this file")
    parser.add_argument("--lane-changes", action="store_true", help="the followers change lanes (follower_lane_changes=True)")
    parser.add_argument("--follower-model", default=None, help="the followers' built-in model (default: style)")
    parser.add_argument("--hosts", default="1", choices=("1", "2", "mixed"), help="hosts per scene: 1 (default), 2, or mixed (1 for even seeds, 2 for odd)")
    parser.add_argument("--road", default="straight", choices=RANDOM_ROADS, help="the road random_scenario draws (default straight)")
    try:
        args = parser.parse_args(argv)
        if args.first_seed < 0:
            raise ValueError(f"--first-seed must be >= 0, got {args.first_seed}")
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    seeds = list(range(args.first_seed, args.first_seed + args.scenes))
    hosts = args.hosts if args.hosts == "mixed" else int(args.hosts)
    one = partial(scan_scene, lane_changes=args.lane_changes, follower_model=args.follower_model, hosts=hosts, road=args.road)
    if args.workers == 1:
        scenes = [one(s) for s in seeds]
    else:
        with ProcessPoolExecutor(args.workers) as pool:
            scenes = list(pool.map(one, seeds, chunksize=1))
    summary = summarize(scenes)
    print(_table(summary))
    if args.lane_changes:
        print(f"lane changes started by the followers: {summary['follower_lane_changes']}")
    if hosts != 1:
        print(f"scenes with two hosts: {summary['two_host_scenes']}; lane changes of the hosts: {summary['host_lane_changes']}")
    for s in scenes:
        for c in s["collisions"]:
            print(f"seed {s['seed']} ({s['n_lanes']} lanes, {s['n_vehicles']} vehicles) t={c['t']:.1f} s {c['rear']} -> {c['front']} {c['kind']}, at fault: {c['at_fault'] or 'none (unavoidable)'}")
    if args.json:
        write_json(args.json, {"summary": summary, "scenes": scenes, "lanes": list(LANES), "vehicles": list(VEHICLES)}, producer="examples/safety_scan.py")
    return 0


if __name__ == "__main__":
    sys.exit(main())
