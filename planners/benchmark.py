"""Benchmark of the convexified MPC (Section IV) against the paper's evolutionary approach and SLSQP.

For a set of lane-change instances (N_p = 30, N_c = 10, dt = 0.1 s unless
told otherwise) it measures, in one run: our planner's wall time per plan
(cold start), the part spent inside Clarabel, SCP iterations and the exact
nonlinear cost reached (numpy twin); the same plan solved by
``scipy.optimize.differential_evolution`` (default settings) over the control
sequence and by ``scipy.optimize.minimize(method="SLSQP")`` on the exact
problem; and the warm-started per-plan time along a simulated Case 1 lane
change. Prints a table; ``--json FILE`` writes the numbers.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace

import numpy as np
from scipy.optimize import differential_evolution, minimize

from styles import get_style

from .mpc import MPCConfig, MPCPlanner, PlanningProblem, rollout, true_cost
from .potential_field import RoadField, VehicleFieldSource

__all__ = ["instances", "run_benchmark", "main"]


def _vehicles(cfg: MPCConfig, specs: list[tuple[float, float, float, str]]) -> VehicleFieldSource | None:
    if not specs:
        return None
    t = cfg.dt * np.arange(1, cfg.n_p + 1)
    xs = np.array([x0 + v * t for x0, _, v, _ in specs])
    ys = np.array([np.full(cfg.n_p, y) for _, y, _, _ in specs])
    vs = np.array([np.full(cfg.n_p, v) for _, _, v, _ in specs])
    return VehicleFieldSource(xs, ys, vs, tuple(get_style(s).field for *_, s in specs))


def instances(cfg: MPCConfig) -> list[tuple[str, PlanningProblem]]:
    """Lane-change instances: free road, Case-1-like traffic, obstacles near the path, three lanes."""
    r2, r3 = RoadField(2), RoadField(3)
    c1, c2 = float(r2.lane_center(1)), float(r2.lane_center(2))
    out = [
        ("free_2to1", PlanningProblem(np.array([20.0, 0.0, 0.0, c2]), 0.0, c1, r2)),
        ("case1_like", PlanningProblem(np.array([20.0, 0.0, 12.0, c2]), 0.0, c1, r2, _vehicles(cfg, [(-2.0, c1, 12.0, "normal"), (50.0, c2, 15.0, "normal")]))),
        ("target_lane_leader", PlanningProblem(np.array([20.0, 0.0, 0.0, c2]), 0.0, c1, r2, _vehicles(cfg, [(12.0, c1, 18.0, "aggressive")]))),
        ("close_rear_aggressive", PlanningProblem(np.array([18.0, 0.0, 0.0, c2]), -0.5, c1, r2, _vehicles(cfg, [(-9.0, c1, 17.0, "aggressive"), (30.0, c2, 15.0, "cautious")]))),
        ("mid_change_return", PlanningProblem(np.array([19.0, 0.04, 0.0, 3.0]), 0.0, c2, r2, _vehicles(cfg, [(8.0, c1, 19.0, "normal")]))),
        (
            "three_lane_right",
            PlanningProblem(
                np.array([20.0, 0.0, 0.0, float(r3.lane_center(2))]), -1.0, float(r3.lane_center(3)), r3,
                _vehicles(cfg, [(30.0, float(r3.lane_center(2)), 15.0, "normal"), (-2.0, float(r3.lane_center(1)), 12.0, "aggressive"), (3.0, float(r3.lane_center(3)), 13.0, "normal")]),
            ),
        ),
    ]
    return out


def _time_ours(cfg: MPCConfig, prob: PlanningProblem, repeats: int) -> dict:
    planner = MPCPlanner(cfg)
    planner.plan(prob)  # first call builds Clarabel's workspace; the next ones are what a step costs
    walls, clar, its = [], [], []
    res = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = planner.plan(prob)
        walls.append(time.perf_counter() - t0)
        clar.append(res.solver_time_s)
        its.append(res.iterations)
    return {"wall": walls, "clarabel": clar, "iterations": its, "cost": res.cost, "source": res.source}


def _de(cfg: MPCConfig, prob: PlanningProblem, seed: int) -> tuple[float, float]:
    bounds = [(-cfg.a_y_max, cfg.a_y_max)] * cfg.n_c
    t0 = time.perf_counter()
    r = differential_evolution(lambda u: true_cost(prob, u, cfg), bounds, seed=seed)
    return time.perf_counter() - t0, float(true_cost(prob, np.clip(r.x, -cfg.a_y_max, cfg.a_y_max), cfg))


def _slsqp(cfg: MPCConfig, prob: PlanningProblem) -> tuple[float, float]:
    bounds = [(-cfg.a_y_max, cfg.a_y_max)] * cfg.n_c
    t0 = time.perf_counter()
    r = minimize(lambda u: true_cost(prob, u, cfg), np.zeros(cfg.n_c), method="SLSQP", bounds=bounds)
    return time.perf_counter() - t0, float(true_cost(prob, np.clip(r.x, -cfg.a_y_max, cfg.a_y_max), cfg))


def _closed_loop(cfg: MPCConfig, steps: int = 60) -> list[float]:
    """Warm-started plans along a simulated Case 1 lane change (planner only, constant-speed traffic)."""
    road = RoadField(2)
    planner = MPCPlanner(cfg)
    s = np.array([20.0, 0.0, 12.0, float(road.lane_center(2))])
    others = [(-2.0 + 12.0 * 0.6, float(road.lane_center(1)), 12.0, "normal"), (50.0 + 15.0 * 0.6, float(road.lane_center(2)), 15.0, "normal")]
    prev, times = None, []
    for k in range(steps):
        t = k * cfg.dt
        obst = _vehicles(cfg, [(x0 + v * t, y, v, st) for x0, y, v, st in others])
        prob = PlanningProblem(s, 0.0, float(road.lane_center(1)), road, obst, u_prev=0.0 if prev is None else prev.a_y)
        t0 = time.perf_counter()
        prev = planner.plan(prob, warm_start=prev)
        times.append(time.perf_counter() - t0)
        s = rollout(s, 0.0, prev.controls, cfg)[1]
    return times[1:]


def run_benchmark(cfg: MPCConfig | None = None, repeats: int = 15, seed: int = 0) -> dict:
    cfg = cfg or MPCConfig(n_p=30, n_c=10, dt=0.1)
    rows, all_wall, all_clar, all_its = [], [], [], []
    for name, prob in instances(cfg):
        ours = _time_ours(cfg, prob, repeats)
        de_t, de_c = _de(cfg, prob, seed)
        sl_t, sl_c = _slsqp(cfg, prob)
        all_wall += ours["wall"]
        all_clar += ours["clarabel"]
        all_its += ours["iterations"]
        rows.append(
            {
                "instance": name, "ours_ms": 1e3 * float(np.median(ours["wall"])), "clarabel_ms": 1e3 * float(np.median(ours["clarabel"])),
                "scp_iterations": int(np.median(ours["iterations"])), "cost_ours": ours["cost"], "source": ours["source"],
                "de_ms": 1e3 * de_t, "cost_de": de_c, "slsqp_ms": 1e3 * sl_t, "cost_slsqp": sl_c,
                "ratio": ours["cost"] / min(de_c, sl_c),
            }
        )
    loop = _closed_loop(cfg)
    return {
        "config": {"n_p": cfg.n_p, "n_c": cfg.n_c, "dt": cfg.dt},
        "plan_ms_median": 1e3 * float(np.median(all_wall)),
        "plan_ms_p90": 1e3 * float(np.percentile(all_wall, 90)),
        "closed_loop_plan_ms_median": 1e3 * float(np.median(loop)),
        "clarabel_ms_median": 1e3 * float(np.median(all_clar)),
        "scp_iterations_median": float(np.median(all_its)),
        "cost_ours": float(sum(r["cost_ours"] for r in rows)),
        "cost_de": float(sum(r["cost_de"] for r in rows)),
        "cost_slsqp": float(sum(r["cost_slsqp"] for r in rows)),
        "de_ms_median": float(np.median([r["de_ms"] for r in rows])),
        "slsqp_ms_median": float(np.median([r["slsqp_ms"] for r in rows])),
        "cost_ratio_worst": float(max(r["ratio"] for r in rows)),
        "instances": rows,
    }


def _print(result: dict) -> None:
    c = result["config"]
    print(f"MPC benchmark (N_p={c['n_p']}, N_c={c['n_c']}, dt={c['dt']} s)")
    print(f"{'instance':24} {'ours ms':>8} {'clar ms':>8} {'iters':>5} {'cost ours':>10} {'DE ms':>8} {'cost DE':>10} {'SLSQP ms':>9} {'cost SLSQP':>10} {'ratio':>6}")
    for r in result["instances"]:
        print(
            f"{r['instance']:24} {r['ours_ms']:8.2f} {r['clarabel_ms']:8.2f} {r['scp_iterations']:5d} {r['cost_ours']:10.3f} {r['de_ms']:8.1f} {r['cost_de']:10.3f} {r['slsqp_ms']:9.1f} {r['cost_slsqp']:10.3f} {r['ratio']:6.3f}"
        )
    keys = ["plan_ms_median", "plan_ms_p90", "closed_loop_plan_ms_median", "clarabel_ms_median", "scp_iterations_median", "de_ms_median", "slsqp_ms_median", "cost_ratio_worst"]
    print("  " + "  ".join(f"{k}={result[k]:.3f}" for k in keys))
    print(f"  speed-up vs DE (median plan): {result['de_ms_median'] / result['plan_ms_median']:.0f}x; total/Clarabel: {result['plan_ms_median'] / max(result['clarabel_ms_median'], 1e-9):.2f}x")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--json", metavar="FILE")
    p.add_argument("--repeats", type=int, default=15)
    p.add_argument("--n-c", type=int, default=10, help="control horizon (the issue's benchmark uses 10; the closed loop's default is 20)")
    p.add_argument("--quick", action="store_true", help="3 repeats")
    a = p.parse_args(argv)
    cfg = replace(MPCConfig(), n_p=30, n_c=a.n_c, dt=0.1)
    result = run_benchmark(cfg, repeats=3 if a.quick else a.repeats)
    _print(result)
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(result, fh, indent=2)
        print(f"wrote {a.json}")
    return 0
