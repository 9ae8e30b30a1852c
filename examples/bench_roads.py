"""Speed and quality of the host on curved roads (issue 26): numbers, no assertions.

1. The MPC on curved roads: every instance of :func:`planners.benchmark.curved_instances` planned by
   our SCP and by differential evolution and twelve-start SLSQP on the exact problem; the ratio is
   our cost over the better of the two (target: within 2 %).
2. The host step (decision game + MPC, :class:`~stackelberg_env.agents.host.stackelberg.DecisionPlanner`)
   over the nine Section VI episodes on the straight road and on an arc of radius 500 m
   (``road={"curvature": 1/500}``), the two episodes of each pair run one after the other; the
   median step time of each and their ratio (target: at most 1.3).

    python examples/bench_roads.py [--rounds 3] [--json out/bench_roads.json]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from planners.benchmark import _instance_row, curved_instances
from planners.mpc import MPCConfig

from stackelberg_env.experiments.reproduce import REPRODUCTION_RUNS
from stackelberg_env.provenance import provenance
from stackelberg_env.rollout.episode import run_episode
from stackelberg_env.strict_json import write_json

CURVE = {"curvature": 1.0 / 500.0}


def planner_rows(repeats: int) -> list[dict]:
    """Our plan against DE and SLSQP on each curved instance (the benchmark's row, timings in ms)."""
    cfg = MPCConfig(n_p=30, n_c=10, dt=0.1)
    rows = []
    for name, prob in curved_instances(cfg):
        r = _instance_row(cfg, "curved", name, prob, repeats, 0)
        rows.append({k: v for k, v in r.items() if not k.startswith("_")})
    return rows


def host_steps(rounds: int) -> dict:
    """Median host step [ms] on the straight road and on the arc, over every step of ``rounds``
    passes of the nine episodes (straight and curved alternating per episode), and their ratio."""
    straight, curved = [], []
    run_episode("case1")  # the first episode loads the solver and caches: not timed
    for _ in range(rounds):
        for case, styles in REPRODUCTION_RUNS:
            straight += run_episode(case, styles).stats.step_s
            curved += run_episode(case, styles, road=CURVE).stats.step_s
    s, c = 1e3 * float(np.median(straight)), 1e3 * float(np.median(curved))
    return {"rounds": rounds, "steps": len(straight), "straight_step_ms_median": s, "curved_step_ms_median": c, "ratio": c / s}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3, help="passes over the nine episodes (default 3)")
    parser.add_argument("--repeats", type=int, default=5, help="timed plans per curved instance (default 5)")
    parser.add_argument("--json", metavar="FILE", help="also write the numbers (strict JSON with provenance)")
    args = parser.parse_args()
    t0 = time.perf_counter()
    rows = planner_rows(args.repeats)
    print(f"{'curved instance':26} {'ours ms':>8} {'cost ours':>10} {'cost DE':>10} {'cost SLSQP':>10} {'ratio':>7}")
    for r in rows:
        print(f"{r['instance']:26} {r['ours_ms']:8.2f} {r['cost_ours']:10.3f} {r['cost_de']:10.3f} {r['cost_slsqp']:10.3f} {r['ratio']:7.4f}")
    worst = max(r["ratio"] for r in rows)
    print(f"worst ratio over {len(rows)} curved instances: {worst:.4f} (target <= 1.02)")
    steps = host_steps(args.rounds)
    print(f"host step, median over {steps['steps']} steps each: straight {steps['straight_step_ms_median']:.2f} ms, "
          f"curved (R = 500 m) {steps['curved_step_ms_median']:.2f} ms, ratio {steps['ratio']:.2f} (target <= 1.3)")
    print(f"({time.perf_counter() - t0:.0f} s)")
    if args.json:
        write_json(args.json, {"curved_instances": rows, "cost_ratio_worst_curved": worst, "host_step": steps}, producer="examples/bench_roads.py",
                   provenance=provenance(mpc=MPCConfig(), seeds=[0], config={"road": CURVE, "rounds": args.rounds, "repeats": args.repeats}))


if __name__ == "__main__":
    main()
