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
from planners.game import follower_cost_now

from styles import Weights

from stackelberg_env.sim.commands import HostCommand
from stackelberg_env.sim.follower_setup import (  # noqa: F401 (the set-up's names, re-exported from their old home)
    cruise_limit,
    follower_batch,
    follower_cost_table,
    follower_cost_tables,
    follower_cost_tables_after,
)
from stackelberg_env.sim.perception import host_neighbours
from stackelberg_env.sim.world import World

__all__ = ["host_step_cost", "follower_step_cost", "follower_cost_table", "cruise_limit", "step_reward", "NONFINITE_REWARD", "follower_cost_tables", "follower_step_costs", "cycle_rewards", "follower_batch", "follower_cost_tables_after", "follower_cost_bound", "host_cost_bound", "collision_costs"]

# Reward given instead of -cost when a cost is not finite (it cannot be with clipped gaps and
# upsilon > 0; the guard keeps a reward a number whatever a user's custom parameters do).
NONFINITE_REWARD = -1e6


def _v_bar(v_max: float, host_x: float, host_v: float, lead: "tuple[float, float] | None", game: GameConfig) -> float:
    """Eq. (10) with the gap-aware bound of the decision game; lead : (X, v_x) of the vehicle ahead."""
    if lead is None:
        return float(v_max)
    bound = costs.gap_bounded_leader_speed(lead[0] - host_x - game.cost.l_v, lead[1], host_v, game.target_gap_min, game.target_gap_time)
    return float(costs.target_speed(v_max, bound))


def host_step_cost(world: World, signal: int, a_x: float, a_y: float, game: GameConfig) -> float:
    """Eq. (1)-(11) at the current state, with alpha = the host's committed signal.

    The vehicles are those of the host's game (:func:`~stackelberg_env.sim.perception.host_neighbours`,
    what :func:`~stackelberg_env.sim.perception.host_context` builds the Situation from). v_bar of
    eq. (10) is the decision game's gap-aware one: a vehicle ahead bounds it only while its gap is
    below ``GameConfig.target_gap_min + target_gap_time * v`` (see
    :func:`planners.costs.gap_bounded_leader_speed`), so the reward and the cost the host decides on agree.
    """
    nb = host_neighbours(world, game)
    xs, vs, _ = world.as_lists()
    p = game.cost
    hx, hv = xs[0], vs[0]
    v_max = float(world.speed_limit)
    side = nb.sides.get(signal) if signal != 0 else None
    alpha = signal if side is not None else 0
    if alpha == 0:
        ahead = nb.ahead
        safety = 0.0
    else:
        f, _, ahead = side
        safety = 0.0 if f is None else float(costs.lateral_safety(hx, hv, xs[f], vs[f], p))
    lead = (xs[ahead], vs[ahead]) if ahead is not None and xs[ahead] - hx <= game.ahead_range else None
    if alpha == 0 and lead is not None:
        safety = float(costs.host_longitudinal_safety(hx, hv, lead[0], lead[1], p))
    v_bar = _v_bar(v_max, hx, hv, lead, game)
    comfort = float(costs.host_comfort(alpha, a_x, a_y, p))
    efficiency = float(costs.efficiency_cost(hv, v_bar) + game.lane_speed_weight * costs.lane_speed_deficit(v_max, v_bar))
    return float(costs.host_cost(safety, comfort, efficiency, game.host_weights))


def follower_step_costs(world: World, indices: "np.ndarray | list[int]", intention: tuple[int, ...], a_x: np.ndarray, game: GameConfig) -> np.ndarray:
    """Eq. (12)-(20) at the current state for each follower of ``indices`` having applied its ``a_x``
    (:func:`planners.stackelberg.follower_cost_now`: the t = 0 instant of :func:`follower_cost_tables`)."""
    batch = follower_batch(world, indices, intention, game)
    return follower_cost_now(batch, float(world.x[0]), float(world.v[0]), np.asarray(a_x, dtype=float).reshape(-1), game)


def follower_step_cost(world: World, index: int, intention: tuple[int, ...], a_x: float, game: GameConfig) -> float:
    """Eq. (12)-(20) at the current state for vehicle ``index`` having applied ``a_x``."""
    return float(follower_step_costs(world, [index], intention, np.array([a_x]), game)[0])


