"""Why Case 2's aggressive outcome (no return) holds in some starts and not in others.

    python examples/case2_margin.py [--spec examples/sweeps/case2_aggressive_margin.toml] [--json out.json]

Runs every point of the sweep spec (the same seeded draws as ``stackelberg-sim sweep``) and sorts
each run by what happened, read from its trajectory:

* ``hold``: one lane change (2 -> 1) and the host is still in lane 1 at the end;
* ``returned_ahead``: the host came back to lane 2 in front of V1 (the case the paper's aggressive
  V1 blocks); the gap to V1 at the start of the return is reported;
* ``returned_behind``: the host never got past V1 in lane 1 and came back behind it (V1 is ahead,
  so its style cannot block anything: a different situation from the paper's);
* ``other``: anything else (more changes, a collision, a road departure).

For ``hold`` runs it also reports the largest gap to V1 seen while the host drove in lane 1 ahead
of it. Deterministic (no timings); ``--json FILE`` writes strict JSON.
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

import numpy as np

from stackelberg_env.experiments.sweep_spec import build_point, load_spec, point_seed
from stackelberg_env.rollout.episode import run_episode
from stackelberg_env.rollout.metrics import summarize
from stackelberg_env.strict_json import write_json

SPEC = Path(__file__).parent / "sweeps" / "case2_aggressive_margin.toml"
HOST, V1 = 0, 1


def classify(tr) -> dict:
    """What one Case 2 run did: its kind (see the module docstring) and the gap to V1 [m] that decided it."""
    summary = summarize(tr, "case2", {})
    changes = summary["lane_changes"]
    gap = tr.x[:, HOST] - tr.x[:, V1]
    in_lane_1 = np.asarray(tr.host_lane) == 1
    if summary["collision"] or summary["off_road"]:
        return {"kind": "other", "gap_m": None}
    moves = [(c["from_lane"], c["to_lane"]) for c in changes]
    if moves == [(2, 1)] and in_lane_1[-1]:
        ahead = gap[in_lane_1 & (gap > 0)]
        return {"kind": "hold", "gap_m": float(ahead.max()) if ahead.size else None}
    if moves == [(2, 1), (1, 2)]:
        k = int(round(changes[1]["t_start"] / tr.scenario.dt))
        return {"kind": "returned_ahead" if gap[k] > 0 else "returned_behind", "gap_m": float(gap[k])}
    return {"kind": "other", "gap_m": None}


def run_point(base, values: dict) -> dict:
    scenario, game, mpc, seed = build_point(base, values)
    tr = run_episode(scenario, game_config=game, mpc_config=mpc, seed=point_seed(values) if seed is None else seed)
    return {"point": values, **classify(tr)}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--spec", default=str(SPEC))
    p.add_argument("--json")
    a = p.parse_args()
    spec = load_spec(a.spec)
    rows = [run_point(spec.base, values) for values in spec.points()]
    counts = Counter(r["kind"] for r in rows)
    print(f"{len(rows)} runs: " + ", ".join(f"{k} {counts[k]}" for k in ("hold", "returned_ahead", "returned_behind", "other")))
    for kind in ("hold", "returned_ahead", "returned_behind"):
        gaps = [r["gap_m"] for r in rows if r["kind"] == kind and r["gap_m"] is not None]
        if gaps:
            label = "largest gap to V1 while ahead of it in lane 1" if kind == "hold" else "gap to V1 at the return's start"
            print(f"  {kind:16} {label}: {min(gaps):.1f} .. {max(gaps):.1f} m")
    if a.json:
        write_json(a.json, {"spec": str(a.spec), "counts": dict(counts), "rows": rows}, producer="examples/case2_margin.py")


if __name__ == "__main__":
    main()
