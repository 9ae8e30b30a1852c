"""Benchmark of the convexified MPC (Section IV) against the paper's evolutionary approach and SLSQP,
and of the closed loop and the environment.

Planner (no environment). For a set of lane-change instances (N_p = 30,
N_c = 10, dt = 0.1 s unless told otherwise) it measures, in one run: our
planner's wall time per plan (cold start), the part spent in Clarabel's
``solve()`` (wall time by ``time.perf_counter`` around the call, not
Clarabel's self-reported ``solve_time``), SCP iterations and the exact
nonlinear cost reached (numpy twin); the same plan solved by
``scipy.optimize.differential_evolution`` (default settings) over the control
sequence and by ``scipy.optimize.minimize(method="SLSQP")`` on the exact
problem from twelve starts (best kept); the share of the field term in our plan's
cost; the same plan with a single SCP start (``MPCConfig.extra_starts=False``),
which prices the planner's extra starts; and the warm-started per-plan time along
a simulated Case 1 lane change. :func:`curved_instances` (class ``curved``) are lane changes on
curved roads (issue 26), where the MPC rolls its model out in the plane and maps it to the road. :func:`field_heavy_instances` are instances where
the obstacle vehicles' field is a large part of the cost, and
:func:`field_heavy_classes` the classes where a single start can stop in the
wrong basin (the worst ratio over them is reported on its own).

The closed loop and the environment are timed by :mod:`stackelberg_env.experiments.bench`
(``stackelberg-sim bench``), which runs this planner part first: ``planners`` never imports
``stackelberg_env``.

``stackelberg-sim bench`` prints a table; ``--json FILE`` writes the numbers. Timings only: no timed
assertions anywhere, and nothing here feeds research outputs.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
from scipy.optimize import differential_evolution, minimize

from styles import get_style

from .mpc import MPCConfig, MPCPlanner, PlanningProblem, rollout, steering_seed, true_cost
from .potential_field import RoadField, VehicleFieldSource
from .road import RoadGeometry, Segment

__all__ = ["instances", "field_heavy_instances", "field_heavy_classes", "curved_instances", "field_share", "lane_change_seed", "run_benchmark", "print_planner_table"]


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
    return out + field_heavy_instances(cfg)


def field_heavy_instances(cfg: MPCConfig) -> list[tuple[str, PlanningProblem]]:
    """Instances where the obstacle vehicles' field is a large part of the plan cost.

    Four lanes with both neighbours alongside at 24 m/s (keeping the lane, and changing into a
    neighbour's lane), a drifting neighbour (three lanes, the host in the middle one at 20 m/s, an
    aggressive neighbour in the left lane 8 m behind at the same speed, drifted 0.7 m toward the
    host: the instance of :mod:`stackelberg_env.experiments.field_clearance`) and a lane change
    just ahead of a faster aggressive follower.
    """
    r2, r3, r4 = RoadField(2), RoadField(3), RoadField(4)
    c2 = [float(r2.lane_center(k)) for k in (1, 2)]
    c3 = [float(r3.lane_center(k)) for k in (1, 2, 3)]
    c4 = [float(r4.lane_center(k)) for k in (1, 2, 3, 4)]
    drifting = _vehicles(cfg, [(-8.0, c3[0] - 0.7, 20.0, "aggressive")])
    boxed = [(-1.0, c4[0], 24.0, "aggressive"), (1.0, c4[2], 24.0, "aggressive")]
    return [
        ("four_lane_boxed_keep", PlanningProblem(np.array([20.0, 0.0, 0.0, c4[1]]), 0.0, c4[1], r4, _vehicles(cfg, boxed))),
        ("four_lane_boxed_change", PlanningProblem(np.array([20.0, 0.0, 0.0, c4[1]]), 0.0, c4[2], r4, _vehicles(cfg, boxed))),
        ("drifting_neighbour", PlanningProblem(np.array([20.0, 0.0, 0.0, c3[1]]), 0.0, c3[1], r3, drifting)),
        ("change_ahead_of_fast_rear", PlanningProblem(np.array([20.0, 0.0, 0.0, c2[1]]), 0.0, c2[0], r2, _vehicles(cfg, [(-6.0, c2[0], 22.0, "aggressive")]))),
    ]


def _curved(n_lanes: int, curvature: "float | None" = None, segments: "list[tuple[float, float]] | None" = None, start: float = -100.0) -> RoadField:
    """A road of ``n_lanes`` bent into one arc of ``curvature`` from ``start`` or made of ``segments``
    ((length, curvature) pieces) (:mod:`planners.road`)."""
    pieces = (Segment(2000.0, curvature),) if segments is None else tuple(Segment(length, k) for length, k in segments)
    return RoadField(n_lanes, geometry=RoadGeometry(n_lanes, 3.5, pieces, start))


def curved_instances(cfg: MPCConfig) -> list[tuple[str, PlanningProblem]]:
    """Lane-change instances on curved roads (issue 26; the state is [v, phi, s, d] in the road's
    frame): Case 1 on arcs of radius 500 m to the left and to the right, a free change on a 200 m
    bend, lane keeping on a 150 m bend with a slower car ahead, a change mid-way through an S-bend
    (left arc into a right one), and three lanes on a 300 m bend with a follower alongside."""
    left, right = _curved(2, 1.0 / 500.0), _curved(2, -1.0 / 500.0)
    c1, c2 = float(left.lane_center(1)), float(left.lane_center(2))
    case1 = [(-2.0, c1, 12.0, "normal"), (50.0, c2, 15.0, "normal")]
    tight, keep = _curved(2, 1.0 / 200.0), _curved(2, 1.0 / 150.0)
    s_bend = _curved(2, segments=[(40.0, 1.0 / 250.0), (200.0, -1.0 / 250.0)], start=-20.0)
    r3 = _curved(3, 1.0 / 300.0)
    d3 = [float(r3.lane_center(k)) for k in (1, 2, 3)]
    return [
        ("curve_case1_left_r500", PlanningProblem(np.array([20.0, 0.0, 12.0, c2]), 0.0, c1, left, _vehicles(cfg, case1))),
        ("curve_case1_right_r500", PlanningProblem(np.array([20.0, 0.0, 12.0, c2]), 0.0, c1, right, _vehicles(cfg, case1))),
        ("curve_free_change_r200", PlanningProblem(np.array([18.0, 0.0, 0.0, c2]), 0.0, c1, tight)),
        ("curve_keep_behind_r150", PlanningProblem(np.array([16.0, 0.0, 0.0, c2]), -1.0, c2, keep, _vehicles(cfg, [(20.0, c2, 12.0, "normal")]))),
        ("s_bend_mid_change", PlanningProblem(np.array([19.0, 0.03, 10.0, 3.0]), 0.0, c1, s_bend, _vehicles(cfg, [(25.0, c1, 17.0, "normal")]))),
        ("curve_three_lane_r300", PlanningProblem(np.array([20.0, 0.0, 0.0, d3[1]]), 0.0, d3[2], r3, _vehicles(cfg, [(-3.0, d3[2], 19.0, "aggressive"), (30.0, d3[1], 15.0, "normal")]))),
    ]


def field_share(cfg: MPCConfig, prob: PlanningProblem, controls: np.ndarray) -> float:
    """Part of the exact eq. (40) cost that is the field term q_field * sum y^2 (numpy twin)."""
    total = true_cost(prob, controls, cfg)
    without = true_cost(prob, controls, replace(cfg, q_field=0.0))
    return (total - without) / total if total > 0 else 0.0


def lane_change_seed(cfg: MPCConfig, prob: PlanningProblem) -> np.ndarray:
    """The planner's steering seed toward the target lane (:func:`planners.mpc.steering_seed`)."""
    return steering_seed(prob, cfg)


