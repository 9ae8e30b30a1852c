"""Road, vehicle states and kinematics of the environment (the simulation side of eq. (32)-(35)).

Frame: X forward along the road, Y lateral from the right road edge, positive to
the left; heading phi counter-clockwise from +X. Lane delta (1 = leftmost) of an
n-lane road has its centre at Y = (n - delta + 0.5) * lane_width.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from functools import cached_property, lru_cache

import numpy as np
from numpy.typing import NDArray

from planners.mpc_model import plane_pose
from planners.potential_field import RoadField
from planners.road import piece_between
from styles import DrivingStyle

from stackelberg_env.scenarios import Scenario

FloatArray = NDArray[np.float64]

__all__ = [
    "World", "world_from_scenario", "advance", "collisions", "off_road", "lane_end_hits", "lane_end_ahead", "lane_exists_at", "lane_open_for_change", "host_on_bend", "without_vehicle", "MIN_TURN_RADIUS", "KAPPA_MAX",
    "LaneManeuver", "begin_lane_changes", "SIGNAL_TIME", "LATERAL_ACCEL_COMFORT", "MIN_CHANGE_DURATION", "MIN_CHANGE_SPEED",
]

# Smallest radius of the path a vehicle can drive [m] (a passenger car's turning circle, about 5 m),
# and the largest path curvature it gives [1/m]: the heading rate of :func:`advance` is at most
# |v_x| * KAPPA_MAX, so a vehicle at rest cannot turn. With |a_y| <= a_y_max = 2 m/s^2 (the host's
# action bound) the limit only binds below sqrt(a_y_max * MIN_TURN_RADIUS) = 3.2 m/s.
MIN_TURN_RADIUS = 5.0
KAPPA_MAX = 1.0 / MIN_TURN_RADIUS

# A follower's lane change (not in the paper, whose obstacle vehicles keep their lanes): the turn
# signal is on for SIGNAL_TIME [s] first, then the vehicle moves sideways along the minimum-jerk
# (quintic) profile of :class:`LaneManeuver`, whose duration keeps the peak lateral acceleration at
# LATERAL_ACCEL_COMFORT [m/s^2] and is never shorter than MIN_CHANGE_DURATION [s]. A change starts
# only at MIN_CHANGE_SPEED [m/s] or faster (a vehicle turns by driving along a curve).
SIGNAL_TIME = 1.0
LATERAL_ACCEL_COMFORT = 1.5
MIN_CHANGE_DURATION = 3.0
MIN_CHANGE_SPEED = 5.0
_QUINTIC_PEAK_ACCEL = 10.0 / math.sqrt(3.0)  # max |s''| of s(u) = 10u^3 - 15u^4 + 6u^5 on [0, 1]
_T_TOL = 1e-9  # [s] times of the step scheme are sums of dt: compared with this tolerance


@dataclass(frozen=True)
class LaneManeuver:
    """A follower's lane change under way: signal from ``t_signal`` [s], lateral motion from
    ``t_signal + SIGNAL_TIME`` for ``duration`` [s] from Y = ``y_from`` to ``y_to`` [m] (the target
    lane's centre). Lanes 1 = leftmost; ``direction`` -1 is a change to the left (the paper's alpha).

    Lateral profile (minimum jerk): Y(t) = y_from + (y_to - y_from) s(u), u = (t - t_move) / duration,
    s(u) = 10u^3 - 15u^4 + 6u^5, so lateral speed and acceleration are 0 at both ends and the peak
    |a_y| is (10 / sqrt 3) |dY| / duration^2 <= LATERAL_ACCEL_COMFORT.
    """

    from_lane: int
    to_lane: int
    t_signal: float
    y_from: float
    y_to: float
    duration: float

    @property
    def direction(self) -> int:
        return -1 if self.to_lane < self.from_lane else 1

    @property
    def t_move(self) -> float:
        return self.t_signal + SIGNAL_TIME

    def signalling(self, t: float) -> bool:
        """Still in the signal phase at ``t`` (no lateral motion yet)."""
        return t < self.t_move - _T_TOL

    def lateral(self, t: float) -> tuple[float, float]:
        """(Y [m], dY/dt [m/s]) at time ``t``."""
        u = min(max((t - self.t_move) / self.duration, 0.0), 1.0)
        dy = self.y_to - self.y_from
        s = u * u * u * (10.0 + u * (-15.0 + 6.0 * u))
        ds = 30.0 * u * u * (1.0 - u) * (1.0 - u)
        return self.y_from + dy * s, dy * ds / self.duration

    def finished(self, t: float) -> bool:
        return t >= self.t_move + self.duration - _T_TOL

    def band(self, half_width: float) -> tuple[float, float]:
        """The lateral band [m] the vehicle sweeps over the whole change (its footprint's half
        width ``half_width`` added on both sides)."""
        return min(self.y_from, self.y_to) - half_width, max(self.y_from, self.y_to) + half_width


def change_duration(dy: float) -> float:
    """Duration [s] of a lateral move by ``dy`` [m]: the peak lateral acceleration of the profile is
    LATERAL_ACCEL_COMFORT, but never shorter than MIN_CHANGE_DURATION."""
    return max(MIN_CHANGE_DURATION, math.sqrt(_QUINTIC_PEAK_ACCEL * abs(dy) / LATERAL_ACCEL_COMFORT))


@dataclass(frozen=True)
class World:
    """Snapshot of every vehicle; index 0 is the host. Arrays are never mutated in place.

    maneuvers : per vehicle, its :class:`LaneManeuver` under way or None (followers only; a world
        built by hand may leave it empty: nobody changes lanes)
    """

    t: float
    x: FloatArray
    y: FloatArray
    v: FloatArray
    phi: FloatArray
    length: FloatArray
    width: FloatArray
    names: tuple[str, ...]
    styles: tuple[DrivingStyle, ...]
    reactive: tuple[bool, ...]
    cruise_speed: FloatArray
    road: RoadField
    speed_limit: float
    maneuvers: tuple = ()  # per vehicle: its LaneManeuver under way or None; () (a world built by hand): none

    @property
    def n(self) -> int:
        return self.x.size

    def maneuver(self, i: int) -> "LaneManeuver | None":
        """Vehicle ``i``'s lane change under way (None: it keeps its lane)."""
        return self.maneuvers[i] if self.maneuvers else None

    @property
    def changing(self) -> bool:
        """Some vehicle has a lane change under way (signal or lateral motion)."""
        kept = self.derived.get("changing")
        if kept is None:
            kept = self.derived["changing"] = any(m is not None for m in self.maneuvers)
        return kept

    def signals(self) -> list[int]:
        """Turn signal of every vehicle: -1 left, +1 right, 0 off (the host's signal is its command's)."""
        return [0 if m is None else m.direction for m in self.maneuvers] if self.maneuvers else [0] * self.n

    def other_lanes(self) -> list[int]:
        """The second lane of every vehicle: while a follower straddles two lanes (the lateral motion of
        its change) the one its centre is not in, else its own lane. Perception counts a vehicle in
        both (:mod:`stackelberg_env.sim.perception`)."""
        kept = self.derived.get("other_lanes")
        if kept is None:
            lanes = self.as_lists()[2]
            kept = list(lanes)
            if self.changing:
                for i, m in enumerate(self.maneuvers):
                    if m is not None and not m.signalling(self.t):
                        kept[i] = m.to_lane if lanes[i] == m.from_lane else m.from_lane
            self.derived["other_lanes"] = kept
        return kept

    def lanes(self) -> NDArray[np.int64]:
        """Lane of each vehicle's centre (1 = leftmost); computed once per snapshot."""
        return self._lanes

    @cached_property
    def _lanes(self) -> NDArray[np.int64]:
        return self.road.lane_of(self.y)

    @cached_property
    def derived(self) -> dict:
        """Quantities derived from this snapshot, computed once and kept with it (key -> value).

        A snapshot is never mutated and every step makes a new one, so nothing here goes stale;
        several consumers of one cycle (rewards, the followers' policy, infos) share the work.
        """
        return {}

    def as_lists(self) -> tuple[list[float], list[float], list[int]]:
        """X [m], v_x [m/s] and lane of every vehicle as Python lists, kept with the snapshot: what
        the perception loops read (a list item costs a fraction of a numpy scalar)."""
        kept = self.derived.get("lists")
        if kept is None:
            kept = self.derived["lists"] = (self.x.tolist(), self.v.tolist(), self.lanes().tolist())
        return kept

    def lateral_lists(self) -> tuple[list[float], list[float], tuple[float, ...]]:
        """Y [m] and heading [rad] of every vehicle, and the road's lane centres Y [m] (lane 1
        first), as Python lists kept with the snapshot (for the one-vehicle observation)."""
        kept = self.derived.get("lateral_lists")
        if kept is None:
            kept = self.derived["lateral_lists"] = (self.y.tolist(), self.phi.tolist(), _lane_centres(self.road))
        return kept

    def __getstate__(self) -> dict:
        """Pickles and copies hold the fields only: what is derived is recomputed where it is needed
        (smaller to send to a worker, and a copy never shares the original's :attr:`derived`)."""
        return {k: v for k, v in self.__dict__.items() if k not in ("derived", "_lanes")}


