"""The environment's options in one object: :class:`EnvConfig`, and the checks of single options.

As highway-env's ``default_config()``, every option of :class:`~stackelberg_env.envs.aec.raw_env`
has its default here; unlike highway-env's dict, the config is a frozen dataclass whose options are
checked once, when it is made (:meth:`EnvConfig.replace` makes a checked copy). What needs the
scene is checked when the env is built from it: the scenario name or file, the styles' vehicle
names, the follower models' vehicle names, the observation type and the sampling time.
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

import numpy as np

from planners.checks import flag
from planners.mpc import MPCConfig
from planners.params import GameConfig
from planners.road import RoadGeometry

from stackelberg_env.envs.render import RenderOptions
from stackelberg_env.envs.spaces import FOLLOWER_ACTION_KINDS
from stackelberg_env.scenarios import Scenario
from stackelberg_env.scenarios.random import LANES_RANGE, RANDOM_ROADS, VEHICLES_RANGE

__all__ = ["EnvConfig", "check_number", "check_flag", "check_random_size", "RENDER_MODES"]

RENDER_MODES = ("human", "rgb_array")


def check_number(name: str, value: object, allowed: str, ok: "Callable[[float], bool]") -> float:
    """``value`` of keyword ``name`` as a float: a real number (bools refused: True is not 1.0),
    finite, with ``ok(value)``; else a ValueError naming ``name`` and ``allowed``."""
    real = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))
    if not (real and math.isfinite(value) and ok(float(value))):
        raise ValueError(f"{name} must be {allowed}, got {value!r}")
    return float(value)


def check_flag(name: str, value: object) -> bool:
    """``value`` of a yes/no keyword: True or False (numpy bools too); ``clip_actions="no"`` or 0 is
    refused rather than read by its truth value (:func:`planners.checks.flag`)."""
    return flag("", name, value)


def check_random_size(name: str, value: object, allowed: tuple[int, int]) -> None:
    """``random_lanes`` / ``random_vehicles``: an int in ``allowed`` (inclusive), or an inclusive
    range (lo, hi) of such ints with lo <= hi; else a ValueError naming the keyword and the range."""
    is_int = lambda v: isinstance(v, int) and not isinstance(v, bool)  # noqa: E731
    inside = lambda v: is_int(v) and allowed[0] <= v <= allowed[1]  # noqa: E731
    if is_int(value):
        ok = inside(value)
    else:
        ok = isinstance(value, (tuple, list)) and len(value) == 2 and all(map(inside, value)) and value[0] <= value[1]
    if not ok:
        raise ValueError(
            f"{name} must be an int in [{allowed[0]}, {allowed[1]}] or an inclusive range (lo, hi) of such ints "
            f"with lo <= hi, got {value!r}"
        )


def _check_choice(name: str, value: object, allowed: "tuple[Any, ...]") -> None:
    if value not in allowed:
        raise ValueError(f"{name} must be one of {list(allowed)}, got {value!r}")


@dataclass(frozen=True)
class EnvConfig:
    """Every option of the environment, with its default (``raw_env.default_config()``).

    scenario : "case1" (default) | "case2" | "case3" | "random" | path to a TOML file | Scenario;
        "random" draws a new scene from every reset's seed (``random_lanes`` lanes,
        ``random_vehicles`` vehicles, host included)
    styles : {paper vehicle name: style}, e.g. ``{"V2": "aggressive"}`` (None: the scenario's)
    render_mode : None (default), "rgb_array" or "human"
    render_options : how frames are drawn, a mapping of
        :class:`~stackelberg_env.envs.render.RenderOptions` fields (width [px], span_m [m],
        behind_fraction, margin_m [m], hud, labels, plan, field, scale_bar, colour_by) or a
        RenderOptions; unknown keys are refused; kept as a RenderOptions
    follower_actions : "continuous" (default, Box(1,) a_x), "discrete" (an index into Phi^2), or a
        layout with a lane command: "discrete_lane" (Phi^2 x {left, keep, right}) or
        "continuous_lane" (Box(2,) [a_x, lane]); see :func:`~stackelberg_env.envs.spaces.follower_action_space`
    follower_lane_changes : False (default: every follower keeps its lane, as the paper assumes);
        True: the built-in follower models choose lanes (:mod:`stackelberg_env.agents.followers.lanes`),
        for every follower in a layout without a lane command, for the built-in ones in a layout with it
    clip_actions : False (default): an out-of-bounds action raises; True: it is clipped
    max_steps : truncation step limit, a positive int, or None (default: the scenario's duration / dt)
    game_config, mpc_config : planner parameters; the action spaces' bounds come from them (None:
        the calibrated defaults); the scenario's dt must equal ``mpc_config.dt``
    random_lanes, random_vehicles : size of the "random" scenes, an int or an inclusive range
        (lo, hi): lanes in [2, 5] (default 3), vehicles in [2, 100] (default 6)
    follower_model : built-in model of the followers not driven by an agent's actions: one name for
        all or {vehicle name: model} (:mod:`stackelberg_env.agents.followers`; None: "style")
    observation : "kinematics" (default, 38 floats), "occupancy_grid", a dict such as
        ``{"type": "kinematics", "vehicles_count": 6}``, a spec object or an observer
        (:mod:`stackelberg_env.observations`)
    road : the road, replacing the scenario's (a mapping of :func:`planners.road.road_from_spec`,
        e.g. ``{"curvature": 1/500}`` bends the whole road into an arc of radius 500 m, keeping the
        scenario's lanes that begin or end; None: the scenario's own); checked when the env is built
    random_road : the road of the "random" scenes: "straight" (default; every seed draws the scene
        it always drew), "curve", "lane_drop" or "any" (one of those three, drawn from the seed;
        :func:`~stackelberg_env.scenarios.random.random_road`)
    collision_cost : what a crash costs the vehicles in it (the host also for leaving the road),
        subtracted from their reward of that step: "bound" (default) = the bound of that agent's
        per-step cost (:func:`~stackelberg_env.sim.rewards.follower_cost_bound`, eq. 20; the host's
        :func:`~stackelberg_env.sim.rewards.host_cost_bound`, eq. 11) times the steps left to
        ``max_steps``, so a crash never pays; a number >= 0: that fixed cost; 0: the rewards are
        exactly minus eq. (11) / (20)
    random_hosts : number of hosts of the "random" scenes, an int >= 1 (default 1), at most the
        smallest ``random_vehicles`` (:func:`~stackelberg_env.scenarios.random.random_scenario`'s
        ``n_hosts``; agents ``host_0`` .. ``host_{k-1}``, :mod:`stackelberg_env.sim.hosts`)
    """

    scenario: "str | os.PathLike | Scenario" = "case1"
    styles: "Mapping[str, Any] | None" = None
    render_mode: str | None = None
    render_options: "Mapping[str, Any] | RenderOptions | None" = None
    follower_actions: str = "continuous"
    follower_lane_changes: bool = False
    clip_actions: bool = False
    max_steps: int | None = None
    game_config: GameConfig = field(default_factory=GameConfig)
    mpc_config: MPCConfig = field(default_factory=MPCConfig)
    random_lanes: "int | tuple[int, int]" = 3
    random_vehicles: "int | tuple[int, int]" = 6
    follower_model: "str | Mapping[str, str] | None" = None
    observation: Any = "kinematics"
    collision_cost: "str | float" = "bound"
    random_hosts: int = 1
    road: "Mapping[str, Any] | None" = None
    random_road: str = "straight"

    def __post_init__(self) -> None:
        if self.styles is not None and not isinstance(self.styles, Mapping):
            raise ValueError(f"styles must be a mapping {{vehicle name: style}} or None, got {type(self.styles).__name__}")
        if self.render_mode is not None:
            _check_choice("render_mode", self.render_mode, (None,) + RENDER_MODES)
        _check_choice("follower_actions", self.follower_actions, FOLLOWER_ACTION_KINDS)
        _check_choice("random_road", self.random_road, RANDOM_ROADS)
        if self.road is not None and not isinstance(self.road, (Mapping, RoadGeometry)):
            raise ValueError(f"road must be a mapping such as {{'curvature': 0.002}}, a RoadGeometry or None, got {self.road!r}")
        m = self.max_steps
        if m is not None and (isinstance(m, bool) or not isinstance(m, int) or m < 1):
            raise ValueError(f"max_steps must be a positive integer or None, got {m!r}")
        check_random_size("random_lanes", self.random_lanes, LANES_RANGE)
        check_random_size("random_vehicles", self.random_vehicles, VEHICLES_RANGE)
        fewest = self.random_vehicles if isinstance(self.random_vehicles, int) else min(self.random_vehicles)
        h = self.random_hosts
        if isinstance(h, bool) or not isinstance(h, int) or not 1 <= h <= fewest:
            raise ValueError(f"random_hosts must be an integer in [1, {fewest}] (the fewest random_vehicles), got {h!r}")
        if not (isinstance(self.collision_cost, str) and self.collision_cost == "bound"):
            check_number("collision_cost", self.collision_cost, '"bound" or a finite number >= 0', lambda x: x >= 0)
        self._set("clip_actions", check_flag("clip_actions", self.clip_actions))
        self._set("follower_lane_changes", check_flag("follower_lane_changes", self.follower_lane_changes))
        self._set("styles", None if not self.styles else dict(self.styles))
        self._set("render_options", RenderOptions.from_mapping(self.render_options))
        for name, cls in (("game_config", GameConfig), ("mpc_config", MPCConfig)):
            value = getattr(self, name)
            if value is None:
                self._set(name, cls())
            elif not isinstance(value, cls):
                raise ValueError(f"{name} must be a {cls.__name__} or None, got {type(value).__name__}")

    def _set(self, name: str, value: Any) -> None:
        object.__setattr__(self, name, value)  # normalizing a field of the frozen config, once

    def replace(self, **overrides: Any) -> "EnvConfig":
        """A checked copy with ``overrides``; an unknown option is a TypeError naming it and the known ones."""
        unknown = sorted(set(overrides) - set(self.option_names()))
        if unknown:
            raise TypeError(f"unknown environment option(s) {unknown}; the options are {list(self.option_names())}")
        return dataclasses.replace(self, **overrides)

    @classmethod
    def option_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(cls))