def field_heavy_classes(cfg: MPCConfig) -> list[tuple[str, str, PlanningProblem]]:
    """(class, name, problem): the field-heavy classes where a single SCP start can stop in the
    wrong basin (the cost is non-convex near other vehicles):

    * ``dead_ahead``: a slow leader close ahead in the host's lane, the neighbouring lanes
      symmetric (empty, or a vehicle alongside on each side); u = 0 is the symmetric saddle;
    * ``boxed_drifted``: four lanes, a neighbour on each side alongside, drifted toward the host;
    * ``mid_change``: the host mid-way into its target lane, a leader in that lane close ahead
      and a faster vehicle behind in the lane it leaves;
    * ``four_obstacles``: keeping the middle lane of three with a vehicle ahead and behind in it
      and one in each neighbouring lane.
    """
    r2, r3, r4 = RoadField(2), RoadField(3), RoadField(4)
    c2 = [float(r2.lane_center(k)) for k in (1, 2)]
    c3 = [float(r3.lane_center(k)) for k in (1, 2, 3)]
    c4 = [float(r4.lane_center(k)) for k in (1, 2, 3, 4)]
    out = []
    for v, gap, lead, a_x in [(20.0, 9.0, 12.0, 0.0), (15.0, 9.0, 10.0, -1.0), (25.0, 12.0, 15.0, -2.0), (10.0, 7.0, 6.0, 0.0)]:
        out.append(("dead_ahead", f"dead_ahead_v{v:.0f}", PlanningProblem(np.array([v, 0.0, 0.0, c3[1]]), a_x, c3[1], r3, _vehicles(cfg, [(gap + 4.8, c3[1], lead, "normal")]))))
    side = [(-3.0, c3[0], 20.0, "normal"), (-3.0, c3[2], 20.0, "normal")]
    out.append(("dead_ahead", "dead_ahead_boxed_v20", PlanningProblem(np.array([20.0, 0.0, 0.0, c3[1]]), -1.0, c3[1], r3, _vehicles(cfg, [(13.8, c3[1], 14.0, "aggressive")] + side))))
    for v, left, right, dx in [(20.0, 0.6, 0.3, -1.0), (24.0, 0.8, 0.8, 2.0), (12.0, 0.5, 0.0, 0.0)]:
        boxed = [(dx, c4[0] - left, v + 1.0, "aggressive"), (-dx, c4[2] + right, v + 2.0, "normal")]
        out.append(("boxed_drifted", f"boxed_drifted_v{v:.0f}", PlanningProblem(np.array([v, 0.0, 0.0, c4[1]]), 0.0, c4[1], r4, _vehicles(cfg, boxed))))
    for v, y, phi, gap, lead in [(17.0, 3.0, 0.04, 10.0, 12.0), (20.0, 2.6, 0.05, 14.0, 15.0), (22.0, 3.4, 0.02, 12.0, 18.0), (12.0, 2.2, 0.06, 8.0, 9.0)]:
        traffic = [(gap, c2[0], lead, "normal"), (-8.0, c2[1], v, "aggressive")]
        out.append(("mid_change", f"mid_change_v{v:.0f}", PlanningProblem(np.array([v, phi, 0.0, y]), 0.0, c2[0], r2, _vehicles(cfg, traffic))))
    for v in (14.0, 20.0, 24.0):
        four = [(-5.0, c3[0], v + 2.0, "aggressive"), (4.0, c3[2], v - 1.0, "normal"), (14.0, c3[1], v - 5.0, "cautious"), (-12.0, c3[1], v + 3.0, "aggressive")]
        out.append(("four_obstacles", f"four_obstacles_v{v:.0f}", PlanningProblem(np.array([v, 0.0, 0.0, c3[1]]), 0.0, c3[1], r3, _vehicles(cfg, four))))
    return out


