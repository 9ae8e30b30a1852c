"""The vector env's contract: shapes and the agent mask, learned followers' actions (equal to the
AEC env stepped with them), bad input refused naming the field, unsupported scenes refused."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from stackelberg_env.scenarios import Scenario, get_scenario
from stackelberg_env.vector import vector_env

from tests.vector.reference import compare, play, record_vector


def test_shapes_and_mask_of_scenes_of_varying_size():
    env = vector_env(6, "random", host_model="scripted", random_vehicles=(3, 8))
    obs, info = env.reset(seed=4)
    mask = info["agent_mask"]
    assert obs.shape == (6, 8, 38) and obs.dtype == np.float32 and mask.shape == (6, 8)
    assert mask.sum(axis=1).tolist() == [env.world(k).n for k in range(6)]
    assert not obs[~mask].any() and env.observation_space.contains(obs[mask][0])
    obs, reward, terminated, truncated, info = env.step()
    assert reward.shape == terminated.shape == truncated.shape == (6, 8)
    assert not reward[~info["acted"]].any() and not terminated[~info["acted"]].any()
    assert env.memory_per_scene() > 0


def _value(cycle, agent):
    """A deterministic acceleration for agent at cycle, inside the follower box [-4, 3]."""
    i = int(agent.split("_")[1])
    return float(np.float32(3.0 * np.sin(0.7 * cycle + i) - 0.5))


@pytest.mark.parametrize("layout", ["continuous", "discrete"])
def test_learned_followers_equal_the_aec_env_stepped_with_the_same_actions(layout):
    k_n, cycles = 3, 30
    kw = dict(random_vehicles=7, follower_actions=layout)
    env = vector_env(k_n, "random", host_model="scripted", learned=["V1", "vehicle_3"], **kw)
    grid = env.game.follower_grid()
    learned = {"vehicle_1", "vehicle_3"}

    def encode(cycle, agent):
        a = _value(cycle, agent)
        return int(np.argmin(np.abs(grid - a))) if layout == "discrete" else np.array([a], dtype=np.float32)

    def vec_actions(step, obs, info):
        shape = (k_n, env.n_agents) if layout == "discrete" else (k_n, env.n_agents, 1)
        out = np.zeros(shape, dtype=np.int64 if layout == "discrete" else np.float32)
        for c, agent in enumerate(env.possible_agents):
            if agent in learned:
                out[:, c] = encode(step, agent)
        return out

    got = record_vector(env, 2, cycles, actions=vec_actions)
    for k in range(k_n):
        driver_env = {}

        def ref_actions(cycle, agent, k=k):
            if agent in learned:
                return encode(cycle, agent)
            return driver_env["driver"].action(agent)

        ref = _play_mixed(2 + k, cycles, ref_actions, driver_env, **kw)
        assert compare(got[k][:1], ref, f"scene {k}") > 0


def _play_mixed(seed, cycles, actions, holder, **kw):
    """:func:`play` with some followers learned: the others by the built-in driver of the same env."""
    import tests.vector.reference as reference
    from stackelberg_env.envs.driving import FollowerDriver

    original = reference.FollowerDriver

    class Capture(FollowerDriver):
        def __init__(self, env, plugged=None):
            super().__init__(env, plugged)
            holder["driver"] = self

    reference.FollowerDriver = Capture
    try:
        return reference.play("random", seed, cycles, actions=actions, **kw)
    finally:
        reference.FollowerDriver = original


def test_bad_actions_are_refused_naming_the_agent_and_scene():
    env = vector_env(2, "random", host_model="scripted", learned="all", random_vehicles=4)
    env.reset(seed=0)
    good = np.zeros((2, 4, 1))
    with pytest.raises(ValueError, match="need actions"):
        env.step(None)
    bad = good.copy()
    bad[1, 2, 0] = np.nan
    with pytest.raises(ValueError, match=r"vehicle_2 of scene 1 must be finite"):
        env.step(bad)
    bad[1, 2, 0] = 9.0
    with pytest.raises(ValueError, match=r"vehicle_2 of scene 1 must lie in \[\[-4.0\], \[3.0\]\].*clip_actions"):
        env.step(bad)
    with pytest.raises(ValueError, match=r"shape \(2, 4, 1\)"):
        env.step(np.zeros((2, 4)))
    bad[0, 0, 0] = np.nan  # the host's column is never read (the host is played by its model)
    clipping = vector_env(2, "random", host_model="scripted", learned="all", random_vehicles=4, clip_actions=True)
    clipping.reset(seed=0)
    _, _, _, _, info = clipping.step(bad)
    assert info["action_clipped"][1, 2] and info["a_x"][1, 2] == 3.0 and info["action_clipped"].sum() == 1


def test_bad_keywords_are_refused():
    with pytest.raises(ValueError, match="num_envs"):
        vector_env(0)
    with pytest.raises(ValueError, match="num_envs = 3 scenes, got 2"):
        vector_env(3, ["case1", "case2"])
    with pytest.raises(ValueError, match="follower_model.*not supported"):
        vector_env(2, "case1", follower_model="idm")
    with pytest.raises(ValueError, match="discrete_lane.*not supported"):
        vector_env(2, "case1", follower_actions="discrete_lane")
    with pytest.raises(ValueError, match=r"unknown host_options \['speed'\]"):
        vector_env(2, "case1", host_model="scripted", host_options={"speed": 1})
    with pytest.raises(ValueError, match="learned: no follower 'V9'"):
        vector_env(2, "case1", learned=["V9"])
    with pytest.raises(RuntimeError, match="reset"):
        vector_env(1, "case1", host_model="scripted").step()


@dataclasses.dataclass(frozen=True)
class CurvedScenario(Scenario):
    curvature: float = 0.0  # what a future road geometry might add


def test_unsupported_scene_fields_are_refused_naming_them():
    base = get_scenario("case1")
    same = CurvedScenario(**{f.name: getattr(base, f.name) for f in dataclasses.fields(base)})
    vector_env(1, [same], host_model="scripted").reset(seed=0)  # a default extra field is fine
    curved = dataclasses.replace(same, curvature=0.01)
    with pytest.raises(ValueError, match=r"Scenario field\(s\) \['curvature'\]"):
        vector_env(1, [curved], host_model="scripted")
    # the real fields the vector env does not simulate yet: a road that is not straight, a second host
    for road_scene in ("merge", "lane_drop"):
        with pytest.raises(ValueError, match=r"Scenario field\(s\) \['road'\]"):
            vector_env(1, road_scene, host_model="scripted")
    with pytest.raises(ValueError, match=r"Scenario field\(s\) \['road'\]"):
        vector_env(1, "case1", host_model="scripted", road={"curvature": 1 / 500})
    hv = dataclasses.replace(base.vehicles[0], host=True)
    v1 = dataclasses.replace(base.vehicles[1], host=True, style="normal", reactive=True)
    two_hosts = dataclasses.replace(base, vehicles=(hv, v1) + base.vehicles[2:])
    assert two_hosts.n_hosts == 2
    with pytest.raises(ValueError, match=r"vehicle '(HV|V1)' sets VehicleSpec field\(s\) \['host'\]"):
        vector_env(1, [two_hosts], host_model="scripted")


def test_scene_list_equals_single_env_per_scene():
    scenes = ["case1", "case3"]
    env = vector_env(2, scenes, host_model="scripted", styles={"V2": "aggressive"})
    got = record_vector(env, 0, 20)
    for k, name in enumerate(scenes):
        compare(got[k], play(name, k, 20, styles={"V2": "aggressive"}), name)


def _brake_policy(obs):
    """A policy of the observation, row by row: brake harder the faster the vehicle (obs[..., 0])."""
    obs = np.asarray(obs, dtype=np.float32)
    return np.clip(1.0 - 0.2 * obs[..., :1], -4.0, 3.0).astype(np.float32)


def test_follower_policies_are_called_once_per_step_with_every_scene():
    calls = []

    def policy(obs):
        calls.append(obs.shape)
        return _brake_policy(obs)

    k_n = 3
    env = vector_env(k_n, "random", host_model="scripted", random_vehicles=6, follower_policies={"V2": policy})
    got = record_vector(env, 8, 25)
    assert calls and all(c == (k_n, 38) for c in calls) and len(calls) == 25
    for k in range(k_n):
        compare(got[k][:1], play("random", 8 + k, 25, random_vehicles=6, plugged={"vehicle_2": _brake_policy}), f"scene {k}")
    with pytest.raises(ValueError, match="learned or has a policy"):
        vector_env(2, "random", learned=["V2"], follower_policies={"V2": policy})
