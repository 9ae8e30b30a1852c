"""The outcome tables of docs/roads.md (deterministic; no timings):

1. Cases 1-3 on the straight road and on arcs of radius 500 m bending left and right: each run's
   lane changes (start time, from -> to), final lane and collision.
2. The merge for each style of V1 and the lane drop for each style of V2: when the host's centre
   enters the mainline lane, whether it is ahead of or behind that car, the farthest its front got
   in the lane that ends, collisions and lane ends.

    python examples/road_outcomes.py
"""

from __future__ import annotations

import numpy as np

from stackelberg_env.experiments.reproduce import REPRODUCTION_RUNS
from stackelberg_env.rollout.episode import run_episode
from stackelberg_env.rollout.metrics import lane_changes

BENDS = (("straight", None), ("left R=500", {"curvature": 1 / 500}), ("right R=500", {"curvature": -1 / 500}))


def _changes(tr) -> str:
    return "; ".join(f"{c.t_start:.1f} s {c.from_lane}->{c.to_lane}" for c in lane_changes(tr)) or "none"


def bend_table() -> None:
    print(f"{'case':6} {'styles':28} " + " ".join(f"{name:28}" for name, _ in BENDS))
    for case, styles in REPRODUCTION_RUNS:
        cells = []
        for _, road in BENDS:
            tr = run_episode(case, styles, road=road)
            cells.append(f"{_changes(tr)}, lane {tr.host_lane[-1]}{', COLLISION' if tr.collision else ''}")
        print(f"{case:6} {', '.join(f'{k}={v}' for k, v in styles.items()):28} " + " ".join(f"{c:28}" for c in cells))


def merge_table() -> None:
    print(f"\n{'scene':10} {'style':11} {'lane changes':28} {'enters mainline':>16} {'order':>7} {'front max in ending lane':>25} {'collision':>9} {'lane end':>8}")
    for scene, key, lane in (("merge", "V1", 2), ("lane_drop", "V2", 2)):
        for style in ("aggressive", "normal", "cautious"):
            tr = run_episode(scene, {key: style})
            j = tr.names.index(key)
            entered = np.flatnonzero(tr.host_lane <= lane)
            k = int(entered[0])
            order = "ahead" if tr.x[k, 0] > tr.x[k, j] else "behind"
            ramp = tr.host_lane > lane
            front = float(np.max(tr.x[ramp, 0])) + 0.5 * tr.scenario.host.length
            end = tr.scenario.road.lane_ends()[0][1]
            print(f"{scene:10} {key}={style:8} {_changes(tr):28} {tr.t[k]:14.1f} s {order:>7} {front:10.1f} m (end {end:.0f} m) {str(tr.collision):>9} {str(tr.lane_end):>8}")


if __name__ == "__main__":
    bend_table()
    merge_table()
