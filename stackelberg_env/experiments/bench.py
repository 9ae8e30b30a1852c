"""The benchmark command (``stackelberg-sim bench``): the planner benchmark of
:mod:`planners.benchmark`, then the closed loop and the environment.

Closed loop and environment (:func:`closed_loop_benchmark`, :func:`env_cycle_benchmark`,
:func:`~stackelberg_env.experiments.vector_bench.vector_benchmark` for the vector env): the
host's step time over the 9 Section VI episodes (median, p90, mean), the time inside Clarabel and
the MPC per step, and the wall time of one environment cycle (host, every follower, physics) with
built-in followers and a scripted host, per scene, and per agent step.

Prints a table; ``--json FILE`` writes the numbers (strict JSON with provenance). Timings only:
no timed assertions anywhere, and nothing here feeds research outputs.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from typing import Any

import numpy as np

from planners.benchmark import print_planner_table, run_benchmark
from planners.mpc import MPCConfig

__all__ = ["closed_loop_benchmark", "env_cycle_benchmark", "main"]


def _reproduction_runs() -> tuple:
    from stackelberg_env.experiments.reproduce import REPRODUCTION_RUNS

    return tuple(REPRODUCTION_RUNS)


def closed_loop_benchmark(max_episodes: int | None = None) -> dict:
    """Host step times over the Section VI episodes (``stackelberg_env.run_episode``, imported here).

    Returns, in ms: ``closed_loop_step_ms_median`` / ``_p90`` / ``_mean`` over every host step of
    the episodes, ``clarabel_wall_ms_per_step`` (perf_counter around Clarabel's ``solve()``, summed
    over the step's QPs) and ``mpc_ms_per_step``; also ``plans_per_step`` (MPC plans a step) and the step count.
    ``kernels`` names the backend of :mod:`planners.kernels`, and ``kernel_startup_s`` is the time
    its one-time load took before the episodes (0 on numpy), which the step times leave out.
    """
    from planners import kernels
    from stackelberg_env.rollout.episode import run_episode

    startup = kernels.warm_up()  # numba's one-time load, kept out of the first step timed
    steps, mpc, clarabel = [], [], []
    runs = _reproduction_runs()[:max_episodes]
    for case, styles in runs:
        tr = run_episode(case, styles)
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


def _env_cycles(scenario, cycles: int, lane_changes: bool = False) -> tuple[list[float], int, int]:
    """Wall time [s] of ``cycles`` AEC cycles (host turn to next host turn) with a scripted host, the
    agent count and the lane changes the followers started (``follower_lane_changes=lane_changes``).
    A scene whose episode ends sooner (the scripted host may run into a car) is replayed from its
    start until that many cycles are timed."""
    from stackelberg_env.agents.followers.style import StyleFollowerPolicy
    from stackelberg_env.envs.aec import raw_env
    from stackelberg_env.envs.hosts import is_host_agent

    env = raw_env(scenario=scenario, max_steps=cycles + 1, follower_lane_changes=lane_changes)
    follower = StyleFollowerPolicy(env.game)
    started = 0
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
            if is_host_agent(agent):
                if agent == env.cycle_order(list(env.agents))[0]:  # the cycle's first turn
                    now = time.perf_counter()
                    if start is not None:
                        times.append(now - start)
                        started += sum(1 for m in env.world.maneuvers if m is not None and abs(m.t_signal + env.scenario.dt - env.world.t) < 1e-9)
                    start = now
                env.step(hold)
            else:
                view, row, command, _ = env.follower_view(env.index_of(agent))  # the world itself with one host
                env.step(env.encode_follower_action(follower.act(view, row, command)))
        if len(times) == before:  # an episode of a single cycle: nothing to time
            break
    return times[:cycles], len(env.possible_agents), started


def env_cycle_benchmark(cycles: int = 100) -> dict:
    """Median wall time [ms] of one environment cycle per scene, and per agent step (cycle / agents).

    Scenes: ``case1``; ``random`` with 6, 12 and 50 vehicles (``random_scenario(0, 3, n)``); built-in
    style followers, a scripted host (holds speed and lane), so this is the environment's own cost.
    ``random_50_lanes`` is the 50-vehicle scene with ``follower_lane_changes=True``, timed right
    after ``random_50`` in the same run: ``env_lane_changes_cost_ratio`` is its cycle time over
    ``random_50``'s (the issue's bound: at most 2), ``env_lane_changes_started`` how many changes
    the followers started in its timed cycles. ``random_50_two_hosts`` is the same scene with two
    hosts (``random_scenario(0, 3, 50, n_hosts=2)``) and lane-changing traffic, timed after them:
    ``env_two_hosts_cost_ratio`` is its cycle time over ``random_50_lanes``'s (the price of the
    second host's view, :mod:`stackelberg_env.sim.hosts`).
    ``kernels`` names the backend of the followers' costs (:mod:`planners.kernels`, chosen with
    ``STACKELBERG_KERNELS``).
    """
    from planners import kernels
    from stackelberg_env.scenarios import random_scenario

    kernels.warm_up()  # the one-time load, kept out of the cycles timed (closed_loop_benchmark reports it)
    scenes = {"case1": "case1"}
    for n in (6, 12, 50):
        scenes[f"random_{n}"] = random_scenario(0, 3, n)
    scenes["random_50_lanes"] = scenes["random_50"]
    scenes["random_50_two_hosts"] = random_scenario(0, 3, 50, n_hosts=2)
    cycle_ms, per_agent_us, agents, counted, started = {}, {}, {}, {}, 0
    for name, scene in scenes.items():
        times, n_agents, begun = _env_cycles(scene, cycles, lane_changes=name.endswith(("_lanes", "_hosts")))
        started += begun if name.endswith("_lanes") else 0
        cycle_ms[name] = 1e3 * float(np.median(times)) if times else float("nan")
        per_agent_us[name] = 1e3 * cycle_ms[name] / n_agents
        agents[name] = n_agents
        counted[name] = len(times)
    ratio = cycle_ms["random_50_lanes"] / cycle_ms["random_50"]
    return {
        "env_cycle_ms": cycle_ms, "env_agent_step_us": per_agent_us, "env_agents": agents, "env_cycles_timed": counted,
        "env_lane_changes_cost_ratio": ratio, "env_lane_changes_started": started, "kernels": kernels.backend(),
        "env_two_hosts_cost_ratio": cycle_ms["random_50_two_hosts"] / cycle_ms["random_50_lanes"],
    }


def _print_loop(loop: dict, env: dict) -> None:
    print(f"Closed loop, {loop['episodes']} Section VI episode{'s' if loop['episodes'] != 1 else ''}, {loop['host_steps']} host steps:")
    keys = ["closed_loop_step_ms_median", "closed_loop_step_ms_p90", "closed_loop_step_ms_mean", "clarabel_wall_ms_per_step", "mpc_ms_per_step", "plans_per_step"]
    print("  " + "  ".join(f"{k}={loop[k]:.3f}" for k in keys))
    print(f"  kernels: {loop['kernels']} (warm-up before the steps were timed: {loop['kernel_startup_s']:.2f} s)")
    print(f"Environment cycle (built-in followers, scripted host; follower kernels: {env['kernels']}):")
    for name, ms in env["env_cycle_ms"].items():
        print(f"  {name:15} {env['env_agents'][name]:3d} agents  {ms:7.3f} ms/cycle  {env['env_agent_step_us'][name]:7.1f} us/agent step  ({env['env_cycles_timed'][name]} cycles)")
    print(f"  lane-changing traffic on the 50-vehicle scene: {env['env_lane_changes_cost_ratio']:.2f}x the cycle without ({env['env_lane_changes_started']} changes started)")
    print(f"  two hosts on that scene (lane-changing traffic): {env['env_two_hosts_cost_ratio']:.2f}x the cycle with one")


QUICK = {"repeats": 3, "episodes": 1, "env_cycles": 20}  # --quick: planner without DE / SLSQP, one episode, 20 env cycles per scene


def quick_planner_benchmark(cfg: MPCConfig, repeats: int = QUICK["repeats"]) -> dict:
    """``--quick``'s planner part: our planner's time per plan on the lane-change instances of
    :func:`planners.benchmark.instances` (one untimed plan builds Clarabel's workspace, then
    ``repeats`` timed plans), without the DE and SLSQP baselines that take minutes (no cost ratios)."""
    from planners.benchmark import instances, time_ours

    rows, walls, clarabel, iterations = [], [], [], []
    for name, prob in instances(cfg)[:6]:
        timed = time_ours(cfg, prob, repeats)
        walls += timed["wall"]
        clarabel += timed["clarabel"]
        iterations += timed["iterations"]
        rows.append({"instance": name, "ours_ms": 1e3 * float(np.median(timed["wall"])), "cost_ours": float(timed["cost"]), "source": timed["source"]})
    return {
        "config": {"n_p": cfg.n_p, "n_c": cfg.n_c, "dt": cfg.dt}, "quick": True,
        "plan_ms_median": 1e3 * float(np.median(walls)), "plan_ms_p90": 1e3 * float(np.percentile(walls, 90)),
        "plan_ms_max": 1e3 * float(np.max(walls)), "clarabel_ms_median": 1e3 * float(np.median(clarabel)),
        "scp_iterations_median": float(np.median(iterations)), "instances": rows,
    }


def _print_quick_planner(result: dict) -> None:
    c = result["config"]
    print(f"MPC planner, quick (N_p={c['n_p']}, N_c={c['n_c']}, dt={c['dt']} s; no DE / SLSQP baselines, no cost ratios: run without --quick)")
    for r in result["instances"]:
        print(f"  {r['instance']:26} {r['ours_ms']:8.2f} ms/plan  cost {r['cost_ours']:10.3f}  {r['source']}")
    keys = ["plan_ms_median", "plan_ms_p90", "plan_ms_max", "clarabel_ms_median", "scp_iterations_median"]
    print("  " + "  ".join(f"{k}={result[k]:.3f}" for k in keys))


def add_options(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The bench options: one scaffold for ``stackelberg-sim bench`` and ``examples/benchmark_planner.py``."""
    p.add_argument("--json", metavar="FILE", help="also write the benchmark's numbers (medians, ratios; strict JSON with provenance) to FILE")
    p.add_argument("--repeats", type=int, default=15, metavar="N", help="timed plans per planner instance (default 15)")
    p.add_argument("--n-c", type=int, default=10, metavar="N", help="control horizon (the issue's benchmark uses 10; the closed loop's default is 20)")
    p.add_argument(
        "--quick", action="store_true",
        help=f"a rough number in a few seconds: our planner's time per plan on the 6 lane-change instances ({QUICK['repeats']} repeats, "
        f"without the DE and SLSQP baselines, so no cost ratios), the host's step time over {QUICK['episodes']} Section VI episode, "
        f"and {QUICK['env_cycles']} environment cycles per scene",
    )
    p.add_argument("--planner-only", action="store_true", help="skip the closed loop and the environment (no stackelberg_env)")
    return p


