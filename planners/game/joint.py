"""A follower engaged by several hosts at once: its best response to their joint commitment.

Not in the paper (it has one host). When two or more hosts announce a change into a follower's
lane with it as that side's follower (eq. 12 with |alpha| = 1 for each), the follower minimizes
eq. (20) given all their commitments:

    J(a) = w_s sum_h S_h(a) + w_c C(a) + w_e E(a)                      (eq. 16, 17, 18-20)

* S_h : eq. (16), the lateral safety cost against host h on its committed track (constant a_x^h,
  eq. 23), summed over the hosts: each is a car it must keep clear of;
* C : eq. (17), kappa_ax^ov a^2, once (it has one acceleration);
* E : eq. (18) with v_bar of eq. (19) = min(v^max, v_ahead), v_ahead the speed of the slowest host
  ahead of it at that instant, or, with no host ahead, its own vehicle ahead's (as eq. 12-20 read
  with one engaging host, where the host ahead replaces the own leader).

Each term is evaluated on the follower's predicted track for each candidate a of its grid and
averaged over the decision instants; the minimum goes to the smallest |a| among near-ties (the
follower's tie rule, :func:`~planners.game.ties.smallest_best_response`). With one host this is
the engaged follower's cost of :func:`~planners.game.followers.follower_cost_batch` (a test
checks it).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from planners import costs
from planners.game.ties import smallest_best_response
from planners.params import GameConfig
from styles import Weights

FloatArray = NDArray[np.float64]

__all__ = ["joint_follower_costs", "joint_best_response"]


def joint_follower_costs(
    follower: "tuple[float, float, float]",
    weights: Weights,
    own_ahead: "tuple[float, float] | None",
    v_limit: float,
    hosts: "Sequence[tuple[float, float, float, float]]",
    t: FloatArray,
    grid: FloatArray,
    config: GameConfig,
) -> FloatArray:
    """J(a) of the module docstring, horizon-averaged, for every a of ``grid`` (n_a,).

    follower : (X [m], v_x [m/s], speed bound of its prediction [m/s]); own_ahead : (X, v_x) of its
    own vehicle ahead (the hosts left out) or None; v_limit : v^max of eq. (19) [m/s];
    hosts : (X, v_x, committed a_x, speed bound) of each engaging host; t : instants [s].
    """
    if not hosts:
        raise ValueError("joint_follower_costs: hosts must hold at least one engaging host")
    p = config.cost
    t = np.asarray(t, dtype=float)
    a = np.asarray(grid, dtype=float)
    fx, fv = costs.predict_longitudinal(follower[0], follower[1], a[:, None], t[None, :], follower[2])
    safety = np.zeros_like(fx)
    host_ahead_v = np.full_like(fx, np.inf)
    for hx0, hv0, ha, hcap in hosts:
        hx, hv = costs.predict_longitudinal(hx0, hv0, ha, t, hcap)
        hx, hv = hx[None, :], hv[None, :]
        safety = safety + costs.lateral_safety(hx, hv, fx, fv, p)
        host_ahead_v = np.where(hx > fx, np.minimum(host_ahead_v, hv), host_ahead_v)
    own_v = np.inf if own_ahead is None else float(own_ahead[1])
    v_ahead = np.where(np.isfinite(host_ahead_v), host_ahead_v, own_v)
    efficiency = costs.efficiency_cost(fv, costs.target_speed(v_limit, v_ahead))
    comfort = costs.obstacle_comfort(a[:, None], p)
    total = costs.obstacle_cost(safety, comfort, efficiency, weights)
    return total.sum(axis=-1) / t.size


def joint_best_response(
    follower: "tuple[float, float, float]",
    weights: Weights,
    own_ahead: "tuple[float, float] | None",
    v_limit: float,
    hosts: "Sequence[tuple[float, float, float, float]]",
    t: FloatArray,
    grid: FloatArray,
    config: GameConfig,
) -> float:
    """The follower's best response [m/s^2] to the joint commitment (module docstring)."""
    cost = joint_follower_costs(follower, weights, own_ahead, v_limit, hosts, t, grid, config)
    return smallest_best_response(cost, np.asarray(grid, dtype=float), config.tie_tolerance)
