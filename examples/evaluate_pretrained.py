"""The shipped pretrained followers against the built-in style followers on held-out random scenes.

    python examples/evaluate_pretrained.py                 # 100 scenes, every style
    python examples/evaluate_pretrained.py --scenes 20 --styles aggressive

Scenes: random, 2-4 lanes and 3-10 vehicles, seeds 2**31 - 1 .. 2**31 - 2 + scenes, which training
(``examples/train_pretrained.py``, seeds from 0 up) never saw: the env's generator draws scene seeds
below 2**31 - 1. In each scene V1 has the style under test and is driven twice with
:func:`stackelberg_env.run_episode`: by the built-in style model and by
``pretrained.follower(style)`` (the host anticipates it through the policy, as any plugged-in
follower); the other followers and the host are the built-in ones.

Per style: episodes with a collision; V1's mean own-style cost, -sum of its rewards (eq. (20) with
its style's weights; in an episode with a crash also the env's crash cost); the host's lane-change
success (share of the episodes in which it announced a change that end with a settled change and
no collision). Targets (issue 28): no more collisions than the built-in and a mean cost at most
1.05 times the built-in's. ``--out FILE`` writes the numbers as strict JSON.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from stackelberg_env.envs.aec import random_size
from stackelberg_env.integrations.pretrained import STYLES, follower
from stackelberg_env.rollout.episode import run_episode
from stackelberg_env.rollout.metrics import lane_changes
from stackelberg_env.scenarios import random_scenario, with_styles
from stackelberg_env.strict_json import write_json

HELD_OUT_BASE = 2**31 - 1
LANES, VEHICLES = (2, 4), (3, 10)
COST_RATIO = 1.05


def episode_row(tr) -> dict:
    announced = bool(any(tr.intention))
    changed = bool(any(c.settled for c in lane_changes(tr))) and not tr.collision
    return {"collision": bool(tr.collision), "cost": -float(np.nansum(tr.rewards[:, 1])), "announced": announced, "changed": changed}


def summary(rows: list[dict]) -> dict:
    ann = [r for r in rows if r["announced"]]
    return {
        "episodes": len(rows), "collisions": int(sum(r["collision"] for r in rows)),
        "V1_cost_mean": float(np.mean([r["cost"] for r in rows])),
        "host_announced": len(ann), "host_change_success": float(np.mean([r["changed"] for r in ann])) if ann else float("nan"),
    }


def evaluate_style(style: str, n_scenes: int, weights: "Path | None" = None) -> dict:
    policy = follower(style, path=None if weights is None else weights / f"{style}.pt")
    rows: dict[str, list[dict]] = {"built-in": [], "pretrained": []}
    for k in range(n_scenes):
        seed = HELD_OUT_BASE + k
        sc = with_styles(random_scenario(seed, *random_size((LANES, VEHICLES), seed)), {"V1": style})
        rows["built-in"].append(episode_row(run_episode(sc, seed=seed)))
        rows["pretrained"].append(episode_row(run_episode(sc, follower_policies={"V1": policy}, seed=seed)))
    out = {label: summary(r) for label, r in rows.items()}
    b, p = out["built-in"], out["pretrained"]
    out["targets_met"] = bool(p["collisions"] <= b["collisions"] and p["V1_cost_mean"] <= COST_RATIO * b["V1_cost_mean"])
    out["cost_ratio"] = p["V1_cost_mean"] / b["V1_cost_mean"] if b["V1_cost_mean"] > 0 else float("nan")
    return out


def print_table(results: dict) -> None:
    head = f"{'style':10} {'follower':10} {'episodes':>8} {'collisions':>10} {'V1 cost mean':>12} {'ratio':>6} {'host change ok':>14} {'targets':>7}"
    print(head)
    print("-" * len(head))
    for style, r in results.items():
        for label in ("built-in", "pretrained"):
            s = r[label]
            ok = "-" if not np.isfinite(s["host_change_success"]) else f"{s['host_change_success']:.2f} of {s['host_announced']}"
            ratio = f"{r['cost_ratio']:.3f}" if label == "pretrained" else ""
            met = ("met" if r["targets_met"] else "NOT met") if label == "pretrained" else ""
            print(f"{style:10} {label:10} {s['episodes']:8d} {s['collisions']:10d} {s['V1_cost_mean']:12.1f} {ratio:>6} {ok:>14} {met:>7}")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenes", type=int, default=100)
    p.add_argument("--styles", nargs="+", default=list(STYLES), choices=list(STYLES))
    p.add_argument("--out", default=None, help="write the numbers to this JSON file")
    p.add_argument("--weights", default=None, metavar="DIR", help="evaluate DIR/<style>.pt (of examples/train_pretrained.py --out DIR) instead of the shipped weights")
    a = p.parse_args()
    if a.scenes < 1:
        p.error(f"--scenes must be an integer >= 1, got {a.scenes}")
    t0 = time.perf_counter()
    results = {}
    for style in a.styles:
        results[style] = evaluate_style(style, a.scenes, None if a.weights is None else Path(a.weights))
        print(f"{style}: done ({time.perf_counter() - t0:.0f} s)", flush=True)
    print_table(results)
    if a.out:
        write_json(a.out, {"held_out_seeds": [HELD_OUT_BASE, HELD_OUT_BASE + a.scenes - 1], "results": results}, producer="examples/evaluate_pretrained.py")


if __name__ == "__main__":
    main()
