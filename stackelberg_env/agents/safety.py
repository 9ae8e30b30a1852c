"""The longitudinal safety rule of :mod:`planners.safety` applied to a vehicle of a World.

A vehicle's *path leaders* are the vehicles whose centre is ahead of its own and whose lateral
extent overlaps its own (each footprint's Y half extent ``l/2 |sin phi| + w/2 |cos phi|``, plus
``SafetyRule.lateral_margin``): the vehicles it can run into by going straight on. That includes
the host while it moves into a follower's lane, and, for the host, both lanes while it straddles
them. The bumper gap is measured along X between the footprints' X extents, speeds along X.

Lane-changing followers (not in the paper): a vehicle with a lane change under way counts with the
whole lateral band its change sweeps (:meth:`~stackelberg_env.sim.world.LaneManeuver.band`), from
its turn signal on: the drivers behind it in the target lane keep it in their path from the
signal, and it keeps the target lane's vehicles in its own. A built-in follower starts or keeps
signalling a change only when :func:`change_is_safe`: every pair it forms with the vehicles of the
band it will sweep (ahead: it the rear one; behind, its new followers: they the rear one) is in
the rule's safe set. A pair in that set stays in it while both apply admissible accelerations, so
such a change never causes a rear-end collision. (How hard the new follower would *like* to brake,
MOBIL's b_safe, is the "mobil" model's own comfort criterion, :func:`planners.idm.mobil_follower_choice`.)
"""

from __future__ import annotations

import math

from planners.safety import SafetyRule, is_admissible, max_safe_accel

from stackelberg_env.sim.world import World, lane_end_ahead, lane_exists_at, lane_open_for_change

__all__ = ["path_leaders", "safe_accel_limit", "lateral_guard", "change_is_safe", "lateral_bands"]


def _extents(world: World, i: int) -> tuple[float, float]:
    """(X half extent, Y half extent) of vehicle i's footprint at its heading [m]."""
    phi = float(world.phi[i])
    c, s = abs(math.cos(phi)), abs(math.sin(phi))
    hl, hw = 0.5 * float(world.length[i]), 0.5 * float(world.width[i])
    return hl * c + hw * s, hl * s + hw * c


def _footprints(world: World) -> tuple[list[float], list[float], list[tuple[float, float]], list[float]]:
    """X, Y, footprint half extents (:func:`_extents`) and speed along X of every vehicle, computed
    once per snapshot and kept in :attr:`World.derived` (every follower's limit of a cycle reads them)."""
    kept = world.derived.get("safety_footprints")
    if kept is None:
        extents = [_extents(world, j) for j in range(world.n)]
        kept = world.derived["safety_footprints"] = (world.x.tolist(), world.y.tolist(), extents, [_speed_x(world, j) for j in range(world.n)])
    return kept


def lateral_bands(world: World) -> list[tuple[float, float]]:
    """(lowest, highest) Y [m] of every vehicle's footprint, widened to the band its lane change sweeps
    while one is under way (module docstring); kept with the snapshot."""
    kept = world.derived.get("safety_bands")
    if kept is None:
        _, ys, extents, _ = _footprints(world)
        kept = [(y - e[1], y + e[1]) for y, e in zip(ys, extents)]
        for j, m in enumerate(world.maneuvers if world.changing else ()):
            if m is not None:
                lo, hi = m.band(extents[j][1])
                kept[j] = (min(lo, kept[j][0]), max(hi, kept[j][1]))
        world.derived["safety_bands"] = kept
    return kept


def path_leaders(world: World, i: int, rule: SafetyRule) -> list[tuple[int, float]]:
    """(index, bumper gap [m]) of every path leader of vehicle ``i`` (module docstring)."""
    if world.changing:
        return _band_leaders(world, i, lateral_bands(world)[i], rule)
    xs, ys, extents, _ = _footprints(world)
    x_i, y_i = xs[i], ys[i]
    ex_i, ey_i = extents[i]
    out = []
    for j in range(world.n):
        if j == i or not xs[j] > x_i:
            continue
        ex_j, ey_j = extents[j]
        if abs(ys[j] - y_i) < ey_i + ey_j + rule.lateral_margin:
            out.append((j, xs[j] - x_i - ex_i - ex_j))
    return out


def _band_leaders(world: World, i: int, band: tuple[float, float], rule: SafetyRule, behind: bool = False) -> list[tuple[int, float]]:
    """(index, bumper gap [m]) of the vehicles ahead of ``i`` (or, with ``behind``, at or behind it)
    whose lateral band overlaps ``band`` with ``rule.lateral_margin`` to spare."""
    xs, _, extents, _ = _footprints(world)
    bands = lateral_bands(world)
    x_i, ex_i = xs[i], extents[i][0]
    lo, hi = band
    out = []
    for j in range(world.n):
        if j == i or (xs[j] > x_i) == behind:
            continue
        if bands[j][0] < hi + rule.lateral_margin and lo < bands[j][1] + rule.lateral_margin:
            out.append((j, abs(xs[j] - x_i) - ex_i - extents[j][0]))
    return out