@lru_cache(maxsize=16)
def _lane_centres(road: RoadField) -> tuple[float, ...]:
    """Y [m] of each lane's centre line, lane 1 first (read-only: a road's geometry does not change)."""
    return tuple(float(road.lane_center(lane)) for lane in range(1, road.n_lanes + 1))


def without_vehicle(world: World, i: int) -> World:
    """The world without vehicle ``i``: every per-vehicle field (an array or tuple of length n) loses row i.

    The per-vehicle fields are found from the dataclass itself, so a new field cannot be forgotten.
    """
    n = world.n
    keep = np.array([j for j in range(n) if j != i], dtype=int)
    changes = {}
    for f in fields(world):
        value = getattr(world, f.name)
        if isinstance(value, np.ndarray) and value.shape[:1] == (n,):
            changes[f.name] = value[keep]
        elif isinstance(value, tuple) and len(value) == n:
            changes[f.name] = tuple(value[j] for j in keep)
    out = replace(world, **changes)
    _freeze(out)
    return out


def _freeze(world: World) -> None:
    """Make the per-vehicle arrays of a snapshot the simulation made read-only: it is never changed,
    so what it derives (:attr:`World.derived`) stays true. Worlds built by hand are left as given."""
    for f in fields(world):
        value = getattr(world, f.name)
        if isinstance(value, np.ndarray):
            value.flags.writeable = False


