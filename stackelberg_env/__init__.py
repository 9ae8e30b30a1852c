"""stackelberg-highway: the PettingZoo environment of the paper's lane-change game.

Entry points: :func:`env` / :class:`raw_env` (AEC environment),
:class:`StackelbergWrapper` (host played by the built-in planner),
:func:`run_episode` (a whole closed-loop episode with built-in or plugged-in
policies), :mod:`stackelberg_env.scenarios` (Cases 1-3, random scenes, TOML).
"""

from stackelberg_env.envs.aec import HOST, env, raw_env
from stackelberg_env.envs.parallel import ParallelFollowerEnv, parallel_env
from stackelberg_env.rollout.recorder import Trajectory
from stackelberg_env.rollout.episode import run_episode
from stackelberg_env.envs.gym_follower import FollowerEnv
from stackelberg_env.rollout.metrics import lane_changes, min_gap_and_ttc, summarize
from stackelberg_env.integrations.sb3 import SB3Policy, load_policy
from stackelberg_env.sim.commands import HostCommand
from stackelberg_env.agents.host.stackelberg import StackelbergPlanner
from stackelberg_env.agents.followers.style import StyleFollowerPolicy
from stackelberg_env.agents.responses import StyleResponseModel
from stackelberg_env.scenarios import Scenario, VehicleSpec, get_scenario, random_scenario
from stackelberg_env.envs.host_wrapper import StackelbergWrapper

__all__ = [
    "HOST",
    "env",
    "raw_env",
    "parallel_env",
    "ParallelFollowerEnv",
    "StackelbergWrapper",
    "run_episode",
    "Trajectory",
    "Scenario",
    "VehicleSpec",
    "get_scenario",
    "random_scenario",
    "StackelbergPlanner",
    "StyleFollowerPolicy",
    "StyleResponseModel",
    "HostCommand",
    "FollowerEnv",
    "SB3Policy",
    "load_policy",
    "lane_changes",
    "min_gap_and_ttc",
    "summarize",
]
