"""Potential field of vehicles and road, Section IV.A, eq. (26)-(31).

Coordinates: X longitudinal [m]; Y lateral [m], measured from the road's right
edge and increasing to the left, so lane delta (1 = leftmost) of an
``n``-lane road of lane width ``w`` has its centre line at ``(n - delta + 0.5) w``.

Every function evaluates on arrays of points (any broadcastable shape) and the
``*_gradient`` functions return the analytic partial derivatives that the
convexified MPC linearizes with.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from styles import FieldShape

from . import kernels
from .road import RoadGeometry

FloatArray = NDArray[np.float64]

__all__ = [
    "RoadField",
    "VehicleFieldSource",
    "vehicle_potential",
    "vehicle_potential_gradient",
    "road_potential",
    "road_potential_gradient",
    "combined_potential",
    "combined_potential_gradient",
    "combined_potential_and_gradient",
]

# Below this normalized distance s, xi of eq. (28) is taken as its limit 0
# (the singular point X = X^ov, Y = Y^ov); |xi| <= sqrt(s), so the field is continuous there.
_S_EPS = 1e-12


def _field_and_gradient(dx: FloatArray, dy: FloatArray, v: FloatArray, amp, rho_x, rho_y, b, c, want_gradient: bool):
    """Eq. (26)-(29) and its gradient for broadcast arrays of offsets and shape parameters."""
    ax = 1.0 / (2.0 * rho_x**2)
    ay = 1.0 / (2.0 * rho_y**2)
    sx = ax * dx**2
    s = sx + ay * dy**2
    ok = s > _S_EPS
    s_safe = np.where(ok, s, 1.0)
    k = np.where(dx < 0.0, -1.0, 1.0)
    root = np.sqrt(s_safe)
    xi = np.where(ok, k * sx / root, 0.0)
    sb = np.where(ok, s_safe**b, 0.0)
    cv = c * v
    p = amp * np.exp(-sb + cv * xi)
    if not want_gradient:
        return p, None, None
    ds_dx, ds_dy = 2.0 * ax * dx, 2.0 * ay * dy
    d_sb = b * s_safe ** (b - 1.0)
    dxi_dx = k * (2.0 * ax * dx / root - 0.5 * sx * ds_dx / (s_safe * root))
    dxi_dy = k * (-0.5 * sx * ds_dy / (s_safe * root))
    g_x = np.where(ok, p * (-d_sb * ds_dx + cv * dxi_dx), 0.0)
    g_y = np.where(ok, p * (-d_sb * ds_dy + cv * dxi_dy), 0.0)
    return p, g_x, g_y


def _offsets(x: ArrayLike, y: ArrayLike, x_ov: ArrayLike, y_ov: ArrayLike, v_ov: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
    dx = np.asarray(x, dtype=float) - np.asarray(x_ov, dtype=float)
    dy = np.asarray(y, dtype=float) - np.asarray(y_ov, dtype=float)
    return dx, dy, np.asarray(v_ov, dtype=float)


def _shape_params(shape: FieldShape) -> tuple[float, float, float, float, float]:
    return shape.amplitude, shape.rho_x, shape.rho_y, shape.shape_b, shape.speed_gain


def vehicle_potential(x: ArrayLike, y: ArrayLike, x_ov: ArrayLike, y_ov: ArrayLike, v_ov: ArrayLike, shape: FieldShape) -> FloatArray:
    """Obstacle-vehicle potential, eq. (26)-(29): P^ov = a e^eta.

    eta = -s^b + c v_x^ov xi,  s = dX^2/(2 rho_X^2) + dY^2/(2 rho_Y^2),
    xi = k dX^2/(2 rho_X^2) / sqrt(s),  k = sign(dX) (eq. 29, +1 at dX = 0).
    At the vehicle's own centre (s = 0) xi is its limit 0, so P^ov = a there.
    """
    p, _, _ = _field_and_gradient(*_offsets(x, y, x_ov, y_ov, v_ov), *_shape_params(shape), want_gradient=False)
    return p


def vehicle_potential_gradient(
    x: ArrayLike, y: ArrayLike, x_ov: ArrayLike, y_ov: ArrayLike, v_ov: ArrayLike, shape: FieldShape
) -> tuple[FloatArray, FloatArray]:
    """(dP/dX, dP/dY) of eq. (26)-(29); taken as 0 at the singular point."""
    _, g_x, g_y = _field_and_gradient(*_offsets(x, y, x_ov, y_ov, v_ov), *_shape_params(shape), want_gradient=True)
    return g_x, g_y


@dataclass(frozen=True)
class RoadField:
    """Road potential of eq. (30) for an ``n_lanes`` road.

    lane_width : W_lane [m]
    vehicle_width : W of eq. (30) [m]
    mark_amplitude : a^r for the dashed lane marks between lanes [-]
    edge_amplitude : a^r for the two road edges (stronger than the marks) [-]
    safety_threshold : d^r of eq. (30) [m]
    geometry : the road's shape and where its lanes exist (:class:`planners.road.RoadGeometry`;
        None: the straight road of ``n_lanes`` lanes everywhere). X and Y here are then the road
        coordinates (s, d) of :mod:`planners.road`: the field follows the lanes. Departure: the
        lane marks and edges of eq. (30) stay those of the full cross-section where a lane has
        ended; the end itself enters the host's field as a standing obstacle
        (:mod:`stackelberg_env.agents.host.stackelberg`) and the edge beyond it is the road's
        (:func:`stackelberg_env.sim.world.off_road`)
    """

    n_lanes: int
    lane_width: float = 3.5
    vehicle_width: float = 1.8
    mark_amplitude: float = 0.05
    edge_amplitude: float = 1.0
    safety_threshold: float = -1.0
    geometry: "RoadGeometry | None" = None

    def __post_init__(self) -> None:
        if isinstance(self.n_lanes, bool) or not isinstance(self.n_lanes, int) or self.n_lanes < 1:
            raise ValueError(f"RoadField.n_lanes must be an integer >= 1, got {self.n_lanes!r}")
        for name in ("lane_width", "vehicle_width", "mark_amplitude", "edge_amplitude"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"RoadField.{name} must be a finite number > 0, got {v!r}")
        if not (isinstance(self.safety_threshold, (int, float)) and math.isfinite(self.safety_threshold)):
            raise ValueError(f"RoadField.safety_threshold must be finite, got {self.safety_threshold!r}")
        if self.edge_amplitude <= self.mark_amplitude:
            raise ValueError("RoadField.edge_amplitude must exceed mark_amplitude (edges are stronger than dashed marks)")
        g = self.geometry
        if g is not None and (not isinstance(g, RoadGeometry) or g.n_lanes != self.n_lanes or g.lane_width != self.lane_width):
            raise ValueError(f"RoadField.geometry must be a RoadGeometry of {self.n_lanes} lanes of {self.lane_width} m (or None), got {g!r}")

    @property
    def curved(self) -> bool:
        """The road bends somewhere (its geometry carries curvature)."""
        return self.geometry is not None and self.geometry.curved

    @property
    def width(self) -> float:
        return self.n_lanes * self.lane_width

    def lane_center(self, lane: ArrayLike) -> FloatArray:
        """Centre line Y of lane ``lane`` (1 = leftmost) [m]."""
        return (self.n_lanes - np.asarray(lane, dtype=float) + 0.5) * self.lane_width

    def lane_of(self, y: ArrayLike) -> NDArray[np.int64]:
        """Lane (1 = leftmost) containing lateral position ``y``, clipped to the road."""
        idx = self.n_lanes - np.floor(np.asarray(y, dtype=float) / self.lane_width).astype(int)
        return np.minimum(np.maximum(idx, 1), self.n_lanes)  # np.clip without its wrapper


@lru_cache(maxsize=16)
def _road_lines(road: RoadField) -> tuple[FloatArray, FloatArray]:
    """Lane-mark positions Y [m] and the amplitudes of all lines (marks, then the two edges); read-only."""
    marks = road.lane_width * np.arange(1, road.n_lanes)
    amp = np.concatenate([np.full(marks.size, road.mark_amplitude), [road.edge_amplitude, road.edge_amplitude]])
    marks.flags.writeable = False
    amp.flags.writeable = False
    return marks, amp


def _road_terms(y: FloatArray, road: RoadField) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Per line (marks, then the two edges): amplitude, distance d and dd/dY."""
    marks, amp = _road_lines(road)
    y_col = y[..., None]
    offset = y_col - marks
    # Edges use a signed distance (negative off the road) so the field keeps
    # rising outside instead of decaying again: a departure from eq. (30).
    dist = np.concatenate([np.abs(offset), y_col, road.width - y_col], axis=-1)
    ones = np.ones_like(y_col)
    dd = np.concatenate([np.sign(offset), ones, -ones], axis=-1)
    return amp, dist, dd


