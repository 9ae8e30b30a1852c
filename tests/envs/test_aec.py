import numpy as np
import pytest
from pettingzoo.test import api_test, seed_test

import stackelberg_env as se
from stackelberg_env import HOST, StackelbergWrapper, raw_env

# By design the host (Box(4,)) and the followers (Box(1,)) have different action spaces; PettingZoo's
# api_test warns about that since 1.28. Only that warning is filtered, and only where api_test runs.
heterogeneous_spaces = pytest.mark.filterwarnings("ignore:Agents have different action space sizes:UserWarning")


@heterogeneous_spaces
@pytest.mark.parametrize("scenario", ["case1", "case2", "case3", "random"])
def test_pettingzoo_api_and_seed_tests(scenario):
    api_test(se.env(scenario=scenario, clip_actions=True), num_cycles=40)
    seed_test(lambda: se.env(scenario=scenario, clip_actions=True), num_cycles=40)


@heterogeneous_spaces
@pytest.mark.parametrize("lanes, vehicles", [(2, 2), (4, 9), (5, 12)])
def test_random_scenarios_pass_api_test(lanes, vehicles):
    api_test(se.env(scenario="random", random_lanes=lanes, random_vehicles=vehicles, clip_actions=True), num_cycles=25)


def test_wrapped_env_passes_api_and_seed_tests():
    api_test(StackelbergWrapper(se.env(scenario="case1")), num_cycles=20)
    seed_test(lambda: StackelbergWrapper(se.env(scenario="case3")), num_cycles=20)
    w = StackelbergWrapper(se.env(scenario="case3"))
    w.reset(seed=1)
    assert HOST not in w.agents and w.agents == ["vehicle_1", "vehicle_2", "vehicle_3"]


def _rollout(env, seed, steps):
    env.reset(seed=seed)
    for i, agent in enumerate(env.possible_agents):
        env.action_space(agent).seed(seed + i)
    record = []
    for k, agent in enumerate(env.agent_iter(max_iter=steps)):
        obs, rew, term, trunc, info = env.last()
        record.append((agent, obs.copy(), rew, term, trunc, repr(info)))
        env.step(None if term or trunc else env.action_space(agent).sample())
    return record


def test_determinism_same_seed_and_different_scenes_for_different_seeds():
    a = _rollout(se.env(scenario="random", clip_actions=True, max_steps=400), 7, 300)
    b = _rollout(se.env(scenario="random", clip_actions=True, max_steps=400), 7, 300)
    assert len(a) == len(b) == 300
    for ra, rb in zip(a, b):
        assert ra[0] == rb[0] and ra[2:] == rb[2:]
        np.testing.assert_array_equal(ra[1], rb[1])
    e1, e2 = raw_env(scenario="random"), raw_env(scenario="random")
    e1.reset(seed=1)
    e2.reset(seed=2)
    assert e1.scenario != e2.scenario


def test_follower_sees_the_decision_committed_in_the_same_cycle():
    e = raw_env(scenario="case1")
    e.reset(seed=0)
    assert e.agent_selection == HOST
    e.step(np.array([0.5, 0.3, 1.0, 0.0], dtype=np.float32))  # announce left, a_x 0.5, a_y 0.3
    follower = e.agent_selection
    obs = e.observe(follower)
    assert obs[30] == 1.0 and obs[31] == 0.0
    assert obs[32] == pytest.approx(0.5) and obs[33] == pytest.approx(0.3)
    v2 = e.observe("vehicle_2")
    assert v2[34] == 1.0  # V2 is the obstacle vehicle of the announced lane
    assert e.observe("vehicle_1")[34] == 0.0


def test_long_random_rollouts_stay_in_spaces():
    for seed in range(6):
        e = raw_env(scenario="random", random_lanes=2 + seed % 4, random_vehicles=2 + 2 * seed, clip_actions=True, max_steps=150)
        e.reset(seed=seed)
        for i, a in enumerate(e.possible_agents):
            e.action_space(a).seed(100 * seed + i)
        for agent in e.agent_iter(max_iter=1200):
            obs, rew, term, trunc, info = e.last()
            assert e.observation_space(agent).contains(obs)
            assert np.isfinite(rew)
            e.step(None if term or trunc else e.action_space(agent).sample())


@pytest.mark.parametrize("action, match", [(np.array([0.0, 0.0]), "shape"), (np.array([np.nan, 0, 0, 0]), "finite"), (np.array([50.0, 0, 0, 0]), "lie in"), ("x", "shape")])
def test_bad_host_actions_name_the_agent(action, match):
    e = raw_env(scenario="case1")
    e.reset()
    with pytest.raises(ValueError, match=f"{HOST}.*{match}|{match}.*{HOST}|action of {HOST}"):
        e.step(action)


def test_clip_mode_flags_the_clipped_action():
    e = raw_env(scenario="case1", clip_actions=True)
    e.reset()
    e.step(np.array([50.0, 0.0, 0.0, 0.0], dtype=np.float32))
    assert e.committed.a_x == pytest.approx(e.game.host_accel_max)
    e.step(np.array([0.0], dtype=np.float32))
    e.step(np.array([0.0], dtype=np.float32))
    assert e.infos[HOST]["action_clipped"] is True


