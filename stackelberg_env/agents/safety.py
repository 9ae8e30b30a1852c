"""The longitudinal safety rule of :mod:`planners.safety` applied to a vehicle of a World.

A vehicle's *path leaders* are the vehicles whose centre is ahead of its own and whose lateral
extent overlaps its own (each footprint's Y half extent ``l/2 |sin phi| + w/2 |cos phi|``, plus
``SafetyRule.lateral_margin``): the vehicles it can run into by going straight on. That includes
the host while it moves into a follower's lane, and, for the host, both lanes while it straddles
them. The bumper gap is measured along X between the footprints' X extents, speeds along X.
"""

from __future__ import annotations

import math

from planners.safety import SafetyRule, max_safe_accel

from stackelberg_env.sim.world import World

__all__ = ["path_leaders", "safe_accel_limit"]


def _extents(world: World, i: int) -> tuple[float, float]:
    """(X half extent, Y half extent) of vehicle i's footprint at its heading [m]."""
    phi = float(world.phi[i])
    c, s = abs(math.cos(phi)), abs(math.sin(phi))
    hl, hw = 0.5 * float(world.length[i]), 0.5 * float(world.width[i])
    return hl * c + hw * s, hl * s + hw * c


def path_leaders(world: World, i: int, rule: SafetyRule) -> list[tuple[int, float]]:
    """(index, bumper gap [m]) of every path leader of vehicle ``i`` (module docstring)."""
    xs, ys = world.x.tolist(), world.y.tolist()
    ex_i, ey_i = _extents(world, i)
    out = []
    for j in range(world.n):
        if j == i or not xs[j] > xs[i]:
            continue
        ex_j, ey_j = _extents(world, j)
        if abs(ys[j] - ys[i]) < ey_i + ey_j + rule.lateral_margin:
            out.append((j, xs[j] - xs[i] - ex_i - ex_j))
    return out


def _speed_x(world: World, i: int) -> float:
    return float(world.v[i]) * math.cos(float(world.phi[i]))


def safe_accel_limit(world: World, i: int, rule: SafetyRule, dt: float | None = None) -> float:
    """The largest acceleration [m/s^2] vehicle ``i`` may apply for one step: the minimum of
    :func:`planners.safety.max_safe_accel` over its path leaders (``inf`` without any, or with the
    rule disabled). dt : the step [s] (default ``rule.dt``)."""
    if not rule.enabled:
        return math.inf
    step = rule.dt if dt is None else dt
    v_i = _speed_x(world, i)
    limit = math.inf
    for j, gap in path_leaders(world, i, rule):
        limit = min(limit, max_safe_accel(gap, v_i, _speed_x(world, j), step, rule))
    return limit