def time_ours(cfg: MPCConfig, prob: PlanningProblem, repeats: int) -> dict:
    """Our planner on ``prob``: one untimed plan (it builds Clarabel's workspace), then ``repeats``
    timed ones (perf_counter wall, Clarabel's solve wall, SCP iterations) and the last plan's result."""
    planner = MPCPlanner(cfg)
    planner.plan(prob)  # first call builds Clarabel's workspace; the next ones are what a step costs
    walls, clar, its = [], [], []  # clar: perf_counter wall of Clarabel's solve() (PlanResult.solver_time_s)
    res = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = planner.plan(prob)
        walls.append(time.perf_counter() - t0)
        clar.append(res.solver_time_s)
        its.append(res.iterations)
    return {"wall": walls, "clarabel": clar, "iterations": its, "cost": res.cost, "source": res.source, "controls": res.controls, "starts": res.starts}


def _de(cfg: MPCConfig, prob: PlanningProblem, seed: int) -> tuple[float, float]:
    bounds = [(-cfg.a_y_max, cfg.a_y_max)] * cfg.n_c
    t0 = time.perf_counter()
    r = differential_evolution(lambda u: true_cost(prob, u, cfg), bounds, seed=seed)
    return time.perf_counter() - t0, float(true_cost(prob, np.clip(r.x, -cfg.a_y_max, cfg.a_y_max), cfg))


