"""Followers' lane commands in the environment's cycle (``follower_lane_changes``, lane action layouts).

Where a follower's lane command comes from, each cycle (on the world its action was chosen on):

* a layout with a lane command (``follower_actions="discrete_lane"`` / ``"continuous_lane"``): the
  action's (a learned policy's as it is; a built-in model's through
  :class:`~stackelberg_env.envs.driving.FollowerDriver`, when ``follower_lane_changes=True``, else
  "keep");
* a one-dimensional layout with ``follower_lane_changes=True``: the vehicle's built-in model
  (``env.follower_models``, :func:`~stackelberg_env.agents.followers.lane_command_of`), also for a
  follower whose acceleration an agent chooses;
* otherwise none: every follower keeps its lane (the paper's assumption c).

Commands start or cancel changes through :func:`~stackelberg_env.sim.world.begin_lane_changes`.
The built-in models' new changes are checked once more, one after the other, against the changes
already started this cycle (:func:`~stackelberg_env.agents.safety.change_is_safe`), so two built-in
followers never signal into one gap at once; a learned policy's command is not second-guessed.
"""

from __future__ import annotations

from typing import Any

from stackelberg_env.agents.followers import lane_command_of, make_follower
from stackelberg_env.agents.safety import change_is_safe
from stackelberg_env.sim.world import World, begin_lane_changes

__all__ = ["cycle_lane_changes"]


def _models_by_agent(env: Any) -> "dict[str, Any]":
    """{agent: built-in model} of the env's current scene, made once per scene (one model per name)."""
    kept = env.__dict__.get("_lane_models")
    if kept is None or kept[0] is not env.scenario:
        made: dict[str, Any] = {}
        by_agent = {}
        k = env.scenario.n_hosts
        for agent, vehicle in zip(env.possible_agents[k:], env.scenario.vehicles[k:]):
            name = env.follower_models.get(vehicle.name, "style")
            if name not in made:
                made[name] = make_follower(name, env.game)
            by_agent[agent] = made[name]
        kept = env.__dict__["_lane_models"] = (env.scenario, by_agent)
    return kept[1]


def _builtin_commands(env: Any, world: World) -> dict[int, int]:
    """{row: command} of the built-in models of every live follower; with several hosts each one
    chooses in the view of its concerning host (:meth:`~stackelberg_env.envs.hosts.HostsMixin.follower_view`)."""
    models = _models_by_agent(env)
    out = {}
    for agent, i in env._index.items():
        if agent in models:
            view, row, command, _ = env.follower_view(i, world)
            out[i] = lane_command_of(models[agent], view, row, command)
    return out


def cycle_lane_changes(env: Any, world: World, commands: "dict[str, int]") -> World:
    """``world`` with this cycle's lane commands applied (module docstring).

    commands : {agent: lane command} read from this cycle's actions (empty in a layout without one)
    """
    learned = {env._index[a]: c for a, c in commands.items() if a in env._index}
    builtin = _builtin_commands(env, world) if env.config.follower_lane_changes and not commands else {}
    if not learned and not any(builtin.values()) and not world.changing:
        return world
    world = begin_lane_changes(world, learned) if learned else world
    for i, cmd in sorted(builtin.items()):
        m = world.maneuver(i)
        if m is None and cmd and not change_is_safe(world, i, cmd, env.game.safety):
            continue
        if (m is None and cmd) or (m is not None and cmd != m.direction):
            world = begin_lane_changes(world, {i: cmd})
    return world
