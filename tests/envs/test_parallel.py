"""The Parallel view of the followers (stackelberg_env.envs.parallel)."""

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test, parallel_seed_test
from pettingzoo.utils.conversions import aec_to_parallel

import stackelberg_env as se
from stackelberg_env import HOST, StackelbergWrapper, raw_env
from stackelberg_env.envs.parallel import ParallelFollowerEnv, parallel_env
from stackelberg_env.observations.default import Obs

# With scenes of varying size the agents without a vehicle never take part, so they are neither
# terminated nor truncated when the episode ends; parallel_api_test warns about exactly that.
absent_agents = pytest.mark.filterwarnings("ignore:No agents present but not all possible_agents:UserWarning")


def linear_policy(obs: np.ndarray) -> np.ndarray:
    """A deterministic follower that depends on what it observes (the host's commitment included)."""
    a = 0.4 * obs[Obs.HOST_A_X] - 1.5 * obs[Obs.ENGAGED] + 0.01 * obs[Obs.NEIGHBOURS + 1] - 0.02 * (obs[Obs.SPEED] - 15.0)
    return np.array([np.clip(a, -4.0, 3.0)], dtype=np.float32)


@pytest.mark.parametrize("kwargs", [dict(scenario="case3"), dict(scenario="random", random_lanes=3, random_vehicles=6)])
def test_parallel_api_and_seed_tests(kwargs):
    parallel_api_test(parallel_env(**kwargs), num_cycles=300)
    parallel_seed_test(lambda: parallel_env(**kwargs))


@absent_agents
def test_parallel_api_test_with_scene_ranges():
    env = parallel_env(scenario="random", random_lanes=(2, 4), random_vehicles=(3, 10))
    parallel_api_test(env, num_cycles=200)
    assert env.possible_agents == [f"vehicle_{i}" for i in range(1, 10)]
    sizes = set()
    for seed in range(12):
        env.reset(seed=seed)
        assert env.agents == env.possible_agents[: len(env.raw.scenario.vehicles) - 1]
        sizes.add(len(env.agents))
    assert len(sizes) > 2


def test_raw_env_is_parallelizable_as_its_metadata_says():
    raw = raw_env(scenario="random", random_lanes=3, random_vehicles=5)
    assert raw.metadata["is_parallelizable"] is True
    par = aec_to_parallel(raw)
    parallel_api_test(par, num_cycles=100)
    assert HOST in par.possible_agents


def _run(env: ParallelFollowerEnv, seeds, steps: int, policy=linear_policy):
    """(steps run, records): every step's observations, rewards, done flags and infos."""
    records, n = [], 0
    for seed in seeds:
        obs, infos = env.reset(seed=seed)
        records.append(("reset", obs, infos))
        while env.agents and n < steps:
            actions = {a: policy(obs[a]) for a in env.agents}
            obs, rew, term, trunc, infos = env.step(actions)
            records.append((obs, rew, term, trunc, infos))
            n += 1
        if n >= steps:
            break
    return n, records


def _same(a, b) -> bool:
    if isinstance(a, dict):
        return isinstance(b, dict) and list(a) == list(b) and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return isinstance(b, (list, tuple)) and len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.dtype == b.dtype and np.array_equal(a, b)
    if isinstance(a, float) and np.isnan(a):
        return isinstance(b, float) and np.isnan(b)
    return a == b


def test_determinism_over_300_steps():
    kwargs = dict(scenario="random", random_lanes=(2, 4), random_vehicles=(3, 8))
    n1, first = _run(parallel_env(**kwargs), range(40), 320)
    n2, second = _run(parallel_env(**kwargs), range(40), 320)
    assert n1 == n2 == 320
    assert len(first) == len(second) and _same(first, second)
    # and a different seed sequence gives a different run (the test can fail)
    _, other = _run(parallel_env(**kwargs), range(100, 140), 320)
    assert not _same(first[:5], other[:5])