def world_from_scenario(scenario: Scenario) -> World:
    road = RoadField(scenario.n_lanes, lane_width=scenario.lane_width, vehicle_width=scenario.host.width, geometry=scenario.road)
    vs = scenario.vehicles
    world = World(
        t=0.0,
        x=np.array([v.x for v in vs], dtype=float),
        y=np.array([float(road.lane_center(v.lane)) for v in vs]),
        v=np.array([v.speed for v in vs], dtype=float),
        phi=np.zeros(len(vs)),
        length=np.array([v.length for v in vs], dtype=float),
        width=np.array([v.width for v in vs], dtype=float),
        names=tuple(v.name for v in vs),
        styles=tuple(v.driving_style for v in vs),
        reactive=tuple(v.reactive for v in vs),
        cruise_speed=np.array([v.cruise_speed for v in vs], dtype=float),
        road=road,
        speed_limit=scenario.speed_limit,
        maneuvers=(None,) * len(vs),
    )
    _freeze(world)
    return world


def advance(world: World, a_x: FloatArray, host_a_y: float, dt: float, v_min: float = 1.0, kappa_max: float = KAPPA_MAX) -> World:
    """One forward-Euler step of eq. (35) for everyone.

    The host follows eq. (32) with (a_x[0], host_a_y); obstacle vehicles keep
    their lane (assumption c of Section II) and heading 0, except one with a lane change under way
    (:class:`LaneManeuver`, started by :func:`begin_lane_changes`; not in the paper), which moves
    along its lateral profile (:func:`_lateral_step`). Speeds stay in [0, speed_limit] (eq. 23).

    Heading rate (an addition to the paper's model): eq. (32)'s a_y / v_x, with v_x floored at
    ``v_min`` so it stays defined, and limited to |v_x| * ``kappa_max`` (:data:`KAPPA_MAX`, a
    :data:`MIN_TURN_RADIUS` of 5 m): a real vehicle turns by driving along a curve, so at rest it
    cannot turn, where the paper's rate would pivot it on the spot (and off the road). At the host's
    |a_y| <= 2 m/s^2 the limit binds only below 3.2 m/s, so the paper's cases are unchanged. The
    planner's prediction model (:mod:`planners.mpc`) keeps the paper's rate.

    On a curved road (:mod:`planners.road`) X, Y and phi are the road coordinates s, d and the heading
    relative to the road's tangent, and eq. (32) takes the curvature kappa(s) of the road:
    s' = v cos(phi) / (1 - kappa d), d' = v sin(phi), phi' = a_y / v - kappa s'. The followers
    take this step in the road's frame with heading 0 (they follow their lane); the host's step is
    the MPC's own (:func:`planners.mpc_model.rollout`: its absolute heading turns by dT a_y / v_x,
    it moves dT v_x along the mid-step heading in the plane, and its new position is mapped back to
    (s, d)), which is the same kinematics to second order in dT and keeps the plan and the world
    in step as they are on a straight road. A straight road runs the paper's equations unchanged
    (the same operations, the same numbers).
    """
    v = world.v
    if world.road.curved:
        x, y, phi, rate = _curved_kinematics(world, dt)
    else:
        x = world.x + dt * v * np.cos(world.phi)
        y = world.y + dt * v * np.sin(world.phi)
        phi, rate = world.phi + 0.0, None  # a new array; followers keep their heading (+ 0, as a zero heading rate gives)
    v0 = float(v[0])
    limit = abs(v0) * kappa_max
    turn = dt * min(max(host_a_y / max(v0, v_min), -limit), limit)
    if rate is None:
        phi[0] = world.phi[0] + turn
    else:
        x[0], y[0], phi[0] = host_on_bend(world, turn, dt)
    v_next = np.minimum(np.maximum(v + dt * np.asarray(a_x, dtype=float), 0.0), world.speed_limit)  # np.clip without its wrapper
    maneuvers = world.maneuvers
    if world.changing:
        maneuvers = _lateral_step(world, x, y, phi, v_next, world.t + dt, rate)
    for a in (x, y, v_next, phi):
        a.flags.writeable = False  # a snapshot is never changed: what it derives (World.derived) stays true
    nxt = World(
        t=world.t + dt, x=x, y=y, v=v_next, phi=phi, length=world.length, width=world.width, names=world.names,
        styles=world.styles, reactive=world.reactive, cruise_speed=world.cruise_speed, road=world.road, speed_limit=world.speed_limit,
        maneuvers=maneuvers,
    )
    return nxt


