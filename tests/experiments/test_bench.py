"""The benchmark's closed-loop and environment parts produce the numbers they promise (no timing checks)."""

import math

import pytest

from stackelberg_env.experiments.bench import closed_loop_benchmark, env_cycle_benchmark


def test_closed_loop_benchmark_reports_every_host_step():
    r = closed_loop_benchmark(max_episodes=1)
    assert r["episodes"] == 1 and r["host_steps"] > 0
    for key in ("closed_loop_step_ms_median", "closed_loop_step_ms_p90", "closed_loop_step_ms_mean", "clarabel_wall_ms_per_step", "mpc_ms_per_step"):
        assert math.isfinite(r[key]) and r[key] > 0, key
    assert r["closed_loop_step_ms_p90"] >= r["closed_loop_step_ms_median"]
    # the MPC and Clarabel are parts of the host step, and every step plans at least once
    assert r["clarabel_wall_ms_per_step"] < r["mpc_ms_per_step"] < r["closed_loop_step_ms_mean"]
    assert r["plans_per_step"] >= 1.0


def test_env_cycle_benchmark_covers_the_scenes():
    r = env_cycle_benchmark(cycles=3)
    assert set(r["env_cycle_ms"]) == {"case1", "random_6", "random_12", "random_50", "random_50_lanes", "random_50_two_hosts"}
    assert math.isclose(r["env_lane_changes_cost_ratio"], r["env_cycle_ms"]["random_50_lanes"] / r["env_cycle_ms"]["random_50"])
    assert math.isclose(r["env_two_hosts_cost_ratio"], r["env_cycle_ms"]["random_50_two_hosts"] / r["env_cycle_ms"]["random_50_lanes"])
    assert r["env_agents"]["random_50_lanes"] == 50 and r["env_agents"]["random_50_two_hosts"] == 50
    assert r["env_agents"]["random_50"] == 50 and r["env_agents"]["random_12"] == 12
    for name, ms in r["env_cycle_ms"].items():
        assert r["env_cycles_timed"][name] >= 1 and ms > 0
        assert math.isclose(r["env_agent_step_us"][name], 1e3 * ms / r["env_agents"][name])


@pytest.mark.slow  # about 8 s: the hosts' MPCs and tracemalloc
def test_vector_benchmark_reports_its_numbers():
    from stackelberg_env.experiments.bench import _env_cycles
    from stackelberg_env.experiments.vector_bench import vector_benchmark

    tiny = {"ks": (2, 3), "cycles": 1, "aec_scenes": 1, "aec_cycles": 2, "host_k": 1, "host_cycles": 1, "heap_k": 2}
    r = vector_benchmark(_env_cycles, settings=tiny)
    assert set(r["vector_by_k"]) == {"2", "3"} and r["vector_k_max"] == 3
    top = r["vector_by_k"]["3"]
    assert math.isclose(r["vector_over_aec"], top["follower_steps_per_s"] / r["vector_aec_follower_steps_per_s"])
    assert math.isclose(top["us_per_agent_step"], 1e6 / top["follower_steps_per_s"])
    assert top["memory_bytes_per_scene"] == 12 * (7 * 8 + 2 + 3 * 8) + 5 * 8 and r["vector_heap_bytes_per_scene"] > 0
    for h in r["vector_hosts"].values():
        assert math.isclose(h["ratio"], h["vector_host_steps_per_s"] / h["single_host_steps_per_s"])
        # the MPC is a part of the host's act, which is a part of the cycle; the bound follows from the MPC's share
        assert 0.0 < h["single_mpc_share"] < h["single_act_share"] < 1.0
        assert math.isclose(h["ratio_bound_mpc_per_scene"], 1.0 / h["single_mpc_share"])
