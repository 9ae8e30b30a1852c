"""The cycle protocol, written once: :class:`CycleLoop`.

One cycle of the game (Section V.C, one sampling period ``dt``):

1. the host model decides on the current world (``act``) and its command is stepped as the host's
   action, which commits it: every follower acting after it observes it;
2. each live follower acts;
3. the last action advances physics (the env does), and the host model is shown what the followers
   did (``after_cycle``) before it decides again.

With several hosts (:mod:`stackelberg_env.envs.hosts`) ``host`` is a mapping {host agent: host
policy}: each host decides on its own view of the world (``raw.host_view_of``), in the env's turn
order, and every host model is shown the cycle in its own view.

Both the Stackelberg wrapper (the host played inside a PettingZoo env) and ``play_episode`` (a
whole episode) run their cycles through this loop; what each records hangs on its hooks.
"""

from __future__ import annotations

from typing import Any, Callable, Mapping

from stackelberg_env.envs.driving import applied_by_vehicle
from stackelberg_env.envs.hosts import is_host_agent

__all__ = ["CycleLoop"]


class CycleLoop:
    """Steps an AEC env of this package with the host played by ``host`` (a host policy).

    env : the env that is stepped: a :class:`~stackelberg_env.envs.aec.raw_env` or a wrapper of one
        (its ``unwrapped`` gives the world, the cycle count and the committed command)
    host : a host policy, or {host agent: host policy} for several hosts
    on_decision(step) : after the host decided, before its action is stepped
    on_committed(step, cycle) : right after the host's action is stepped (``cycle``: the index of
        the cycle the decision belongs to)
    on_cycle_end() : after physics advanced and the host model saw the cycle
    """

    def __init__(
        self, env: Any, host: Any, on_decision: "Callable[[Any], None] | None" = None,
        on_committed: "Callable[[Any, int], None] | None" = None, on_cycle_end: "Callable[[], None] | None" = None,
    ) -> None:
        self.env, self.raw, self.host = env, env.unwrapped, host
        self.on_decision, self.on_committed, self.on_cycle_end = on_decision, on_committed, on_cycle_end
        self.agent: str | None = None  # the host agent whose decision is being made (for the hooks)

    def planner(self, agent: str) -> Any:
        """The host policy of host ``agent``."""
        return self.host[agent] if isinstance(self.host, Mapping) else self.host

    def step(self, action: Any, on_stepped: "Callable[[int], None] | None" = None) -> bool:
        """Step the selected agent's ``action``; True when it ended the cycle (physics advanced)."""
        cycle = self.raw.steps
        self.env.step(action)
        if on_stepped is not None:
            on_stepped(cycle)
        if self.raw.steps == cycle:
            return False
        applied = applied_by_vehicle(self.raw)
        if isinstance(self.host, Mapping):
            for agent in self.raw.host_agents():
                self.host[agent].after_cycle(self.raw.host_view_of(agent), self.raw.command_of(agent), applied)
        else:
            self.host.after_cycle(self.raw.world, self.raw.committed, applied)
        if self.on_cycle_end is not None:
            self.on_cycle_end()
        return True

    def host_turn(self) -> Any:
        """The host decides and its command is stepped; returns its step (decision and plan)."""
        self.agent = agent = self.env.agent_selection
        step = self.planner(agent).act(self.raw.host_view_of(agent))
        if self.on_decision is not None:
            self.on_decision(step)
        committed = None if self.on_committed is None else (lambda cycle: self.on_committed(step, cycle))
        self.step(self.raw.encode_host_action(step.command), committed)
        return step

    def host_turns(self) -> None:
        """Play the host while it is the selected agent (a done host takes its dead step)."""
        env = self.env
        while env.agents and is_host_agent(env.agent_selection):
            agent = env.agent_selection
            if env.terminations[agent] or env.truncations[agent]:
                env.step(None)
            else:
                self.host_turn()

    def run(self, follower_action: "Callable[[str], Any]") -> None:
        """Play to the end of the episode, the followers' actions from ``follower_action(agent)``."""
        env = self.env
        while env.agents:
            agent = env.agent_selection
            if env.terminations[agent] or env.truncations[agent]:
                env.step(None)
            elif is_host_agent(agent):
                self.host_turn()
            else:
                self.step(follower_action(agent))
