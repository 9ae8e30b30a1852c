"""Several hosts in the environment: agents ``host_0`` .. ``host_{k-1}`` (issue 25 part 2).

A scene with ``k = scenario.n_hosts`` hosts has the agents ``host_0`` .. ``host_{k-1}`` (rows
0..k-1 of the world, the scenario's hosts in order) and ``vehicle_k`` .. ``vehicle_{n-1}`` (an
agent's number is its vehicle's row in the scenario, as with one host). Each cycle:

1. the hosts act first, front to back (:func:`~stackelberg_env.sim.hosts.turn_order`: larger X
   first, ties to the lower row), each observing its own view of the world
   (:func:`~stackelberg_env.sim.hosts.host_view`) in which the hosts that committed before it are
   given their committed change;
2. then the followers, in scenario order, each observing the view of the host that concerns it
   (:func:`~stackelberg_env.sim.hosts.concerning_host`);
3. physics advances every vehicle (:func:`~stackelberg_env.sim.hosts.advance_hosts`).

Rewards: host ``k``'s is minus eq. (11) in its view; a follower's minus eq. (20) in the view of
its concerning host, or, engaged by several hosts, minus its joint cost
(:func:`planners.game.joint.joint_follower_costs`) at the state after the step and the applied a_x
(the cost its built-in response minimizes over the horizon, here at t = 0). Termination: a host in a collision or off the road ends the game for
everyone (as the one host does). Infos: a host's ``intention``, ``a_y``, ``off_road`` are its
own; a follower's ``intention`` is its concerning host's, its ``engaged`` is True when any host
engages it, and ``concerning_host`` names the agent of its concerning host. With one host nothing of this
applies: the env is the single-host env.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from planners.game.joint import joint_follower_costs

from stackelberg_env.agents.followers.style import joint_setup
from stackelberg_env.sim.commands import HostCommand
from stackelberg_env.sim.hosts import concerning_host, engaging_hosts, host_view, turn_order, view_row
from stackelberg_env.sim.world import World

__all__ = ["is_host_agent", "agent_names", "HostsMixin", "HostTeam", "host_team"]


def is_host_agent(agent: str) -> bool:
    """True for ``host_0``, ``host_1``, ..."""
    return isinstance(agent, str) and agent.startswith("host_")


def agent_names(n_hosts: int, n_vehicles: int) -> list[str]:
    """``host_0`` .. ``host_{k-1}``, then ``vehicle_k`` .. ``vehicle_{n-1}``."""
    return [f"host_{k}" for k in range(n_hosts)] + [f"vehicle_{i}" for i in range(n_hosts, n_vehicles)]


_HOLD = HostCommand()


class HostsMixin:
    """The hosts' bookkeeping of :class:`~stackelberg_env.envs.aec.raw_env` (module docstring):
    ``self._commands`` (host agent -> its last committed HostCommand), ``self._index``,
    ``self.world`` and ``self.game`` are the env's."""

    @property
    def multi_host(self) -> bool:
        return self.scenario.n_hosts > 1

    def host_agents(self) -> list[str]:
        """This scene's host agents, ``host_0`` first (a host is never removed: its end ends the game)."""
        kept = self.__dict__.get("_hosts_kept")
        if kept is None or kept[0] is not self.scenario:
            k = self.scenario.n_hosts
            kept = self.__dict__["_hosts_kept"] = (self.scenario, list(self.possible_agents[:k]), list(range(k)))
        return kept[1]

    def host_rows(self) -> list[int]:
        """The hosts' rows of the world: 0 .. k-1 (the scenario lists them first)."""
        self.host_agents()
        return self.__dict__["_hosts_kept"][2]

    def command_of(self, agent: str) -> HostCommand:
        """The last command host ``agent`` committed (this cycle's once it acted)."""
        return self._commands.get(agent, HostCommand())

    def _row_commands(self) -> dict[int, HostCommand]:
        commands = self._commands
        return {j: commands.get(a, _HOLD) for j, a in zip(self.host_rows(), self.host_agents())}

    def _signals(self) -> dict[int, int]:
        return {j: c.signal for j, c in self._row_commands().items()}

    def host_view_of(self, agent: str, world: World | None = None) -> World:
        """The view of host ``agent`` (itself in row 0; the world itself with one host)."""
        w = self.world if world is None else world
        return host_view(w, self._index[agent], self.host_rows(), self._signals())

    def follower_view(self, i: int, world: World | None = None) -> tuple[World, int, HostCommand, int]:
        """(view, row of ``i`` in it, that host's command, the host's row) of follower row ``i``:
        the view of its concerning host (the world itself, row ``i`` and the host's command with one
        host)."""
        w = self.world if world is None else world
        if not self.multi_host:
            return w, i, self._command, 0
        rows, cmds = self.host_rows(), self._row_commands()
        signals = {j: c.signal for j, c in cmds.items()}
        # every follower's concerning host, kept with the snapshot per set of commitments
        key = ("concerning", tuple(rows), tuple(cmds[j] for j in rows), id(self.game))
        kept = w.derived.get(key)
        if kept is None or kept[0] is not self.game:
            kept = w.derived[key] = (self.game, {})
        found = kept[1]
        k = found.get(i)
        if k is None:
            order = turn_order(w, rows)
            k = found[i] = concerning_host(w, i, order, {j: c.intention for j, c in cmds.items()}, self.game, signals)
        return host_view(w, k, rows, signals), view_row(i, k), cmds[k], k

    def engaging_rows(self, i: int, world: World | None = None) -> list[int]:
        """The host rows that engage follower row ``i`` (eq. 12), in turn order."""
        w = self.world if world is None else world
        rows, cmds = self.host_rows(), self._row_commands()
        if not any(c.intention for c in cmds.values()):
            return []
        return engaging_hosts(w, i, turn_order(w, rows), {j: c.intention for j, c in cmds.items()}, self.game, self._signals())

    def cycle_order(self, agents: list[str]) -> list[str]:
        """``agents`` in this cycle's turn order: the hosts front to back, then the others as given."""
        if not self.multi_host or self.world is None:
            return agents
        rank = {j: r for r, j in enumerate(turn_order(self.world, self.host_rows()))}
        hosts = sorted((a for a in agents if is_host_agent(a) and a in self._index), key=lambda a: rank[self._index[a]])
        return hosts + [a for a in agents if not is_host_agent(a)]

    def _hosts_rewards(self, w: World, a_x: np.ndarray, cycle_rewards: Any) -> np.ndarray:
        """Every row's reward of the step (module docstring): each host's in its view, each follower's
        in its concerning host's view."""
        out = np.zeros(w.n)
        rows = self.host_rows()
        by_host: dict[int, list[int]] = {}
        for i in range(w.n):
            if i in rows:
                by_host.setdefault(i, []).append(i)
            else:
                by_host.setdefault(self.follower_view(i, w)[3], []).append(i)
        cmds = self._row_commands()
        for k, members in by_host.items():
            view = host_view(w, k, rows, self._signals())
            order = [k] + [j for j in range(w.n) if j != k]
            values = cycle_rewards(view, cmds[k], a_x[order], self.game)
            for i in members:
                out[i] = values[view_row(i, k)]
        for i in range(len(rows), w.n):  # a follower engaged by several hosts: its joint eq. (20)
            engaging = self.engaging_rows(i, w)
            if len(engaging) > 1:
                setup = joint_setup(w, i, {j: cmds[j] for j in engaging})
                out[i] = -float(joint_follower_costs(*setup, np.zeros(1), np.array([a_x[i]]), self.game)[0])
        return out

    def _hosts_infos(self, infos: dict, world: World, off: "dict[int, bool]") -> dict:
        """``infos`` of :func:`~stackelberg_env.envs.aec.cycle_infos` made for the first host, with
        each host's own entries and each follower's concerning host (module docstring)."""
        if not self.multi_host:
            return infos
        rows = self.host_rows()
        for agent, i in self._index.items():
            info = infos[agent]
            if i in rows:
                c = self.command_of(agent)
                info.pop("engaged", None)
                info.update(intention=list(c.intention), a_y=float(c.a_y), off_road=bool(off.get(i, False)), signal=int(c.signal))
            else:
                _, _, c, k = self.follower_view(i, world)
                info.pop("a_y", None), info.pop("off_road", None)
                info.update(intention=list(c.intention), engaged=bool(self.engaging_rows(i, world)), concerning_host=self.possible_agents[k])
        return infos


class HostTeam(dict):
    """{host agent: host policy} of a scene with several hosts, each host its own policy (its own
    DecisionPlanner and MPC). ``reset`` resets every one; ``stats`` and ``beliefs`` are ``host_0``'s
    (what a single-host record reads)."""

    def reset(self) -> None:
        for policy in self.values():
            policy.reset()

    @property
    def stats(self) -> Any:
        return self["host_0"].stats

    @property
    def beliefs(self) -> Any:
        return getattr(self["host_0"], "beliefs", None)


def host_team(env: Any, make: Any) -> Any:
    """``make()`` for a single-host env; a :class:`HostTeam` of one ``make()`` per host agent otherwise."""
    k = env.scenario.n_hosts
    if k == 1:
        return make()
    return HostTeam({agent: make() for agent in env.possible_agents[:k]})
