"""Road geometry beyond a straight segment: curves, lanes that begin and end (issue 26).

The paper's assumption b ("only lane change scenario and straight lane scenarios are considered")
is lifted here. A road is a reference line (the right edge of its widest cross-section, the Y = 0
line of :mod:`planners.potential_field`) made of segments, each straight or an arc of constant
curvature, and ``n_lanes`` lanes of one width beside it; the rightmost lanes may exist only on an
interval of s (an on-ramp's acceleration lane that begins and ends, a lane drop).

Coordinates (Frenet frame): every vehicle keeps (s, d): s the arc length along the reference line
[m], d the offset to its left [m] (the X and Y of the straight road: on a straight road starting at
the origin heading +X the map (s, d) -> (X, Y) is the identity). The plane's (X, Y) and heading
are used for pictures, and by the MPC to roll its model out (:mod:`planners.mpc_model`).

Kinematics in the frame (eq. (32) and (35) are written for a straight road; on a road of
curvature kappa(s) they become, phi the heading relative to the road's tangent):

    s' = v cos(phi) / (1 - kappa d),   d' = v sin(phi),   phi' = a_y / v - kappa s'.

At kappa = 0 these are eq. (32) exactly.

Only the rightmost lanes may begin or end (an on-ramp joins from the right, the right lane
drops); lane 1 (the leftmost) and every lane left of a lane that exists everywhere exist
everywhere, so the lanes present at any s are 1 .. k, contiguous.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .checks import finite

FloatArray = NDArray[np.float64]

__all__ = ["Segment", "LaneSpan", "RoadGeometry", "Piece", "piece_between", "road_from_spec", "ROAD_KEYS", "MAX_CURVATURE"]

# Largest |curvature| a road segment may have [1/m]: a radius of 50 m (a tight motorway ramp);
# the kinematics above need 1 - kappa d > 0 across the road (d <= 5 lanes of 5 m).
MAX_CURVATURE = 1.0 / 50.0


def _real(owner: str, name: str, value: object, low: float | None = None, strict: bool = False) -> float:
    return finite(owner, name, value, low, strict, numpy_ok=True)


@dataclass(frozen=True)
class Segment:
    """One piece of the reference line: ``length`` [m] (> 0) at constant ``curvature`` [1/m]
    (0 straight, > 0 bending left, |curvature| <= MAX_CURVATURE)."""

    length: float
    curvature: float = 0.0

    def __post_init__(self) -> None:
        _real("Segment", "length", self.length, 0.0, strict=True)
        _real("Segment", "curvature", self.curvature)
        if abs(self.curvature) > MAX_CURVATURE:
            raise ValueError(f"Segment: curvature must lie in [-{MAX_CURVATURE:g}, {MAX_CURVATURE:g}] 1/m (radius >= 50 m), got {self.curvature!r}")


@dataclass(frozen=True)
class LaneSpan:
    """Lane ``lane`` (1 = leftmost) exists for ``begin`` <= s <= ``end`` only [m] (-inf / inf: open)."""

    lane: int
    begin: float = -math.inf
    end: float = math.inf

    def __post_init__(self) -> None:
        if isinstance(self.lane, bool) or not isinstance(self.lane, int) or self.lane < 2:
            raise ValueError(f"LaneSpan: lane must be an integer >= 2 (lane 1, the leftmost, exists everywhere), got {self.lane!r}")
        for name in ("begin", "end"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or math.isnan(v):
                raise ValueError(f"LaneSpan: {name} must be a number (or +-inf), got {v!r}")
        if not self.begin < self.end:
            raise ValueError(f"LaneSpan: begin must be < end, got begin={self.begin}, end={self.end}")


@dataclass(frozen=True)
class RoadGeometry:
    """The road's shape and where its lanes exist.

    n_lanes : lanes of the widest cross-section (1..5); lane_width [m]
    segments : the reference line from s = ``start``; before ``start`` and after the last segment it
        goes on straight along its tangent (no segments: a straight road)
    start : s [m] where the first segment begins; the line is placed so that its point at s = 0 is
        the origin with heading +X (on a straight road (s, d) = (X, Y))
    spans : the lanes that exist on an interval only (:class:`LaneSpan`), rightmost lanes only
    """

    n_lanes: int
    lane_width: float = 3.5
    segments: tuple[Segment, ...] = ()
    start: float = 0.0
    spans: tuple[LaneSpan, ...] = ()

    def __post_init__(self) -> None:
        if isinstance(self.n_lanes, bool) or not isinstance(self.n_lanes, int) or not 1 <= self.n_lanes <= 5:
            raise ValueError(f"road: n_lanes must be an integer in [1, 5], got {self.n_lanes!r}")
        _real("road", "lane_width", self.lane_width, 0.0, strict=True)
        _real("road", "start", self.start)
        object.__setattr__(self, "segments", tuple(self.segments))
        object.__setattr__(self, "spans", tuple(sorted(self.spans, key=lambda p: p.lane)))
        for seg in self.segments:
            if not isinstance(seg, Segment):
                raise ValueError(f"road: segments must be Segment values, got {seg!r}")
            if abs(seg.curvature) * self.n_lanes * self.lane_width >= 0.5:
                raise ValueError(f"road: curvature {seg.curvature} is too tight for a {self.n_lanes}-lane road (radius must exceed twice its width)")
        lanes = [p.lane for p in self.spans]
        if len(set(lanes)) != len(lanes):
            raise ValueError(f"road: one span per lane, got lanes {lanes}")
        for p in self.spans:
            if p.lane > self.n_lanes:
                raise ValueError(f"road: span of lane {p.lane} on a road of {self.n_lanes} lanes (lanes are 1..{self.n_lanes})")
        # only the rightmost lanes are partial: every lane right of a partial one is partial too and
        # exists only where the lane left of it does
        for p in self.spans:
            for q in range(p.lane + 1, self.n_lanes + 1):
                right = self.span(q)
                if right is None or right.begin < p.begin or right.end > p.end:
                    raise ValueError(
                        f"road: lane {q} must exist only where lane {p.lane} does (only the rightmost lanes begin or end), "
                        f"got lane {p.lane} on [{p.begin}, {p.end}]" + ("" if right is None else f" and lane {q} on [{right.begin}, {right.end}]")
                    )

    def __hash__(self) -> int:  # kept: a road is a key of the field's caches, hashed every plan
        kept = self.__dict__.get("_hash")
        if kept is None:
            kept = self.__dict__["_hash"] = hash((self.n_lanes, self.lane_width, self.segments, self.start, self.spans))
        return kept

    # -- lanes -----------------------------------------------------------------------------------
    @property
    def width(self) -> float:
        return self.n_lanes * self.lane_width

    @property
    def curved(self) -> bool:
        """Some segment bends (the kinematics then carry the curvature terms)."""
        return any(seg.curvature != 0.0 for seg in self.segments)

    def span(self, lane: int) -> LaneSpan | None:
        for p in self.spans:
            if p.lane == lane:
                return p
        return None

    def lane_exists(self, lane: int, s: float) -> bool:
        """Lane ``lane`` exists at ``s`` (a lane off the cross-section never does)."""
        if not 1 <= lane <= self.n_lanes:
            return False
        p = self.span(lane)
        return p is None or p.begin <= s <= p.end

    def lanes_at(self, s: ArrayLike) -> NDArray[np.int64]:
        """How many lanes exist at ``s`` (lanes 1 .. that number)."""
        s = np.asarray(s, dtype=float)
        count = np.full(s.shape, self.n_lanes, dtype=np.int64)
        for p in reversed(self.spans):  # the rightmost first
            count = np.where((s < p.begin) | (s > p.end), np.minimum(count, p.lane - 1), count)
        return count

    def right_edge(self, s: ArrayLike) -> FloatArray:
        """d [m] of the road's right edge at ``s`` (0 where every lane exists)."""
        return (self.n_lanes - self.lanes_at(s)) * self.lane_width

    def lane_ends(self) -> tuple[tuple[int, float], ...]:
        """(lane, s of its end) of every lane that ends."""
        return tuple((p.lane, p.end) for p in self.spans if math.isfinite(p.end))

    # -- the reference line ------------------------------------------------------------------------
    @cached_property
    def _table(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        """Per piece (a straight lead-in before ``start``, the segments, a straight run-out): the s it
        covers from, curvature, the s of its base pose and that pose (X, Y, heading), placed so that
        the pose at s = 0 is the origin heading +X. Read-only."""
        kappas = [0.0] + [seg.curvature for seg in self.segments] + [0.0]
        ends = self.start + np.concatenate([[0.0], np.cumsum([seg.length for seg in self.segments])])
        s_from = np.concatenate([[-np.inf], ends])
        base = np.concatenate([[self.start], ends])
        poses = [(0.0, 0.0, 0.0)]  # at s = start, before the shift
        for seg in self.segments:
            poses.append(_advance_pose(poses[-1], seg.length, seg.curvature))
        poses = [poses[0]] + poses
        k0 = max(int(np.searchsorted(s_from, 0.0, side="right")) - 1, 0)
        x0, y0, h0 = _advance_pose(poses[k0], 0.0 - base[k0], kappas[k0])
        c, s = math.cos(h0), math.sin(h0)
        shifted = np.array([((px - x0) * c + (py - y0) * s, -(px - x0) * s + (py - y0) * c, ph - h0) for px, py, ph in poses])
        out = (s_from, np.array(kappas), base, shifted[:, 0].copy(), shifted[:, 1].copy(), shifted[:, 2].copy())
        for a in out:
            a.flags.writeable = False
        return out

    def _piece(self, s: FloatArray) -> NDArray[np.int64]:
        return np.maximum(np.searchsorted(self._table[0], s, side="right") - 1, 0)

    def curvature(self, s: ArrayLike) -> FloatArray:
        """kappa(s) of the reference line [1/m]."""
        s = np.asarray(s, dtype=float)
        if not self.segments:
            return np.zeros(s.shape)
        return self._table[1][self._piece(s)]

    def heading(self, s: ArrayLike) -> FloatArray:
        """Heading theta(s) of the reference line's tangent [rad]."""
        s = np.asarray(s, dtype=float)
        if not self.segments:
            return np.zeros(s.shape)
        _, kap, base, _, _, h = self._table
        k = self._piece(s)
        return h[k] + kap[k] * (s - base[k])

    def to_xy(self, s: ArrayLike, d: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Plane position (X, Y) [m] of road coordinates (s, d)."""
        s, d = np.broadcast_arrays(np.asarray(s, dtype=float), np.asarray(d, dtype=float))
        if not self.segments:
            return s.copy(), d.copy()
        _, kap, base, px, py, ph = self._table
        k = self._piece(s)
        ds = s - base[k]
        kk, h0 = kap[k], ph[k]
        theta = h0 + kk * ds
        # along an arc: chord sin(kappa ds)/kappa, (1 - cos(kappa ds))/kappa (the straight limit at kappa -> 0)
        a = kk * ds
        small = np.abs(a) < 1e-9
        safe = np.where(small, 1.0, kk)
        f_sin = np.where(small, ds, np.sin(a) / safe)
        f_cos = np.where(small, 0.5 * kk * ds * ds, (1.0 - np.cos(a)) / safe)
        cx, sx = np.cos(h0), np.sin(h0)
        bx = px[k] + f_sin * cx - f_cos * sx
        by = py[k] + f_sin * sx + f_cos * cx
        return bx - d * np.sin(theta), by + d * np.cos(theta)

    def to_frenet(self, x: ArrayLike, y: ArrayLike, s_hint: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Road coordinates (s, d) of plane points (X, Y), each projected on the piece of the line
        that holds ``s_hint`` (a guess within a few tens of metres, e.g. the last known s), then on
        its neighbour when the projection leaves that piece. Exact inverse of :meth:`to_xy` for
        points within ``1 / (2 |kappa|)`` of the line."""
        x, y, hint = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float), np.asarray(s_hint, dtype=float))
        if not self.segments:
            return x.copy(), y.copy()
        k = self._piece(hint)
        s, d = _project(self._table, x, y, hint, k)
        for _ in range(2):  # crossing into the next (or previous) piece
            k2 = self._piece(s)
            moved = k2 != k
            if not moved.any():
                break
            s2, d2 = _project(self._table, x, y, s, k2)
            s, d, k = np.where(moved, s2, s), np.where(moved, d2, d), k2
        return s, d

    def frenet_jacobian(self, s: ArrayLike, d: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """(ds/dX, ds/dY, dd/dX, dd/dY) at road coordinates (s, d): ds = t . dP / (1 - kappa d),
        dd = n . dP (t, n the tangent and left normal at s)."""
        s, d = np.asarray(s, dtype=float), np.asarray(d, dtype=float)
        theta, kap = self.heading(s), self.curvature(s)
        c, sn = np.cos(theta), np.sin(theta)
        scale = 1.0 / (1.0 - kap * d)
        return c * scale, sn * scale, -sn, c

    # -- kinematics --------------------------------------------------------------------------------
    def s_rate_factor(self, s: ArrayLike, d: ArrayLike) -> FloatArray:
        """1 / (1 - kappa(s) d): ds/dt per unit speed along the road at offset d."""
        return 1.0 / (1.0 - self.curvature(s) * np.asarray(d, dtype=float))


@dataclass(frozen=True)
class Piece:
    """One piece of a road's reference line (a segment, or the straight lead-in / run-out) as plain
    numbers: from s = ``base`` it has curvature ``kappa`` and starts at the pose (``x0``, ``y0``,
    ``h0``). What the MPC's rollouts use while its whole horizon lies on one piece
    (:func:`piece_between`): the same maps as :class:`RoadGeometry`'s, with scalars instead of
    per-point lookups."""

    base: float
    kappa: float
    x0: float
    y0: float
    h0: float

    def curvature(self, s: ArrayLike) -> FloatArray:
        return np.full(np.shape(s), self.kappa)

    def heading(self, s: ArrayLike) -> FloatArray:
        return self.h0 + self.kappa * (np.asarray(s, dtype=float) - self.base)

    def pose(self, s: float, d: float) -> tuple[float, float, float]:
        """(X, Y, heading of the line) of the road point (s, d) on this piece, in scalars."""
        ds = s - self.base
        a = self.kappa * ds
        if abs(a) < 1e-9:
            fs, fc = ds, 0.5 * self.kappa * ds * ds
        else:
            fs, fc = math.sin(a) / self.kappa, (1.0 - math.cos(a)) / self.kappa
        c, sn = math.cos(self.h0), math.sin(self.h0)
        theta = self.h0 + a
        return self.x0 + fs * c - fc * sn - d * math.sin(theta), self.y0 + fs * sn + fc * c + d * math.cos(theta), theta

    def to_frenet(self, x: FloatArray, y: FloatArray, hint: FloatArray, hint_direction: "tuple[FloatArray, FloatArray] | None" = None) -> tuple[FloatArray, FloatArray]:
        """:meth:`RoadGeometry.to_frenet` on this piece (``hint_direction``: :meth:`hint_direction` of
        ``hint``, when already known)."""
        c, sn = math.cos(self.h0), math.sin(self.h0)
        if self.kappa == 0.0:
            rx, ry = x - self.x0, y - self.y0
            return self.base + rx * c + ry * sn, -rx * sn + ry * c
        rho = 1.0 / self.kappa
        sig = 1.0 if rho > 0 else -1.0
        qx, qy = x - (self.x0 - rho * sn), y - (self.y0 + rho * c)  # the point minus the arc's centre
        # the polar angle about the centre, measured from the hint's (so that no angle wraps)
        hc, hs = self.hint_direction(hint) if hint_direction is None else hint_direction
        dtheta = np.arctan2(sig * (qx * hc + qy * hs), sig * (qx * hs - qy * hc))
        return hint + dtheta * rho, rho - sig * np.hypot(qx, qy)

    def hint_direction(self, hint: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(cos, sin) of the line's heading at the s of ``hint`` (what :meth:`to_frenet` measures from)."""
        theta = self.h0 + self.kappa * (hint - self.base)
        return np.cos(theta), np.sin(theta)

    def frenet_jacobian(self, s: FloatArray, d: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """:meth:`RoadGeometry.frenet_jacobian` on this piece."""
        theta = self.heading(s)
        c, sn = np.cos(theta), np.sin(theta)
        scale = 1.0 / (1.0 - self.kappa * d)
        return c * scale, sn * scale, -sn, c


def piece_between(geometry: RoadGeometry, s_lo: float, s_hi: float) -> Piece | None:
    """The :class:`Piece` holding every s in [``s_lo``, ``s_hi``], with a margin of 20 m each side
    (what the points of a horizon may reach), or None when they span two pieces."""
    kept = geometry.__dict__.get("_last_piece")  # (from, to, piece) of the last answer: most calls ask for it again
    if kept is not None and kept[0] <= s_lo - 20.0 and s_hi + 20.0 < kept[1]:
        return kept[2]
    s_from, kap, base, px, py, ph = geometry._table
    k = max(int(np.searchsorted(s_from, s_lo - 20.0, side="right")) - 1, 0)
    upper = float(s_from[k + 1]) if k + 1 < s_from.size else math.inf
    if s_hi + 20.0 >= upper:
        return None
    piece = Piece(float(base[k]), float(kap[k]), float(px[k]), float(py[k]), float(ph[k]))
    geometry.__dict__["_last_piece"] = (float(s_from[k]), upper, piece)
    return piece


def _project(table: tuple, x: FloatArray, y: FloatArray, hint: FloatArray, k: NDArray[np.int64]) -> tuple[FloatArray, FloatArray]:
    """(s, d) of plane points on piece ``k`` of a road's table (RoadGeometry._table), an arc's angle
    unwrapped around the hint's."""
    _, kap, base, px, py, ph = table
    start = base[k]
    kk, h0 = kap[k], ph[k]
    rx, ry = x - px[k], y - py[k]
    c0, n0 = (np.cos(h0), np.sin(h0)), (-np.sin(h0), np.cos(h0))
    straight = kk == 0.0
    # straight piece: s = r . t0, d = r . n0
    s_str = start + rx * c0[0] + ry * c0[1]
    d_str = rx * n0[0] + ry * n0[1]
    # arc: centre c = p0 + rho n0, point = c - (rho - d) n(theta)
    rho = 1.0 / np.where(straight, 1.0, kk)
    qx, qy = rx - rho * n0[0], ry - rho * n0[1]  # point - centre
    sig = np.sign(rho)
    theta = np.arctan2(sig * qx, -sig * qy)
    theta_hint = h0 + kk * (hint - start)
    dtheta = np.mod(theta - theta_hint + np.pi, 2.0 * np.pi) - np.pi
    s_arc = hint + dtheta * rho
    d_arc = rho - sig * np.hypot(qx, qy)
    return np.where(straight, s_str, s_arc), np.where(straight, d_str, d_arc)


def _advance_pose(pose: tuple[float, float, float], ds: float, kappa: float) -> tuple[float, float, float]:
    x, y, h = pose
    a = kappa * ds
    if abs(a) < 1e-12:
        return x + ds * math.cos(h), y + ds * math.sin(h), h + a
    fs, fc = math.sin(a) / kappa, (1.0 - math.cos(a)) / kappa
    return x + fs * math.cos(h) - fc * math.sin(h), y + fs * math.sin(h) + fc * math.cos(h), h + a


ROAD_KEYS = ("curvature", "length", "start", "segments", "lanes")


def road_from_spec(spec: "Mapping | RoadGeometry | None", n_lanes: int, lane_width: float) -> RoadGeometry | None:
    """A :class:`RoadGeometry` from the ``road=`` keyword / a scenario's ``[road]`` table.

    * None: the straight road (None is returned);
    * ``{"curvature": k}``: the whole road bent into one arc of curvature k [1/m] (radius 1/k) from
      ``start`` (default -200 m) for ``length`` (default 3000 m);
    * ``{"segments": [{"length": L, "curvature": k}, ...], "start": s0}``: a sequence of pieces;
    * ``"lanes"``: ``[{"lane": 3, "begin": -50, "end": 200}, ...]``, lanes that exist on an interval
      (with either of the two forms above, or alone on a straight road).
    """
    if spec is None:
        return None
    if isinstance(spec, RoadGeometry):
        if spec.n_lanes != n_lanes or spec.lane_width != lane_width:
            raise ValueError(f"road: a RoadGeometry of {spec.n_lanes} lanes of {spec.lane_width} m on a scenario of {n_lanes} lanes of {lane_width} m")
        return spec
    if not isinstance(spec, Mapping):
        raise ValueError(f"road must be a mapping with keys among {list(ROAD_KEYS)}, a RoadGeometry or None, got {spec!r}")
    unknown = sorted(set(spec) - set(ROAD_KEYS))
    if unknown:
        raise ValueError(f"road: unknown keys {unknown}; allowed: {list(ROAD_KEYS)}")
    if "curvature" in spec and "segments" in spec:
        raise ValueError("road: give either 'curvature' (one arc) or 'segments', not both")
    start = _real("road", "start", spec.get("start", -200.0 if "curvature" in spec else 0.0))
    segments: list[Segment] = []
    if "curvature" in spec:
        kappa = _real("road", "curvature", spec["curvature"])
        length = _real("road", "length", spec.get("length", 3000.0), 0.0, strict=True)
        if kappa != 0.0:
            try:
                segments = [Segment(length, kappa)]
            except ValueError as exc:
                raise ValueError(f"road: {exc}") from None
    elif "segments" in spec:
        raw = spec["segments"]
        if not isinstance(raw, (list, tuple)):
            raise ValueError(f"road: segments must be a list of {{length, curvature}} tables, got {raw!r}")
        for i, item in enumerate(raw):
            if isinstance(item, Segment):
                segments.append(item)
                continue
            if not isinstance(item, Mapping) or set(item) - {"length", "curvature"} or "length" not in item:
                raise ValueError(f"road: segments[{i}] must be a table with 'length' and optional 'curvature', got {item!r}")
            try:
                segments.append(Segment(item["length"], item.get("curvature", 0.0)))
            except ValueError as exc:
                raise ValueError(f"road: segments[{i}]: {exc}") from None
    elif "length" in spec:
        raise ValueError("road: 'length' goes with 'curvature'")
    spans = _spans(spec.get("lanes", ()))
    return RoadGeometry(n_lanes, lane_width, tuple(segments), start, tuple(spans))


def _spans(raw: object) -> list[LaneSpan]:
    """The ``lanes`` list of a road spec as LaneSpans (:func:`road_from_spec`)."""
    spans = []
    if not isinstance(raw, (list, tuple)):
        raise ValueError(f"road: lanes must be a list of {{lane, begin, end}} tables, got {raw!r}")
    for i, item in enumerate(raw):
        if isinstance(item, LaneSpan):
            spans.append(item)
            continue
        if not isinstance(item, Mapping) or set(item) - {"lane", "begin", "end"} or "lane" not in item:
            raise ValueError(f"road: lanes[{i}] must be a table with 'lane' and 'begin' and/or 'end' [m], got {item!r}")
        try:
            spans.append(LaneSpan(item["lane"], float(item.get("begin", -math.inf)), float(item.get("end", math.inf))))
        except (TypeError, ValueError) as exc:
            raise ValueError(f"road: lanes[{i}]: {exc}") from None
    return spans