def _curved_kinematics(world: World, dt: float) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """(s, d, phi) after one Euler step on a curved road and each vehicle's kappa s' [rad/s] (the
    rate at which the road's tangent turns under it): eq. (32) in the road's frame (:func:`advance`)."""
    geometry = world.road.geometry
    v, phi = world.v, world.phi
    kappa = geometry.curvature(world.x)
    s_rate = v * np.cos(phi) / (1.0 - kappa * world.y)
    return world.x + dt * s_rate, world.y + dt * v * np.sin(phi), phi + 0.0, kappa * s_rate


def host_on_bend(world: World, turn: float, dt: float, i: int = 0) -> tuple[float, float, float]:
    """Host row ``i``'s (s, d, phi) after a step on a curved road that turns its absolute heading by
    ``turn`` [rad] (:func:`advance`): the MPC's step in the plane, mapped back to the road."""
    geometry = world.road.geometry
    s0, d0, v0 = float(world.x[i]), float(world.y[i]), float(world.v[i])
    pose = plane_pose(world.road, np.array([v0, float(world.phi[i]), s0, d0]))
    heading = float(pose[0]) + turn
    mid = float(pose[0]) + 0.5 * turn
    px, py = np.array([pose[1] + dt * v0 * math.cos(mid)]), np.array([pose[2] + dt * v0 * math.sin(mid)])
    hint = np.array([s0 + dt * v0])
    piece = piece_between(geometry, s0, s0 + dt * v0)
    s, d = (geometry if piece is None else piece).to_frenet(px, py, hint)
    return float(s[0]), float(d[0]), heading - float((geometry if piece is None else piece).heading(s)[0])


def _lateral_step(world: World, x: FloatArray, y: FloatArray, phi: FloatArray, v_next: FloatArray, t: float, turn: "FloatArray | None" = None) -> tuple:
    """Move every follower with a lane change under way to time ``t`` (in place on the new arrays).

    Such a vehicle's v is its speed along X: X advances by dt v, Y is the profile of its
    :class:`LaneManeuver`, and its heading (for the footprint the collision check sees) is
    atan2(dY/dt, v) with v floored at MIN_CHANGE_SPEED (on a curved road X is s, advancing by
    dt v / (1 - kappa d), ``turn`` given) (at most 19 degrees for a 3.75 m lane).
    A finished change ends on the target lane's centre, heading 0. Returns the new maneuvers."""
    dt = t - world.t
    out = list(world.maneuvers)
    scale = None if turn is None else world.road.geometry.s_rate_factor(world.x, world.y)
    for i, m in enumerate(world.maneuvers):
        if m is None:
            continue
        x[i] = world.x[i] + dt * world.v[i] * (1.0 if scale is None else float(scale[i]))
        if m.finished(t):
            y[i], phi[i], out[i] = m.y_to, 0.0, None
            continue
        y[i], rate = m.lateral(t)
        phi[i] = math.atan2(rate, max(float(v_next[i]), MIN_CHANGE_SPEED))
    return tuple(out)


