"""More than one host in a scene (issue 25 part 2; the paper has one host, its HV).

A scenario's hosts are its first ``n_hosts`` rows (:attr:`~stackelberg_env.scenarios.Scenario.n_hosts`);
every other module of the package reads a world with *one* host, in row 0. This module connects the
two by *views*: the view of host ``k`` (:func:`host_view`) is the world with row ``k`` moved to the
front, every other row in its order. In it host ``k`` is "the host" of every single-host rule (its
game, eq. (1)-(25); its MPC, eq. (26)-(42); the safety rule; the observations; the followers' costs
eq. (12)-(20) against it) and the other hosts are ordinary vehicles.

What a host treats as given
---------------------------
The hosts commit one after the other, front to back (:func:`turn_order`: larger X first, ties to
the lower row). In the view of host ``k`` every other host ``j`` that has committed a lane change
(its command announces exactly one side, toward a lane that exists) is given that change: it is
shown as a lane changer under way (a :class:`~stackelberg_env.sim.world.LaneManeuver` in its
lateral phase), so by the rule every lane changer keeps in :mod:`stackelberg_env.sim.perception`
it counts in both its lane and the lane it heads for, plays the side follower of the lane it heads
for (predicted by the host's response model as any follower, with the normal style's weights, a
host's style), and as a vehicle ahead it is predicted at its current X and speed (eq. 23, a = 0). A host
that has not committed yet in this cycle is shown with its last command. So the first host to
commit claims a gap; a host behind it sees the gap taken.

Which host concerns a follower
------------------------------
A follower responds to every commitment that concerns it (:func:`engaging_hosts`: the hosts that
announce a change into its lane with it as that side's follower, eq. 12 and 22). Its observation,
reward and lane choice are those of the view of :func:`concerning_host`: the first engaging host
in turn order, or, engaged by none, the nearest host by |dX| (ties to the lower row). Engaged by
two or more hosts, the built-in style follower best-responds to all their commitments at once
(:func:`planners.game.joint.joint_best_response`).

With one host every view is the world itself: single-host scenes run exactly as before.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Mapping, Sequence

import numpy as np

from planners.params import GameConfig

from stackelberg_env.sim.perception import follower_engaged
from stackelberg_env.sim.world import SIGNAL_TIME, KAPPA_MAX, LaneManeuver, World, _freeze, advance, change_duration, host_on_bend

__all__ = ["host_view", "view_row", "turn_order", "engaging_hosts", "concerning_host", "advance_hosts", "given_maneuver"]


def _permutation(n: int, k: int) -> list[int]:
    return [k] + [i for i in range(n) if i != k]


def view_row(i: int, k: int) -> int:
    """Row of world row ``i`` in the view of the host in row ``k``."""
    return 0 if i == k else (i + 1 if i < k else i)


# A host whose centre is this fraction of a lane width or more off its lane's centre straddles the
# neighbouring lane on that side: the other hosts see it in both (as a follower's lateral motion).
STRADDLE_FRACTION = 0.25


def given_maneuver(world: World, j: int, side: int) -> "LaneManeuver | None":
    """Host ``j``'s committed change toward ``side`` (-1 left, +1 right) as a lane change under way
    (module docstring), None for no side or a lane off the road. Without a side, a host off its
    lane's centre by :data:`STRADDLE_FRACTION` of a lane width or more is shown moving toward the
    lane on that side (it straddles both)."""
    lane = int(world.as_lists()[2][j])
    if side == 0:
        off = float(world.y[j]) - float(world.road.lane_center(lane))  # > 0: toward the left (lane - 1)
        if abs(off) >= STRADDLE_FRACTION * world.road.lane_width:
            side = -1 if off > 0 else 1
    target = lane + int(side)
    if side not in (-1, 1) or not 1 <= target <= world.road.n_lanes:
        return None
    y0, y1 = float(world.road.lane_center(lane)), float(world.road.lane_center(target))
    return LaneManeuver(lane, target, float(world.t) - SIGNAL_TIME, y0, y1, change_duration(y1 - y0))


def host_view(world: World, k: int, host_rows: Sequence[int], signals: "Mapping[int, int] | None" = None) -> World:
    """The view of the host in row ``k`` (module docstring): row ``k`` first, the other hosts of
    ``host_rows`` given their committed change (``signals``: host row -> -1 / 0 / +1). The world
    itself when it has one host. Kept with the snapshot per (k, signals)."""
    others = tuple((j, int((signals or {}).get(j, 0))) for j in host_rows if j != k)
    if not others:
        return world
    key = ("host_view", k, others)
    kept = world.derived.get(key)
    if kept is not None:
        return kept
    maneuvers = list(world.maneuvers) if world.maneuvers else [None] * world.n
    for j, side in others:
        if maneuvers[j] is None:
            maneuvers[j] = given_maneuver(world, j, side)
    order = np.array(_permutation(world.n, k), dtype=int)
    changes = {}
    for name in ("x", "y", "v", "phi", "length", "width", "cruise_speed"):
        changes[name] = np.asarray(getattr(world, name))[order]
    for name in ("names", "styles", "reactive"):
        value = getattr(world, name)
        changes[name] = tuple(value[i] for i in order)
    changes["maneuvers"] = tuple(maneuvers[i] for i in order)
    view = replace(world, **changes)
    _freeze(view)
    world.derived[key] = view
    return view


def turn_order(world: World, host_rows: Sequence[int]) -> list[int]:
    """The hosts' rows in the order they commit each cycle: front to back (larger X first), ties to
    the lower row."""
    xs = world.as_lists()[0]
    return sorted(host_rows, key=lambda j: (-xs[j], j))


def engaging_hosts(world: World, i: int, order: Sequence[int], intentions: Mapping[int, tuple], game: GameConfig, signals: "Mapping[int, int] | None" = None) -> list[int]:
    """The hosts (rows, in ``order``) whose announcement engages follower row ``i`` (eq. 12): in
    the host's view, it announces a change into ``i``'s lane and ``i`` is that side's follower."""
    out = []
    for k in order:
        intention = intentions.get(k, ())
        if intention and follower_engaged(host_view(world, k, order, signals), view_row(i, k), intention, game):
            out.append(k)
    return out