def _slsqp_starts(cfg: MPCConfig, prob: PlanningProblem) -> list[np.ndarray]:
    """The twelve SLSQP starts: zeros, the steering seed toward the target, steering seeds toward
    half a lane to each side of it, constants +-0.5, +-1, +-1.5 m/s^2, and two seeded random ones."""
    half = 0.5 * prob.road.lane_width
    sides = [steering_seed(prob, cfg, min(max(prob.target_y + d, 0.0), prob.road.width)) for d in (half, -half)]
    rng = np.random.default_rng(12)
    constants = [np.full(cfg.n_c, a) for a in (-1.5, -1.0, -0.5, 0.5, 1.0, 1.5)]
    return [np.zeros(cfg.n_c), steering_seed(prob, cfg), *sides, *constants] + [rng.uniform(-1.0, 1.0, cfg.n_c) for _ in range(2)]


def _slsqp(cfg: MPCConfig, prob: PlanningProblem) -> tuple[float, float]:
    """Twelve-start SLSQP on the exact problem (:func:`_slsqp_starts`); (total wall time [s], best cost)."""
    bounds = [(-cfg.a_y_max, cfg.a_y_max)] * cfg.n_c
    starts = _slsqp_starts(cfg, prob)
    t0 = time.perf_counter()
    best = np.inf
    for start in starts:
        r = minimize(lambda u: true_cost(prob, u, cfg), start, method="SLSQP", bounds=bounds)
        best = min(best, float(true_cost(prob, np.clip(r.x, -cfg.a_y_max, cfg.a_y_max), cfg)))
    return time.perf_counter() - t0, best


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


def _instance_row(cfg: MPCConfig, kind: str, name: str, prob: PlanningProblem, repeats: int, seed: int) -> dict:
    ours = time_ours(cfg, prob, repeats)
    single = time_ours(replace(cfg, extra_starts=False), prob, repeats)
    de_t, de_c = _de(cfg, prob, seed)
    sl_t, sl_c = _slsqp(cfg, prob)
    best = min(de_c, sl_c)
    return {
        "instance": name, "class": kind, "ours_ms": 1e3 * float(np.median(ours["wall"])), "ours_ms_max": 1e3 * float(np.max(ours["wall"])),
        "clarabel_ms": 1e3 * float(np.median(ours["clarabel"])), "scp_iterations": int(np.median(ours["iterations"])),
        "starts": ours["starts"], "cost_ours": ours["cost"], "source": ours["source"],
        "de_ms": 1e3 * de_t, "cost_de": de_c, "slsqp_ms": 1e3 * sl_t, "cost_slsqp": sl_c, "ratio": ours["cost"] / best,
        "field_share": field_share(cfg, prob, ours["controls"]),
        "single_start_ms": 1e3 * float(np.median(single["wall"])), "cost_single_start": single["cost"], "ratio_single_start": single["cost"] / best,
        "time_over_single_start": float(np.median(ours["wall"])) / float(np.median(single["wall"])),
        "_wall": ours["wall"], "_clarabel": ours["clarabel"], "_iterations": ours["iterations"],
    }