def cycle_rewards(world: World, command: HostCommand, a_x: np.ndarray, game: GameConfig) -> np.ndarray:
    """Every vehicle's reward for the step just taken (row order of ``world``): -eq. (11) for the host,
    -eq. (20) for each follower (one vectorized evaluation); :data:`NONFINITE_REWARD` for a cost
    that is not finite."""
    cost = np.empty(world.n)
    cost[0] = host_step_cost(world, command.signal, command.a_x, command.a_y, game)
    if world.n > 1:
        cost[1:] = follower_step_costs(world, np.arange(1, world.n), command.intention, np.asarray(a_x, dtype=float)[1:], game)
    return np.where(np.isfinite(cost), -cost, NONFINITE_REWARD)


def step_reward(world: World, index: int, command: HostCommand, a_x: float, game: GameConfig) -> float:
    """Reward of vehicle ``index`` for the step just taken: -eq. (11) for the host (index 0), -eq. (20)
    for a follower; :data:`NONFINITE_REWARD` if the cost is not finite."""
    if index == 0:
        cost = host_step_cost(world, command.signal, command.a_x, command.a_y, game)
    else:
        cost = follower_step_cost(world, index, command.intention, a_x, game)
    return -cost if math.isfinite(cost) else NONFINITE_REWARD


def follower_cost_bound(weights: Weights, game: GameConfig, speed_limit: float) -> float:
    """An upper bound of one step's follower cost eq. (20) under ``weights``, whatever the state.

    Term by term: the proximity cost eq. (13) / (16), kappa_v * lambda / (dv^2 + upsilon) +
    kappa_s / (ds^2 + upsilon), is at most (kappa_v + kappa_s) / upsilon (lambda <= 1, squares >= 0),
    and eq. (12) takes one of the two (|alpha| in {0, 1}); the comfort eq. (17) is at most
    kappa_ax_ov * max(a_min^2, a_max^2) over the follower's action bounds; the efficiency eq. (18)
    (v - v_bar)^2 is at most v_limit^2, both speeds lying in [0, v_limit]. So

        C_f = w_s * max(kappa_v_log + kappa_s_log, kappa_v_lat + kappa_s_lat) / upsilon
              + w_c * kappa_ax_ov * max(a_min^2, a_max^2) + w_e * v_limit^2.
    """
    p = game.cost
    safety = max(p.kappa_v_log + p.kappa_s_log, p.kappa_v_lat + p.kappa_s_lat) / p.upsilon
    comfort = p.kappa_ax_ov * max(game.follower_accel_min**2, game.follower_accel_max**2)
    efficiency = float(speed_limit) ** 2
    return float(weights.safety * safety + weights.comfort * comfort + weights.efficiency * efficiency)


def host_cost_bound(game: GameConfig, a_y_max: float, speed_limit: float) -> float:
    """An upper bound of one step's host cost eq. (11), as :func:`follower_cost_bound`: safety eq. (2)
    / (5) at most max(kappa_v_log + kappa_s_log, kappa_v_lat + kappa_s_lat) / upsilon; comfort eq. (8)
    at most kappa_ax * max(a_min^2, a_max^2) + kappa_ay * a_y_max^2; efficiency eq. (9) plus our
    lane-speed term (:func:`planners.costs.lane_speed_deficit`) at most (1 + lane_speed_weight) * v_limit^2."""
    p, w = game.cost, game.host_weights
    safety = max(p.kappa_v_log + p.kappa_s_log, p.kappa_v_lat + p.kappa_s_lat) / p.upsilon
    comfort = p.kappa_ax * max(game.host_accel_min**2, game.host_accel_max**2) + p.kappa_ay * float(a_y_max) ** 2
    efficiency = (1.0 + game.lane_speed_weight) * float(speed_limit) ** 2
    return float(w.safety * safety + w.comfort * comfort + w.efficiency * efficiency)


def collision_costs(world: World, ended: "set[int] | frozenset[int]", remaining: int, game: GameConfig, a_y_max: float, hosts: "tuple[int, ...] | list[int]" = (0,)) -> np.ndarray:
    """The collision cost of every row of ``world`` (0 outside ``ended``): for a vehicle whose own
    crash (or, for the host, leaving the road) ended its episode with ``remaining`` steps left, the
    bound of its per-step cost (:func:`host_cost_bound` / :func:`follower_cost_bound`) times
    ``remaining``. It costs at least what the rest of the episode could have cost, so ending the
    episode by a crash never pays (our addition: the paper has no learner to deter). ``hosts``: the
    host rows (several in a multi-host scene, :mod:`stackelberg_env.sim.hosts`)."""
    out = np.zeros(world.n)
    limit = float(world.speed_limit)
    for i in ended:
        bound = host_cost_bound(game, a_y_max, limit) if i in hosts else follower_cost_bound(world.styles[i].weights, game, limit)
        out[i] = bound * max(int(remaining), 0)
    return out
