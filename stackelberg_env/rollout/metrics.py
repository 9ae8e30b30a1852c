"""Outcome measures of an episode, as the reproduction table and summary.json report them.

Lane change: detected when a vehicle's centre (the host's by default) crosses into another lane; it
*starts* at the last instant before the crossing when the host was within
``settle_tol`` (0.2 m) of the origin lane's centre line, and *ends* when it
first comes within ``settle_tol`` of the target centre line after the
crossing (``settled`` False if it never does within the episode).
Gaps are bumper to bumper along X between the host and vehicles whose
footprints overlap it laterally (the only ones it can hit); TTC is that gap
over the closing speed, 999 s when never closing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stackelberg_env.rollout.recorder import Trajectory

__all__ = ["LaneChange", "lane_changes", "min_gap_and_ttc", "summarize", "host_summaries"]

TTC_NEVER = 999.0


@dataclass(frozen=True)
class LaneChange:
    t_start: float
    t_end: float
    x_end: float
    from_lane: int
    to_lane: int
    settled: bool


def lane_changes(tr: Trajectory, settle_tol: float = 0.2, vehicle: "str | int | None" = None) -> list[LaneChange]:
    """The lane changes of ``vehicle`` (a name such as "V2" or a column; None: the host), detected as
    the module docstring says; a follower's from ``Trajectory.lanes``, up to the cycle it left."""
    col = 0 if vehicle is None else tr.column(vehicle)
    if col == 0:
        lanes = tr.host_lane
    else:
        if tr.lanes is None:
            raise ValueError("lane_changes: this Trajectory has no per-vehicle lanes (recorded before they were kept)")
        lanes = tr.lanes[:, col]
        gone = np.flatnonzero(lanes == 0)
        lanes = lanes[: gone[0]] if gone.size else lanes
    y, x, t = tr.y[: lanes.size, col], tr.x[: lanes.size, col], tr.t[: lanes.size]
    out = []
    crossings = [int(c) for c in np.flatnonzero(np.diff(lanes)) + 1]
    for k, i in enumerate(crossings):
        src, dst = int(lanes[i - 1]), int(lanes[i])
        # a change starts after the previous crossing and ends before the next one (an aborted
        # change that crosses back is two changes, each within its own interval)
        lo = crossings[k - 1] if k > 0 else 0
        hi = crossings[k + 1] if k + 1 < len(crossings) else len(t)
        near_src = lo + np.flatnonzero(np.abs(y[lo:i] - tr.lane_center(src)) <= settle_tol)
        start = int(near_src[-1]) if near_src.size else lo
        near_dst = np.flatnonzero(np.abs(y[i:hi] - tr.lane_center(dst)) <= settle_tol)
        settled = bool(near_dst.size)
        end = int(i + near_dst[0]) if settled else hi - 1
        out.append(LaneChange(float(t[start]), float(t[end]), float(x[end]), src, dst, settled))
    return out


def min_gap_and_ttc(tr: Trajectory) -> tuple[float, float]:
    veh = tr.scenario.vehicles
    lengths = np.array([v.length for v in veh])
    widths = np.array([v.width for v in veh])
    best_gap, best_ttc = np.inf, np.inf
    for j in range(1, len(veh)):
        dy = np.abs(tr.y[:, j] - tr.y[:, 0])
        overlap = dy < 0.5 * (widths[0] + widths[j])
        ok = overlap & np.isfinite(tr.x[:, j])
        if not ok.any():
            continue
        dx = tr.x[ok, j] - tr.x[ok, 0]
        gap = np.abs(dx) - 0.5 * (lengths[0] + lengths[j])
        best_gap = min(best_gap, float(gap.min()))
        closing = np.where(dx > 0, tr.v[ok, 0] - tr.v[ok, j], tr.v[ok, j] - tr.v[ok, 0])
        with np.errstate(divide="ignore", invalid="ignore"):
            ttc = np.where(closing > 1e-6, np.maximum(gap, 0.0) / closing, np.inf)
        best_ttc = min(best_ttc, float(ttc.min()))
    gap = float(best_gap) if np.isfinite(best_gap) else float("nan")
    return gap, float(best_ttc) if np.isfinite(best_ttc) else TTC_NEVER


def _changes_json(changes: list[LaneChange]) -> list[dict]:
    return [
        {"t_start": round(c.t_start, 3), "t_end": round(c.t_end, 3), "x_end": round(c.x_end, 2), "from_lane": c.from_lane, "to_lane": c.to_lane, "settled": c.settled}
        for c in changes
    ]


def host_summaries(tr: Trajectory) -> dict:
    """Per host of a scene with several hosts, {name: its lane changes, final lane, applied
    acceleration range and decisions' alpha counts}, read from the recorded world state (the
    columns of ``tr.lanes``, ``tr.y``, ``tr.a_x``); empty with one host."""
    out = {}
    if len(tr.hosts) < 2:
        return out
    for k, name in enumerate(tr.hosts):
        col = tr.a_x[:, k]
        col = col[np.isfinite(col)]
        alpha = tr.host_decisions[name]["alpha"]
        out[name] = {
            "lane_changes": _changes_json(lane_changes(tr, vehicle=name)),
            "final_lane": int(tr.lanes[-1, k]),
            "accel_range": [float(col.min()), float(col.max())] if col.size else [0.0, 0.0],
            "alpha_counts": {str(a): int((alpha == a).sum()) for a in (-1, 0, 1)},
        }
    return out


def summarize(tr: Trajectory, case: str, styles: dict[str, str]) -> dict:
    """One run of summary.json (schema of the reproduction issue, plus extra keys). The host
    fields are the first host's; a scene with several hosts adds ``hosts`` (:func:`host_summaries`)."""
    changes = lane_changes(tr)
    gap, ttc = min_gap_and_ttc(tr)
    accel = {}
    first = max(len(tr.hosts), 1)
    for j, name in enumerate(tr.names[first:], start=first):
        col = tr.a_x[:, j]
        col = col[np.isfinite(col)]
        accel[name] = [float(col.min()), float(col.max())] if col.size else [0.0, 0.0]
    host_ax = tr.a_x[:, 0]
    out = {
        "case": case,
        "styles": dict(styles),
        "lane_changes": _changes_json(changes),
        "final_lane": int(tr.host_lane[-1]),
        "collision": bool(tr.collision),
        "off_road": bool(tr.off_road),
        "lane_end": bool(tr.lane_end),
        "min_gap_m": round(gap, 3),
        "min_ttc_s": round(ttc, 3),
        "duration_s": round(float(tr.t[-1] + tr.scenario.dt), 3),
        "planner_ms_median": round(tr.stats.median_ms(), 3),
        "host_accel_range": [float(np.nanmin(host_ax)), float(np.nanmax(host_ax))],
        "host_lateral_accel_max": float(np.nanmax(np.abs(tr.host_a_y))),
        "follower_accel_range": accel,
        "plan_sources": {s: int(sum(1 for p in tr.plan_source if p == s)) for s in sorted(set(tr.plan_source))},
    }
    hosts = host_summaries(tr)
    if hosts:
        out["hosts"] = hosts
    return out
