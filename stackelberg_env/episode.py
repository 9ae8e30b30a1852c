"""Run a whole closed-loop episode and record its trajectory.

:func:`run_episode` plays the host with the Stackelberg wrapper and every
follower with its built-in style policy, unless a policy is plugged in for it
(``follower_policies={"V2": my_policy}``): a callable ``observation -> action``
or an object with an ``act(observation)`` method, where the action is in that
agent's action space.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from planners.mpc import MPCConfig
from planners.params import GameConfig
from styles import DrivingStyle

from .env import HOST, raw_env
from .policies import PlannerStats, PolicyResponseModel, StackelbergPlanner, StyleFollowerPolicy
from .scenarios import Scenario
from .wrapper import StackelbergWrapper

__all__ = ["Trajectory", "run_episode"]


@dataclass
class Trajectory:
    """Per-cycle record of an episode (T cycles, n vehicles in scenario order).

    t (T,) [s]; x, y, v, phi (T, n) at the start of each cycle; a_x (T, n) applied
    [m/s^2] (NaN after a vehicle left); host_a_y (T,); alpha, turn_signal, host_lane (T,);
    intention (list of tuples); rewards (T, n); plan_source (list of str);
    predicted_responses (list of dict name -> m/s^2).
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
    stats: PlannerStats = field(repr=False, default_factory=PlannerStats)

    @property
    def lane_width(self) -> float:
        return self.scenario.lane_width

    def lane_center(self, lane: int) -> float:
        return (self.scenario.n_lanes - lane + 0.5) * self.scenario.lane_width


def _as_callable(policy: Any) -> Callable[[np.ndarray], Any]:
    if hasattr(policy, "act") and callable(policy.act):
        return policy.act
    if callable(policy):
        return policy
    raise ValueError(f"a follower policy must be callable or have an act(observation) method, got {type(policy).__name__}")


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
    styles : {paper vehicle name: style}, e.g. ``{"V2": "aggressive"}``
    follower_policies : {name: policy}; keys are paper names ("V2") or agent names ("vehicle_2")
    seed : reset seed (chooses the scene for "random")
    game_config, mpc_config : planner parameters (defaults: the calibrated ones)
    max_steps : step limit (default: the scenario's duration)
    follower_actions : "continuous" or "discrete" (what plugged-in policies output)
    anticipate : see below

    With ``anticipate`` (default) the host's response model queries the plugged-in
    policies on counterfactual observations (:class:`PolicyResponseModel`); without
    it the host keeps assuming each follower's style.
    """
    base = raw_env(
        scenario=scenario, styles=styles, game_config=game_config, mpc_config=mpc_config, max_steps=max_steps, follower_actions=follower_actions
    )
    names = tuple(v.name for v in base.scenario.vehicles)
    agent_names = base.possible_agents
    by_name = dict(zip(names, agent_names))
    plugged: dict[str, Callable] = {}
    for key, pol in (follower_policies or {}).items():
        agent = by_name.get(key, key)
        if agent not in agent_names or agent == HOST:
            raise ValueError(f"follower_policies: no follower {key!r}; followers are {[n for n in names[1:]]} / {agent_names[1:]}")
        plugged[agent] = _as_callable(pol)
    planner = None
    if plugged and anticipate:
        vehicle_of = dict(zip(agent_names, names))
        model = PolicyResponseModel({vehicle_of[a]: p for a, p in plugged.items()}, discrete=follower_actions == "discrete")
        planner = StackelbergPlanner(game=base.game, mpc=base.mpc_config, response_model=model)
    env = StackelbergWrapper(base, planner=planner)
    env.reset(seed=seed)
    builtin = StyleFollowerPolicy(base.game)
    n = len(names)
    rec: dict[str, list] = {k: [] for k in ("t", "x", "y", "v", "phi", "a_x", "a_y", "alpha", "signal", "lane", "intention", "rew", "src", "resp")}
    collision = off = False
    terminated_at = None

    def snapshot_state() -> None:
        w = base.world
        full = {k: np.full(n, np.nan) for k in ("x", "y", "v", "phi")}
        for agent, i in base._index.items():
            j = agent_names.index(agent)
            full["x"][j], full["y"][j], full["v"][j], full["phi"][j] = w.x[i], w.y[i], w.v[i], w.phi[i]
        rec["t"].append(float(w.t))
        for k in full:
            rec[k].append(full[k])
        hs = env.last_host_step
        rec["a_y"].append(hs.command.a_y if hs else 0.0)
        rec["alpha"].append(hs.decision.alpha if hs else 0)
        rec["signal"].append(hs.decision.turn_signal if hs else 0)
        rec["intention"].append(hs.decision.intention if hs else ())
        rec["lane"].append(int(w.lanes()[0]))
        rec["src"].append(hs.plan.source if hs else "none")
        rec["resp"].append(dict(env._host_info.get("predicted_responses", {})))
        rec["a_x"].append(np.full(n, np.nan))
        rec["a_x"][-1][0] = hs.command.a_x if hs else 0.0

    snapshot_state()
    while env.agents:
        agent = env.agent_selection
        obs, _, term, trunc, _ = env.last()
        if term or trunc:
            env.step(None)
            continue
        if agent in plugged:
            action = plugged[agent](obs)
        else:
            i = base.index_of(agent)
            action = base.encode_follower_action(builtin.act(base.world, i, base.committed))
        env.step(action)
        j = agent_names.index(agent)
        rec["a_x"][-1][j] = base.infos[agent]["a_x"] if agent in base.infos else np.nan
        # a cycle has ended when the world clock moved
        if base.world.t > rec["t"][-1] + 1e-9:
            rew = np.full(n, np.nan)
            for a, r in env.cycle_rewards.items():
                rew[agent_names.index(a)] = r
            rec["rew"].append(rew)
            infos = base.infos
            if any(infos[a].get("collision") for a in infos):
                collision = True
            if infos.get(HOST, {}).get("off_road"):
                off = True
            if (collision or off) and terminated_at is None:
                terminated_at = float(base.world.t)
            if env.agents and not all(base.terminations[a] or base.truncations[a] for a in base.agents):
                snapshot_state()
            else:
                break
    T = len(rec["rew"])
    arr = lambda k: np.array(rec[k][:T])  # noqa: E731
    return Trajectory(
        scenario=base.scenario,
        names=names,
        styles=tuple(v.driving_style.name for v in base.scenario.vehicles),
        t=arr("t"),
        x=arr("x"),
        y=arr("y"),
        v=arr("v"),
        phi=arr("phi"),
        a_x=arr("a_x"),
        host_a_y=arr("a_y"),
        alpha=arr("alpha"),
        turn_signal=arr("signal"),
        host_lane=arr("lane"),
        intention=rec["intention"][:T],
        rewards=np.array(rec["rew"]),
        plan_source=rec["src"][:T],
        predicted_responses=rec["resp"][:T],
        collision=collision,
        off_road=off,
        terminated_at=terminated_at,
        stats=env.planner.stats,
    )