def begin_lane_changes(world: World, requests: "dict[int, int]") -> World:
    """The world with the lane commands ``requests`` (vehicle index -> -1 left, 0 keep, +1 right) applied.

    A follower (never the host, index 0) without a change under way starts one toward an existing
    adjacent lane at MIN_CHANGE_SPEED or faster: its signal goes on now. A command other than the
    direction of a change still in its signal phase cancels it (the signal goes off); once the
    vehicle moves sideways the change is completed whatever it is told. Other commands are ignored
    (an announcement toward a lane that does not exist, as the host's; on a road with lanes that
    begin or end, also toward a lane that does not exist where the vehicle is, :func:`lane_exists_at`).
    Returns ``world`` itself when nothing changes."""
    current = list(world.maneuvers) if world.maneuvers else [None] * world.n
    changed = False
    lanes, t = world.as_lists()[2], world.t
    for i, cmd in requests.items():
        m = current[i]
        if i == 0 or (m is not None and not m.signalling(t)):
            continue
        if m is not None:
            if cmd != m.direction:
                current[i], changed = None, True
            continue
        target = lanes[i] + int(cmd)
        if cmd in (-1, 1) and lane_exists_at(world, i, target) and float(world.v[i]) >= MIN_CHANGE_SPEED:
            y0, y1 = float(world.y[i]), float(world.road.lane_center(target))
            current[i], changed = LaneManeuver(lanes[i], target, t, y0, y1, change_duration(y1 - y0)), True
    if not changed:
        return world
    out = replace(world, maneuvers=tuple(current))
    _freeze(out)
    return out


def _corners(world: World, i: int) -> FloatArray:
    c, s = np.cos(world.phi[i]), np.sin(world.phi[i])
    hl, hw = 0.5 * world.length[i], 0.5 * world.width[i]
    local = np.array([[hl, hw], [hl, -hw], [-hl, -hw], [-hl, hw]])
    rot = np.array([[c, -s], [s, c]])
    return local @ rot.T + np.array([world.x[i], world.y[i]])


def _overlap(a: FloatArray, b: FloatArray) -> bool:
    """Separating-axis test of two convex quadrilaterals."""
    for poly in (a, b):
        for k in range(4):
            edge = poly[(k + 1) % 4] - poly[k]
            axis = np.array([-edge[1], edge[0]])
            pa, pb = a @ axis, b @ axis
            if pa.max() < pb.min() or pb.max() < pa.min():
                return False
    return True


# Margin [m] added to the broad phases below, so that rounding in the bounds can only let more
# pairs through to the exact test, never fewer.
_BROAD_MARGIN = 1e-9


def collisions(world: World) -> list[tuple[int, int]]:
    """Pairs (i < j) of vehicles whose rectangular footprints overlap (touching counts).

    Broad phase: only pairs whose axis-aligned bounding boxes (half extents
    ``l/2 |cos phi| + w/2 |sin phi|`` along X and ``l/2 |sin phi| + w/2 |cos phi|`` along Y, which
    contain the footprint at any heading) meet go to the separating-axis test; they are found by
    sweeping the boxes in X order (sort and sweep), so cars side by side in adjacent lanes, or far
    apart, never reach it.
    """
    n = world.n
    if n < 2:
        return []
    x, y = world.x.tolist(), world.y.tolist()
    half_l, half_w = (0.5 * world.length).tolist(), (0.5 * world.width).tolist()
    ex, ey = [], []
    for phi, hl, hw in zip(world.phi.tolist(), half_l, half_w):
        if not math.isfinite(phi):  # no box: the exact test decides (it did before there was one)
            ex.append(math.inf), ey.append(math.inf)
            continue
        c, s = abs(math.cos(phi)), abs(math.sin(phi))
        ex.append(hl * c + hw * s + _BROAD_MARGIN)
        ey.append(hl * s + hw * c + _BROAD_MARGIN)
    near = lambda i, j: abs(y[i] - y[j]) <= ey[i] + ey[j] and abs(x[i] - x[j]) <= ex[i] + ex[j]  # noqa: E731
    rear = [xi - e for xi, e in zip(x, ex)]
    total = sum(rear)
    if total != total:  # a NaN rear edge cannot be sorted: every pair (a NaN box never meets)
        candidates = [(i, j) for i in range(n) for j in range(i + 1, n) if near(i, j)]
    else:
        order = sorted(range(n), key=rear.__getitem__)  # by the rear edge of the box
        candidates = []
        for a, i in enumerate(order):
            front, xi, yi, exi, eyi = x[i] + ex[i], x[i], y[i], ex[i], ey[i]
            for j in order[a + 1 :]:
                if rear[j] > front:
                    break  # this box and every later one start beyond i's front edge
                if abs(yi - y[j]) <= eyi + ey[j] and abs(xi - x[j]) <= exi + ex[j]:
                    candidates.append((min(i, j), max(i, j)))
    pairs = [(i, j) for i, j in sorted(candidates) if _overlap(_corners(world, i), _corners(world, j))]
    return pairs


