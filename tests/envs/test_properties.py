"""Property-based checks that what the environment reports is what happened in the world.

Random scenes, random and scripted action sequences, and reset patterns; the invariants:
- recorded collisions and road departures equal the world state;
- the recorded a_x is the applied acceleration (dv/dt wherever the speed is not saturated);
- observations lie in their space and rewards are finite;
- an unseeded reset draws a new scene, a seeded one the same scene.
"""

from dataclasses import replace

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from stackelberg_env import HOST, raw_env, run_episode
from stackelberg_env.scenarios import random_scenario
from stackelberg_env.agents.followers.scripted import always_accelerate, always_brake, constant, keep_speed
from stackelberg_env.sim.world import collisions, off_road, without_vehicle, world_from_scenario
from tests.strategies import random_scenes

scenes = random_scenes(12)


def _world_at(tr, k):
    """The world of row k of a trajectory (vehicles that had left are dropped)."""
    w = world_from_scenario(tr.scenario)
    alive = np.isfinite(tr.x[k])
    w = replace(w, t=float(tr.t[k]), x=tr.x[k], y=tr.y[k], v=tr.v[k], phi=tr.phi[k])
    for i in reversed(np.flatnonzero(~alive)):
        w = without_vehicle(w, int(i))
    return w


def _events_from_worlds(tr):
    out = []
    worlds = [_world_at(tr, k) for k in range(1, len(tr.t))] + [tr.final_world]
    for w in worlds:
        for i, j in collisions(w):
            out.append((round(w.t, 6), "collision", (w.names[i], w.names[j])))
        if off_road(w, 0):
            out.append((round(w.t, 6), "off_road", (w.names[0],)))
    return out


@given(scene=scenes, script=st.sampled_from(["builtin", "brake", "accelerate", "keep", "random"]), data=st.data())
def test_episode_reports_equal_the_world(scene, script, data):
    seed, lanes, n = scene
    sc = random_scenario(seed, lanes, n, duration_s=2.5)
    policies = {}
    if script != "builtin":
        for v in sc.vehicles[1:]:
            if script == "random":
                policies[v.name] = constant(data.draw(st.floats(-4.0, 3.0), label=v.name))
            else:
                policies[v.name] = {"brake": always_brake, "accelerate": always_accelerate, "keep": keep_speed}[script]
    tr = run_episode(sc, follower_policies=policies, anticipate=False)
    assert len(tr.t) >= 1
    recorded = [(round(e["t"], 6), e["kind"], tuple(e["vehicles"])) for e in tr.events]
    assert recorded == _events_from_worlds(tr)
    assert tr.collision == any(e[1] == "collision" for e in recorded)
    assert tr.off_road == off_road(tr.final_world, 0) or any(e[1] == "off_road" for e in recorded)
    # a_x is the applied acceleration: dv/dt wherever the speed did not saturate
    dv = np.diff(tr.v, axis=0) / sc.dt
    a = tr.a_x[:-1]
    ok = np.isfinite(dv) & (tr.v[:-1] > 1e-9) & (tr.v[1:] > 1e-9) & (tr.v[1:] < sc.speed_limit - 1e-9) & (tr.v[:-1] < sc.speed_limit - 1e-9)
    np.testing.assert_allclose(a[ok], dv[ok], atol=1e-9)
    assert np.array_equal(np.isfinite(tr.rewards), np.isfinite(tr.a_x))  # a reward for every vehicle that acted


@given(scene=scenes, actions_seed=st.integers(0, 2**16), cycles=st.integers(1, 25))
def test_raw_env_random_actions_infos_equal_the_world(scene, actions_seed, cycles):
    seed, lanes, n = scene
    e = raw_env(scenario="random", random_lanes=lanes, random_vehicles=n, clip_actions=True, max_steps=cycles)
    e.reset(seed=seed)
    for i, agent in enumerate(e.possible_agents):
        e.action_space(agent).seed(actions_seed + i)
    before = e.world
    for agent in e.agent_iter(max_iter=cycles * n + n):
        obs, rew, term, trunc, info = e.last()
        assert e.observation_space(agent).contains(obs) and np.isfinite(rew)
        cycle = e.steps
        e.step(None if term or trunc else e.action_space(agent).sample())
        if e.steps != cycle:
            w = e.world
            crashed = {w.names[i] for pair in collisions(w) for i in pair}
            for a, i in e._index.items():
                assert e.infos[a]["collision"] == (w.names[i] in crashed)
                applied = e.applied_a_x[a]
                v0, v1 = before.v[before.names.index(w.names[i])], w.v[i]
                if 1e-9 < v1 < w.speed_limit - 1e-9:
                    assert abs((v1 - v0) / e.scenario.dt - applied) < 1e-9
            assert e.infos[HOST]["off_road"] == off_road(w, 0)
            before = w


@given(pattern=st.lists(st.one_of(st.none(), st.integers(0, 10**6)), min_size=2, max_size=6), first=st.integers(0, 10**6))
def test_reset_patterns(pattern, first):
    a, b = raw_env(scenario="random"), raw_env(scenario="random")
    a.reset(seed=first)
    b.reset(seed=first)
    previous = a.scenario
    for seed in pattern:
        a.reset(seed=seed)
        b.reset(seed=seed)
        assert a.scenario == b.scenario  # same pattern, same scenes
        if seed is None:
            assert a.scenario != previous  # continues the generator: a new scene
        else:
            assert a.scenario == random_scenario(seed)
        previous = a.scenario
