"""numba twins of the hottest functions of :mod:`stackelberg_env.vector.batched` (imported only
there, when :mod:`planners.kernels` has numba in use).

Each loops over (scene, vehicle, other vehicle) and performs, per element, the IEEE operations of
the numpy function it replaces in the same order (Python's ``max`` / ``min`` rules where the
single-scene code uses them, numpy's ``maximum`` / ``minimum`` where it does, the lowest index on
ties); no fast-math. The trigonometry stays numpy's (computed before the call). The tests compare
them with the numpy versions bit for bit (tests/vector/test_compiled.py).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_JIT = dict(cache=True, error_model="numpy", nogil=True)


@njit(inline="always", **_JIT)
def _np_max(a, b):
    return a if (a != a or (b == b and a > b)) else b


@njit(inline="always", **_JIT)
def _np_min(a, b):
    return a if (a != a or (b == b and a < b)) else b


@njit(inline="always", **_JIT)
def _py_max(a, b):
    return b if b > a else a


@njit(inline="always", **_JIT)
def _py_min(a, b):
    return b if b < a else a


@njit(**_JIT)
def own_leaders(x, lane, present, skip_host):
    """``batched.own_leaders``: (K, N) column of the nearest vehicle strictly ahead in the own lane."""
    k_n, n = x.shape
    out = np.full((k_n, n), -1, dtype=np.int64)
    for s in range(k_n):
        for i in range(n):
            best, best_dx = -1, math.inf
            for j in range(n):
                if j == i or not present[s, j] or lane[s, j] != lane[s, i] or (j == 0 and skip_host[s, i]):
                    continue
                dx = x[s, j] - x[s, i]
                if dx > 0.0 and dx < best_dx:
                    best, best_dx = j, dx
            out[s, i] = best
    return out


@njit(**_JIT)
def follower_rows(x, v, speed_limit, cruise_speed, weights, engaged, leader, scenes, cols):
    """``batched.follower_rows`` of the rows (``scenes[r]``, ``cols[r]``) in one pass, packed as
    :func:`planners.kernels.pack` packs a FollowerBatch: (m, 11) float64 rows x, v, safety,
    comfort, efficiency, ahead_x, ahead_v, v_limit, v_cap, then the own leader's speed with 0 and
    with inf for none; and the engaged flags (m,) bool."""
    m = scenes.size
    out = np.empty((m, 11))
    flags = np.empty(m, dtype=np.bool_)
    for r in range(m):
        s, c = scenes[r], cols[r]
        vs, limit = v[s, c], speed_limit[s]
        j = leader[s, c]
        out[r, 0], out[r, 1] = x[s, c], vs
        out[r, 2], out[r, 3], out[r, 4] = weights[s, c, 0], weights[s, c, 1], weights[s, c, 2]
        if j >= 0:
            out[r, 5], out[r, 6] = x[s, j], v[s, j]
            out[r, 9], out[r, 10] = v[s, j], v[s, j]
        else:
            out[r, 5], out[r, 6] = math.inf, math.inf
            out[r, 9], out[r, 10] = 0.0, math.inf
        e = engaged[s, c]
        flags[r] = e
        out[r, 7] = limit if e else _np_max(_np_min(_np_max(vs, cruise_speed[s, c]), limit), 1e-6)
        out[r, 8] = limit
    return out, flags


@njit(inline="always", **_JIT)
def _stopping(v, brake, dt):
    v = _py_max(v, 0.0)
    return v * v / (2.0 * brake) + 0.5 * v * dt


@njit(inline="always", **_JIT)
def _max_safe_accel(gap, v_rear, v_front, dt, brake, margin):
    gap1 = gap + dt * (v_front - v_rear)
    vf1 = _py_max(v_front - brake * dt, 0.0)
    budget = gap1 + _stopping(vf1, brake, dt) - margin - brake * dt * dt / 8.0
    if gap1 < margin or budget < 0.0:
        return -brake
    h = 0.5 * dt
    v_ok = brake * (-h + math.sqrt(h * h + 2.0 * budget / brake))
    v_ok = _py_max(v_ok, vf1)
    return _py_max((v_ok - v_rear) / dt, -brake)


@njit(inline="always", **_JIT)
def _extents_of(s, length, width, cos, sin, margin, ex, ey):
    """Scene s's half extents (``batched._extents``, + ``margin`` where it is not None) into ex, ey."""
    for i in range(length.shape[1]):
        c, si = abs(cos[s, i]), abs(sin[s, i])
        hl, hw = 0.5 * length[s, i], 0.5 * width[s, i]
        if margin is None:
            ex[i], ey[i] = hl * c + hw * si, hl * si + hw * c
        else:
            ex[i], ey[i] = hl * c + hw * si + margin, hl * si + hw * c + margin


