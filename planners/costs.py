"""Decision-making costs of the host and obstacle vehicles, Section III.B-C, eq. (1)-(20).

Every function is vectorized: arguments broadcast, so a whole grid of candidate
accelerations (and prediction instants) is evaluated in one call. Called with plain numbers only,
the cost functions (not the prediction) compute in Python floats and return a float, with the
same bits as the array path.

Departures from the paper, each forced by a degenerate case the paper does not
discuss:

* Gaps ``Delta s`` are clipped at 0 before squaring. As written, eq. (2), (5)
  and (13) fall again once two footprints overlap (``Delta s < 0``), which would
  reward driving *into* another car.
* Eq. (6) assumes the host is in front of the obstacle vehicle. For an obstacle
  vehicle ahead of the host (Case 3's V4) we use the same formula with the roles
  of front and rear swapped, so ``Delta v = v_front - v_rear`` and
  ``Delta s = X_front - X_rear - l_v``; with the host in front it is eq. (6) exactly.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from styles import Weights

from . import kernels
from .params import CostParams

FloatArray = NDArray[np.float64]


def _real(q: ArrayLike) -> "float | FloatArray":
    """A number stays a Python float, anything else becomes a float64 array.

    The costs below are written once for both: one host's reward is plain-float arithmetic (a
    fraction of the cost of 0-d arrays), a grid of candidates is numpy. The same IEEE operations
    run either way, squares are written ``x * x`` (what numpy's ``x**2`` computes for arrays; a
    float's ``**`` would call the C library's ``pow``), and the min/max rules follow numpy's, so
    a float gives the bits of the array element.
    """
    kind = type(q)
    if kind is np.ndarray and q.dtype is _FLOAT64:  # the common case first: as it is
        return q
    if kind is float:
        return q
    if isinstance(q, (float, int)):  # numpy's float64 is a float; bool is an int
        return float(q)
    return np.asarray(q, dtype=float)


_FLOAT64 = np.dtype(np.float64)


def _maximum(a: float, b: float) -> float:
    """np.maximum of two floats: a NaN on either side wins, else the larger (b on a tie, as numpy)."""
    return a if (a != a or (b == b and a > b)) else b


def _minimum(a: float, b: float) -> float:
    """np.minimum of two floats: a NaN on either side wins, else the smaller (b on a tie, as numpy)."""
    return a if (a != a or (b == b and a < b)) else b


# public names of the two scalar rules, for modules that must reproduce numpy's results on floats
scalar_maximum = _maximum
scalar_minimum = _minimum


def _clip_below_zero(q: "float | FloatArray") -> "float | FloatArray":
    """max(q, 0) by np.maximum's rule: NaN stays NaN, and a zero of either sign gives 0.0."""
    return _maximum(q, 0.0) if isinstance(q, float) else np.maximum(q, 0.0)

__all__ = [
    "predict_rows",
    "predict_longitudinal",
    "closing_indicator",
    "proximity_cost",
    "host_longitudinal_safety",
    "lateral_safety",
    "host_safety",
    "host_comfort",
    "efficiency_cost",
    "target_speed",
    "lane_speed_deficit",
    "gap_bounded_leader_speed",
    "host_cost",
    "obstacle_safety",
    "obstacle_comfort",
    "obstacle_cost",
]


