"""Per-step costs that become rewards: eq. (11) for the host, eq. (20) for each follower.

Evaluated on the state *after* the physics step with the accelerations just
applied (no prediction: the decision game's horizon is for deciding, the
reward is what happened).
"""

from __future__ import annotations

import numpy as np

from planners import costs
from planners.params import GameConfig
from planners.stackelberg import Car, Follower, follower_cost_grid

from .perception import follower_engaged, host_context, nearest_ahead
from .policies import cruise_limit
from .world import World

__all__ = ["host_step_cost", "follower_step_cost"]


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


def follower_step_cost(world: World, index: int, intention: tuple[int, ...], a_x: float, game: GameConfig) -> float:
    """Eq. (12)-(20) at the current state for vehicle ``index`` having applied ``a_x``."""
    engaged = follower_engaged(world, index, intention, game)
    lane = int(world.lanes()[index])
    exclude = (index, 0) if engaged else (index,)
    ahead = nearest_ahead(world, lane, float(world.x[index]), exclude=exclude)
    ahead_car = None if ahead is None else Car(float(world.x[ahead]), float(world.v[ahead]))
    me = Follower(Car(float(world.x[index]), float(world.v[index])), world.styles[index].weights, ahead=ahead_car)
    t = np.zeros(1)
    total, _ = follower_cost_grid(
        me, np.array([world.x[0]]), np.array([world.v[0]]), t, np.array([a_x]), cruise_limit(world, index, engaged), game, engaged,
        v_cap=float(world.speed_limit),
    )
    return float(total.ravel()[0])