def road_potential(y: ArrayLike, road: RoadField) -> FloatArray:
    """Road potential, eq. (30), summed over lane marks and edges: a^r e^{-d + d^r + 0.5 W}."""
    y = np.asarray(y, dtype=float)
    amp, dist, _ = _road_terms(y, road)
    return np.sum(amp * np.exp(-dist + road.safety_threshold + 0.5 * road.vehicle_width), axis=-1)


def road_potential_gradient(y: ArrayLike, road: RoadField) -> FloatArray:
    """dP^r/dY of :func:`road_potential` (the road field does not depend on X)."""
    y = np.asarray(y, dtype=float)
    amp, dist, dd = _road_terms(y, road)
    return np.sum(-dd * amp * np.exp(-dist + road.safety_threshold + 0.5 * road.vehicle_width), axis=-1)


@lru_cache(maxsize=64)
def _shape_arrays(shapes: tuple[FieldShape, ...], ndim: int) -> tuple[tuple[FloatArray, ...], tuple]:
    """Per-vehicle columns (m, 1, ...) of (a, rho_X, rho_Y, b, c) and the derived constants of eq. (26)-(29)
    (a, ax, ay, 2 ax, 2 ay, b, b - 1, -b, all b == 1), computed exactly as :func:`_field_and_gradient` does; read-only."""
    m = len(shapes)
    table = np.array([[f.amplitude, f.rho_x, f.rho_y, f.shape_b, f.speed_gain] for f in shapes], dtype=float).reshape(m, 5)
    amp, rho_x, rho_y, b, c = (table[:, i].reshape((m,) + (1,) * (ndim - 1)) for i in range(5))
    ax, ay = 1.0 / (2.0 * rho_x**2), 1.0 / (2.0 * rho_y**2)
    params, consts = (amp, rho_x, rho_y, b, c), (amp, ax, ay, 2.0 * ax, 2.0 * ay, b, b - 1.0, -b)
    for a in params + consts:
        a.flags.writeable = False
    return params, consts + (bool(np.all(b == 1.0)),)