@njit(**_JIT)
def safety_limits(x, y, v, length, width, cos, sin, present, dt, brake, margin, lateral_margin):
    """``batched.safety_limits`` with the rule on: (K, N) the minimum of max_safe_accel over each
    vehicle's path leaders (inf without any); the extents and the speeds v cos(phi) made here,
    with numpy's cos / sin of the headings."""
    k_n, n = x.shape
    out = np.full((k_n, n), math.inf)
    ex, ey, speed = np.empty(n), np.empty(n), np.empty(n)
    for s in range(k_n):
        _extents_of(s, length, width, cos, sin, None, ex, ey)
        for i in range(n):
            speed[i] = v[s, i] * cos[s, i]
        for i in range(n):
            lim = math.inf
            for j in range(n):
                if j == i or not present[s, j] or not x[s, j] > x[s, i]:
                    continue
                if not abs(y[s, j] - y[s, i]) < ey[i] + ey[j] + lateral_margin:
                    continue
                gap = x[s, j] - x[s, i] - ex[i] - ex[j]
                a = _max_safe_accel(gap, speed[i], speed[j], dt, brake, margin)
                lim = _np_min(lim, a)
            out[s, i] = lim
    return out


@njit(**_JIT)
def observations(x, y, v, phi, lane, present, n_lanes, lane_width, commands, engaged, low, high):
    """``batched.observations``: (K, N, 38) float32, absent rows zero. Each row is filled in float64
    first, then clipped to [low, high] and rounded to float32 in one pass (as ``build_observations``)."""
    k_n, n = x.shape
    d = low.size
    out = np.zeros((k_n, n, d), dtype=np.float32)
    row = np.empty(d)
    best = np.empty(6, dtype=np.int64)  # per row: the vehicle in each slot and its distance
    gap = np.empty(6)
    for s in range(k_n):
        for i in range(n):
            if not present[s, i]:
                continue
            li = lane[s, i]
            xi, yi, vi = x[s, i], y[s, i], v[s, i]
            row[0], row[1] = vi, phi[s, i]
            row[2] = yi - (n_lanes[s] - float(li) + 0.5) * lane_width[s]
            row[3], row[4], row[5] = float(li), float(n_lanes[s]), 1.0 if i == 0 else 0.0
            for q in range(6):
                best[q], gap[q] = -1, math.inf
            for j in range(n):  # the six slots in one pass (per slot: nearest first, lowest index on ties)
                offset = lane[s, j] - li
                if j == i or not present[s, j] or offset < -1 or offset > 1:
                    continue
                base = 0 if offset == 0 else (2 if offset == -1 else 4)
                dx = x[s, j] - xi
                if dx > 0.0:
                    if dx < gap[base]:
                        best[base], gap[base] = j, dx
                elif dx <= 0.0 and -dx < gap[base + 1]:
                    best[base + 1], gap[base + 1] = j, -dx
            for slot in range(6):
                c = 6 + 4 * slot
                b = best[slot]
                if b >= 0:
                    row[c], row[c + 1], row[c + 2], row[c + 3] = 1.0, x[s, b] - xi, y[s, b] - yi, v[s, b] - vi
                else:
                    row[c], row[c + 1], row[c + 2], row[c + 3] = 0.0, 0.0, 0.0, 0.0
            for q in range(4):
                row[30 + q] = commands[s, q]
            row[34] = 1.0 if engaged[s, i] else 0.0
            if i == 0:
                row[35], row[36], row[37] = 0.0, 0.0, 0.0
            else:
                row[35], row[36], row[37] = x[s, 0] - xi, y[s, 0] - yi, v[s, 0] - vi
            for c in range(d):
                out[s, i, c] = np.float32(_np_min(_np_max(row[c], low[c]), high[c]))
    return out