def off_road(world: World, i: int) -> bool:
    """True when any corner of vehicle i lies outside [0, road width] laterally.

    A vehicle whose bounding box (the Y half extent of :func:`collisions`) lies inside the road is
    on it without computing its corners. On a road whose lanes end or begin the right edge is where
    the lanes at each corner's s end (:meth:`planners.road.RoadGeometry.right_edge`): a corner over
    a lane beyond its end is off the road.
    """
    phi, y = float(world.phi[i]), float(world.y[i])
    g = world.road.geometry
    spans = g is not None and bool(g.spans)
    if math.isfinite(phi) and not spans:
        extent = 0.5 * float(world.length[i]) * abs(math.sin(phi)) + 0.5 * float(world.width[i]) * abs(math.cos(phi)) + _BROAD_MARGIN
        if y - extent > 0.0 and y + extent < world.road.width:
            return False
    corners = _corners(world, i)
    ys = corners[:, 1]
    low = 0.0 if not spans else g.right_edge(corners[:, 0])
    return bool((ys < low).any() or ys.max() > world.road.width)


def lane_end_hits(world: World) -> list[int]:
    """The vehicles still in a lane at its end (or in a lane before it begins): the lane of the
    centre (:meth:`World.lanes`) does not exist at the front bumper's s. This counts as an event like
    a collision (issue 26): a lane end is a hard boundary, and a vehicle in that lane must stop
    before it. Empty on a road whose lanes all exist everywhere."""
    g = world.road.geometry
    if g is None or not g.spans:
        return []
    lanes = world.lanes()
    front = world.x + 0.5 * world.length
    count = g.lanes_at(front)
    return [i for i in range(world.n) if int(lanes[i]) > int(count[i])]


def lane_exists_at(world: World, i: int, lane: int) -> bool:
    """Lane ``lane`` exists where vehicle ``i`` is (at the s of its centre; issue 26: an on-ramp's
    lane before it begins, a dropped lane after its end do not)."""
    if not 1 <= lane <= world.road.n_lanes:
        return False
    g = world.road.geometry
    return g is None or not g.spans or g.lane_exists(lane, float(world.x[i]))


def lane_open_for_change(world: World, i: int, lane: int) -> bool:
    """Lane ``lane`` is there for the whole of a change of vehicle ``i`` into it (issue 26): it
    exists from the vehicle's rear now and, if it ends, its end lies beyond where the vehicle's
    front will be when the change is complete at its current speed (signal phase and lateral
    motion, :data:`SIGNAL_TIME` + :func:`change_duration` of one lane width). On a road whose lanes
    go on this is "the lane exists"."""
    if not lane_exists_at(world, i, lane):
        return False
    g = world.road.geometry
    span = None if g is None else g.span(lane)
    if span is None:
        return True
    half = 0.5 * float(world.length[i])
    s = float(world.x[i])
    reach = s + half + max(float(world.v[i]), 0.0) * (SIGNAL_TIME + change_duration(world.road.lane_width))
    return span.begin <= s - half and reach < span.end


def lane_end_ahead(world: World, i: int, lane: "int | None" = None) -> "float | None":
    """s [m] of the end of vehicle ``i``'s lane (the lane of its centre; or of ``lane``) ahead of
    its centre (None: that lane goes on). A vehicle in that lane must stop before it."""
    g = world.road.geometry
    if g is None or not g.spans:
        return None
    span = g.span(int(world.lanes()[i]) if lane is None else int(lane))
    if span is None or not math.isfinite(span.end) or span.end <= float(world.x[i]):
        return None
    return float(span.end)
