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
a simulated Case 1 lane change. :func:`field_heavy_instances` are instances where
the obstacle vehicles' field is a large part of the cost, and
:func:`field_heavy_classes` the classes where a single start can stop in the
wrong basin (the worst ratio over them is reported on its own).

Closed loop and environment (:func:`closed_loop_benchmark`,
:func:`env_cycle_benchmark`; they import ``stackelberg_env`` lazily, inside the
function, so ``planners`` itself never depends on it): the host's step time
over the 9 Section VI episodes (median, p90, mean), the time inside Clarabel
and the MPC per step, and the wall time of one environment cycle (host,
every follower, physics) with built-in followers and a scripted host, per
scene, and per agent step.

Prints a table; ``--json FILE`` writes the numbers. Timings only: no timed
assertions anywhere, and nothing here feeds research outputs.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np
from scipy.optimize import differential_evolution, minimize

from styles import get_style

from .mpc import MPCConfig, MPCPlanner, PlanningProblem, rollout, steering_seed, true_cost
from .potential_field import RoadField, VehicleFieldSource

__all__ = ["instances", "field_heavy_instances", "field_heavy_classes", "field_share", "lane_change_seed", "run_benchmark", "closed_loop_benchmark", "env_cycle_benchmark", "main"]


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
    neighbour's lane), the clearance instance of ``planners.field_clearance`` (a neighbour 8 m
    behind, drifted 0.7 m toward the host) and a lane change just ahead of a faster aggressive
    follower.
    """
    from .field_clearance import clearance_problem

    r2, r4 = RoadField(2), RoadField(4)
    c2 = [float(r2.lane_center(k)) for k in (1, 2)]
    c4 = [float(r4.lane_center(k)) for k in (1, 2, 3, 4)]
    boxed = [(-1.0, c4[0], 24.0, "aggressive"), (1.0, c4[2], 24.0, "aggressive")]
    return [
        ("four_lane_boxed_keep", PlanningProblem(np.array([20.0, 0.0, 0.0, c4[1]]), 0.0, c4[1], r4, _vehicles(cfg, boxed))),
        ("four_lane_boxed_change", PlanningProblem(np.array([20.0, 0.0, 0.0, c4[1]]), 0.0, c4[2], r4, _vehicles(cfg, boxed))),
        ("drifting_neighbour", clearance_problem("aggressive", cfg)[0]),
        ("change_ahead_of_fast_rear", PlanningProblem(np.array([20.0, 0.0, 0.0, c2[1]]), 0.0, c2[0], r2, _vehicles(cfg, [(-6.0, c2[0], 22.0, "aggressive")]))),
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


def _time_ours(cfg: MPCConfig, prob: PlanningProblem, repeats: int) -> dict:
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
    ours = _time_ours(cfg, prob, repeats)
    single = _time_ours(replace(cfg, extra_starts=False), prob, repeats)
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
    rows = [_instance_row(cfg, kind, name, prob, repeats, seed) for kind, name, prob in cases + field_heavy_classes(cfg)]
    all_wall = [w for r in rows for w in r.pop("_wall")]
    all_clar = [w for r in rows for w in r.pop("_clarabel")]
    all_its = [w for r in rows for w in r.pop("_iterations")]
    heavy = [r for r in rows if r["class"] not in ("lane_change", "field_heavy")]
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
        "cost_ratio_single_start_worst": float(max(r["ratio_single_start"] for r in rows)),
        "field_share_median": float(np.median([r["field_share"] for r in rows])),
        "time_over_single_start_median": float(np.median([r["time_over_single_start"] for r in rows])),
        "time_over_single_start_field_heavy_classes_median": float(np.median([r["time_over_single_start"] for r in heavy])),
        "instances": rows,
    }


def _reproduction_runs() -> tuple:
    import stackelberg_env as se

    runs = getattr(se, "REPRODUCTION_RUNS", None)
    if runs is None:  # not re-exported at top level (yet): its home at the time of writing
        from stackelberg_env.experiments.reproduce import REPRODUCTION_RUNS as runs
    return tuple(runs)


def closed_loop_benchmark(max_episodes: int | None = None) -> dict:
    """Host step times over the Section VI episodes (``stackelberg_env.run_episode``, imported here).

    Returns, in ms: ``closed_loop_step_ms_median`` / ``_p90`` / ``_mean`` over every host step of
    the episodes, ``clarabel_wall_ms_per_step`` (perf_counter around Clarabel's ``solve()``, summed
    over the step's QPs) and ``mpc_ms_per_step``; also ``plans_per_step`` (MPC plans a step) and the step count.
    ``kernels`` names the backend of :mod:`planners.kernels`, and ``kernel_startup_s`` is the time
    its one-time load took before the episodes (0 on numpy), which the step times leave out.
    """
    import stackelberg_env as se
    from planners import kernels

    startup = kernels.warm_up()  # numba's one-time load, kept out of the first step timed
    steps, mpc, clarabel = [], [], []
    runs = _reproduction_runs()[:max_episodes]
    for case, styles in runs:
        tr = se.run_episode(case, styles)
        steps += tr.stats.step_s
        mpc += tr.stats.mpc_s
        clarabel += tr.stats.clarabel_s
    step_ms = 1e3 * np.asarray(steps)
    n = max(step_ms.size, 1)
    return {
        "episodes": len(runs),
        "host_steps": int(step_ms.size),
        "closed_loop_step_ms_median": float(np.median(step_ms)),
        "closed_loop_step_ms_p90": float(np.percentile(step_ms, 90)),
        "closed_loop_step_ms_mean": float(step_ms.mean()),
        "clarabel_wall_ms_per_step": 1e3 * float(np.sum(clarabel)) / n,
        "mpc_ms_per_step": 1e3 * float(np.sum(mpc)) / n,
        "plans_per_step": len(mpc) / n,
        "kernels": kernels.backend(),
        "kernel_startup_s": startup,
    }


def _env_cycles(scenario, cycles: int) -> tuple[list[float], int]:
    """Wall time [s] of ``cycles`` AEC cycles (host turn to next host turn) with a scripted host, and
    the agent count. A scene whose episode ends sooner (the scripted host may run into a car) is
    replayed from its start until that many cycles are timed."""
    import stackelberg_env as se

    env = se.raw_env(scenario=scenario, max_steps=cycles + 1)
    follower = se.StyleFollowerPolicy(env.game)
    hold = np.zeros(4)  # scripted host: a_x = a_y = 0, no announcement
    times: list[float] = []
    while len(times) < cycles:
        env.reset(seed=0)
        start, before = None, len(times)
        for agent in env.agent_iter():
            _, _, terminated, truncated, _ = env.last()
            if terminated or truncated:
                env.step(None)
                continue
            if agent == se.HOST:
                now = time.perf_counter()
                if start is not None:
                    times.append(now - start)
                start = now
                env.step(hold)
            else:
                env.step(env.encode_follower_action(follower.act(env.world, env.index_of(agent), env.committed)))
        if len(times) == before:  # an episode of a single cycle: nothing to time
            break
    return times[:cycles], len(env.possible_agents)


def env_cycle_benchmark(cycles: int = 100) -> dict:
    """Median wall time [ms] of one environment cycle per scene, and per agent step (cycle / agents).

    Scenes: ``case1``; ``random`` with 6, 12 and 50 vehicles (``random_scenario(0, 3, n)``); built-in
    style followers, a scripted host (holds speed and lane), so this is the environment's own cost.
    ``kernels`` names the backend of the followers' costs (:mod:`planners.kernels`, chosen with
    ``STACKELBERG_KERNELS``).
    """
    import stackelberg_env as se
    from planners import kernels

    kernels.warm_up()  # the one-time load, kept out of the cycles timed (closed_loop_benchmark reports it)
    scenes = {"case1": "case1"}
    for n in (6, 12, 50):
        scenes[f"random_{n}"] = se.random_scenario(0, 3, n)
    cycle_ms, per_agent_us, agents, counted = {}, {}, {}, {}
    for name, scene in scenes.items():
        times, n_agents = _env_cycles(scene, cycles)
        cycle_ms[name] = 1e3 * float(np.median(times)) if times else float("nan")
        per_agent_us[name] = 1e3 * cycle_ms[name] / n_agents
        agents[name] = n_agents
        counted[name] = len(times)
    return {"env_cycle_ms": cycle_ms, "env_agent_step_us": per_agent_us, "env_agents": agents, "env_cycles_timed": counted, "kernels": kernels.backend()}


def _print(result: dict) -> None:
    c = result["config"]
    print(f"MPC benchmark (N_p={c['n_p']}, N_c={c['n_c']}, dt={c['dt']} s); ratio = our cost / best of DE and 12-start SLSQP")
    print(f"{'instance':26} {'class':14} {'ours ms':>8} {'max ms':>7} {'iters':>5} {'starts':>6} {'cost ours':>10} {'field':>6} {'DE ms':>8} {'cost DE':>10} {'SLSQP ms':>9} {'cost SLSQP':>10} {'ratio':>6} {'1-start':>7} {'ratio1':>7}")
    for r in result["instances"]:
        print(
            f"{r['instance']:26} {r['class']:14} {r['ours_ms']:8.2f} {r['ours_ms_max']:7.1f} {r['scp_iterations']:5d} {r['starts']:6d} {r['cost_ours']:10.3f} {r['field_share']:6.1%} "
            f"{r['de_ms']:8.1f} {r['cost_de']:10.3f} {r['slsqp_ms']:9.1f} {r['cost_slsqp']:10.3f} {r['ratio']:6.4f} {r['single_start_ms']:7.2f} {r['ratio_single_start']:7.4f}"
        )
    keys = ["plan_ms_median", "plan_ms_p90", "plan_ms_max", "closed_loop_plan_ms_median", "clarabel_ms_median", "scp_iterations_median", "de_ms_median", "slsqp_ms_median",
            "cost_ratio_worst", "cost_ratio_worst_field_heavy_classes", "cost_ratio_single_start_worst", "field_share_median", "time_over_single_start_median",
            "time_over_single_start_field_heavy_classes_median"]
    print("  " + "  ".join(f"{k}={result[k]:.3f}" for k in keys))
    print(f"  speed-up vs DE (median plan): {result['de_ms_median'] / result['plan_ms_median']:.0f}x; total/Clarabel: {result['plan_ms_median'] / max(result['clarabel_ms_median'], 1e-9):.2f}x")


def _print_loop(loop: dict, env: dict) -> None:
    print(f"Closed loop, {loop['episodes']} Section VI episodes, {loop['host_steps']} host steps:")
    keys = ["closed_loop_step_ms_median", "closed_loop_step_ms_p90", "closed_loop_step_ms_mean", "clarabel_wall_ms_per_step", "mpc_ms_per_step", "plans_per_step"]
    print("  " + "  ".join(f"{k}={loop[k]:.3f}" for k in keys))
    print(f"  kernels: {loop['kernels']} (warm-up before the steps were timed: {loop['kernel_startup_s']:.2f} s)")
    print(f"Environment cycle (built-in followers, scripted host; follower kernels: {env['kernels']}):")
    for name, ms in env["env_cycle_ms"].items():
        print(f"  {name:10} {env['env_agents'][name]:3d} agents  {ms:7.3f} ms/cycle  {env['env_agent_step_us'][name]:7.1f} us/agent step  ({env['env_cycles_timed'][name]} cycles)")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--json", metavar="FILE")
    p.add_argument("--repeats", type=int, default=15)
    p.add_argument("--n-c", type=int, default=10, help="control horizon (the issue's benchmark uses 10; the closed loop's default is 20)")
    p.add_argument("--quick", action="store_true", help="3 repeats, 3 closed-loop episodes, 30 env cycles")
    p.add_argument("--planner-only", action="store_true", help="skip the closed loop and the environment (no stackelberg_env)")
    a = p.parse_args(argv)
    cfg = replace(MPCConfig(), n_p=30, n_c=a.n_c, dt=0.1)
    result = run_benchmark(cfg, repeats=3 if a.quick else a.repeats)
    _print(result)
    if not a.planner_only:
        loop = closed_loop_benchmark(max_episodes=3 if a.quick else None)
        env = env_cycle_benchmark(cycles=30 if a.quick else 100)
        result.update(loop)
        result.update(env)
        _print_loop(loop, env)
    if a.json:
        from stackelberg_env.provenance import provenance
        from stackelberg_env.strict_json import write_json  # strict JSON: a non-finite timing is written as null

        scenes = {
            "planner": "the benchmark's MPC problems, with config.mpc",
            "closed_loop": None if a.planner_only else "Section VI runs with the default MPCConfig",
            "env_cycle": None if a.planner_only else "case1 and random_scenario(0, 3, n), n = 6, 12, 50",
        }
        prov = provenance(mpc=cfg, scenario=scenes, seeds={"reset_seed": 0, "random_scenario_seed": 0})
        write_json(a.json, result, producer="stackelberg-sim bench", provenance=prov)
        print(f"wrote {a.json}")
    return 0