@dataclass(frozen=True)
class VehicleFieldSource:
    """Arrays describing m obstacle vehicles at one or several instants.

    x, y, v : shape (m,) or (m, T) [m, m, m/s]; shapes : one FieldShape per vehicle.
    """

    x: FloatArray
    y: FloatArray
    v: FloatArray
    shapes: tuple[FieldShape, ...]

    def __post_init__(self) -> None:
        m = len(self.shapes)
        for name in ("x", "y", "v"):
            arr = np.asarray(getattr(self, name), dtype=float)
            if arr.shape[:1] != (m,):
                raise ValueError(f"VehicleFieldSource.{name} must have {m} rows (one per shape), got shape {arr.shape}")
            object.__setattr__(self, name, arr)
        params, consts = _shape_arrays(tuple(self.shapes), self.x.ndim)
        object.__setattr__(self, "_params", params)
        object.__setattr__(self, "_consts", consts[:-1] + (params[4] * self.v,))
        object.__setattr__(self, "_unit_b", consts[-1])

    def field(self, x: FloatArray, y: FloatArray, want_gradient: bool = False):
        """Sum over vehicles of eq. (26) at (x, y), and optionally its gradient, in one vectorized pass.

        Same operations as :func:`vehicle_potential` / :func:`vehicle_potential_gradient` (same
        numbers), with the per-vehicle constants computed once and, when no point sits on a
        vehicle's centre, without the singular-point masking.
        """
        dx, dy = x - self.x, y - self.y
        amp, ax, ay, two_ax, two_ay, b, b_minus_1, minus_b, cv = self._consts
        # In-place arithmetic on our own temporaries; every line notes the reference expression it
        # equals exactly (IEEE + and * commute, negation is exact).
        sx = dx * dx
        sx *= ax  # ax * dx**2
        s = dy * dy
        s *= ay
        s += sx  # sx + ay * dy**2
        if not (s > _S_EPS).all():
            p, gx, gy = _field_and_gradient(dx, dy, self.v, *self._params, want_gradient=want_gradient)
            return p.sum(axis=0), (None if gx is None else gx.sum(axis=0)), (None if gy is None else gy.sum(axis=0))
        unit_b = self._unit_b  # b = 1 (every built-in style): s**b is s and s**(b-1) is 1, exactly
        k = np.where(dx < 0.0, -1.0, 1.0)
        root = np.sqrt(s)
        p = k * sx
        p /= root
        p *= cv
        p -= s if unit_b else s**b  # -s**b + cv * (k * sx / root)
        np.exp(p, out=p)
        p *= amp  # amp * exp(eta), eq. (26)
        if not want_gradient:
            return p.sum(axis=0), None, None
        minus_d_sb = minus_b if unit_b else s**b_minus_1 * minus_b  # -(b * s**(b - 1))
        ds_dx, ds_dy = dx, dy
        ds_dx *= two_ax  # 2 ax dx
        ds_dy *= two_ay
        half_sx, s_root = sx, s
        half_sx *= 0.5
        s_root *= root
        dxi_dx = ds_dx / root
        term = half_sx * ds_dx
        term /= s_root
        dxi_dx -= term
        dxi_dx *= k  # k * (ds_dx / root - half_sx * ds_dx / s_root)
        minus_dxi_dy = half_sx * ds_dy
        minus_dxi_dy /= s_root
        minus_dxi_dy *= k  # -(k * (-half_sx * ds_dy / s_root))
        g_x = ds_dx * minus_d_sb
        dxi_dx *= cv
        g_x += dxi_dx
        g_x *= p  # p * (-d_sb * ds_dx + cv * dxi_dx)
        g_y = ds_dy * minus_d_sb
        minus_dxi_dy *= cv
        g_y -= minus_dxi_dy
        g_y *= p  # p * (-d_sb * ds_dy + cv * dxi_dy)
        return p.sum(axis=0), g_x.sum(axis=0), g_y.sum(axis=0)