def concerning_host(world: World, i: int, order: Sequence[int], intentions: Mapping[int, tuple], game: GameConfig, signals: "Mapping[int, int] | None" = None) -> int:
    """The host whose view follower row ``i`` observes, is rewarded and chooses its lane in (module
    docstring): the first engaging host in turn order, else the nearest by |dX| (ties: lower row)."""
    if len(order) == 1:
        return order[0]
    engaged = engaging_hosts(world, i, order, intentions, game, signals)
    if engaged:
        return engaged[0]
    xs = world.as_lists()[0]
    return min(order, key=lambda k: (abs(xs[k] - xs[i]), k))


def advance_hosts(world: World, a_x: np.ndarray, a_y: "Mapping[int, float]", dt: float, v_min: float = 1.0, kappa_max: float = KAPPA_MAX) -> World:
    """:func:`~stackelberg_env.sim.world.advance` with several hosts: every host row of ``a_y``
    (row -> its lateral acceleration [m/s^2]) turns by the heading rate of eq. (32) with the limits
    of ``advance``; the other rows as ``advance`` moves them. On a curved road every host takes the
    host's step of ``advance`` (:func:`~stackelberg_env.sim.world.host_on_bend`: its heading turns
    in the plane and the road's tangent turns under it), so host row j moves as it would in row 0.
    With row 0 the only host it is ``advance`` itself."""
    rows = sorted(a_y)
    if rows == [0]:
        return advance(world, a_x, float(a_y[0]), dt, v_min, kappa_max)
    nxt = advance(world, a_x, float(a_y.get(0, 0.0)), dt, v_min, kappa_max)
    curved = world.road.curved
    phi = np.array(nxt.phi, dtype=float)
    moved = {"x": np.array(nxt.x, dtype=float), "y": np.array(nxt.y, dtype=float)} if curved else {}
    v = world.v.tolist()
    for j in rows:
        limit = abs(v[j]) * kappa_max
        turn = dt * min(max(float(a_y[j]) / max(v[j], v_min), -limit), limit)
        if not curved:
            phi[j] = float(world.phi[j]) + turn
        elif j != 0:  # row 0 took this step in advance; the others moved there as followers do
            moved["x"][j], moved["y"][j], phi[j] = host_on_bend(world, turn, dt, j)
    out = replace(nxt, phi=phi, **moved)
    _freeze(out)
    return out

