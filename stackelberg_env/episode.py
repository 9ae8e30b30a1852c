"""Run a whole closed-loop episode and record its trajectory.

:func:`run_episode` plays the host with the built-in Stackelberg planner and every follower with
its built-in style policy, unless a policy is plugged in for it
(``follower_policies={"V2": my_policy}``): a callable ``observation -> action`` or an object with
an ``act(observation)`` method, where the action is in that agent's action space.

What a :class:`Trajectory` reports is read from the world itself by the :class:`Recorder`: the
state at the start of each cycle, the accelerations the physics step applied, and the collisions
and road departures of the world right after each step (not from ``infos``, which a wrapper may
already have dropped when an agent died).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from planners.mpc import MPCConfig
from planners.params import GameConfig
from styles import DrivingStyle

from .driving import FollowerDriver, resolve_followers
from .env import HOST, raw_env
from .policies import HostStep, PlannerStats, PolicyResponseModel, StackelbergPlanner
from .scenarios import Scenario
from .world import World, collisions, off_road

__all__ = ["Trajectory", "Recorder", "run_episode", "host_info"]


def host_info(step: HostStep, names: tuple[str, ...]) -> dict:
    """Plain-data summary of a host step (deterministic: no timings); responses keyed by vehicle name."""
    d = step.decision
    responses = {}
    for side, accel in d.responses.items():
        j = step.follower_of_side.get(side)
        if j is not None:
            responses[names[j]] = float(accel)
    return {
        "alpha": int(d.alpha),
        "a_x": float(d.accel),
        "intention": list(d.intention),
        "turn_signal": int(d.turn_signal),
        "leader_cost": float(d.leader_cost),
        "option_costs": {int(k): float(v) for k, v in d.option_costs.items()},
        "predicted_responses": responses,
        "plan_source": step.plan.source,
        "plan_status": step.plan.status,
        "scp_iterations": int(step.plan.iterations),
        "fig7_iterations": int(step.fig7_iterations),
    }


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
    plan_source : per cycle, where the host's plan came from (planners.mpc.SOURCES)
    predicted_responses : per cycle, {vehicle name: predicted response [m/s^2]}
    events : collisions and road departures read from the world after each step:
        dicts {"t", "kind" ("collision" | "off_road"), "vehicles" (names)}
    collision : any collision happened; off_road : the host left the road
    terminated_at : time of the first collision or road departure [s], else None
    final_world : the world right after the last step
    stats : wall-clock timings of the host planner (kept apart from the research outputs)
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
    final_world: World | None = field(default=None, repr=False)
    stats: PlannerStats = field(repr=False, default_factory=PlannerStats)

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
        self.agents = list(env.possible_agents)
        self.names = tuple(v.name for v in env.scenario.vehicles)
        self.rows: dict[str, list] = {k: [] for k in ("t", "x", "y", "v", "phi", "a_x", "a_y", "alpha", "signal", "lane", "intention", "rew", "src", "resp")}
        self.events: list[dict] = []
        self.final_world: World | None = None

    def _by_agent(self, values: Mapping[str, float]) -> np.ndarray:
        out = np.full(len(self.agents), np.nan)
        for agent, value in values.items():
            out[self.agents.index(agent)] = value
        return out

    def start_cycle(self, step: HostStep | None) -> None:
        env, w, r = self.env, self.env.world, self.rows
        for key in ("x", "y", "v", "phi"):
            column = getattr(w, key)
            r[key].append(self._by_agent({a: column[env.index_of(a)] for a in env.agents if a in self.agents}))
        r["t"].append(float(w.t))
        r["lane"].append(int(w.lanes()[0]))
        r["a_y"].append(step.command.a_y if step else 0.0)
        r["alpha"].append(step.decision.alpha if step else 0)
        r["signal"].append(step.decision.turn_signal if step else 0)
        r["intention"].append(step.decision.intention if step else ())
        r["src"].append(step.plan.source if step else "none")
        r["resp"].append(host_info(step, w.names)["predicted_responses"] if step else {})

    def end_cycle(self) -> None:
        env, w = self.env, self.env.world
        self.rows["a_x"].append(self._by_agent(env.applied_a_x))
        self.rows["rew"].append(self._by_agent({a: env.rewards[a] for a in env.applied_a_x}))
        for i, j in collisions(w):
            self.events.append({"t": round(float(w.t), 9), "kind": "collision", "vehicles": [w.names[i], w.names[j]]})
        if off_road(w, 0):
            self.events.append({"t": round(float(w.t), 9), "kind": "off_road", "vehicles": [w.names[0]]})
        self.final_world = w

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
            styles=("host",) + tuple(v.driving_style.name for v in sc.vehicles[1:]),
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
            collision=any(e["kind"] == "collision" for e in self.events),
            off_road=any(e["kind"] == "off_road" for e in self.events),
            terminated_at=self.events[0]["t"] if self.events else None,
            events=list(self.events),
            final_world=self.final_world,
            stats=stats,
        )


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
    follower_actions : "continuous" or "discrete" (what plugged-in policies output)
    anticipate : see below

    With ``anticipate`` (default) the host's response model queries the plugged-in
    policies on counterfactual observations (:class:`PolicyResponseModel`); without
    it the host keeps assuming each follower's style.
    """
    env = raw_env(
        scenario=scenario, styles=styles, game_config=game_config, mpc_config=mpc_config, max_steps=max_steps, follower_actions=follower_actions
    )
    plugged = resolve_followers(env, follower_policies)
    model = None
    if plugged and anticipate:
        vehicle_of = dict(zip(env.possible_agents, (v.name for v in env.scenario.vehicles)))
        model = PolicyResponseModel({vehicle_of[a]: p for a, p in plugged.items()}, discrete=follower_actions == "discrete")
    planner = StackelbergPlanner(game=env.game, mpc=env.mpc_config, response_model=model)
    env.reset(seed=seed)
    planner.reset()
    driver = FollowerDriver(env, plugged)
    recorder = Recorder(env)
    while env.agents:
        agent = env.agent_selection
        if env.terminations[agent] or env.truncations[agent]:
            env.step(None)
            continue
        if agent == HOST:
            step = planner.act(env.world)
            recorder.start_cycle(step)
            action = env.encode_host_action(step.command)
        else:
            action = driver.action(agent)
        cycle = env.steps
        env.step(action)
        if env.steps != cycle:
            recorder.end_cycle()
    return recorder.trajectory(planner.stats)