def register(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``bench`` subcommand to a ``stackelberg-sim`` subparsers object (the CLI checks the
    --json path before it calls :func:`cmd_bench`)."""
    p = subparsers.add_parser("bench", help="benchmark the MPC planner against DE and SLSQP, the closed loop and the environment cycle", description=__doc__)
    add_options(p)
    p.set_defaults(func=cmd_bench)
    return p


def _check_options(a: argparse.Namespace) -> None:
    if a.repeats < 1:
        raise ValueError(f"--repeats must be an integer >= 1, got {a.repeats}")
    if not 1 <= a.n_c <= 30:
        raise ValueError(f"--n-c must be an integer in [1, 30] (the prediction horizon is 30 steps), got {a.n_c}")


def cmd_bench(a: argparse.Namespace) -> int:
    """Run the benchmark (see the module docstring); a bad option is a ValueError before any work."""
    _check_options(a)
    cfg = replace(MPCConfig(), n_p=30, n_c=a.n_c, dt=0.1)
    if a.quick:
        result = quick_planner_benchmark(cfg)
        _print_quick_planner(result)
    else:
        result = run_benchmark(cfg, repeats=a.repeats)
        print_planner_table(result)
    if not a.planner_only:
        loop = closed_loop_benchmark(max_episodes=QUICK["episodes"] if a.quick else None)
        env = env_cycle_benchmark(cycles=QUICK["env_cycles"] if a.quick else 100)
        result.update(loop)
        result.update(env)
        _print_loop(loop, env)
        from stackelberg_env.experiments.vector_bench import print_vector, vector_benchmark

        vec = vector_benchmark(_env_cycles, quick=a.quick)
        result.update(vec)
        print_vector(vec)
    if a.json:
        _write_bench(a, cfg, result)
    return 0


def _write_bench(a: argparse.Namespace, cfg: MPCConfig, result: dict) -> None:
    from stackelberg_env.provenance import provenance
    from stackelberg_env.strict_json import write_json  # strict JSON: a non-finite timing is written as null

    scenes = {
        "planner": "the benchmark's MPC problems, with config.mpc" + (" (quick: the 6 lane-change instances, no baselines)" if a.quick else ""),
        "closed_loop": None if a.planner_only else "Section VI runs with the default MPCConfig",
        "env_cycle": None if a.planner_only else "case1 and random_scenario(0, 3, n), n = 6, 12, 50",
        "vector": None if a.planner_only else "vector env: random_scenario(s, 3, 12), K scenes of reset(seed=0); AEC: s = 0 .. aec_scenes - 1",
    }
    prov = provenance(mpc=cfg, scenario=scenes, seeds={"reset_seed": 0, "random_scenario_seed": 0})
    write_json(a.json, result, producer="stackelberg-sim bench", provenance=prov)
    print(f"wrote {a.json}")


def main(argv: list[str] | None = None) -> int:
    """``examples/benchmark_planner.py``: the bench command's options (:func:`add_options`) on their own."""
    return cmd_bench(add_options(argparse.ArgumentParser(description=__doc__)).parse_args(argv))
