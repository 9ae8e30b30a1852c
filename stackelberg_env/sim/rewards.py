"""Per-step costs that become rewards: eq. (11) for the host, eq. (20) for each follower.

Evaluated on the state *after* the physics step with the accelerations just
applied (no prediction: the decision game's horizon is for deciding, the
reward is what happened).
"""

from __future__ import annotations

import math

import numpy as np

from planners import costs
from planners.params import GameConfig
from planners.stackelberg import Car, Follower, follower_cost_grid

from styles import Weights

from stackelberg_env.sim.commands import HostCommand
from stackelberg_env.sim.perception import follower_engaged, host_context, nearest_ahead
from stackelberg_env.sim.world import World

__all__ = ["host_step_cost", "follower_step_cost", "follower_cost_table", "cruise_limit", "step_reward", "NONFINITE_REWARD"]

# Reward given instead of -cost when a cost is not finite (it cannot be with clipped gaps and
# upsilon > 0; the guard keeps a reward a number whatever a user's custom parameters do).
NONFINITE_REWARD = -1e6


def host_step_cost(world: World, signal: int, a_x: float, a_y: float, game: GameConfig) -> float:
    """Eq. (1)-(11) at the current state, with alpha = the host's committed signal."""
    ctx = host_context(world, game, lambda j: world.styles[j].weights)
    s = ctx.situation
    p = game.cost
    side = s.side(signal) if signal != 0 else None
    alpha = signal if side is not None else 0
    host = s.host
    if alpha == 0:
        lead = s.ahead if s.ahead is not None and s.ahead.x - host.x <= game.ahead_range else None
        safety = 0.0 if lead is None else float(costs.host_longitudinal_safety(host.x, host.v, lead.x, lead.v, p))
        v_bar = s.v_max if lead is None else min(s.v_max, lead.v)
    else:
        f = side.follower
        safety = 0.0 if f is None else float(costs.lateral_safety(host.x, host.v, f.car.x, f.car.v, p))
        lead = side.ahead if side.ahead is not None and side.ahead.x - host.x <= game.ahead_range else None
        v_bar = s.v_max if lead is None else min(s.v_max, lead.v)
    comfort = float(costs.host_comfort(alpha, a_x, a_y, p))
    efficiency = float(costs.efficiency_cost(host.v, v_bar) + game.lane_speed_weight * costs.lane_speed_deficit(s.v_max, v_bar))
    return float(costs.host_cost(safety, comfort, efficiency, game.host_weights))


def cruise_limit(world: World, index: int, engaged: bool) -> float:
    """v^max of eq. (19) for a follower: the lane's speed limit while engaged; otherwise the speed it
    cruises at, max(current speed, its desired speed), capped by the limit (it keeps its speed)."""
    if engaged:
        return float(world.speed_limit)
    return float(max(min(max(world.v[index], world.cruise_speed[index]), world.speed_limit), 1e-6))


def follower_cost_table(
    world: World,
    index: int,
    intention: tuple[int, ...],
    host_x: np.ndarray,
    host_v: np.ndarray,
    t: np.ndarray,
    accels: np.ndarray,
    game: GameConfig,
    weights: Weights | None = None,
) -> tuple[np.ndarray, bool]:
    """Follower ``index``'s cost eq. (12)-(20) for each candidate acceleration at each instant.

    The one place where a follower's cost is set up from the world: its style policy minimizes it
    (averaged over the decision horizon) and its reward is its value at the applied acceleration.
    host_x, host_v : the host's predicted position [m] and speed [m/s] at the instants ``t`` [s]
    accels : candidate accelerations [m/s^2]; weights : Table II weights (default: its style's)
    Returns (cost of shape (len(accels), len(t)), whether the follower is engaged by the host's
    announcement, i.e. |alpha| = 1 in eq. (12)).
    """
    weights = world.styles[index].weights if weights is None else weights
    engaged = follower_engaged(world, index, intention, game)
    lane = int(world.lanes()[index])
    exclude = (index, 0) if engaged else (index,)
    ahead = nearest_ahead(world, lane, float(world.x[index]), exclude=exclude)
    ahead_car = None if ahead is None else Car(float(world.x[ahead]), float(world.v[ahead]))
    me = Follower(Car(float(world.x[index]), float(world.v[index])), weights, ahead=ahead_car)
    total, _ = follower_cost_grid(
        me, host_x, host_v, t, accels, cruise_limit(world, index, engaged), game, engaged, v_cap=float(world.speed_limit)
    )
    return total, engaged


def follower_step_cost(world: World, index: int, intention: tuple[int, ...], a_x: float, game: GameConfig) -> float:
    """Eq. (12)-(20) at the current state for vehicle ``index`` having applied ``a_x``."""
    total, _ = follower_cost_table(world, index, intention, np.array([world.x[0]]), np.array([world.v[0]]), np.zeros(1), np.array([a_x]), game)
    return float(total.ravel()[0])


def step_reward(world: World, index: int, command: HostCommand, a_x: float, game: GameConfig) -> float:
    """Reward of vehicle ``index`` for the step just taken: -eq. (11) for the host (index 0), -eq. (20)
    for a follower; :data:`NONFINITE_REWARD` if the cost is not finite."""
    if index == 0:
        cost = host_step_cost(world, command.signal, command.a_x, command.a_y, game)
    else:
        cost = follower_step_cost(world, index, command.intention, a_x, game)
    return -cost if math.isfinite(cost) else NONFINITE_REWARD
