"""observation= on raw_env / env / FollowerEnv: every layout passes api_test and check_env, and the
host's response model queries plugged-in policies with the layout they were trained on."""

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import api_test

import stackelberg_env as se
from stackelberg_env.agents.host import make_host
from stackelberg_env.agents.responses import PolicyResponseModel
from stackelberg_env.envs.aec import raw_env
from stackelberg_env.observations.default import build_observation
from stackelberg_env.envs.gym_follower import FollowerEnv
from stackelberg_env.observations import make_observer

GRID = {"type": "occupancy_grid", "cells": 8, "cell_length": 6.0, "channels": ["presence", "speed", "style", "host", "road"]}
SPECS = [
    "kinematics",
    {"type": "kinematics", "vehicles_count": 5, "features": ["presence", "x", "y", "vx", "vy", "heading", "lane", "style"], "normalize": True},
    {"type": "kinematics", "vehicles_count": 3, "features": ["presence", "x", "y", "vx", "length"], "absolute": True},
    "occupancy_grid",
    dict(GRID, normalize=True),
]
heterogeneous_spaces = pytest.mark.filterwarnings("ignore:Agents have different action space sizes:UserWarning")


@heterogeneous_spaces
@pytest.mark.parametrize("spec", SPECS, ids=str)
def test_raw_env_with_each_observation_passes_api_test(spec):
    api_test(se.env(scenario="random", random_lanes=3, random_vehicles=5, clip_actions=True, observation=spec), num_cycles=15)


@pytest.mark.filterwarnings("ignore:.*recommend using a symmetric and normalized space.*")
@pytest.mark.filterwarnings("ignore:.*Not able to test alternative render modes.*")
@pytest.mark.parametrize("spec", SPECS, ids=str)
def test_follower_env_with_each_observation_passes_check_env(spec):
    env = FollowerEnv("case1", "V2", max_steps=12, observation=spec)
    assert env.observation_space.shape == (make_observer(spec).size,)
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=1)
    assert env.observation_space.contains(obs)


def test_observe_uses_the_chosen_layout_and_keeps_the_default_bitwise():
    default, grid = raw_env(scenario="case1"), raw_env(scenario="case1", observation=GRID)
    for e in (default, grid):
        e.reset(seed=0)
    assert default.observation_space("vehicle_2").shape == (38,)
    assert grid.observation_space("vehicle_2").shape == (6 + 5 + 3 + 5 * 3 * 8,)
    c = default.committed
    expected = build_observation(default.world, 2, c.intention, c.a_x, c.a_y, default.game)
    assert default.observe("vehicle_2").tobytes() == expected.tobytes()
    o = grid.observe("vehicle_2")
    assert grid.observation_space("vehicle_2").contains(o)
    # case 1: V2 is behind the host in the left lane; the host shows up in V2's host channel
    presence, speed, style, host, road = grid.observer.grid_view(o)
    assert host.sum() == 1.0 and presence[host == 1.0] == 1.0


def test_invalid_observation_is_refused_by_the_env():
    with pytest.raises(ValueError, match=r"observation\['type'\] must be one of"):
        raw_env(scenario="case1", observation={"type": "pixels"})
    with pytest.raises(ValueError, match="cells must be an integer"):
        FollowerEnv("case1", "V2", observation={"type": "occupancy_grid", "cells": 0})


class GridOnlyPolicy:
    """Stands in for a network trained on grids: it refuses any other observation width and
    brakes when the host (the grid's host channel) is in its grid."""

    def __init__(self, observer):
        self.observer = observer
        self.batches = []

    def __call__(self, obs):
        obs = np.asarray(obs)
        if obs.shape[-1] != self.observer.size:
            raise ValueError(f"trained on observations of {self.observer.size} floats, got {obs.shape}")
        self.batches.append(obs.copy())
        host = self.observer.grid_view(obs)[..., self.observer.channels.index("host"), :, :]
        near = host.reshape(host.shape[:-2] + (-1,)).max(axis=-1)
        return np.where(near > 0, -2.0, 1.0).reshape(-1, 1)


def _host_step(env, model):
    planner = make_host("stackelberg", env.game, env.mpc_config, response_model=model)
    env.reset(seed=0)
    planner.reset()
    return planner.act(env.world)


def test_response_model_queries_a_grid_policy_with_grids():
    env = raw_env(scenario="case1", observation=GRID)
    policy = GridOnlyPolicy(env.observer)
    step = _host_step(env, PolicyResponseModel({"V2": policy}, observer=env.observer))
    grid = env.game.host_grid()
    assert policy.batches, "the host's game never asked V2's policy"
    for batch in policy.batches:
        assert batch.shape == (grid.size, env.observer.size)
        assert np.all(batch >= env.observer.space_low) and np.all(batch <= env.observer.space_high)
        commitment = env.observer.to_raw(batch)[:, env.observer.slices["commitment"]]
        np.testing.assert_allclose(commitment[:, 2], grid, atol=1e-6)  # one row per candidate a_x
        np.testing.assert_array_equal(commitment[:, 0], 1.0)  # case 1: the change is to the left
        np.testing.assert_array_equal(commitment[:, 4], 1.0)  # ... and V2 is its follower
    # the policy's answer (brake: the host is within its grid) is what the host anticipates
    assert step.decision.responses[-1] == pytest.approx(-2.0)


def test_without_the_envs_observer_a_grid_policy_gets_the_default_layout():
    """The negative control of the test above: the default counterfactual is 38 floats."""
    env = raw_env(scenario="case1", observation=GRID)
    with pytest.raises(ValueError, match="trained on observations of 134 floats"):
        _host_step(env, PolicyResponseModel({"V2": GridOnlyPolicy(env.observer)}))
