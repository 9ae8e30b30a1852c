"""The env with lane-changing followers: the option, the lane action layouts, the PettingZoo tests."""

import numpy as np
import pytest
from gymnasium import spaces
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test, seed_test

import stackelberg_env as se
from stackelberg_env import HOST, raw_env
from stackelberg_env.envs.parallel import parallel_env
from stackelberg_env.rollout.episode import run_episode
from stackelberg_env.rollout.metrics import lane_changes

# the host's Box(4,) and the followers' spaces differ by design (a Discrete one in "discrete_lane");
# api_test warns about exactly that, and only those warnings are filtered, only where it runs
heterogeneous_spaces = pytest.mark.filterwarnings(
    "ignore:Agents have different action space sizes:UserWarning", "ignore:The class of action spaces is different:UserWarning"
)
LANES = dict(scenario="random", random_lanes=3, random_vehicles=10, follower_lane_changes=True)


def test_the_option_is_checked_and_off_by_default():
    assert raw_env().config.follower_lane_changes is False
    with pytest.raises(ValueError, match="follower_lane_changes must be True or False"):
        raw_env(follower_lane_changes="yes")
    with pytest.raises(ValueError, match="follower_actions must be one of .*'discrete_lane', 'continuous_lane'"):
        raw_env(follower_actions="lane")


def test_the_lane_layouts():
    game = raw_env().game
    n = game.follower_grid().size
    d = raw_env(follower_actions="discrete_lane")
    assert d.action_space("vehicle_1") == spaces.Discrete(3 * n)
    c = raw_env(follower_actions="continuous_lane")
    box = c.action_space("vehicle_1")
    assert box.shape == (2,) and box.low.tolist() == [game.follower_accel_min, -1.0] and box.high.tolist() == [game.follower_accel_max, 1.0]
    grid = game.follower_grid()
    k = int(np.argmin(np.abs(grid - 1.0)))
    assert d.encode_follower_action(1.0, -1) == 3 * k and d.encode_follower_action(1.0, 1) == 3 * k + 2
    assert c.encode_follower_action(1.0, 1).tolist() == [1.0, 1.0]


@pytest.mark.parametrize("kind", ["discrete_lane", "continuous_lane"])
def test_a_learned_followers_lane_command_starts_a_change_toward_an_existing_lane(kind):
    env = raw_env(scenario="random", random_lanes=3, random_vehicles=4, follower_actions=kind, max_steps=40)
    env.reset(seed=3)
    env.step(np.zeros(4, dtype=np.float32))
    lanes = env.world.lanes().tolist()
    wanted = {}
    while env.agent_selection != HOST:
        agent = env.agent_selection
        i = env.index_of(agent)
        wanted[i] = -1 if lanes[i] > 1 else 1
        env.step(env.encode_follower_action(0.0, wanted[i]))
    fast = {i: d for i, d in wanted.items() if env.world.v[i] >= 5.0}
    assert fast and all(env.world.signals()[i] == d for i, d in fast.items())
    # "keep" in the next cycle cancels a change still in its signal phase
    env.step(np.zeros(4, dtype=np.float32))
    while env.agent_selection != HOST:
        env.step(env.encode_follower_action(0.0, 0))
    assert env.world.signals() == [0] * env.world.n


def test_without_the_option_and_in_a_one_dimensional_layout_nobody_changes_lanes():
    tr = run_episode("random", seed=5, max_steps=120)
    assert all(not lane_changes(tr, vehicle=name) for name in tr.names[1:])
    assert not tr.signals[:, 1:].any()


def test_with_the_option_the_builtin_followers_change_lanes_in_run_episode():
    found = 0
    for seed in range(4):
        tr = run_episode("random", seed=seed, max_steps=150, follower_lane_changes=True)
        assert not tr.collision
        found += sum(len(lane_changes(tr, vehicle=name)) for name in tr.names[1:])
        for name in tr.names[1:]:
            j = tr.names.index(name)
            for ch in lane_changes(tr, vehicle=name):
                k = int(np.flatnonzero(tr.t >= ch.t_start - 1e-9)[0])
                assert tr.signals[k, j] == (-1 if ch.to_lane < ch.from_lane else 1)  # the signal is on when it leaves
    assert found > 0


@heterogeneous_spaces
@pytest.mark.parametrize("kwargs", [LANES, dict(LANES, follower_actions="discrete_lane"), dict(LANES, follower_actions="continuous_lane", follower_model="mobil")])
def test_api_and_seed_tests_with_lane_changing_followers(kwargs):
    api_test(se.env(clip_actions=True, **kwargs), num_cycles=60)
    seed_test(lambda: se.env(clip_actions=True, **kwargs), num_cycles=60)


@pytest.mark.parametrize("kwargs", [LANES, dict(LANES, follower_actions="discrete_lane")])
def test_parallel_api_and_seed_tests_with_lane_changing_followers(kwargs):
    parallel_api_test(parallel_env(**kwargs), num_cycles=200)
    parallel_seed_test(lambda: parallel_env(**kwargs))


def _record(seed):
    env = raw_env(scenario="random", random_lanes=4, random_vehicles=16, follower_lane_changes=True, follower_model="mobil", max_steps=200)
    env.reset(seed=seed)
    for i, a in enumerate(env.possible_agents):
        env.action_space(a).seed(seed + i)
    out = []
    for agent in env.agent_iter(max_iter=1500):
        obs, rew, term, trunc, info = env.last()
        out.append((agent, obs.copy(), rew, term, trunc, tuple(env.world.signals())))
        if agent == HOST:
            env.step(None if term or trunc else np.zeros(4, dtype=np.float32))
        else:
            env.step(None if term or trunc else env.action_space(agent).sample())
    return out


def test_determinism_with_lane_changing_followers():
    a, b = _record(11), _record(11)
    assert len(a) == len(b)
    for ra, rb in zip(a, b):
        assert ra[0] == rb[0] and ra[2:] == rb[2:]
        np.testing.assert_array_equal(ra[1], rb[1])
    assert any(any(r[5]) for r in a)  # some follower did signal (the comparison covers changes)


def test_infos_report_each_followers_signal_and_both_lanes_while_it_straddles():
    env = raw_env(scenario="random", random_lanes=4, random_vehicles=16, follower_lane_changes=True, follower_model="mobil", max_steps=200)
    env.reset(seed=11)
    seen_signal = seen_straddle = False
    for agent in env.agent_iter(max_iter=3000):
        _, _, term, trunc, _ = env.last()
        cycle = env.steps
        env.step(None if term or trunc else np.zeros(env.action_space(agent).shape, dtype=np.float32))
        if env.steps == cycle or not env.agents:
            continue  # the infos are made when physics advances
        lanes, others, signals = env.world.lanes(), env.world.other_lanes(), env.world.signals()
        for a, i in env._index.items():
            info = env.infos[a]
            assert info["lanes"] == sorted({int(lanes[i]), int(others[i])})
            if i:
                assert info["signal"] == signals[i]
            seen_signal |= info["signal"] != 0
            seen_straddle |= len(info["lanes"]) == 2
    assert seen_signal and seen_straddle
