"""Keyword arguments of the environments: numbers are real numbers (a bool is not 1.0), flags are
bools, the trained follower has no other policy, and random scene sizes name their own range."""

import math
import re

import numpy as np
import pytest

from stackelberg_env import FollowerEnv, raw_env
from stackelberg_env.envs.aec import env as aec_env
from stackelberg_env.envs.parallel import parallel_env


@pytest.mark.parametrize("bad", [True, False, np.bool_(True), 0, -1.0, math.inf, math.nan, "1", None])
def test_reward_scale_must_be_a_positive_finite_number(bad):
    with pytest.raises(ValueError, match=r"reward_scale must be a finite number > 0"):
        FollowerEnv("case1", "V2", reward_scale=bad)


@pytest.mark.parametrize("bad", [False, True, np.bool_(False), 0.5, -math.inf, math.nan, "0"])
def test_collision_penalty_must_be_a_finite_number_at_most_zero(bad):
    with pytest.raises(ValueError, match=r"collision_penalty must be a finite number <= 0"):
        FollowerEnv("case1", "V2", collision_penalty=bad)


def test_numeric_keywords_take_numpy_numbers():
    env = FollowerEnv("case1", "V2", reward_scale=np.float32(0.5), collision_penalty=np.int64(-3))
    assert env.reward_scale == 0.5 and env.collision_penalty == -3.0


@pytest.mark.parametrize("bad", [1, 0, "yes", None, 1.0])
@pytest.mark.parametrize(
    "make",
    [lambda **kw: raw_env(scenario="case1", **kw), lambda **kw: aec_env(scenario="case1", **kw),
     lambda **kw: parallel_env(scenario="case1", **kw), lambda **kw: FollowerEnv("case1", "V2", **kw)],
    ids=["raw_env", "env", "parallel_env", "FollowerEnv"],
)
def test_clip_actions_must_be_a_bool(make, bad):
    with pytest.raises(ValueError, match=r"clip_actions must be True or False"):
        make(clip_actions=bad)


@pytest.mark.parametrize("bad", [1, "no", None])
def test_normalize_actions_must_be_a_bool(bad):
    with pytest.raises(ValueError, match=r"normalize_actions must be True or False"):
        FollowerEnv("case1", "V2", normalize_actions=bad)


@pytest.mark.parametrize("key", [True, 1.0, np.bool_(True)])
def test_max_steps_refuses_bools_and_floats(key):
    with pytest.raises(ValueError, match="max_steps must be a positive integer"):
        FollowerEnv("case1", "V2", max_steps=key)


@pytest.mark.parametrize("key", ["V2", "vehicle_2"])
def test_a_policy_for_the_trained_vehicle_is_refused(key):
    with pytest.raises(ValueError, match=r"other_policies: .*'V2' \(vehicle_2\) is the trained vehicle"):
        FollowerEnv("case1", "V2", other_policies={key: lambda obs: np.zeros(1, dtype=np.float32)})


def test_policies_for_the_other_followers_are_still_used():
    calls = []

    def brake(obs):
        calls.append(1)
        return np.array([-2.0], dtype=np.float32)

    env = FollowerEnv("case1", "V2", other_policies={"V1": brake})
    env.reset(seed=0)
    env.step(np.zeros(1, dtype=np.float32))
    assert calls and env._raw.applied_a_x["vehicle_1"] == pytest.approx(-2.0)


@pytest.mark.parametrize(
    "kwargs, name, allowed",
    [
        (dict(random_vehicles=(1, 10)), "random_vehicles", "[2, 100]"),
        (dict(random_vehicles=(3, 101)), "random_vehicles", "[2, 100]"),
        (dict(random_vehicles=1), "random_vehicles", "[2, 100]"),
        (dict(random_vehicles=(True, 5)), "random_vehicles", "[2, 100]"),
        (dict(random_vehicles=(6, 3)), "random_vehicles", "[2, 100]"),
        (dict(random_lanes=(1, 3)), "random_lanes", "[2, 5]"),
        (dict(random_lanes=6), "random_lanes", "[2, 5]"),
    ],
)
def test_random_scene_sizes_name_their_keyword_and_range(kwargs, name, allowed):
    with pytest.raises(ValueError, match="^" + re.escape(f"{name} must be an int in {allowed}")) as exc:
        FollowerEnv("random", "V1", **kwargs)
    assert "follower" not in str(exc.value)
    with pytest.raises(ValueError, match=name):
        raw_env(scenario="random", **kwargs)


def test_the_follower_must_still_exist_in_the_smallest_scene():
    with pytest.raises(ValueError, match=r"follower must exist in every scene: with random_vehicles=\(3, 10\) it is one of \['V1', 'V2'\]"):
        FollowerEnv("random", "V5", random_vehicles=(3, 10))
    FollowerEnv("random", "V2", random_vehicles=(3, 10))  # V2 exists in every scene
