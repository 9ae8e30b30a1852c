"""Every keyword of the public constructors and every config field is documented; unknown ones are rejected."""

import dataclasses
import inspect

import pytest

from planners.mpc import MPCConfig, MPCPlanner, PlanningProblem
from planners.params import CostParams, GameConfig
from planners.potential_field import RoadField
from stackelberg_env import StackelbergPlanner, StackelbergWrapper, raw_env, run_episode
from stackelberg_env.envs.config import EnvConfig
from stackelberg_env.envs.gym_follower import FollowerEnv
from stackelberg_env.envs.host_spec import HostSpec
from stackelberg_env.scenarios import Scenario, VehicleSpec
from styles import FieldShape

CALLABLES = [raw_env, run_episode, FollowerEnv, StackelbergWrapper, StackelbergPlanner, MPCPlanner]
DATACLASSES = [EnvConfig, HostSpec, GameConfig, CostParams, MPCConfig, PlanningProblem, RoadField, Scenario, VehicleSpec, FieldShape]


@pytest.mark.parametrize("obj", CALLABLES, ids=lambda o: o.__name__)
def test_keywords_are_documented(obj):
    doc = inspect.getdoc(obj) or ""
    target = obj.__init__ if inspect.isclass(obj) else obj
    params = [p for p in inspect.signature(target).parameters if p not in ("self", "kwargs", "env_kwargs")]
    missing = [p for p in params if p not in doc and p not in (inspect.getdoc(target) or "")]
    assert not missing, f"{obj.__name__}: undocumented {missing}"


@pytest.mark.parametrize("cls", DATACLASSES, ids=lambda c: c.__name__)
def test_config_fields_are_documented(cls):
    doc = inspect.getdoc(cls) or ""
    missing = [f.name for f in dataclasses.fields(cls) if f.name not in doc]
    assert not missing, f"{cls.__name__}: undocumented fields {missing}"


@pytest.mark.parametrize("factory", [lambda: raw_env(warp_drive=True), lambda: GameConfig(warp=1), lambda: MPCConfig(warp=1)])
def test_unknown_keywords_are_rejected(factory):
    with pytest.raises(TypeError, match="warp"):
        factory()


def test_info_keys_are_the_documented_ones():
    """Every key the env writes into ``infos`` is named in the env's docstring, and the wrapper's too."""
    import re

    import numpy as np

    import stackelberg_env.envs.aec as aec
    from stackelberg_env import StackelbergWrapper, env

    section = aec.__doc__.split("\nInfos\n-----\n")[1].split("\nVersion history\n")[0]  # the env card's Infos section
    documented = set(re.findall(r"``(\w+)``", section))
    assert "engaged" in documented and "host_model" not in documented
    e = raw_env(scenario="case3")
    e.reset(seed=0)
    seen = set()
    for agent in e.agent_iter(max_iter=40):
        obs, rew, term, trunc, info = e.last()
        seen |= set(info)
        e.step(None if term or trunc else e.action_space(agent).sample() * 0)
    assert {"engaged", "off_road", "a_y"} <= seen
    assert seen <= documented, f"undocumented info keys {sorted(seen - documented)}"
    w = StackelbergWrapper(env(scenario="case1"))
    w.reset(seed=0)
    assert set(w.last()[4]) - seen <= documented
