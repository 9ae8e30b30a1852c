"""The vector environment's part of ``stackelberg-sim bench`` (issue 27): the vector env side by side
with the single-scene AEC env, in one run, on the same scenes.

* Built-in style followers, scripted host (holds speed and lane), 12-vehicle random scenes
  ``random_scenario(s, 3, 12)``: follower agent-steps per second of the AEC env (one scene after
  the other, the loop of :func:`~stackelberg_env.experiments.bench._env_cycles`) and of the vector
  env at each K; their ratio; the cost per follower agent-step [us] at each K (flat is the aim),
  from wall time (``time.perf_counter``) and, as a diagnostic of a shared machine, from the
  process's CPU time (``time.process_time``); the bytes of the struct-of-arrays state per scene,
  and the Python heap per scene (``tracemalloc`` around building and resetting an env of
  ``heap_k`` scenes: 1000, 10 with ``--quick``, as tracemalloc slows what it traces).
* The Stackelberg host (and the IDM/MOBIL host, "mobil"): host steps per second of the single env
  (StackelbergWrapper cycles, one scene after the other) and of the vector env (K scenes per step,
  each host's decision game and MPC one after the other) on the same scenes and cycles, both as
  host steps over their total time: a host's plan times are heavy-tailed (the MPC's extra
  starts), so a median per single-env cycle would not compare with a median per K-scene step.

Timings only (medians over the timed steps for the scripted host, totals for the planning hosts;
ratios of those): no timed assertions anywhere, and nothing here feeds research outputs.
"""

from __future__ import annotations

import time
import tracemalloc

import numpy as np

__all__ = ["vector_benchmark", "print_vector"]

QUICK = {"ks": (10, 100), "cycles": 4, "aec_scenes": 2, "aec_cycles": 10, "host_k": 1, "host_cycles": 2, "hosts": ("stackelberg",), "heap_k": 10}
FULL = {"ks": (10, 100, 1000), "cycles": 20, "aec_scenes": 10, "aec_cycles": 30, "host_k": 8, "host_cycles": 10, "hosts": ("stackelberg", "mobil"), "heap_k": 1000}


def _aec_follower_rate(env_cycles, scenes: int, cycles: int) -> float:
    """Follower agent-steps per second of the AEC env with a scripted host over ``scenes`` scenes
    (``env_cycles``: the bench's AEC loop, :func:`stackelberg_env.experiments.bench._env_cycles`)."""
    from stackelberg_env.scenarios import random_scenario

    times, followers = [], []
    for s in range(scenes):
        t, n_agents, _ = env_cycles(random_scenario(s, 3, 12), cycles)
        times += t
        followers += [n_agents - 1] * len(t)
    return float(np.median(followers) / np.median(times))


def _vector_rate(k: int, cycles: int, host_model: str = "scripted", vehicles: int = 12) -> dict:
    """Median step of a K-scene vector env: wall and CPU ms, follower agent-steps and host steps per second."""
    from stackelberg_env.vector import vector_env

    env = vector_env(k, "random", host_model=host_model, random_vehicles=vehicles, random_lanes=3)
    env.reset(seed=0)
    env.step()  # untimed: first-call set-up
    wall, cpu, agents = [], [], []
    for _ in range(cycles):
        followers = int(env.mask[:, 1:].sum())
        t0, c0 = time.perf_counter(), time.process_time()
        env.step()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        agents.append(followers)
    w, c, a = float(np.median(wall)), float(np.median(cpu)), float(np.median(agents))
    return {"step_ms": 1e3 * w, "cpu_ms": 1e3 * c, "follower_steps_per_s": a / w, "host_steps_per_s": k * len(wall) / float(np.sum(wall)),
            "us_per_agent_step": 1e6 * w / a, "cpu_us_per_agent_step": 1e6 * c / a, "memory_bytes_per_scene": env.memory_per_scene()}


def _heap_per_scene(k: int) -> float:
    """Python heap [bytes] per scene of a K-scene env built and reset (tracemalloc)."""
    from stackelberg_env.vector import vector_env

    tracemalloc.start()
    before = tracemalloc.get_traced_memory()[0]
    env = vector_env(k, "random", host_model="scripted", random_vehicles=12)
    env.reset(seed=0)
    after = tracemalloc.get_traced_memory()[0]
    tracemalloc.stop()
    del env
    return (after - before) / k