def change_is_safe(world: World, i: int, direction: int, rule: SafetyRule) -> bool:
    """True when the rule calls the gap safe for follower ``i`` changing one lane to ``direction``
    (-1 left, +1 right) and for its new followers (module docstring): in the band from its Y to the
    target lane's centre (its footprint's half width added), every vehicle ahead admits a
    full-braking stop of ``i`` and every vehicle at or behind it a full-braking stop behind ``i``
    (:func:`planners.safety.is_admissible` at -brake: the pair is in the rule's safe set). A lane
    off the road is never safe, nor a lane that is not there for the whole change (one that begins
    ahead or ends before the change is complete, :func:`~stackelberg_env.sim.world.lane_open_for_change`,
    issue 26), whether the rule is on or not; a disabled rule calls every other gap safe."""
    target = int(world.lanes()[i]) + direction
    if not lane_open_for_change(world, i, target):
        return False
    if not rule.enabled:
        return True
    _, ys, extents, speeds = _footprints(world)
    y1 = float(world.road.lane_center(target))
    band = (min(ys[i], y1) - extents[i][1], max(ys[i], y1) + extents[i][1])
    for j, gap in _band_leaders(world, i, band, rule):
        if not is_admissible(-rule.brake, gap, speeds[i], speeds[j], rule.dt, rule):
            return False
    for j, gap in _band_leaders(world, i, band, rule, behind=True):
        if not is_admissible(-rule.brake, gap, speeds[j], speeds[i], rule.dt, rule):
            return False
    return True


def _speed_x(world: World, i: int) -> float:
    return float(world.v[i]) * math.cos(float(world.phi[i]))


def safe_accel_limit(world: World, i: int, rule: SafetyRule, dt: float | None = None) -> float:
    """The largest acceleration [m/s^2] vehicle ``i`` may apply for one step: the minimum of
    :func:`planners.safety.max_safe_accel` over its path leaders (``inf`` without any, or with the
    rule disabled). dt : the step [s] (default ``rule.dt``). The end of its lane (the lane of its
    centre, :func:`~stackelberg_env.sim.world.lane_end_ahead`) is a path leader standing at the
    end: a built-in driver in a lane that ends stops before the end."""
    if not rule.enabled:
        return math.inf
    step = rule.dt if dt is None else dt
    speeds = _footprints(world)[3]
    v_i = speeds[i]
    limit = math.inf
    for j, gap in path_leaders(world, i, rule):
        limit = min(limit, max_safe_accel(gap, v_i, speeds[j], step, rule))
    end = lane_end_ahead(world, i)
    if end is not None:  # the end of its lane: a standing obstacle at the end (issue 26)
        gap = end - float(world.x[i]) - _footprints(world)[2][i][0]
        limit = min(limit, max_safe_accel(gap, v_i, 0.0, step, rule))
    return limit


# Lateral keep-clear rule of the host (not in the paper). Gains of the steer-back law
# a_y = -KP (Y - Y_lane) - KD dY/dt [1/s^2, 1/s], the longitudinal buffer [m] and the closing-speed
# look-ahead [s] of "alongside", the deadband [m] within which an off-centre host is not steered.
KP, KD = 2.0, 2.5
ALONGSIDE_BUFFER, ALONGSIDE_TIME, DEADBAND = 1.0, 1.0, 0.3


def _alongside(world: World, j: int, direction: float) -> bool:
    """Vehicle j is beside the host on the side ``direction`` (+1: larger Y, the left), not in its
    path, and overlaps it along X within the buffer and a second of closing."""
    xs, ys, vs = world.x.tolist(), world.y.tolist(), world.v.tolist()
    dy = (ys[j] - ys[0]) * direction
    if dy <= 0.0 or dy > 1.5 * world.road.lane_width:
        return False
    reach = 0.5 * (float(world.length[0]) + float(world.length[j])) + ALONGSIDE_BUFFER + ALONGSIDE_TIME * abs(vs[j] - vs[0])
    return abs(xs[j] - xs[0]) < reach


def lateral_guard(world: World, alpha: int, a_y: float, a_y_max: float) -> float:
    """The host's lateral acceleration [m/s^2] with the keep-clear rule: toward a side it is not
    changing to (alpha [-1 left, 0, +1 right]) where a vehicle is alongside, the host may not drift.

    The potential field of eq. (26)-(31) pushes the host away from a vehicle ahead or behind in its
    own lane, also sideways into an adjacent lane while the game says "keep the lane"; in the
    500-scene scan two hosts were pushed into a car alongside that way. When the host is off its
    lane centre by more than ``DEADBAND`` or moves sideways toward such a side, ``a_y`` is replaced
    by the steer-back law toward the lane centre wherever that law steers away harder; within
    ``[-a_y_max, a_y_max]``. Elsewhere ``a_y`` is returned unchanged.

    The road's edge is such a side too (issue 26's scan: a follower that changed into the host's
    lane close behind it pushed the host off the right edge of a lane that ends): where there is
    no lane on a side at the host's s, the same law applies once the host is off its lane centre
    toward that edge by more than ``DEADBAND`` (its sideways motion alone does not trigger it, so a
    change that arrives in an edge lane is not touched).
    """
    y, v, phi = float(world.y[0]), float(world.v[0]), float(world.phi[0])
    lane = int(world.lanes()[0])
    centre = float(world.road.lane_center(lane))
    offset, rate = y - centre, v * math.sin(phi)
    out = a_y
    for side in (-1, 1):
        if side == alpha:
            continue
        direction = -float(side)  # alpha = -1 (left) is +Y
        if not lane_exists_at(world, 0, lane + side):  # the road's edge on that side
            if offset * direction <= DEADBAND:
                continue
        elif offset * direction <= DEADBAND and rate * direction <= 0.0:
            continue
        elif not any(_alongside(world, j, direction) for j in range(1, world.n)):
            continue
        back = min(max(-KP * offset - KD * rate, -a_y_max), a_y_max)
        if back * direction < out * direction:
            out = back
    return out
