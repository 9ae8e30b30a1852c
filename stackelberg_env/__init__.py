"""stackelberg-highway: the PettingZoo environment of the paper's lane-change game.

Entry points: :func:`env` / :class:`raw_env` (AEC environment),
:class:`StackelbergWrapper` (host played by the built-in planner),
:func:`run_episode` (a whole closed-loop episode with built-in or plugged-in
policies), :mod:`stackelberg_env.scenarios` (Cases 1-3, random scenes, TOML).
"""

from .env import HOST, env, raw_env
from .episode import Trajectory, run_episode
from .gym_view import FollowerEnv
from .metrics import lane_changes, min_gap_and_ttc, summarize
from .plugins import SB3Policy, load_policy
from .policies import HostCommand, StackelbergPlanner, StyleFollowerPolicy, StyleResponseModel
from .scenarios import Scenario, VehicleSpec, get_scenario, random_scenario
from .wrapper import StackelbergWrapper

__all__ = [
    "HOST",
    "env",
    "raw_env",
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
