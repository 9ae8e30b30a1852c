"""The shipped pretrained followers against the built-in style followers on held-out random scenes.

    python examples/evaluate_pretrained.py                 # 100 scenes, every style
    python examples/evaluate_pretrained.py --scenes 20 --styles aggressive
    python examples/evaluate_pretrained.py --first-seed 5000 --weights out/pretrained   # validation

Scenes (:mod:`heldout_common`): random, 2-4 lanes and 3-10 vehicles, seeds 2**31 - 1 .. 2**31 - 2 +
scenes, which training (``examples/train_pretrained.py``, seeds from 0 up) never saw: the env's
generator draws scene seeds below 2**31 - 1. ``--first-seed`` evaluates other seeds (a validation
set for choosing training options, so that the held-out scenes are looked at once). In each scene V1
has the style under test and is driven twice with :func:`stackelberg_env.rollout.episode.play_episode`:
by the built-in style model and by ``pretrained.follower(style)`` (the host anticipates it through
the policy, as any plugged-in follower); the other followers and the host are the built-in ones.

Per style: episodes with a collision; V1's mean own-style cost, -sum of its rewards (eq. (20) with
its style's weights; in an episode with a crash also the env's crash cost), split into its terms:
comfort eq. (17) of the applied accelerations and efficiency eq. (18)-(19) on the world after each
step (as the reward is; not for the step in which V1 leaves the road), each weighted and summed
over the episode, and safety, eq. (12)-(16), the rest; the host's lane-change success (share of the episodes in which it announced
a change that end with a settled change and no collision); the scenes that make most of the
difference. Targets (issue 28): no more collisions than the built-in and a mean cost at most 1.05
times the built-in's. ``--out FILE`` writes the numbers as strict JSON (deterministic, no timings).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from planners import costs
from planners.game import follower_cost_now
from styles import Weights

from stackelberg_env.envs.aec import raw_env
from stackelberg_env.integrations.pretrained import STYLES, follower
from stackelberg_env.rollout.episode import play_episode
from stackelberg_env.sim.follower_setup import follower_batch
from stackelberg_env.strict_json import write_json

sys.path.insert(0, str(Path(__file__).resolve().parent))
from heldout_common import HELD_OUT_BASE, LANES, VEHICLES, change_success, episode_row, held_out_scene, summarize  # noqa: E402

COST_RATIO = 1.05
TERMS = ("safety", "comfort", "efficiency")
_EFFICIENCY = Weights(0.0, 0.0, 1.0)  # eq. (20) with the efficiency term alone


class TermRecorder:
    """Sums V1's weighted comfort and efficiency costs over an episode (``on_host_step`` hook of
    :func:`play_episode`: each call sees the world after the previous cycle's step)."""

    def __init__(self) -> None:
        self.command = None
        self.sums = {"comfort": 0.0, "efficiency": 0.0}

    def __call__(self, env, step, cycle) -> None:
        self.add(env)
        self.command = env.committed

    def add(self, env) -> None:
        agent = env.possible_agents[1]
        if self.command is None or agent not in env.applied_a_x:
            return
        w, a = env.world, np.array([env.applied_a_x[agent]])
        weights = env.scenario.vehicles[1].driving_style.weights
        self.sums["comfort"] += weights.comfort * float(costs.obstacle_comfort(a, env.game.cost)[0])  # eq. (17)
        name = env.scenario.vehicles[1].name
        if name not in w.names:  # V1 left the road in this step: its efficiency stays in the rest
            return
        i = w.names.index(name)  # V1's row (the rows of vehicles that left are dropped)
        batch = follower_batch(w, [i], self.command.intention, env.game, [_EFFICIENCY])
        self.sums["efficiency"] += weights.efficiency * float(follower_cost_now(batch, float(w.x[0]), float(w.v[0]), a, env.game)[0])


def run(scene, seed: int, policy=None) -> dict:
    """One episode's row (:func:`heldout_common.episode_row` of V1) with V1's cost and its terms."""
    env = raw_env(scene)
    terms = TermRecorder()
    tr = play_episode(env, None if policy is None else {"V1": policy}, seed=seed, on_host_step=terms)
    terms.add(env)  # the last cycle's step
    row = episode_row(tr, columns=[1])
    row["cost"] = -row.pop("return")
    row["terms"] = {**terms.sums, "safety": row["cost"] - sum(terms.sums.values())}
    row["seed"] = seed
    return row


def summary(rows: list[dict]) -> dict:
    s = summarize([{**r, "return": -r["cost"]} for r in rows])
    return {
        "episodes": s["episodes"], "collisions": s["collisions"], "V1_cost_mean": -s["return_mean"],
        "V1_cost_terms_mean": {k: float(np.mean([r["terms"][k] for r in rows])) for k in TERMS},
        "host_announced": s["episodes_with_announcement"], "host_change_success": s["lane_change_success_rate"],
    }


