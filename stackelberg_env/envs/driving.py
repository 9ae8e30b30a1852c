"""One way to drive the followers of an environment: plugged-in policies, built-in styles for the rest.

Used by :func:`~stackelberg_env.rollout.episode.run_episode` and the single-follower Gymnasium view, so the
same rules apply everywhere: a plugged-in policy sees exactly the agent's observation (with the
host's decision committed in this cycle) and must return an action of the agent's space; every
other follower plays its built-in model (``env.follower_models``; the paper's style best response
by default).
"""

from __future__ import annotations

from typing import Any, Callable, Mapping

import numpy as np

from stackelberg_env.envs.aec import raw_env
from stackelberg_env.envs.hosts import is_host_agent
from stackelberg_env.agents.followers import lane_command_of, make_follower
from stackelberg_env.envs.spaces import LANE_ACTION_KINDS
from stackelberg_env.agents.protocols import FollowerPolicy

__all__ = ["as_policy", "resolve_followers", "FollowerDriver", "applied_by_vehicle"]


def as_policy(policy: Any, owner: str = "a follower policy") -> Callable[[np.ndarray], Any]:
    """A callable ``observation -> action`` from a callable or an object with ``act``."""
    if hasattr(policy, "act") and callable(policy.act):
        return policy.act
    if callable(policy):
        return policy
    raise ValueError(f"{owner} must be callable or have an act(observation) method, got {type(policy).__name__}")


def resolve_followers(env: raw_env, policies: Mapping[str, Any] | None, owner: str = "follower_policies") -> dict[str, Callable]:
    """``{agent name: policy}`` from keys that are paper names ("V2") or agent names ("vehicle_2")."""
    names = [v.name for v in env.scenario.vehicles]
    agents = env.possible_agents
    by_name = dict(zip(names, agents))
    out: dict[str, Callable] = {}
    for key, pol in (policies or {}).items():
        agent = by_name.get(key, key)
        if agent not in agents or is_host_agent(agent):
            k = env.scenario.n_hosts
            raise ValueError(f"{owner}: no follower {key!r}; followers are {names[k:]} / {agents[k:]}")
        out[agent] = as_policy(pol, f"{owner}[{key!r}]")
    return out


class FollowerDriver:
    """Chooses the action of the follower whose turn it is.

    env : the raw environment (its ``follower_models`` say which built-in model drives each vehicle)
    plugged : ``{agent name: policy}`` (see :func:`resolve_followers`)
    """

    def __init__(self, env: raw_env, plugged: Mapping[str, Callable] | None = None) -> None:
        self.env = env
        self.plugged = dict(plugged or {})
        names = set(env.follower_models.values()) | {"style"}
        self._models: dict[str, FollowerPolicy] = {name: make_follower(name, env.game) for name in sorted(names)}
        # the built-in models' lane commands go into the action in a layout with one (envs.lanes)
        self._lanes = env.config.follower_lane_changes and env.follower_actions in LANE_ACTION_KINDS

    def builtin(self, agent: str) -> FollowerPolicy:
        """The built-in model of ``agent``'s vehicle."""
        env = self.env
        name = env.scenario.vehicles[env.possible_agents.index(agent)].name
        return self._models[env.follower_models.get(name, "style")]

    def action(self, agent: str) -> Any:
        env = self.env
        policy = self.plugged.get(agent)
        if policy is None:
            model, i = self.builtin(agent), env.index_of(agent)
            world, row, command, _ = env.follower_view(i)
            a_x = self._joint(model, i)
            a_x = model.act(world, row, command) if a_x is None else a_x
            lane = lane_command_of(model, world, row, command) if self._lanes else 0
            return env.encode_follower_action(a_x, lane)
        action = policy(env.observe(agent))
        if action is None:
            raise ValueError(f"the policy of {env.label(agent)} returned None; it must return an action of {env.action_space(agent)}")
        return action


    def _joint(self, model: FollowerPolicy, i: int) -> "float | None":
        """A follower engaged by two or more hosts with a model that answers joint commitments
        (``joint_act``, the style follower): its joint best response; else None."""
        env = self.env
        if not env.multi_host or not callable(getattr(model, "joint_act", None)):
            return None
        rows = env.engaging_rows(i)
        if len(rows) < 2:
            return None
        commands = {k: env.command_of(env.possible_agents[k]) for k in rows}
        return float(model.joint_act(env.world, i, commands))


def applied_by_vehicle(env: raw_env) -> dict[str, float]:
    """{vehicle name: acceleration applied in the cycle that just ended [m/s^2]}."""
    names = [v.name for v in env.scenario.vehicles]
    return {names[env.possible_agents.index(a)]: a_x for a, a_x in env.applied_a_x.items()}
