"""Host and follower model registries and their plumbing through the env, run_episode and the wrapper."""

import numpy as np
import pytest
from pettingzoo.test import api_test

import stackelberg_env as se
from planners.level_k import decide_level_k
from planners.nash import decide_nash
from stackelberg_env.agents.followers import resolve_follower_models
from stackelberg_env.agents.host import make_host
from stackelberg_env.agents.protocols import HostPolicy
from planners.mpc import MPCConfig
from planners.params import GameConfig


def test_registered_host_models_plug_their_decision_into_the_same_loop():
    g, m = GameConfig(), MPCConfig()
    assert make_host("nash", g, m).decision_model is decide_nash
    lk = make_host("level-k", g, m, k=3)
    assert lk.decision_model.func is decide_level_k and lk.decision_model.keywords == {"k": 3}
    assert isinstance(make_host("stackelberg", g, m), HostPolicy)
    with pytest.raises(ValueError, match="host_model must be one of"):
        make_host("telepathy", g, m)
    with pytest.raises(ValueError, match="k must be an integer >= 1"):
        make_host("level-k", g, m, k=0)


@pytest.mark.slow
@pytest.mark.parametrize("host_model", ["nash", "level-k"])
def test_other_host_models_run_the_cases(host_model):
    for case in ("case1", "case3"):
        tr = se.run_episode(case, host_model=host_model)
        assert len(tr.t) == tr.scenario.n_steps and not tr.collision and not tr.off_road


def test_a_host_model_object_is_used_as_is():
    host = make_host("nash", GameConfig(), MPCConfig())
    w = se.StackelbergWrapper(se.env(scenario="case1", host_model="nash"))
    assert w.planner.decision_model is decide_nash
    assert make_host(host, GameConfig(), MPCConfig()) is host


def test_follower_model_resolution():
    names = ["HV", "V1", "V2"]
    assert resolve_follower_models(None, names) == {"V1": "style", "V2": "style"}
    assert resolve_follower_models({"V2": "style"}, names) == {"V1": "style", "V2": "style"}
    with pytest.raises(ValueError, match="no follower 'V9'"):
        resolve_follower_models({"V9": "style"}, names)
    with pytest.raises(ValueError, match="follower_model must be one of"):
        resolve_follower_models("psychic", names)


@pytest.mark.filterwarnings("ignore:Agents have different action space sizes:UserWarning")
def test_random_scene_sizes_vary_with_a_fixed_layout():
    e = se.raw_env(scenario="random", random_lanes=(2, 4), random_vehicles=(3, 10), clip_actions=True, max_steps=20)
    assert len(e.possible_agents) == 10
    sizes, lanes = set(), set()
    for seed in range(12):
        e.reset(seed=seed)
        sizes.add(len(e.agents))
        lanes.add(e.scenario.n_lanes)
        assert e.agents == e.possible_agents[: len(e.scenario.vehicles)]
        assert e.observe(e.agents[-1]).shape == (38,)
    assert len(sizes) > 2 and lanes <= {2, 3, 4} and len(lanes) > 1
    api_test(e, num_cycles=15)
    with pytest.raises(ValueError, match="random_vehicles"):
        se.raw_env(scenario="random", random_vehicles=(5, 3))