def _aec_cycles(kwargs, seed, cycles):
    """Drive the AEC env + StackelbergWrapper with linear_policy; per cycle: the host's command and
    every vehicle's X as the live followers see them at their first turn."""
    env = StackelbergWrapper(raw_env(**kwargs))
    env.reset(seed=seed)
    raw, out, seen = env.unwrapped, [], -1
    for agent in env.agent_iter(max_iter=10_000):
        obs, _, term, trunc, _ = env.last()
        if raw.steps != seen and not (term or trunc):
            seen = raw.steps
            out.append((raw.committed, dict(zip(raw.world.names, raw.world.x.tolist()))))
            if len(out) > cycles:
                break
        env.step(None if term or trunc else linear_policy(obs))
    return out


def _parallel_cycles(kwargs, seed, cycles):
    env = parallel_env(**kwargs)
    obs, _ = env.reset(seed=seed)
    raw, out = env.raw, []
    while env.agents and len(out) <= cycles:
        out.append((raw.committed, dict(zip(raw.world.names, raw.world.x.tolist()))))
        obs, *_ = env.step({a: linear_policy(obs[a]) for a in env.agents})
    return out


@pytest.mark.parametrize("scenario, seed", [("case3", 0), ("random", 4)])
def test_same_cycles_as_the_aec_env_with_the_host_wrapper(scenario, seed):
    kwargs = dict(scenario=scenario, random_lanes=3, random_vehicles=7, max_steps=80)
    aec, par = _aec_cycles(kwargs, seed, 60), _parallel_cycles(kwargs, seed, 60)
    assert len(aec) == len(par) > 10
    assert aec == par


def test_followers_observe_the_commitment_of_the_cycle_they_act_in():
    env = parallel_env(scenario="case1", styles={"V2": "normal"})
    obs, infos = env.reset(seed=0)
    announced = 0
    for _ in range(40):
        c = env.raw.committed
        for a in env.agents:
            assert obs[a][Obs.HOST_LEFT] == float(c.left) and obs[a][Obs.HOST_RIGHT] == float(c.right)
            assert obs[a][Obs.HOST_A_X] == pytest.approx(c.a_x, abs=1e-6)
            assert infos[a]["host"] == env.host_wrapper._host_info
        announced += c.left or c.right
        obs, _, _, _, infos = env.step({a: np.array([0.0], dtype=np.float32) for a in env.agents})
    assert announced > 0  # the host of Case 1 with a normal V2 announces its change early


def test_a_crashed_follower_is_reported_once_then_gone():
    # every other follower drives flat out and the rest brake hard, so some run into their leaders
    # while others live on
    env = parallel_env(scenario="random", random_lanes=2, random_vehicles=12)
    for seed in range(60):
        obs, _ = env.reset(seed=seed)
        while env.agents:
            live = list(env.agents)
            actions = {a: np.array([3.0 if int(a.split("_")[1]) % 2 else -4.0], dtype=np.float32) for a in live}
            obs, rew, term, trunc, infos = env.step(actions)
            assert list(obs) == list(rew) == list(term) == list(trunc) == list(infos) == live
            crashed = [a for a in live if term[a] and infos[a]["collision"]]
            assert all(a not in env.agents for a in crashed)
            if crashed and env.agents:
                obs, rew, *_ = env.step({a: np.array([0.0], dtype=np.float32) for a in env.agents})
                assert not set(crashed) & set(rew)
                return
    pytest.fail("no follower crashed while others stayed alive in 60 scenes")


def test_bad_actions_and_steps_are_refused():
    env = parallel_env(scenario="case3")
    with pytest.raises(RuntimeError, match="reset"):
        env.step({})
    env.reset(seed=0)
    with pytest.raises(ValueError, match="missing"):
        env.step({"vehicle_1": np.array([0.0], dtype=np.float32)})
    with pytest.raises(ValueError, match="not live"):
        env.step({**{a: np.array([0.0], dtype=np.float32) for a in env.agents}, "vehicle_9": np.array([0.0], dtype=np.float32)})
    with pytest.raises(ValueError, match="vehicle_1"):
        env.step({a: np.array([9.0], dtype=np.float32) for a in env.agents})


def test_exported_at_top_level_and_styles_known():
    env = se.parallel_env(scenario="case3", styles={"V2": "aggressive"})
    env.reset(seed=0)
    assert env.vehicle_name("vehicle_2") == "V2" and env.style_of("vehicle_2") == "aggressive"
    assert env.metadata["is_parallelizable"] is True