def run_benchmark(cfg: MPCConfig | None = None, repeats: int = 15, seed: int = 0) -> dict:
    """The planner part: every instance of :func:`instances` (class ``lane_change`` or ``field_heavy``)
    and of :func:`field_heavy_classes`, our plan against DE and twelve-start SLSQP, and the same
    plan with a single SCP start (``extra_starts=False``), which prices the extra starts."""
    cfg = cfg or MPCConfig(n_p=30, n_c=10, dt=0.1)
    cases = [("lane_change" if k < 6 else "field_heavy", name, prob) for k, (name, prob) in enumerate(instances(cfg))]
    cases += [("curved", name, prob) for name, prob in curved_instances(cfg)]
    rows = [_instance_row(cfg, kind, name, prob, repeats, seed) for kind, name, prob in cases + field_heavy_classes(cfg)]
    all_wall = [w for r in rows for w in r.pop("_wall")]
    all_clar = [w for r in rows for w in r.pop("_clarabel")]
    all_its = [w for r in rows for w in r.pop("_iterations")]
    heavy = [r for r in rows if r["class"] not in ("lane_change", "field_heavy", "curved")]
    loop = _closed_loop(cfg)
    return {
        "config": {"n_p": cfg.n_p, "n_c": cfg.n_c, "dt": cfg.dt},
        "plan_ms_median": 1e3 * float(np.median(all_wall)),
        "plan_ms_p90": 1e3 * float(np.percentile(all_wall, 90)),
        "plan_ms_max": 1e3 * float(np.max(all_wall)),
        "closed_loop_plan_ms_median": 1e3 * float(np.median(loop)),
        "clarabel_ms_median": 1e3 * float(np.median(all_clar)),
        "scp_iterations_median": float(np.median(all_its)),
        "de_ms_median": float(np.median([r["de_ms"] for r in rows])),
        "slsqp_ms_median": float(np.median([r["slsqp_ms"] for r in rows])),
        "cost_ratio_worst": float(max(r["ratio"] for r in rows)),
        "cost_ratio_worst_field_heavy_classes": float(max(r["ratio"] for r in heavy)),
        "cost_ratio_worst_curved": float(max(r["ratio"] for r in rows if r["class"] == "curved")),
        "cost_ratio_single_start_worst": float(max(r["ratio_single_start"] for r in rows)),
        "field_share_median": float(np.median([r["field_share"] for r in rows])),
        "time_over_single_start_median": float(np.median([r["time_over_single_start"] for r in rows])),
        "time_over_single_start_field_heavy_classes_median": float(np.median([r["time_over_single_start"] for r in heavy])),
        "instances": rows,
    }


def print_planner_table(result: dict) -> None:
    """Print :func:`run_benchmark`'s result as a table."""
    c = result["config"]
    print(f"MPC benchmark (N_p={c['n_p']}, N_c={c['n_c']}, dt={c['dt']} s); ratio = our cost / best of DE and 12-start SLSQP")
    print(f"{'instance':26} {'class':14} {'ours ms':>8} {'max ms':>7} {'iters':>5} {'starts':>6} {'cost ours':>10} {'field':>6} {'DE ms':>8} {'cost DE':>10} {'SLSQP ms':>9} {'cost SLSQP':>10} {'ratio':>6} {'1-start':>7} {'ratio1':>7}")
    for r in result["instances"]:
        print(
            f"{r['instance']:26} {r['class']:14} {r['ours_ms']:8.2f} {r['ours_ms_max']:7.1f} {r['scp_iterations']:5d} {r['starts']:6d} {r['cost_ours']:10.3f} {r['field_share']:6.1%} "
            f"{r['de_ms']:8.1f} {r['cost_de']:10.3f} {r['slsqp_ms']:9.1f} {r['cost_slsqp']:10.3f} {r['ratio']:6.4f} {r['single_start_ms']:7.2f} {r['ratio_single_start']:7.4f}"
        )
    keys = ["plan_ms_median", "plan_ms_p90", "plan_ms_max", "closed_loop_plan_ms_median", "clarabel_ms_median", "scp_iterations_median", "de_ms_median", "slsqp_ms_median",
            "cost_ratio_worst", "cost_ratio_worst_field_heavy_classes", "cost_ratio_worst_curved", "cost_ratio_single_start_worst", "field_share_median", "time_over_single_start_median",
            "time_over_single_start_field_heavy_classes_median"]
    print("  " + "  ".join(f"{k}={result[k]:.3f}" for k in keys))
    print(f"  speed-up vs DE (median plan): {result['de_ms_median'] / result['plan_ms_median']:.0f}x; total/Clarabel: {result['plan_ms_median'] / max(result['clarabel_ms_median'], 1e-9):.2f}x")