def combined_potential(x: ArrayLike, y: ArrayLike, vehicles: VehicleFieldSource | None, road: RoadField) -> FloatArray:
    """Integrated field, eq. (31): sum of all obstacle-vehicle fields and all road lines.

    ``x``, ``y`` have shape (T,) when the vehicle arrays are (m, T) (each instant
    against the vehicles at that instant), or any shape with (m,) vehicles.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    total = road_potential(y, road) + np.zeros_like(x)
    if vehicles is not None and vehicles.shapes:
        total = total + _vehicles_field(x, y, vehicles, want_gradient=False)[0]
    return total


def _vehicles_field(x: FloatArray, y: FloatArray, vehicles: VehicleFieldSource, want_gradient: bool):
    if vehicles.x.ndim == 1:  # (m,) vehicles against points of any shape
        xe, ye = x[None, ...], y[None, ...]
        pad = (slice(None),) + (None,) * x.ndim
        p, gx, gy = _field_and_gradient(
            xe - vehicles.x[pad], ye - vehicles.y[pad], vehicles.v[pad], *(q.reshape(-1)[pad] for q in vehicles._params), want_gradient=want_gradient
        )
        return p.sum(axis=0), (None if gx is None else gx.sum(axis=0)), (None if gy is None else gy.sum(axis=0))
    return vehicles.field(x, y, want_gradient)


def combined_potential_and_gradient(x: ArrayLike, y: ArrayLike, vehicles: VehicleFieldSource | None, road: RoadField) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Value and gradient of eq. (31) in one pass (what the MPC's linearization needs)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    fast = _compiled_field_and_gradient(x, y, vehicles, road)  # the same numbers, compiled (planners.kernels)
    if fast is not None:
        return fast
    amp, dist, dd = _road_terms(y, road)
    e = amp * np.exp(-dist + road.safety_threshold + 0.5 * road.vehicle_width)
    value = e.sum(axis=-1)
    g_y = (-dd * e).sum(axis=-1)
    if value.shape != x.shape:  # the road field is constant along X: broadcast it to the points
        value, g_y = value + np.zeros_like(x), g_y + np.zeros_like(x)
    if vehicles is not None and vehicles.shapes:
        p, gx, gy = _vehicles_field(x, y, vehicles, want_gradient=True)
        return value + p, np.zeros_like(value) + gx, g_y + gy
    return value, np.zeros_like(value), g_y


def _compiled_field_and_gradient(x: FloatArray, y: FloatArray, vehicles: VehicleFieldSource | None, road: RoadField):
    """:func:`combined_potential_and_gradient` from the compiled kernels (:func:`planners.kernels.field_and_gradient`,
    given the road's lines and the vehicles' per-instant arrays and shape constants), or None where
    numpy is in use or the kernels do not take the case."""
    marks, amp = _road_lines(road)
    lines = (marks, amp, road.width, road.safety_threshold, 0.5 * road.vehicle_width)
    if vehicles is None or not vehicles.shapes:
        return kernels.field_and_gradient(x, y, lines, None, True, _S_EPS)
    amp_v, ax, ay = vehicles._consts[:3]
    arrays = (vehicles.x, vehicles.y, vehicles.v, vehicles._consts[-1], amp_v, ax, ay)
    return kernels.field_and_gradient(x, y, lines, arrays, vehicles._unit_b, _S_EPS)


def combined_potential_gradient(
    x: ArrayLike, y: ArrayLike, vehicles: VehicleFieldSource | None, road: RoadField
) -> tuple[FloatArray, FloatArray]:
    """(dP^c/dX, dP^c/dY) of eq. (31)."""
    _, g_x, g_y = combined_potential_and_gradient(x, y, vehicles, road)
    return g_x, g_y
