"""The world's side of the game's follower costs, eq. (12)-(20): the set-up of a
:class:`~planners.game.FollowerBatch` from a :class:`~stackelberg_env.sim.world.World` (states,
own vehicles ahead, engagement of eq. 12, v^max of eq. 19, Table II weights) and the cost tables
on it. The costs themselves are :mod:`planners.game.followers`; this module only reads the world
(planners never import stackelberg_env, so the reading stays here). The built-in style follower
minimizes these tables and :mod:`stackelberg_env.sim.rewards` takes a follower's reward from them.
"""

from __future__ import annotations

import math
from dataclasses import fields

import numpy as np

from planners import costs
from planners.game import FollowerBatch, follower_cost_batch, follower_cost_batch_after
from planners.params import GameConfig
from styles import Weights

from stackelberg_env.sim.perception import engaged_followers, own_leaders
from stackelberg_env.sim.world import World

__all__ = ["cruise_limit", "follower_batch", "follower_cost_tables", "follower_cost_tables_after", "follower_cost_table"]


def cruise_limit(world: World, index: int, engaged: bool) -> float:
    """v^max of eq. (19) for a follower: the lane's speed limit while engaged; otherwise the speed it
    cruises at, max(current speed, its desired speed), capped by the limit (it keeps its speed)."""
    limit = float(world.speed_limit)
    return limit if engaged else _cruise_bound(float(world.v[index]), float(world.cruise_speed[index]), limit)


def _cruise_bound(v: float, desired: float, limit: float) -> float:
    """v^max of eq. (19) off engagement: max(v, desired) capped by the limit, at least 1e-6 m/s
    (numpy's max/min rules, as the vectorized set-up had them)."""
    return costs.scalar_maximum(costs.scalar_minimum(costs.scalar_maximum(v, desired), limit), 1e-6)


def _batch_of(world: World, idx: np.ndarray, intention: tuple[int, ...], game: GameConfig, weights: "list[Weights] | None") -> FollowerBatch:
    xs, vs, _ = world.as_lists()
    cruise_speed = world.cruise_speed.tolist()
    ids = idx.tolist()
    engaged_set = engaged_followers(world, intention, game)
    engaged = [i in engaged_set for i in ids]
    leaders = own_leaders(world, idx, np.array(engaged, dtype=bool)).tolist()
    w = [world.styles[i].weights for i in ids] if weights is None else list(weights)
    limit = float(world.speed_limit)
    rows = []
    for i, q, j, e in zip(ids, w, leaders, engaged):
        v_limit = limit if e else _cruise_bound(vs[i], cruise_speed[i], limit)  # eq. (19), as cruise_limit
        ahead = (xs[j], vs[j]) if j >= 0 else (math.inf, math.inf)
        rows.append((xs[i], vs[i], q.safety, q.comfort, q.efficiency, ahead[0], ahead[1], v_limit, limit))
    return FollowerBatch.from_rows(rows, engaged)


def follower_batch(world: World, indices: "np.ndarray | list[int]", intention: tuple[int, ...], game: GameConfig, weights: "list[Weights] | None" = None) -> FollowerBatch:
    """The vehicles of ``indices`` as a :class:`~planners.game.FollowerBatch`: their states,
    own vehicles ahead, engagement (eq. 12), v^max of eq. (19) and Table II weights (default: their
    styles').

    With the styles' weights, the set-up of every vehicle of the snapshot is kept with it
    (:attr:`World.derived`, per config and intention) and rows are taken from it: the reward of a
    step and the next cycle's responses, both on the same snapshot, set up once.
    """
    idx = np.asarray(indices, dtype=int)
    if weights is not None:
        return _batch_of(world, idx, intention, game, weights)
    key = ("follower_batch", id(game), tuple(intention))
    kept = world.derived.get(key)
    if kept is None or kept[0] is not game:
        # every follower (rows 1..n-1); the config is kept with it, so its id cannot be reused
        kept = world.derived[key] = (game, _batch_of(world, np.arange(1, world.n), intention, game, None))
    full = kept[1]
    if idx.tolist() == list(range(1, world.n)):
        return full  # all the followers, in row order
    rows = idx - 1
    if (rows < 0).any():
        return _batch_of(world, idx, intention, game, None)  # the host's own row was asked for
    return FollowerBatch(**{f.name: getattr(full, f.name)[rows] for f in fields(FollowerBatch)})


def follower_cost_tables(
    world: World,
    indices: "np.ndarray | list[int]",
    intention: tuple[int, ...],
    host_x: np.ndarray,
    host_v: np.ndarray,
    t: np.ndarray,
    accels: np.ndarray,
    game: GameConfig,
    weights: "list[Weights] | None" = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The cost eq. (12)-(20) of each follower of ``indices`` for each candidate acceleration at each
    instant, in one vectorized evaluation (:func:`planners.game.follower_cost_batch`).

    The one place where a follower's cost is set up from the world (:func:`follower_batch`): the
    style policy minimizes it (averaged over the decision horizon) and the reward is its value at
    the applied acceleration.
    host_x, host_v : the host's predicted position [m] and speed [m/s] at the instants ``t`` [s]
    accels : candidate accelerations [m/s^2], (n_a,) for all or (m, n_a) per follower;
    weights : Table II weights per follower (default: their styles')
    Returns (cost of shape (m, n_a, n_t), engaged flags (m,): the host announces a change into that
    follower's lane and it is that side's follower, |alpha| = 1 in eq. (12)).
    """
    batch = follower_batch(world, indices, intention, game, weights)
    return follower_cost_batch(batch, host_x, host_v, t, accels, game), batch.engaged


def follower_cost_tables_after(world: World, intention: tuple[int, ...], host_a_x: float, t: np.ndarray, accels: np.ndarray, game: GameConfig) -> tuple[np.ndarray, np.ndarray]:
    """:func:`follower_cost_tables` of every follower (rows 1..n-1) after the host committed to
    ``host_a_x`` [m/s^2]: its track over ``t`` is predicted with theirs in one evaluation
    (:func:`planners.game.follower_cost_batch_after`). Returns (cost (n-1, n_a, n_t), engaged)."""
    batch = follower_batch(world, np.arange(1, world.n), intention, game)
    xs, vs, _ = world.as_lists()
    total, _, _ = follower_cost_batch_after(batch, (xs[0], vs[0], float(host_a_x), float(world.speed_limit)), t, accels, game)
    return total, batch.engaged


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
    """:func:`follower_cost_tables` for one follower: (cost (n_a, n_t), engaged)."""
    total, engaged = follower_cost_tables(world, [index], intention, host_x, host_v, t, accels, game, None if weights is None else [weights])
    return total[0], bool(engaged[0])
