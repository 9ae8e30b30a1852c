"""Actions are validated before anything changes: the Parallel view's whole dict, the normalized
actions of the single-follower view, and steps before a reset."""

import math

import numpy as np
import pytest

from stackelberg_env import FollowerEnv, raw_env
from stackelberg_env.envs.aec import env as aec_env
from stackelberg_env.envs.parallel import parallel_env


def _cycle(env, actions):
    obs, rew, term, trunc, infos = env.step(actions)
    return obs, rew, term, trunc, infos


def _same_cycle(a, b):
    obs_a, rew_a, term_a, trunc_a, info_a = a
    obs_b, rew_b, term_b, trunc_b, info_b = b
    assert list(obs_a) == list(obs_b)
    for agent in obs_a:
        assert np.array_equal(obs_a[agent], obs_b[agent])
        assert info_a[agent]["a_x"] == info_b[agent]["a_x"]
    assert rew_a == rew_b and term_a == term_b and trunc_a == trunc_b


@pytest.mark.parametrize(
    "bad",
    [
        {"vehicle_1": [-3.0], "vehicle_2": [99.0]},  # the second is outside the box
        {"vehicle_1": [-3.0], "vehicle_2": [math.nan]},
        {"vehicle_1": [-3.0], "vehicle_2": [True]},
        {"vehicle_1": [-3.0], "vehicle_2": [-3.0], "vehicle_9": [0.0]},  # an unknown agent
        {"vehicle_1": [-3.0]},  # a live agent is missing
    ],
)
def test_a_refused_parallel_step_leaves_the_env_as_it_was(bad):
    env = parallel_env(scenario="case1")
    env.reset(seed=3)
    with pytest.raises(ValueError, match="vehicle_"):
        env.step({a: np.asarray(v, dtype=object if isinstance(v[0], bool) else np.float64) for a, v in bad.items()})
    valid = {a: np.array([0.5], dtype=np.float32) for a in env.agents}
    after_refusal = _cycle(env, valid)
    fresh = parallel_env(scenario="case1")
    fresh.reset(seed=3)
    _same_cycle(after_refusal, _cycle(fresh, valid))
    assert all(after_refusal[4][a]["a_x"] == pytest.approx(0.5) for a in valid)


def test_a_refused_parallel_step_names_the_agent_and_its_range():
    env = parallel_env(scenario="case1")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"vehicle_2 \(V2\).*must lie in"):
        env.step({"vehicle_1": np.array([-3.0], dtype=np.float32), "vehicle_2": np.array([99.0], dtype=np.float32)})


@pytest.mark.parametrize("bad", [[math.inf], [-math.inf], [math.nan], [True], [1 + 2j], [5.0], [-1.5], [[0.0]], [0.0, 0.0], "0.5", None])
def test_normalized_follower_actions_follow_the_action_rules(bad):
    env = FollowerEnv("case1", "V2", normalize_actions=True)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"\[-1, 1\]"):
        env.step(np.array(bad) if isinstance(bad, list) else bad)
    # the refused step changed nothing: a valid step still works and applies its action
    _, _, _, _, info = env.step(np.array([1.0], dtype=np.float32))
    assert info["a_x"] == pytest.approx(float(env._raw_space.high[0]))


def test_normalized_actions_are_clipped_only_when_asked():
    env = FollowerEnv("case1", "V2", normalize_actions=True, clip_actions=True)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([5.0]))
    assert info["a_x"] == pytest.approx(float(env._raw_space.high[0]))
    assert info["action_clipped"] is True
    _, _, _, _, info = env.step(np.array([0.0]))
    assert info["action_clipped"] is False
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([math.inf]))


def test_normalized_actions_map_onto_the_follower_box():
    env = FollowerEnv("case1", "V2", normalize_actions=True)
    env.reset(seed=0)
    lo, hi = float(env._raw_space.low[0]), float(env._raw_space.high[0])
    _, _, _, _, info = env.step(np.array([-1.0], dtype=np.float32))
    assert info["a_x"] == pytest.approx(lo)
    _, _, _, _, info = env.step(np.array([0.0]))
    assert info["a_x"] == pytest.approx(0.5 * (lo + hi))


def test_follower_env_step_before_reset_says_to_reset():
    env = FollowerEnv("case1", "V2")
    with pytest.raises(RuntimeError, match=r"call reset\(\) before step\(\)"):
        env.step(np.array([0.0], dtype=np.float32))


def test_parallel_and_raw_step_before_reset_say_to_reset():
    with pytest.raises(RuntimeError, match=r"call reset\(\) before step\(\)"):
        parallel_env(scenario="case1").step({"vehicle_1": np.zeros(1, dtype=np.float32)})
    with pytest.raises(RuntimeError, match=r"call reset\(\) before step\(\)"):
        raw_env(scenario="case1").step(np.zeros(4, dtype=np.float32))
    # PettingZoo's order-enforcing wrapper of env() has its own message
    with pytest.raises(Exception, match="reset"):
        aec_env(scenario="case1").step(np.zeros(4, dtype=np.float32))


def test_last_before_reset_says_to_reset():
    from stackelberg_env import StackelbergWrapper

    with pytest.raises(RuntimeError, match=r"call reset\(\) before last\(\)"):
        raw_env(scenario="case1").last()
    with pytest.raises(RuntimeError, match=r"call reset\(\) before last\(\)"):
        StackelbergWrapper(raw_env(scenario="case1")).last()
