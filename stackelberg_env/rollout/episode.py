"""Run a whole closed-loop episode: :func:`run_episode`.

It plays the host with the built-in Stackelberg planner and every follower with its built-in
style policy, unless a policy is plugged in for it (``follower_policies={"V2": my_policy}``): a
callable ``observation -> action`` or an object with an ``act(observation)`` method, where the
action is in that agent's action space. The :class:`~stackelberg_env.rollout.recorder.Recorder`
writes the :class:`~stackelberg_env.rollout.recorder.Trajectory` from the world.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Mapping

from planners.mpc import MPCConfig
from planners.params import GameConfig
from styles import DrivingStyle

from stackelberg_env.agents.host.stackelberg import HostStep
from stackelberg_env.agents.responses import PolicyResponseModel
from stackelberg_env.envs.aec import raw_env
from stackelberg_env.envs.cycle import CycleLoop
from stackelberg_env.envs.driving import FollowerDriver, resolve_followers
from stackelberg_env.envs.host_spec import HostSpec
from stackelberg_env.envs.hosts import host_team
from stackelberg_env.rollout.recorder import Recorder, Trajectory
from stackelberg_env.scenarios import Scenario

__all__ = ["run_episode", "play_episode", "host_for"]


def run_episode(
    scenario: "str | Path | Scenario",
    styles: Mapping[str, "str | DrivingStyle"] | None = None,
    follower_policies: Mapping[str, Any] | None = None,
    seed: int = 0,
    game_config: GameConfig | None = None,
    mpc_config: MPCConfig | None = None,
    max_steps: int | None = None,
    follower_actions: str = "continuous",
    anticipate: bool = True,
    host_model: Any = "stackelberg",
    host_options: Mapping[str, Any] | None = None,
    follower_model: "str | Mapping[str, str] | None" = None,
    infer_styles: bool = False,
    inference: Any = None,
    observation: Any = "kinematics",
    follower_lane_changes: bool = False,
    road: "Mapping[str, Any] | None" = None,
) -> Trajectory:
    """Run one episode with built-in policies (or plugged-in followers) and return its :class:`Trajectory`.

    Parameters
    ----------
    scenario : "case1" | "case2" | "case3" | "random" | TOML path | Scenario
    styles : {paper vehicle name: style}, e.g. ``{"V2": "aggressive"}`` (not the host: its weights
        are ``GameConfig.host_weights``)
    follower_policies : {name: policy}; keys are paper names ("V2") or agent names ("vehicle_2")
    seed : reset seed (chooses the scene for "random")
    game_config, mpc_config : planner parameters (defaults: the calibrated ones); the scenario's
        dt must equal ``mpc_config.dt``
    max_steps : step limit (default: the scenario's duration)
    follower_actions : "continuous", "discrete", "discrete_lane" or "continuous_lane" (what
        plugged-in policies output; :func:`~stackelberg_env.envs.spaces.follower_action_space`)
    anticipate : see below
    host_model, host_options : the host's decision model and its options (see
        :mod:`stackelberg_env.agents.host`); default the paper's Stackelberg leader
    follower_model : built-in model of the followers without a plugged-in policy: one name for
        all or {vehicle name: model} (see :mod:`stackelberg_env.agents.followers`; default "style")
    infer_styles, inference : the host infers the followers' styles online instead of being told
        them (``Trajectory.style_posterior`` records its belief each cycle)
    observation : as for raw_env (plugged-in policies see, and are anticipated with, that layout)
    follower_lane_changes : as for raw_env: the built-in followers choose lanes (default False)
    road : as for raw_env: replaces the scenario's road, e.g. ``{"curvature": 1/500}``

    With ``anticipate`` (default) the host's response model queries the plugged-in
    policies on counterfactual observations (:class:`PolicyResponseModel`); without
    it the host keeps assuming each follower's style.
    """
    host = HostSpec(host_model, host_options, infer_styles, inference)
    env = raw_env(
        scenario=scenario, styles=styles, game_config=game_config, mpc_config=mpc_config, max_steps=max_steps,
        follower_actions=follower_actions, follower_model=follower_model, observation=observation,
        follower_lane_changes=follower_lane_changes, road=road,
    )
    return play_episode(env, follower_policies, seed=seed, anticipate=anticipate, host=host)


def host_for(env: raw_env, plugged: Mapping[str, Any], anticipate: bool = True, host: HostSpec | None = None):
    """The host policy of ``host`` (default: the paper's Stackelberg leader) for ``env``,
    anticipating the plugged-in followers through their policies when ``anticipate``."""
    model = None
    if plugged and anticipate:
        vehicle_of = dict(zip(env.possible_agents, (v.name for v in env.scenario.vehicles)))
        model = PolicyResponseModel(
            {vehicle_of[a]: p for a, p in plugged.items()}, discrete=env.follower_actions in ("discrete", "discrete_lane"),
            observer=env.observer, lane_choices=3 if env.follower_actions == "discrete_lane" else 1,
        )
    return (host or HostSpec()).make(env.game, env.mpc_config, response_model=model)


def play_episode(
    env: raw_env,
    follower_policies: Mapping[str, Any] | None = None,
    seed: int = 0,
    anticipate: bool = True,
    on_host_step: "Callable[[raw_env, HostStep, int], None] | None" = None,
    host: HostSpec | None = None,
) -> Trajectory:
    """Play one episode of an existing environment to the end and record it (what run_episode does).

    host : the host model (a :class:`~stackelberg_env.envs.host_spec.HostSpec`; default the
        paper's Stackelberg leader)
    on_host_step : called as ``on_host_step(env, step, cycle)`` right after the host's command of
        cycle ``cycle`` is committed (e.g. to render a frame that shows the decision and the plan)

    An exception with a ``partial_trajectory`` attribute (a policy's
    :class:`~stackelberg_env.integrations.guard.PolicyFailure`) gets the trajectory of the cycles
    completed before it there, then propagates.
    """
    plugged = resolve_followers(env, follower_policies)
    planner = host_team(env, lambda: host_for(env, plugged, anticipate, host))  # one per host (envs.hosts)
    env.reset(seed=seed)
    planner.reset()
    recorder = Recorder(env)
    try:
        _play(env, planner, FollowerDriver(env, plugged), recorder, on_host_step)
    except Exception as exc:
        if hasattr(exc, "partial_trajectory"):
            exc.partial_trajectory = recorder.trajectory(planner.stats)
        raise
    return recorder.trajectory(planner.stats)


def _play(env: raw_env, planner: Any, driver: FollowerDriver, recorder: Recorder, on_host_step: Any) -> None:
    """The agent loop of :func:`play_episode`, to the end of the episode (the cycle protocol of
    :class:`~stackelberg_env.envs.cycle.CycleLoop`; the recorder on its hooks)."""
    committed = None if on_host_step is None else (lambda step, cycle: on_host_step(env, step, cycle))
    CycleLoop(
        env, planner, on_decision=recorder.start_cycle, on_committed=committed,
        on_cycle_end=lambda: recorder.end_cycle(getattr(planner, "beliefs", None)),
    ).run(driver.action)