def _single_host_rate(host_model: str, scenes: int, cycles: int) -> tuple[float, float, float]:
    """Host steps per second of the single env (StackelbergWrapper, built-in followers) over
    ``scenes`` scenes; and the shares of all its cycles' time (the first included) spent in the
    host's ``act`` (decision game, MPC, safety cap) and in the MPC alone (``planner.stats``)."""
    from stackelberg_env.envs.aec import env as make_env
    from stackelberg_env.envs.driving import FollowerDriver
    from stackelberg_env.envs.host_wrapper import StackelbergWrapper
    from stackelberg_env.scenarios import random_scenario

    times, total, act, mpc = [], 0.0, 0.0, 0.0
    for s in range(scenes):
        wrapped = StackelbergWrapper(make_env(scenario=random_scenario(s, 3, 12), host_model=host_model))
        wrapped.reset(seed=0)
        driver = FollowerDriver(wrapped.unwrapped)
        raw = wrapped.unwrapped
        stats = wrapped.planner.stats
        acts, mpcs = len(stats.step_s), len(stats.mpc_s)  # the reset's first decision left out
        start, cycle, first = time.perf_counter(), raw.steps, raw.steps
        began = start
        while wrapped.agents and raw.steps <= first + cycles:
            agent = wrapped.agent_selection
            done = wrapped.terminations[agent] or wrapped.truncations[agent]
            wrapped.step(None if done else driver.action(agent))
            if raw.steps > cycle:
                now = time.perf_counter()
                if cycle > first:  # the first cycle is left out, as the vector env's first step
                    times.append(now - start)
                start, cycle = now, raw.steps
        total += time.perf_counter() - began
        act += float(np.sum(stats.step_s[acts:]))
        mpc += float(np.sum(stats.mpc_s[mpcs:]))
    return len(times) / float(np.sum(times)), act / total, mpc / total


def vector_benchmark(env_cycles, quick: bool = False, settings: "dict | None" = None) -> dict:
    """The numbers of the module docstring (``quick``: fewer scenes and cycles, K up to 100);
    ``env_cycles`` times the AEC env (:func:`stackelberg_env.experiments.bench._env_cycles`);
    ``settings`` replaces :data:`QUICK` / :data:`FULL` (the same keys)."""
    from planners import kernels

    kernels.warm_up()
    p = settings or (QUICK if quick else FULL)
    aec = _aec_follower_rate(env_cycles, p["aec_scenes"], p["aec_cycles"])
    by_k = {str(k): _vector_rate(k, p["cycles"]) for k in p["ks"]}
    top = by_k[str(max(p["ks"]))]
    hosts = {}
    for model in p.get("hosts", ("stackelberg", "mobil")):
        single, act_share, mpc_share = _single_host_rate(model, p["host_k"], p["host_cycles"])
        vec = _vector_rate(p["host_k"], p["host_cycles"], host_model=model)["host_steps_per_s"]
        hosts[model] = {
            "single_host_steps_per_s": single, "vector_host_steps_per_s": vec, "ratio": vec / single, "k": p["host_k"],
            "single_act_share": act_share, "single_mpc_share": mpc_share, "ratio_bound_mpc_per_scene": 1.0 / mpc_share if mpc_share > 0 else None,
        }
    return {
        "vector_kernels": kernels.backend(), "vector_aec_follower_steps_per_s": aec, "vector_by_k": by_k,
        "vector_follower_steps_per_s": top["follower_steps_per_s"], "vector_over_aec": top["follower_steps_per_s"] / aec,
        "vector_k_max": max(p["ks"]), "vector_heap_k": p.get("heap_k", min(p["ks"])), "vector_heap_bytes_per_scene": _heap_per_scene(p.get("heap_k", min(p["ks"]))), "vector_hosts": hosts,
    }


def print_vector(r: dict) -> None:
    print(f"Vector env (issue 27; 12-vehicle random scenes, built-in followers, scripted host; kernels: {r['vector_kernels']}):")
    print(f"  AEC env, one scene at a time: {r['vector_aec_follower_steps_per_s']:10.0f} follower agent-steps/s")
    for k, row in r["vector_by_k"].items():
        print(
            f"  vector K={int(k):5d}: {row['follower_steps_per_s']:10.0f} follower agent-steps/s  {row['us_per_agent_step']:6.2f} us/agent-step "
            f"(CPU {row['cpu_us_per_agent_step']:5.2f})  {row['step_ms']:8.2f} ms/step  state {row['memory_bytes_per_scene']} B/scene"
        )
    print(f"  K={r['vector_k_max']}: {r['vector_over_aec']:.1f}x the AEC env; Python heap {r['vector_heap_bytes_per_scene'] / 1024:.1f} KiB/scene (K={r['vector_heap_k']})")
    for model, h in r["vector_hosts"].items():
        print(f"  host {model:11}: single env {h['single_host_steps_per_s']:7.1f} host steps/s, vector (K={h['k']}) {h['vector_host_steps_per_s']:7.1f} ({h['ratio']:.2f}x)")
        bound = h["ratio_bound_mpc_per_scene"]
        print(
            f"  {'':16} single env's time: host act {100 * h['single_act_share']:4.1f}%, its MPC {100 * h['single_mpc_share']:4.1f}% "
            f"(an MPC per scene bounds the ratio at {bound:.1f}x)" if bound else f"  {'':16} single env's time: no MPC solves timed"
        )
