"""stackelberg-highway: the PettingZoo environment of the paper's lane-change game.

Entry points: :func:`env` / :class:`raw_env` (AEC environment; its options in one
:class:`EnvConfig`), :class:`StackelbergWrapper` (host played by the built-in planner; the host
model in a :class:`HostSpec`),
:func:`run_episode` (a whole closed-loop episode with built-in or plugged-in
policies), :mod:`stackelberg_env.scenarios` (Cases 1-3, random scenes, TOML), :func:`vector_env`
(K scenes per call, :mod:`stackelberg_env.vector`).

The names below are imported on first use (PEP 562), so that ``import stackelberg_env.cli`` does
not load gymnasium, PettingZoo and the planners before a command needs them (``reproduce`` starts
its figure workers first); ``from stackelberg_env import raw_env`` works as always. The Gymnasium
ids (``gymnasium.make("stackelberg_env/Follower-v0")``) are registered on import, without loading
Gymnasium (:mod:`stackelberg_env.registration`).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

# public name -> the module that defines it
_SOURCES = {
    "HOST": "stackelberg_env.envs.aec",
    "env": "stackelberg_env.envs.aec",
    "raw_env": "stackelberg_env.envs.aec",
    "EnvConfig": "stackelberg_env.envs.config",
    "HostSpec": "stackelberg_env.envs.host_spec",
    "parallel_env": "stackelberg_env.envs.parallel",
    "ParallelFollowerEnv": "stackelberg_env.envs.parallel",
    "StackelbergWrapper": "stackelberg_env.envs.host_wrapper",
    "run_episode": "stackelberg_env.rollout.episode",
    "Trajectory": "stackelberg_env.rollout.recorder",
    "Scenario": "stackelberg_env.scenarios",
    "VehicleSpec": "stackelberg_env.scenarios",
    "get_scenario": "stackelberg_env.scenarios",
    "random_scenario": "stackelberg_env.scenarios",
    "StackelbergPlanner": "stackelberg_env.agents.host.stackelberg",
    "DecisionPlanner": "stackelberg_env.agents.host.stackelberg",
    "StyleFollowerPolicy": "stackelberg_env.agents.followers.style",
    "StyleResponseModel": "stackelberg_env.agents.responses",
    "HostCommand": "stackelberg_env.sim.commands",
    "FollowerEnv": "stackelberg_env.envs.gym_follower",
    "SB3Policy": "stackelberg_env.integrations.sb3",
    "load_policy": "stackelberg_env.integrations.sb3",
    "lane_changes": "stackelberg_env.rollout.metrics",
    "min_gap_and_ttc": "stackelberg_env.rollout.metrics",
    "summarize": "stackelberg_env.rollout.metrics",
    "vector_env": "stackelberg_env.vector",
    "FollowerVectorEnv": "stackelberg_env.vector.gym",
}

__all__ = list(_SOURCES)

# gymnasium.make("stackelberg_env/Follower-v0"): registered now or as soon as Gymnasium loads
from stackelberg_env.registration import register_when_gymnasium_loads  # noqa: E402

register_when_gymnasium_loads()


def __getattr__(name: str) -> Any:
    """A public name (imported from its module once, then kept here) or a subpackage."""
    if name in _SOURCES:
        value = getattr(importlib.import_module(_SOURCES[name]), name)
    elif name.startswith("__"):
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    else:
        try:  # stackelberg_env.rollout etc. after a bare ``import stackelberg_env``, as before
            value = importlib.import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.{name}":
                raise
            raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


if TYPE_CHECKING:  # what type checkers and IDEs see
    from stackelberg_env.agents.followers.style import StyleFollowerPolicy
    from stackelberg_env.agents.host.stackelberg import DecisionPlanner, StackelbergPlanner
    from stackelberg_env.agents.responses import StyleResponseModel
    from stackelberg_env.envs.aec import HOST, env, raw_env
    from stackelberg_env.envs.config import EnvConfig
    from stackelberg_env.envs.host_spec import HostSpec
    from stackelberg_env.envs.gym_follower import FollowerEnv
    from stackelberg_env.envs.host_wrapper import StackelbergWrapper
    from stackelberg_env.envs.parallel import ParallelFollowerEnv, parallel_env
    from stackelberg_env.integrations.sb3 import SB3Policy, load_policy
    from stackelberg_env.rollout.episode import run_episode
    from stackelberg_env.rollout.metrics import lane_changes, min_gap_and_ttc, summarize
    from stackelberg_env.rollout.recorder import Trajectory
    from stackelberg_env.scenarios import Scenario, VehicleSpec, get_scenario, random_scenario
    from stackelberg_env.sim.commands import HostCommand
    from stackelberg_env.vector import vector_env
    from stackelberg_env.vector.gym import FollowerVectorEnv
