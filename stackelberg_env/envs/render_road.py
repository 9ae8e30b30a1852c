"""The road of a frame beyond the straight segment (issue 26): curves, lanes that begin and end.

A frame follows the host (:mod:`stackelberg_env.envs.render`). On a road with a
:class:`~planners.road.RoadGeometry` the picture is the plane seen from above, turned so that the
road's tangent at the host is horizontal: :class:`RoadView` maps road coordinates (s, d) to the
frame's coordinates (u, w) (the identity on a straight road), so curves bend in the picture, a lane
that ends stops at a barrier and a lane that begins joins from the right. The drawing itself is
:func:`draw_road`; :func:`view_margins` is the extra room above and below the road that a bend needs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from planners.road import RoadGeometry

__all__ = ["RoadView", "draw_road", "draw_road_marks", "view_margins"]

_ROAD = (70, 70, 74)
_MARK = (235, 235, 235)
_END = (230, 60, 50)
_STEP_M = 2.0  # sampling of the lines along s [m]


@dataclass(frozen=True)
class RoadView:
    """Road coordinates (s, d) -> frame coordinates (u, w): the plane turned and shifted so that the
    reference line's point at the host's s lies at (s_host, 0) with its tangent along +u."""

    geometry: RoadGeometry
    s_host: float

    def _origin(self) -> tuple[float, float, float]:
        x0, y0 = self.geometry.to_xy(self.s_host, 0.0)
        return float(x0), float(y0), float(self.geometry.heading(self.s_host))

    def local(self, s: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(u, w) [m] of road points (s, d)."""
        s, d = np.asarray(s, dtype=float), np.asarray(d, dtype=float)
        if not self.geometry.segments:
            return s, d
        x, y = self.geometry.to_xy(s, d)
        x0, y0, h = self._origin()
        c, sn = np.cos(h), np.sin(h)
        dx, dy = x - x0, y - y0
        return self.s_host + dx * c + dy * sn, -dx * sn + dy * c

    def road(self, u: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(s, d) of frame points (u, w) (the inverse of :meth:`local` near the road)."""
        u, w = np.asarray(u, dtype=float), np.asarray(w, dtype=float)
        if not self.geometry.segments:
            return u, w
        x0, y0, h = self._origin()
        c, sn = np.cos(h), np.sin(h)
        du = u - self.s_host
        return self.geometry.to_frenet(x0 + du * c - w * sn, y0 + du * sn + w * c, u)


def view_margins(geometry: RoadGeometry | None, span_m: float, behind_fraction: float) -> tuple[float, float]:
    """(extra room above, below) the road [m] that the bends can need within the visible span: at
    most |kappa| L^2 / 2 at a distance L from the host (0 on a straight road)."""
    if geometry is None or not geometry.segments:
        return 0.0, 0.0
    reach = span_m * max(behind_fraction, 1.0 - behind_fraction)
    kappas = [seg.curvature for seg in geometry.segments]
    return 0.5 * max(max(kappas), 0.0) * reach * reach, 0.5 * max(-min(kappas), 0.0) * reach * reach


def _line(cv: Any, view: RoadView, s: np.ndarray, d: np.ndarray, width: int, fill=_MARK) -> None:
    u, w = view.local(s, d)
    pts = [tuple(p) for p in cv.to_local_px(u, w)]
    if len(pts) > 1:
        cv.draw.line(pts, fill=fill, width=width)


def draw_road(cv: Any, geometry: RoadGeometry, view: RoadView, s_lo: float, s_hi: float) -> None:
    """The road surface, its edges, the dashed lane marks where both lanes exist, the barrier at
    each lane end and the taper of each lane that begins, between s = ``s_lo`` and ``s_hi`` [m]."""
    s = np.arange(s_lo, s_hi + _STEP_M, _STEP_M)
    right, left = geometry.right_edge(s), np.full(s.shape, geometry.width)
    u_l, w_l = view.local(s, left)
    u_r, w_r = view.local(s, right)
    poly = np.concatenate([cv.to_local_px(u_l, w_l), cv.to_local_px(u_r, w_r)[::-1]])
    cv.draw.polygon([tuple(p) for p in poly], fill=_ROAD)
    for p in geometry.spans:  # a lane that begins joins from the right: a ramp tapering into it
        if np.isfinite(p.begin) and s_lo - 80.0 < p.begin < s_hi:
            _ramp(cv, geometry, view, p.lane, p.begin)
    draw_road_marks(cv, geometry, view, s_lo, s_hi)


def draw_road_marks(cv: Any, geometry: RoadGeometry, view: RoadView, s_lo: float, s_hi: float) -> None:
    """The edges, the dashed lane marks and the lane-end barriers of :func:`draw_road` (again over
    a tinted surface)."""
    s = np.arange(s_lo, s_hi + _STEP_M, _STEP_M)
    right, left = geometry.right_edge(s), np.full(s.shape, geometry.width)
    _line(cv, view, s, left, 2)
    _line(cv, view, s, right, 2)
    count = geometry.lanes_at(s)
    for k in range(1, geometry.n_lanes):  # the mark between lane k and k + 1
        d = np.full(s.shape, (geometry.n_lanes - k) * geometry.lane_width)
        both = count >= k + 1
        for a in range(0, s.size - 3, 6):  # 6 m dashes, 6 m gaps
            if both[a : a + 4].all():
                _line(cv, view, s[a : a + 4], d[a : a + 4], 1)
    for lane, end in geometry.lane_ends():  # a barrier across the lanes that end there
        if s_lo <= end <= s_hi:
            hi = (geometry.n_lanes - lane + 1) * geometry.lane_width
            _line(cv, view, np.array([end, end]), np.array([float(geometry.right_edge(end - 1e-6)), hi]), 4, _END)


def _ramp(cv: Any, geometry: RoadGeometry, view: RoadView, lane: int, begin: float) -> None:
    """A ramp of one lane width joining lane ``lane`` from the right over the 80 m before ``begin``."""
    w = geometry.lane_width
    top = (geometry.n_lanes - lane + 1) * w
    s = np.linspace(begin - 80.0, begin, 21)
    drop = np.linspace(1.5 * w, 0.0, s.size)  # the ramp comes in from below the road
    u_t, w_t = view.local(s, top - drop)
    u_b, w_b = view.local(s, top - w - drop)
    poly = np.concatenate([cv.to_local_px(u_t, w_t), cv.to_local_px(u_b, w_b)[::-1]])
    cv.draw.polygon([tuple(p) for p in poly], fill=_ROAD)
    _line(cv, view, s, top - w - drop, 2)
