"""Who is around whom: neighbours per lane and the host's game situation (Section III.D).

The host's follower on a side is the vehicle of that lane nearest to it
longitudinally (|dX|) among those behind or alongside it (less than ``l_v`` in
front) within ``interaction_range``: it is the one that would end up behind
the host and whose reaction decides whether the lane change is safe (Case 1's
V2 behind, Case 3's V4 alongside). A vehicle clearly ahead does not have to
yield; it is the host's "vehicle ahead" in that lane (the nearest at least
``l_v`` in front).

Lane-changing traffic (not in the paper, whose obstacle vehicles keep their lanes, assumption c).
A vehicle counts in the lane of its centre and, while it moves sideways between two lanes (the
lateral motion of its :class:`~stackelberg_env.sim.world.LaneManeuver`), also in the other one
(``World.other_lanes``): it is a leader or a follower in both. What the host's game predicts a
lane-changing vehicle does: it completes its change, at its current X and speed (eq. 23 with
a = 0 for a vehicle ahead). So from its turn signal on, a vehicle plays the follower of the side
of its *destination* lane (eq. 22): one that signals into the host's target lane becomes that
side's follower when it is the nearest there, one that signals out of it stops being it. As a
vehicle ahead it counts in every lane it is in or heads for (its origin until it has left it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from planners.params import GameConfig
from planners.game import Car, Follower, Side, Situation

from stackelberg_env.sim.world import World

__all__ = ["lanes_here", "nearest_ahead", "nearest_behind", "lane_neighbours", "side_follower", "HostContext", "host_context", "HostNeighbours", "host_neighbours", "follower_engaged", "engaged_followers", "own_leaders"]


def _others(world: World) -> "list[int] | None":
    """The second lanes of :meth:`World.other_lanes`, None while nobody changes lanes (the fast path)."""
    return world.other_lanes() if world.changing else None


def _game_lanes(world: World) -> "list[int] | None":
    """The lane each vehicle plays in for the host's game: a lane changer's destination from its
    signal on (module docstring), else its own lane; None while nobody changes lanes."""
    if not world.changing:
        return None
    kept = world.derived.get("game_lanes")
    if kept is None:
        lanes = world.as_lists()[2]
        kept = world.derived["game_lanes"] = [lanes[j] if m is None else m.to_lane for j, m in enumerate(world.maneuvers)]
    return kept


def nearest_ahead(world: World, lane: int, x: float, exclude: tuple[int, ...] = (), min_dx: float = 0.0, heading: bool = False) -> int | None:
    """The vehicle of ``lane`` nearest ahead of X = ``x`` (0 < dX, dX >= ``min_dx``), lowest index on ties.

    A vehicle straddling two lanes is in both; with ``heading`` a lane changer also counts in the
    lane it signals into (the host's game, module docstring)."""
    xs, _, lanes = world.as_lists()
    others, heads = _others(world), (_game_lanes(world) if heading else None)
    best, best_dx = None, math.inf
    for j in range(len(xs)):
        if j in exclude:
            continue
        if lanes[j] != lane and (others is None or others[j] != lane) and (heads is None or heads[j] != lane):
            continue
        dx = xs[j] - x
        if dx > 0.0 and dx >= min_dx and dx < best_dx:
            best, best_dx = j, dx
    return best


def nearest_behind(world: World, lane: int, x: float, exclude: tuple[int, ...] = ()) -> int | None:
    """The vehicle of ``lane`` nearest behind or alongside X = ``x`` (dX <= 0), lowest index on ties
    (a vehicle straddling two lanes is in both)."""
    xs, _, lanes = world.as_lists()
    others = _others(world)
    best, best_dx = None, math.inf
    for j in range(len(xs)):
        if j in exclude or (lanes[j] != lane and (others is None or others[j] != lane)):
            continue
        dx = x - xs[j]
        if dx >= 0.0 and dx < best_dx:
            best, best_dx = j, dx
    return best


def lane_neighbours(world: World, slots: "tuple[tuple[int, str], ...]") -> np.ndarray:
    """Index of every vehicle's neighbour in each slot (lane offset, "ahead" | "behind"), or -1.

    Entry [i, k] is :func:`nearest_ahead` (or :func:`nearest_behind`) of lane ``lanes[i] + offset``
    at ``world.x[i]`` with ``exclude=(i,)``, None read as -1, for all vehicles and slots in one
    vectorized pass over the (n, n) pairs: the same distances (ahead: X_j - X_i > 0; behind:
    X_i - X_j >= 0, so a vehicle alongside is behind) and the same tie rule (the lowest index
    among equal distances). A lane off the road holds nobody: ``world.lanes()`` are on the road.
    A vehicle straddling two lanes is a neighbour in both (``World.other_lanes``).
    """
    n = world.n
    offsets, ahead = _slot_arrays(tuple(slots))
    if n == 0:
        return np.zeros((0, len(slots)), dtype=np.int64)
    lanes = world.lanes()
    dx = world.x[None, :] - world.x[:, None]  # X_j - X_i
    dx.flat[:: n + 1] = np.nan  # a vehicle is not its own neighbour: NaN fails both tests below
    # distance along the slot's side: X_j - X_i ahead, X_i - X_j behind (negation is exact)
    dist = np.where(ahead, dx, -dx)
    member = (lanes[None, :] - lanes[:, None]) == offsets
    if world.changing:
        member = member | ((np.asarray(world.other_lanes())[None, :] - lanes[:, None]) == offsets)
    ok = np.where(ahead, dx > 0.0, dx <= 0.0) & member
    # an infinite distance never beats the scalar search's initial best (inf): "not found" both ways
    masked = np.where(ok, dist, np.inf)
    best = masked.argmin(axis=2)
    return np.where(masked.min(axis=2) < np.inf, best, -1).T


@lru_cache(maxsize=8)
def _slot_arrays(slots: "tuple[tuple[int, str], ...]") -> tuple[np.ndarray, np.ndarray]:
    """(lane offsets, is "ahead") of ``slots``, shaped (slot, 1, 1) to broadcast over (i, j); read-only."""
    for _, where in slots:
        if where not in ("ahead", "behind"):
            raise ValueError(f"lane_neighbours: a slot's side must be 'ahead' or 'behind', got {where!r}")
    offsets = np.array([int(offset) for offset, _ in slots], dtype=np.int64).reshape(-1, 1, 1)
    ahead = np.array([where == "ahead" for _, where in slots], dtype=bool).reshape(-1, 1, 1)
    offsets.flags.writeable = False
    ahead.flags.writeable = False
    return offsets, ahead

def side_follower(world: World, host: int, lane: int, config: GameConfig) -> int | None:
    """The follower of the host's game for lane ``lane``: nearest by |dX| among vehicles behind or
    alongside the host (dX < l_v) within the interaction range. A lane changer plays in the lane it
    signals into (module docstring)."""
    xs, _, lanes = world.as_lists()
    lanes = _game_lanes(world) or lanes
    xh, l_v, reach = xs[host], config.cost.l_v, config.interaction_range
    best, best_d = None, math.inf
    for j in range(len(xs)):
        if j == host or lanes[j] != lane:
            continue
        if xs[j] - xh >= l_v:
            continue
        d = abs(xs[j] - xh)
        if d <= reach and d < best_d:
            best, best_d = j, d
    return best


def _car(world: World, j: int | None) -> Car | None:
    if j is None:
        return None
    xs, vs, _ = world.as_lists()
    return Car(xs[j], vs[j])


def lanes_here(world: World, host: int = 0) -> int:
    """How many lanes the host's game sees at its position: those that exist at its s (lanes that
    begin or end, :mod:`planners.road`; only the rightmost ones do, so they are 1 .. this number),
    at least its own lane; ``n_lanes`` on a road whose lanes exist everywhere."""
    g = world.road.geometry
    if g is None or not g.spans:
        return world.road.n_lanes
    return max(int(g.lanes_at(world.as_lists()[0][host])), world.as_lists()[2][host])


def _lane_ends(world: World, lane: int, host: int) -> tuple:
    """((lane offset, s of its end), ...) of the host's lane and its neighbours that end ahead of it
    (``Situation.lane_ends``); () on a road whose lanes go on."""
    g = world.road.geometry
    if g is None or not g.spans:
        return ()
    x = world.as_lists()[0][host]
    out = []
    for alpha in (0, -1, 1):
        span = g.span(lane + alpha)
        if span is not None and x < span.end and math.isfinite(span.end):
            out.append((alpha, float(span.end)))
    return tuple(out)


def _with_lane_end(world: World, lane: int, host: int, car: Car | None) -> Car | None:
    """``car`` (a vehicle ahead of the host in ``lane``), or the end of ``lane`` ahead of the host if
    that is nearer: a car standing with its rear at the end (issue 26's lane end in the host's game,
    a departure from the paper, whose lanes go on: the costs of staying in a lane that ends, eq. (2)
    and the gap-aware eq. (10), then rise as its end approaches, a deadline)."""
    g = world.road.geometry
    if g is None or not g.spans:
        return car
    span = g.span(lane)
    x = world.as_lists()[0][host]
    if span is None or not x < span.end:
        return car
    end = Car(span.end + 0.5 * float(world.length[host]), 0.0)
    return end if car is None or end.x < car.x else car


@dataclass(frozen=True)
class HostContext:
    """The host's Situation plus which vehicle index plays the follower on each side."""

    situation: Situation
    followers: dict[int, int]  # alpha -> vehicle index


@dataclass(frozen=True)
class HostNeighbours:
    """Who is who around the host, as vehicle indices (None: nobody).

    ahead : its vehicle ahead in its own lane; sides : alpha -> (follower, the follower's own vehicle
    ahead, the host's vehicle ahead in that lane other than the follower) for each adjacent lane
    that exists (Section III.D, the module docstring).
    """

    ahead: int | None
    sides: dict[int, tuple[int | None, int | None, int | None]]


def host_neighbours(world: World, config: GameConfig, host: int = 0) -> HostNeighbours:
    """:class:`HostNeighbours` of the host, kept with the world snapshot (per config)."""
    key = ("host_neighbours", id(config), host)
    kept = world.derived.get(key)
    if kept is not None and kept[0] is config:
        return kept[1]
    xs, _, lanes = world.as_lists()
    lane, hx = lanes[host], xs[host]
    sides = {}
    n_lanes = lanes_here(world, host)
    for alpha in (-1, 1):
        target = lane + alpha
        if not 1 <= target <= n_lanes:
            continue
        f = side_follower(world, host, target, config)
        f_ahead = None if f is None else nearest_ahead(world, target, xs[f], exclude=(host, f), heading=True)
        s_ahead = nearest_ahead(world, target, hx, exclude=(host,) + ((f,) if f is not None else ()), min_dx=config.cost.l_v, heading=True)
        sides[alpha] = (f, f_ahead, s_ahead)
    found = HostNeighbours(nearest_ahead(world, lane, hx, exclude=(host,), heading=True), sides)
    world.derived[key] = (config, found)  # the config is kept, so its id cannot be reused
    return found


def host_context(
    world: World,
    config: GameConfig,
    weights_of: "callable",
    lateral_accel: dict[int, float] | None = None,
    host: int = 0,
) -> HostContext:
    """Build the :class:`~planners.stackelberg.Situation` of the host from the world.

    weights_of : vehicle index -> Weights (the response model's view of that driver)
    lateral_accel : alpha -> |a_y| fed back by the MPC (Fig. 7)
    """
    nb = host_neighbours(world, config, host)
    lane = world.as_lists()[2][host]
    sides: dict[int, Side | None] = {-1: None, 1: None}
    followers: dict[int, int] = {}
    for alpha, (f, f_ahead, s_ahead) in nb.sides.items():
        follower = None
        if f is not None:
            followers[alpha] = f
            follower = Follower(_car(world, f), weights_of(f), ahead=_car(world, f_ahead), name=world.names[f])
        a_y = None if lateral_accel is None else lateral_accel.get(alpha)
        ahead = _with_lane_end(world, lane + alpha, host, _car(world, s_ahead))
        sides[alpha] = Side(follower=follower, ahead=ahead, lateral_accel=a_y)
    situation = Situation(
        host=_car(world, host),
        lane=lane,
        n_lanes=lanes_here(world, host),
        v_max=float(world.speed_limit),
        ahead=_with_lane_end(world, lane, host, _car(world, nb.ahead)),
        lane_ends=_lane_ends(world, lane, host),
        left=sides[-1],
        right=sides[1],
    )
    return HostContext(situation, followers)


def _announced_follower(world: World, side: int, config: GameConfig, host: int) -> int | None:
    """The follower of the host's game for the announced ``side`` (-1 left, +1 right): the one
    :func:`host_neighbours` keeps with the snapshot; None for no side or a lane off the road."""
    side = int(side)
    if side in (-1, 1):
        entry = host_neighbours(world, config, host).sides.get(side)
        return None if entry is None else entry[0]
    target = world.as_lists()[2][host] + side
    return side_follower(world, host, target, config) if side != 0 and 1 <= target <= lanes_here(world, host) else None


def engaged_followers(world: World, intention: "tuple[int, ...]", config: GameConfig, host: int = 0) -> frozenset[int]:
    """Every vehicle :func:`follower_engaged` is true for (the announced sides' followers)."""
    found = (_announced_follower(world, side, config, host) for side in intention)
    return frozenset(j for j in found if j is not None)


# Up to this many vehicles own_leaders asks nearest_ahead for each one (a few list items each); from
# there on one vectorized pass over the (m, n) pairs is cheaper.
_SCALAR_LEADERS_UP_TO = 12


def own_leaders(world: World, indices: np.ndarray, skip_host: np.ndarray) -> np.ndarray:
    """For each vehicle of ``indices``, the nearest vehicle strictly ahead in its own lane (index, or
    -1 for none), the host left out where ``skip_host``: :func:`nearest_ahead` with
    ``exclude=(i, 0)`` or ``(i,)`` (ties to the lower index), in one vectorized pass in larger scenes.
    A vehicle straddling two lanes leads in both, and follows the leaders of both."""
    indices = np.asarray(indices, dtype=int)
    skip = np.asarray(skip_host, dtype=bool)
    if world.changing:
        return _straddle_leaders(world, indices, skip)
    if world.n <= _SCALAR_LEADERS_UP_TO:
        xs, _, lanes = world.as_lists()
        found = [nearest_ahead(world, lanes[i], xs[i], exclude=(i, 0) if s else (i,)) for i, s in zip(indices.tolist(), skip.tolist())]
        return np.array([-1 if j is None else j for j in found], dtype=np.int64)
    lanes = world.lanes()
    dx = world.x[None, :] - world.x[indices][:, None]
    ok = (lanes[None, :] == lanes[indices][:, None]) & (dx > 0.0)
    ok[np.arange(indices.size), indices] = False
    ok[:, 0] &= ~skip
    masked = np.where(ok, dx, np.inf)
    best = np.argmin(masked, axis=1)
    return np.where(np.isfinite(masked[np.arange(indices.size), best]), best, -1)


def _straddle_leaders(world: World, indices: np.ndarray, skip: np.ndarray) -> np.ndarray:
    """:func:`own_leaders` while some vehicle straddles two lanes: j leads i when one of j's lanes
    is one of i's, j strictly ahead (nearest, lowest index on ties)."""
    lanes, others = world.lanes(), np.asarray(world.other_lanes())
    li, oi = lanes[indices][:, None], others[indices][:, None]
    share = (lanes[None, :] == li) | (lanes[None, :] == oi) | (others[None, :] == li) | (others[None, :] == oi)
    dx = world.x[None, :] - world.x[indices][:, None]
    ok = share & (dx > 0.0)
    ok[np.arange(indices.size), indices] = False
    ok[:, 0] &= ~skip
    masked = np.where(ok, dx, np.inf)
    best = np.argmin(masked, axis=1) if indices.size else np.zeros(0, dtype=np.int64)
    return np.where(np.isfinite(masked[np.arange(indices.size), best]), best, -1)


def follower_engaged(world: World, index: int, intention: "tuple[int, ...]", config: GameConfig, host: int = 0) -> bool:
    """True when the host announces a change into ``index``'s lane and ``index`` is that side's follower."""
    return index != host and any(_announced_follower(world, side, config, host) == index for side in intention)
