"""raw_env takes one config object (highway-env's default_config), and still every keyword."""

import dataclasses

import pytest

from planners.mpc import MPCConfig
from planners.params import GameConfig
from stackelberg_env import raw_env
from stackelberg_env.envs.config import EnvConfig
from stackelberg_env.envs.render import RenderOptions


def test_default_config_is_what_an_env_without_options_uses():
    assert raw_env.default_config() == EnvConfig() == raw_env().config
    cfg = EnvConfig()
    assert (cfg.scenario, cfg.follower_actions, cfg.random_lanes, cfg.random_vehicles) == ("case1", "continuous", 3, 6)
    assert cfg.game_config == GameConfig() and cfg.mpc_config == MPCConfig() and cfg.render_options == RenderOptions()


def test_a_config_and_keywords_make_the_same_env():
    cfg = EnvConfig(scenario="case3", styles={"V2": "aggressive"}, max_steps=7, follower_actions="discrete")
    by_config, by_keywords = raw_env(cfg), raw_env(scenario="case3", styles={"V2": "aggressive"}, max_steps=7, follower_actions="discrete")
    assert by_config.config == by_keywords.config == cfg
    assert by_config.scenario == by_keywords.scenario and by_config.max_steps == 7
    assert by_config.action_space("vehicle_1") == by_keywords.action_space("vehicle_1")


def test_keywords_override_the_config_and_the_scenario_may_come_first():
    cfg = EnvConfig(scenario="case3", max_steps=7)
    e = raw_env(cfg, max_steps=3)
    assert e.config.max_steps == 3 and e.config.scenario == "case3" and cfg.max_steps == 7
    assert raw_env("case2").scenario.name == raw_env(scenario="case2").scenario.name
    with pytest.raises(TypeError, match="scenario twice"):
        raw_env("case2", scenario="case3")


def test_the_config_is_frozen_and_normalized():
    cfg = EnvConfig(styles={}, game_config=None, render_options={"width": 480})
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.max_steps = 3
    assert cfg.styles is None and cfg.game_config == GameConfig() and cfg.render_options == RenderOptions(width=480)
    assert cfg.replace(max_steps=4).max_steps == 4


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(render_mode="vr"), r"render_mode must be one of \[None, 'human', 'rgb_array'\]"),
        (dict(follower_actions="fuzzy"), r"follower_actions must be one of \['continuous', 'discrete', 'discrete_lane', 'continuous_lane'\]"),
        (dict(clip_actions=1), "clip_actions must be True or False"),
        (dict(max_steps=0), "max_steps must be a positive integer or None"),
        (dict(random_lanes=9), r"random_lanes must be an int in \[2, 5\]"),
        (dict(random_vehicles=(6, 3)), r"random_vehicles must be an int in \[2, 100\]"),
        (dict(game_config=MPCConfig()), "game_config must be a GameConfig or None, got MPCConfig"),
        (dict(mpc_config={"dt": 0.1}), "mpc_config must be a MPCConfig or None, got dict"),
        (dict(styles=["V2"]), "styles must be a mapping"),
        (dict(render_options={"colour": 1}), "render_options has unknown keys"),
    ],
)
def test_each_option_is_checked_once_in_the_config(kwargs, message):
    with pytest.raises(ValueError, match=message):
        EnvConfig(**kwargs)
    with pytest.raises(ValueError, match=message):
        raw_env(**kwargs)
    with pytest.raises(ValueError, match=message):
        EnvConfig().replace(**kwargs)


def test_an_unknown_option_is_a_type_error_naming_it_and_the_options():
    with pytest.raises(TypeError, match=r"unknown environment option\(s\) \['warp'\]; the options are \['scenario'"):
        raw_env(warp=1)
