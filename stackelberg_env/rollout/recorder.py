"""Recording an episode from the world: :class:`Trajectory` and :class:`Recorder`.

What a :class:`Trajectory` reports is read from the world itself: the state at the start of each
cycle, the accelerations the physics step applied, and the collisions and road departures of the
world right after each step (not from ``infos``, which a wrapper may already have dropped when an
agent died).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from stackelberg_env.agents.host.stackelberg import HostStep, PlannerStats
from stackelberg_env.envs.aec import raw_env
from stackelberg_env.envs.host_info import host_info
from stackelberg_env.scenarios import Scenario
from stackelberg_env.sim.world import World, collisions, lane_end_hits, off_road

__all__ = ["Trajectory", "Recorder", "host_info"]


@dataclass
class Trajectory:
    """Per-cycle record of an episode (T cycles, n vehicles in scenario order).

    scenario : the Scenario that was run (styles applied)
    names : vehicle names, host first ("HV", "V1", ...); the agent of names[i] is possible_agents[i]
    styles : style name per vehicle; "host" for the host, whose weights are GameConfig.host_weights
    t (T,) [s]; x, y, v, phi (T, n) [m, m, m/s, rad] at the start of each cycle (NaN once a vehicle left)
    a_x (T, n) : acceleration the physics step of that cycle applied [m/s^2] (NaN once a vehicle left)
    host_a_y (T,) : the host's applied lateral acceleration [m/s^2]
    alpha, turn_signal, host_lane (T,) : the host's decision and its lane (1 = leftmost) at the cycle start
    intention : per cycle, the sides the host announced (-1 left, +1 right)
    rewards (T, n) : each agent's reward of that cycle (NaN for a vehicle that had left)
    lanes (T, n) : every vehicle's lane (1 = leftmost, of its centre) at the cycle start, 0 once it left
    signals (T, n) : every vehicle's turn signal at the cycle start (-1 left, +1 right, 0 off): the
        host's is its decision's ``turn_signal``, a follower's its lane change under way
        (:class:`~stackelberg_env.sim.world.LaneManeuver`), 0 once it left
    plan_source : per cycle, where the host's plan came from (planners.mpc.SOURCES)
    predicted_responses : per cycle, {vehicle name: predicted response [m/s^2]}
    style_posterior : per cycle, the inferring host's belief after that cycle's update,
        {vehicle name: {style: probability}} (empty when the host is told the styles)
    events : collisions and road departures read from the world after each step:
        dicts {"t", "kind" ("collision" | "off_road" | "lane_end"), "vehicles" (names)}; "lane_end":
        the vehicle reached the end of its lane (:func:`~stackelberg_env.sim.world.lane_end_hits`)
    collision : any collision happened (reaching the end of one's lane counts, as in the env's
        infos); off_road : the host left the road; lane_end : some vehicle reached the end of its lane
    terminated_at : time of the first collision or road departure [s], else None
    final_world : the world right after the last step
    stats : wall-clock timings of the host planner (kept apart from the research outputs)
    host_decisions : with several hosts (:mod:`stackelberg_env.sim.hosts`), per host name, its own
        record of the fields above: {"alpha", "turn_signal", "lane", "a_y"} (T,) arrays and
        "intention" (a list); the fields alpha .. intention above are then the first host's
        (``host_0``); empty with one host
    hosts : the hosts' names, host_0 first (the first ``len(hosts)`` columns)
    """

    scenario: Scenario
    names: tuple[str, ...]
    styles: tuple[str, ...]
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    v: np.ndarray
    phi: np.ndarray
    a_x: np.ndarray
    host_a_y: np.ndarray
    alpha: np.ndarray
    turn_signal: np.ndarray
    host_lane: np.ndarray
    intention: list
    rewards: np.ndarray
    plan_source: list
    predicted_responses: list
    collision: bool
    off_road: bool
    terminated_at: float | None
    events: list = field(default_factory=list)
    style_posterior: list = field(default_factory=list)
    final_world: World | None = field(default=None, repr=False)
    stats: PlannerStats = field(repr=False, default_factory=PlannerStats)
    lanes: "np.ndarray | None" = None
    signals: "np.ndarray | None" = None
    host_decisions: dict = field(default_factory=dict)
    hosts: tuple = ()
    lane_end: bool = False

    def column(self, vehicle: "str | int") -> int:
        """The column of ``vehicle`` (a name such as "V2", or a column index) in the (T, n) arrays."""
        if isinstance(vehicle, str):
            if vehicle not in self.names:
                raise ValueError(f"vehicle must be one of {list(self.names)} or a column index, got {vehicle!r}")
            return self.names.index(vehicle)
        if isinstance(vehicle, bool) or not isinstance(vehicle, (int, np.integer)) or not 0 <= vehicle < len(self.names):
            raise ValueError(f"vehicle must be one of {list(self.names)} or a column index in [0, {len(self.names) - 1}], got {vehicle!r}")
        return int(vehicle)

    @property
    def lane_width(self) -> float:
        return self.scenario.lane_width

    def lane_center(self, lane: int) -> float:
        return (self.scenario.n_lanes - lane + 0.5) * self.scenario.lane_width


class Recorder:
    """Records an episode from the environment's world, cycle by cycle.

    ``start_cycle`` takes the state at the start of a cycle and the host's step; ``end_cycle``,
    called right after the physics step, takes the applied accelerations, the rewards, and the
    collisions and road departures of the world after the step.
    """

    def __init__(self, env: raw_env) -> None:
        self.env = env
        self.agents = list(env.agents)  # this scene's agents (a random-size env may have more possible ones)
        self.names = tuple(v.name for v in env.scenario.vehicles)
        self.rows: dict[str, list] = {k: [] for k in ("t", "x", "y", "v", "phi", "a_x", "a_y", "alpha", "signal", "lane", "intention", "rew", "src", "resp", "lanes", "signals")}
        self.events: list[dict] = []
        self.style_posterior: list[dict] = []
        self.final_world: World | None = None
        self._state_world: World | None = None
        self.n_hosts = env.scenario.n_hosts
        self.host_names = self.names[: self.n_hosts]
        self.host_rows: dict[str, dict[str, list]] = {name: {k: [] for k in ("alpha", "turn_signal", "lane", "a_y", "intention")} for name in self.host_names} if self.n_hosts > 1 else {}
        self._cycle: int | None = None

    def _by_agent(self, values: Mapping[str, float]) -> np.ndarray:
        out = np.full(len(self.agents), np.nan)
        for agent, value in values.items():
            out[self.agents.index(agent)] = value
        return out

    def _by_name(self, world: World, column: np.ndarray) -> np.ndarray:
        out = np.full(len(self.names), np.nan)
        for i, name in enumerate(world.names):
            out[self.names.index(name)] = column[i]
        return out

    def start_cycle(self, step: HostStep | None) -> None:
        """The state the cycle starts from is the world right after the previous step (so a vehicle
        that crashed there still shows where it crashed) and the host's decision of this cycle. With
        several hosts it is called at each host's decision (the selected agent's): the state once
        per cycle, each host's decision into its own record."""
        env = self.env
        agent = env.agent_selection if self.n_hosts > 1 else "host_0"
        k = env.possible_agents.index(agent) if agent in env.possible_agents[: self.n_hosts] else 0
        w, r = self._state_world or env.world, self.rows
        if self._cycle != env.steps or self.n_hosts == 1:
            self._cycle = env.steps
            self._record_state(w)
        if step is not None:
            r["signals"][-1][k] = step.decision.turn_signal  # hosts are the first columns
        if self.host_rows:
            own = self.host_rows[self.host_names[k]]
            own["alpha"].append(step.decision.alpha if step else 0)
            own["turn_signal"].append(step.decision.turn_signal if step else 0)
            own["lane"].append(int(w.lanes()[k]))
            own["a_y"].append(step.command.a_y if step else 0.0)
            own["intention"].append(step.decision.intention if step else ())
        if k != 0:
            return
        r["lane"].append(int(w.lanes()[0]))
        r["a_y"].append(step.command.a_y if step else 0.0)
        r["alpha"].append(step.decision.alpha if step else 0)
        r["signal"].append(step.decision.turn_signal if step else 0)
        r["intention"].append(step.decision.intention if step else ())
        r["src"].append(step.plan.source if step else "none")
        r["resp"].append(host_info(step, env.world.names)["predicted_responses"] if step else {})

    def _record_state(self, w: World) -> None:
        r = self.rows
        for key in ("x", "y", "v", "phi"):
            r[key].append(self._by_name(w, getattr(w, key)))
        r["t"].append(float(w.t))
        signals = w.signals()
        signals[0] = 0  # the hosts' signals are their decisions' (start_cycle)
        r["lanes"].append(self._by_name(w, w.lanes()))
        r["signals"].append(self._by_name(w, np.asarray(signals, dtype=float)))

    def end_cycle(self, beliefs: "Mapping[str, Mapping[str, float]] | None" = None) -> None:
        """After the physics step (``beliefs``: an inferring host's belief after this cycle, by vehicle name)."""
        env, w = self.env, self.env.world
        if beliefs is not None:
            self.style_posterior.append({name: dict(b) for name, b in beliefs.items()})
        self.rows["a_x"].append(self._by_agent(env.applied_a_x))
        self.rows["rew"].append(self._by_agent({a: env.rewards[a] for a in env.applied_a_x}))
        for i, j in collisions(w):
            self.events.append({"t": round(float(w.t), 9), "kind": "collision", "vehicles": [w.names[i], w.names[j]]})
        for j in range(self.n_hosts):
            if off_road(w, j):
                self.events.append({"t": round(float(w.t), 9), "kind": "off_road", "vehicles": [w.names[j]]})
        for i in lane_end_hits(w):
            self.events.append({"t": round(float(w.t), 9), "kind": "lane_end", "vehicles": [w.names[i]]})
        self.final_world = self._state_world = w

    def trajectory(self, stats: PlannerStats) -> Trajectory:
        r = self.rows
        T = len(r["rew"])
        n = len(self.agents)

        def arr(key: str) -> np.ndarray:
            return np.array(r[key][:T], dtype=float).reshape(T, n)

        sc = self.env.scenario
        return Trajectory(
            scenario=sc,
            names=self.names,
            styles=("host",) * sc.n_hosts + tuple(v.driving_style.name for v in sc.vehicles[sc.n_hosts :]),
            t=np.array(r["t"][:T]),
            x=arr("x"),
            y=arr("y"),
            v=arr("v"),
            phi=arr("phi"),
            a_x=arr("a_x"),
            host_a_y=np.array(r["a_y"][:T]),
            alpha=np.array(r["alpha"][:T], dtype=int),
            turn_signal=np.array(r["signal"][:T], dtype=int),
            host_lane=np.array(r["lane"][:T], dtype=int),
            intention=r["intention"][:T],
            rewards=arr("rew"),
            plan_source=r["src"][:T],
            predicted_responses=r["resp"][:T],
            collision=any(e["kind"] in ("collision", "lane_end") for e in self.events),
            off_road=any(e["kind"] == "off_road" for e in self.events),
            terminated_at=self.events[0]["t"] if self.events else None,
            events=list(self.events),
            style_posterior=list(self.style_posterior),
            final_world=self.final_world,
            stats=stats,
            lanes=np.nan_to_num(arr("lanes"), nan=0.0).astype(int),
            signals=np.nan_to_num(arr("signals"), nan=0.0).astype(int),
            host_decisions=self._host_decisions(T),
            hosts=tuple(self.host_names),
            lane_end=any(e["kind"] == "lane_end" for e in self.events),
        )

    def _host_decisions(self, T: int) -> dict:
        out = {}
        for name, rows in self.host_rows.items():
            out[name] = {key: (list(v[:T]) if key == "intention" else np.array(v[:T], dtype=float if key == "a_y" else int)) for key, v in rows.items()}
        return out