def evaluate_style(style: str, n_scenes: int, weights: "Path | None" = None, first: int = HELD_OUT_BASE) -> dict:
    policy = follower(style, path=None if weights is None else weights / f"{style}.pt")
    rows: dict[str, list[dict]] = {"built-in": [], "pretrained": []}
    for k in range(n_scenes):
        sc, seed = held_out_scene(k, {"V1": style}, first)
        rows["built-in"].append(run(sc, seed))
        rows["pretrained"].append(run(sc, seed, policy))
    out = {label: summary(r) for label, r in rows.items()}
    b, p = out["built-in"], out["pretrained"]
    out["targets_met"] = bool(p["collisions"] <= b["collisions"] and p["V1_cost_mean"] <= COST_RATIO * b["V1_cost_mean"])
    out["cost_ratio"] = p["V1_cost_mean"] / b["V1_cost_mean"] if b["V1_cost_mean"] > 0 else float("nan")
    gaps = sorted(((q["cost"] - r["cost"], r["seed"]) for r, q in zip(rows["built-in"], rows["pretrained"])), reverse=True)
    total = sum(g for g, _ in gaps)
    out["largest_gaps"] = [{"seed": s, "cost_excess": round(g, 3)} for g, s in gaps[:3]]
    out["share_of_excess_in_3_scenes"] = float(sum(g for g, _ in gaps[:3]) / total) if total > 0 else float("nan")
    return out


def print_table(results: dict) -> None:
    head = (f"{'style':10} {'follower':10} {'episodes':>8} {'collisions':>10} {'V1 cost mean':>12} {'safety':>8} {'comfort':>8} {'effic.':>8}"
            f" {'ratio':>6} {'host change ok':>14} {'targets':>7}")
    print(head)
    print("-" * len(head))
    for style, r in results.items():
        for label in ("built-in", "pretrained"):
            s = r[label]
            t = s["V1_cost_terms_mean"]
            ok = change_success({"lane_change_success_rate": s["host_change_success"], "episodes_with_announcement": s["host_announced"]})
            ratio = f"{r['cost_ratio']:.3f}" if label == "pretrained" else ""
            met = ("met" if r["targets_met"] else "NOT met") if label == "pretrained" else ""
            print(f"{style:10} {label:10} {s['episodes']:8d} {s['collisions']:10d} {s['V1_cost_mean']:12.1f} {t['safety']:8.1f} {t['comfort']:8.1f} {t['efficiency']:8.1f}"
                  f" {ratio:>6} {ok:>14} {met:>7}")
    for style, r in results.items():
        gaps = ", ".join(f"seed {g['seed']} {g['cost_excess']:+.0f}" for g in r["largest_gaps"])
        print(f"{style}: largest cost excesses of the pretrained V1 {gaps} ({r['share_of_excess_in_3_scenes']:.0%} of the total excess)")


def main(argv: "list[str] | None" = None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenes", type=int, default=100)
    p.add_argument("--styles", nargs="+", default=list(STYLES), choices=list(STYLES))
    p.add_argument("--out", default=None, help="write the numbers to this JSON file")
    p.add_argument("--weights", default=None, metavar="DIR", help="evaluate DIR/<style>.pt (of examples/train_pretrained.py --out DIR) instead of the shipped weights")
    p.add_argument("--first-seed", type=int, default=HELD_OUT_BASE, help=f"first scene seed (default {HELD_OUT_BASE}: the held-out scenes)")
    a = p.parse_args(argv)
    if a.scenes < 1:
        p.error(f"--scenes must be an integer >= 1, got {a.scenes}")
    if a.first_seed < 0:
        p.error(f"--first-seed must be an integer >= 0, got {a.first_seed}")
    t0 = time.perf_counter()
    results = {}
    for style in a.styles:
        results[style] = evaluate_style(style, a.scenes, None if a.weights is None else Path(a.weights), a.first_seed)
        print(f"{style}: done ({time.perf_counter() - t0:.0f} s)", flush=True)
    print_table(results)
    if a.out:
        from stackelberg_env.provenance import provenance

        seeds = [a.first_seed, a.first_seed + a.scenes - 1]
        prov = provenance(scenario={"random_lanes": list(LANES), "random_vehicles": list(VEHICLES)}, seeds={"scene_seeds": seeds})
        write_json(a.out, {"seeds": seeds, "held_out": a.first_seed == HELD_OUT_BASE, "results": results}, producer="examples/evaluate_pretrained.py", provenance=prov)


if __name__ == "__main__":
    main()