def test_discrete_follower_actions():
    e = raw_env(scenario="case1", follower_actions="discrete")
    e.reset()
    e.step(np.zeros(4, dtype=np.float32))
    with pytest.raises(ValueError, match="vehicle_1"):
        e.step(999)
    e.step(0)
    assert e.infos.get("vehicle_1") is not None


def test_step_before_reset_and_dead_agent_errors():
    e = raw_env(scenario="case1")
    with pytest.raises(RuntimeError, match="reset"):
        e.step(np.zeros(4))
    e = raw_env(scenario="case1", max_steps=1)
    e.reset()
    for _ in range(3):
        e.step(e.action_space(e.agent_selection).sample() * 0)
    assert all(e.truncations.values())
    with pytest.raises(ValueError, match="done"):
        e.step(np.zeros(4, dtype=np.float32))


def test_bad_constructor_arguments():
    with pytest.raises(ValueError, match="render_mode"):
        raw_env(render_mode="vr")
    with pytest.raises(ValueError, match="follower_actions"):
        raw_env(follower_actions="fuzzy")
    with pytest.raises(ValueError, match="scenario"):
        raw_env(scenario="case9")
    with pytest.raises(ValueError, match="V9"):
        raw_env(scenario="case1", styles={"V9": "normal"})


def test_rgb_array_render():
    e = raw_env(scenario="case3", render_mode="rgb_array")
    e.reset()
    frame = e.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert (frame == np.array([40, 110, 230], dtype=np.uint8)).all(axis=-1).any()  # the host is drawn


@pytest.mark.parametrize("observation", ["kinematics", {"type": "kinematics", "vehicles_count": 4, "absolute": True}, "occupancy_grid"])
def test_observe_is_the_observer_build_of_that_agent_at_every_turn(observation):
    # followers' observations come from one build_all per cycle in scenes of 4+ vehicles: each must
    # still be exactly the agent's own build() under the commitment it sees, and a copy it may modify
    env = raw_env(scenario="random", random_vehicles=12, observation=observation, max_steps=30)
    env.reset(seed=5)
    checked = 0
    for agent in env.agent_iter():
        obs, _, terminated, truncated, _ = env.last()
        c = env.committed
        expected = env.observer.build(env.world, env.index_of(agent), c.intention, c.a_x, c.a_y, env.game)
        np.testing.assert_array_equal(obs, expected)
        obs[:] = 123.0  # the caller's copy: the next observe is unaffected
        np.testing.assert_array_equal(env.observe(agent), expected)
        checked += 1
        if terminated or truncated:
            env.step(None)
        elif agent == HOST:
            env.step(np.array([0.0, 0.0, float(env.steps % 7 == 2), 0.0], dtype=np.float32))
        else:
            env.step(env.action_space(agent).sample())
    assert checked > 100


def test_an_observer_object_with_only_build_works_in_scenes_of_many_vehicles():
    # make_observer accepts any object with build, space_low, space_high and slices; the followers'
    # batched observations must not need a build_all method (found by a review of the batching)
    from stackelberg_env.observations import make_observer

    class OnlyBuild:
        def __init__(self):
            inner = make_observer("kinematics")
            self.build, self.space_low, self.space_high, self.slices = inner.build, inner.space_low, inner.space_high, inner.slices

    env = raw_env(scenario="random", random_vehicles=6, observation=OnlyBuild(), max_steps=5)
    env.reset(seed=0)
    turns = 0
    for agent in env.agent_iter():
        obs, _, terminated, truncated, _ = env.last()
        c = env.committed
        np.testing.assert_array_equal(obs, env.observer.build(env.world, env.index_of(agent), c.intention, c.a_x, c.a_y, env.game))
        env.step(None if terminated or truncated else (np.zeros(4, dtype=np.float32) if agent == HOST else np.zeros(1, dtype=np.float32)))
        turns += 1
    assert turns >= 6 * 5


def test_swapping_the_observer_mid_cycle_is_seen_at_the_next_observe():
    from stackelberg_env.observations import make_observer

    env = raw_env(scenario="random", random_vehicles=6, max_steps=5)
    env.reset(seed=1)
    env.step(np.zeros(4, dtype=np.float32))  # the host commits; the followers' turn begins
    first = env.agent_selection
    assert env.observe(first).shape == (38,)
    env.observer = make_observer({"type": "kinematics", "vehicles_count": 3})
    c = env.committed
    np.testing.assert_array_equal(env.observe(first), env.observer.build(env.world, env.index_of(first), c.intention, c.a_x, c.a_y, env.game))


def test_action_checks_at_and_beyond_the_bounds_are_as_before():
    from gymnasium import spaces

    from stackelberg_env.envs.actions import check_action

    box = spaces.Box(low=np.array([0.0, -1.0]), high=np.array([1.0, np.inf]), dtype=np.float64)
    with pytest.raises(ValueError, match="finite"):
        check_action(box, np.array([0.5, np.inf]), "v", clip=False)
    out, clipped = check_action(box, np.array([-0.0, 0.0]), "v", clip=False)
    assert not clipped and not np.signbit(out[0])  # on the bound 0: the bound itself, as np.clip gives
    out, clipped = check_action(box, np.array([1.0, 3.0]), "v", clip=False)
    assert out.tolist() == [1.0, 3.0] and not clipped