@njit(**_JIT)
def collision_candidates(x, y, phi, length, width, cos, sin, present, margin):
    """``batched.collision_candidates``: (K,) scene k has two present vehicles whose boxes (half
    extents + ``margin``, made here from numpy's cos / sin of the headings) meet, or a heading
    that is not finite."""
    k_n, n = x.shape
    out = np.zeros(k_n, dtype=np.bool_)
    ex, ey = np.empty(n), np.empty(n)
    for s in range(k_n):
        for i in range(n):
            if not math.isfinite(phi[s, i]):
                out[s] = True
        if out[s]:
            continue
        _extents_of(s, length, width, cos, sin, margin, ex, ey)
        for i in range(n):
            if not present[s, i] or out[s]:
                continue
            for j in range(i + 1, n):
                if present[s, j] and abs(y[s, i] - y[s, j]) <= ey[i] + ey[j] and abs(x[s, i] - x[s, j]) <= ex[i] + ex[j]:
                    out[s] = True
                    break
    return out


@njit(**_JIT)
def host_costs(x, v, speed_limit, leader, a_x, a_y, p, w, ahead_range, gap_min, gap_time, lane_speed_weight):
    """``batched.host_costs``: (K,) eq. (1)-(11) of every scene's host with alpha = 0, the
    operations of :mod:`planners.costs` per element. p : (l_v, kappa_v_log, kappa_s_log, upsilon,
    kappa_ax, kappa_ay); w : the host's (safety, comfort, efficiency) weights."""
    k_n = x.shape[0]
    out = np.empty(k_n)
    l_v, kv, ks, ups, kax, kay = p[0], p[1], p[2], p[3], p[4], p[5]
    for s in range(k_n):
        hx, hv, v_max = x[s, 0], v[s, 0], speed_limit[s]
        j = leader[s, 0]
        has = j >= 0
        lx, lv = (x[s, j], v[s, j]) if has else (x[s, 0], v[s, 0])
        has = has and lx - hx <= ahead_range
        safety, v_bar = 0.0, v_max
        if has:
            dv = lv - hv
            ds = _np_max(lx - hx - l_v, 0.0)
            closing = 1.0 if dv < 0.0 else 0.0
            safety = kv * closing / (dv * dv + ups) + ks / (ds * ds + ups)
            bound = lv if math.isinf(gap_time) else (lv if lx - hx - l_v < gap_min + gap_time * hv else math.inf)
            v_bar = _np_min(v_max, bound)
        ax, ay = a_x[s], a_y[s]
        comfort = kax * (ax * ax) + 0.0 * kay * (ay * ay)
        d, e = hv - v_bar, v_max - v_bar
        efficiency = d * d + lane_speed_weight * (e * e)
        out[s] = w[0] * safety + w[1] * comfort + w[2] * efficiency
    return out


@njit(**_JIT)
def advance(x, y, v, phi, t, dt, speed_limit, cos, sin, a_x, host_a_y, v_min, kappa_max):
    """``batched.advance`` of every scene in place (none with a lane change under way): eq. (35),
    the host's heading rate limited; cos, sin : numpy's of ``phi`` (before the step)."""
    k_n, n = x.shape
    for s in range(k_n):
        h = dt[s]
        v0 = v[s, 0]
        limit = abs(v0) * kappa_max
        rate = _py_min(_py_max(host_a_y[s] / _py_max(v0, v_min), -limit), limit)
        bound = speed_limit[s]
        for i in range(n):
            step = h * v[s, i]
            x[s, i] = x[s, i] + step * cos[s, i]
            y[s, i] = y[s, i] + step * sin[s, i]
            v[s, i] = _np_min(_np_max(v[s, i] + h * a_x[s, i], 0.0), bound)
            if i > 0:
                phi[s, i] = phi[s, i] + 0.0  # as numpy's ``phi + 0.0`` (a -0.0 heading becomes 0.0)
        phi[s, 0] = phi[s, 0] + h * rate
        t[s] = t[s] + h