def predict_longitudinal(
    x0: ArrayLike, v0: ArrayLike, accel: ArrayLike, t: ArrayLike, v_max: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Position and speed after ``t`` seconds of constant ``accel``, speed kept in [0, v_max], eq. (23).

    The speed saturates exactly (no overshoot), and the position integrates the
    saturated speed, so a braking car stops and stays stopped. A car already
    faster than ``v_max`` is not snapped down: accelerating it holds its speed.

    x0 [m], v0 [m/s], accel [m/s^2], t [s], v_max [m/s]; all broadcast.
    Returns (X, v_x) with the broadcast shape.
    """
    x0, v0, a, t, vmax = (np.asarray(q, dtype=float) for q in (x0, v0, accel, t, v_max))
    vmax = np.maximum(vmax, v0)
    bound = np.where(a >= 0.0, vmax, 0.0)
    # overflow: a subnormal |accel| gives an infinite saturation time, which is what it is
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        t_sat = np.where(a != 0.0, (bound - v0) / a, np.inf)
    # maximum/minimum are np.clip without its wrapper (same numbers: nothing here is NaN)
    t_move = np.minimum(t, np.maximum(t_sat, 0.0))
    v = np.minimum(np.maximum(v0 + a * t_move, 0.0), vmax)
    x = x0 + v0 * t_move + 0.5 * a * t_move**2 + v * np.maximum(t - t_move, 0.0)
    return x, v


def predict_rows(x0: ArrayLike, v0: ArrayLike, accels: ArrayLike, t: ArrayLike, v_max: float) -> tuple[FloatArray, FloatArray]:
    """Eq. (23) for n cars each at its own constant acceleration, (X, v_x) of shape (n, n_t):
    :func:`predict_longitudinal` of ``(x0[:, None], v0[:, None], accels[:, None], t[None, :], v_max)``.

    x0 [m], v0 [m/s], accels [m/s^2] : shape (n,); t [s] : (n_t,); v_max [m/s] : one bound for all.
    The one entry for this hot path: the compiled kernel (:mod:`planners.kernels`) when it is in
    use and the inputs are float vectors, else numpy; the same numbers either way.
    """
    fast = kernels.predict_rows(x0, v0, accels, t, v_max)
    if fast is not None:
        return fast
    x0, v0, a, t = (np.asarray(q, dtype=float) for q in (x0, v0, accels, t))
    return predict_longitudinal(x0[:, None], v0[:, None], a[:, None], t[None, :], v_max)


def closing_indicator(delta_v: ArrayLike) -> FloatArray:
    """lambda of eq. (4), (7), (15): 1 where Delta v < 0 (the gap is closing), else 0."""
    dv = _real(delta_v)
    if isinstance(dv, float):
        return 1.0 if dv < 0.0 else 0.0
    return (dv < 0.0).astype(float)


def proximity_cost(
    delta_v: ArrayLike, delta_s: ArrayLike, kappa_v: float, kappa_s: float, upsilon: float
) -> FloatArray:
    """The common form of eq. (2), (5) and (13).

    kappa_v * lambda / (Delta v^2 + upsilon) + kappa_s / (Delta s^2 + upsilon),
    with Delta s clipped at 0 (see the module docstring).

    delta_v : speed of the front vehicle minus that of the rear one [m/s]
    delta_s : gap, front X minus rear X minus l_v [m]
    """
    dv = _real(delta_v)
    ds = _clip_below_zero(_real(delta_s))
    # lambda of eq. (4): for arrays the comparison itself (kappa_v * True is kappa_v * 1.0)
    closing = closing_indicator(dv) if isinstance(dv, float) else (dv < 0.0)
    return kappa_v * closing / (dv * dv + upsilon) + kappa_s / (ds * ds + upsilon)


def host_longitudinal_safety(
    x_host: ArrayLike, v_host: ArrayLike, x_ahead: ArrayLike, v_ahead: ArrayLike, params: CostParams
) -> FloatArray:
    """Longitudinal safety cost of the host, eq. (2)-(4), against the vehicle ahead in lane delta."""
    delta_v = _real(v_ahead) - _real(v_host)
    delta_s = _real(x_ahead) - _real(x_host) - params.l_v
    return proximity_cost(delta_v, delta_s, params.kappa_v_log, params.kappa_s_log, params.upsilon)


def lateral_safety(
    x_host: ArrayLike, v_host: ArrayLike, x_obstacle: ArrayLike, v_obstacle: ArrayLike, params: CostParams
) -> FloatArray:
    """Lateral safety cost, eq. (5)-(7), shared by host and obstacle vehicle, eq. (16).

    With the host in front this is eq. (6) as written:
    Delta v = v^hv - v^ov, Delta s = X^hv - X^ov - l_v. With the obstacle
    vehicle in front, front and rear swap (module docstring).
    """
    xh, vh, xo, vo = _real(x_host), _real(v_host), _real(x_obstacle), _real(v_obstacle)
    host_in_front = xh >= xo
    delta_v = (vh - vo if host_in_front else vo - vh) if isinstance(host_in_front, bool) else np.where(host_in_front, vh - vo, vo - vh)
    delta_s = abs(xh - xo) - params.l_v
    return proximity_cost(delta_v, delta_s, params.kappa_v_lat, params.kappa_s_lat, params.upsilon)


def host_safety(alpha: ArrayLike, longitudinal: ArrayLike, lateral: ArrayLike) -> FloatArray:
    """Driving-safety cost of the host, eq. (1): ||alpha|-1| * longitudinal + |alpha| * lateral."""
    m = abs(_real(alpha))
    return abs(m - 1.0) * _real(longitudinal) + m * _real(lateral)


def host_comfort(alpha: ArrayLike, a_x: ArrayLike, a_y: ArrayLike, params: CostParams) -> FloatArray:
    """Ride-comfort cost of the host, eq. (8): kappa_ax a_x^2 + |alpha| kappa_ay a_y^2."""
    m = abs(_real(alpha))
    ax, ay = _real(a_x), _real(a_y)
    return params.kappa_ax * (ax * ax) + m * params.kappa_ay * (ay * ay)


def target_speed(v_limit: ArrayLike, v_ahead: ArrayLike) -> FloatArray:
    """Desired speed, eq. (10) and (19): min(v^max, v^ahead). Pass ``inf`` for "no vehicle ahead"."""
    a, b = _real(v_limit), _real(v_ahead)
    if isinstance(a, float) and isinstance(b, float):
        return _minimum(a, b)
    return np.minimum(a, b)


def gap_bounded_leader_speed(
    gap: ArrayLike, v_leader: ArrayLike, v_host: ArrayLike, min_gap: float, time_gap: float
) -> FloatArray:
    """The leader's speed where it bounds eq. (10), ``inf`` where it does not: our gap-aware eq. (10).

    Eq. (10) sets v_bar = min(v^max, v^ahead) for any vehicle ahead, however far. Taken literally a
    host that has just pulled out behind a slow car 50 m away already "wants" that car's speed and
    brakes, although at 20 m/s it would need several seconds to come close (Case 2: the host braked
    behind V3 while passing V1, and returned at X = 447 m instead of the paper's ~320 m). Here the
    leader bounds v_bar only while the gap is below the desired gap ``min_gap + time_gap * v_host``
    (the s0 + v T of car-following models): where it returns ``v_leader``, elsewhere ``inf``
    (pass the result to :func:`target_speed`). ``time_gap = inf`` gives eq. (10) exactly.

    gap : front X minus rear X minus l_v [m]; v_leader, v_host [m/s]; min_gap [m]; time_gap [s]
    """
    gap, v_leader, v_host = _real(gap), _real(v_leader), _real(v_host)
    scalar = isinstance(gap, float) and isinstance(v_leader, float) and isinstance(v_host, float)
    if np.isinf(time_gap):
        return v_leader if scalar else np.broadcast_to(v_leader, np.broadcast_shapes(np.shape(gap), np.shape(v_leader), np.shape(v_host))).copy()
    if scalar:
        return v_leader if gap < min_gap + time_gap * v_host else math.inf
    return np.where(gap < min_gap + time_gap * v_host, v_leader, np.inf)


def efficiency_cost(v: ArrayLike, v_target: ArrayLike) -> FloatArray:
    """Travel-efficiency cost, eq. (9) and (18): (v_x - v_bar)^2."""
    d = _real(v) - _real(v_target)
    return d * d


def lane_speed_deficit(v_limit: ArrayLike, v_target: ArrayLike) -> FloatArray:
    """Lane-speed deficit (v^max - v_bar)^2, our addition to the host's eq. (9).

    Eq. (9) measures the host's speed against the speed its lane allows,
    v_bar of eq. (10). Once the host has slowed to a slow leader's speed that
    cost is zero, so, taken literally, overtaking never pays: in our runs of
    Cases 1-3 with eq. (9) alone the host never changed lanes. Adding how far
    the lane's own bound v_bar lies below the speed limit makes a slow lane
    cost what the paper's narrative says it costs ("the vehicle ahead moves
    slower, HV must decide"). The term does not depend on the host's own
    acceleration, only on the lane chosen; ``GameConfig.lane_speed_weight = 0``
    removes it.
    """
    d = _real(v_limit) - _real(v_target)
    return d * d


def host_cost(safety: ArrayLike, comfort: ArrayLike, efficiency: ArrayLike, weights: Weights) -> FloatArray:
    """Total host cost, eq. (11)."""
    return weights.safety * _real(safety) + weights.comfort * _real(comfort) + weights.efficiency * _real(efficiency)


def obstacle_safety(alpha: ArrayLike, longitudinal: ArrayLike, lateral: ArrayLike) -> FloatArray:
    """Driving-safety cost of the obstacle vehicle, eq. (12); eq. (13)-(15) give ``longitudinal``
    (use :func:`host_longitudinal_safety` with the obstacle vehicle as the rear car) and eq. (16)
    gives ``lateral``."""
    return host_safety(alpha, longitudinal, lateral)


def obstacle_comfort(a_x: ArrayLike, params: CostParams) -> FloatArray:
    """Ride-comfort cost of the obstacle vehicle, eq. (17): kappa_ax^ov a_x^2."""
    a = _real(a_x)
    return params.kappa_ax_ov * (a * a)


def obstacle_cost(safety: ArrayLike, comfort: ArrayLike, efficiency: ArrayLike, weights: Weights) -> FloatArray:
    """Total obstacle-vehicle cost, eq. (20), with the style's Table II weights."""
    return host_cost(safety, comfort, efficiency, weights)
