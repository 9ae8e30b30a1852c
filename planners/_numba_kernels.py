"""The numba-compiled follower kernels behind :mod:`planners.kernels` (imported only by it).

Each function evaluates, element by element, the IEEE operations of the numpy reference in the
same order: eq. (23) as :func:`planners.costs.predict_longitudinal`, eq. (12)-(20) as
``planners.game.followers._follower_terms``, numpy's min/max rules for ties and NaN, and the horizon
sum in numpy's own (pairwise) order. No fast-math (so no reassociation and no fused multiply-add)
and numpy's error model (a division gives inf/NaN as numpy does, it does not raise). Finite
results and infinities have numpy's bits; a NaN may carry the other sign bit, and no
floating-point warning is raised (planners.kernels).

A batch enters as its rows table (m, 11): x, v, Table II weights (safety, comfort, efficiency),
own leader X (inf for none) and v_x, v^max of eq. (19), the eq. (23) speed bound, the leader's
speed with 0 for none, and with inf for none (the packing of :func:`planners.kernels.pack`).
The cost parameters enter as (kappa_v_log, kappa_s_log, kappa_v_lat, kappa_s_lat, kappa_ax_ov,
upsilon, l_v).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_JIT = dict(cache=True, error_model="numpy", nogil=True)


@njit(inline="always", **_JIT)
def _maximum(a, b):
    # np.maximum: a NaN on either side wins, else the larger (b on a tie)
    return a if (a != a or (b == b and a > b)) else b


@njit(inline="always", **_JIT)
def _minimum(a, b):
    # np.minimum: a NaN on either side wins, else the smaller (b on a tie)
    return a if (a != a or (b == b and a < b)) else b


@njit(inline="always", **_JIT)
def _predict(x0, v0, a, t, v_max):
    """Eq. (23), as planners.costs.predict_longitudinal for one element: (X, v_x)."""
    v_max = _maximum(v_max, v0)
    bound = v_max if a >= 0.0 else 0.0
    t_sat = (bound - v0) / a if a != 0.0 else math.inf
    t_move = _minimum(t, _maximum(t_sat, 0.0))
    v = _minimum(_maximum(v0 + a * t_move, 0.0), v_max)
    x = x0 + v0 * t_move + 0.5 * a * (t_move * t_move) + v * _maximum(t - t_move, 0.0)
    return x, v


@njit(inline="always", **_JIT)
def _proximity(dv, ds, kappa_v, kappa_s, upsilon):
    """The common form of eq. (2), (5), (13), as planners.costs.proximity_cost."""
    ds = _maximum(ds, 0.0)
    closing = 1.0 if dv < 0.0 else 0.0
    return kappa_v * closing / (dv * dv + upsilon) + kappa_s / (ds * ds + upsilon)


@njit(inline="always", **_JIT)
def _follower_cost(hx, hv, fx, fv, a, own_x, own_v, engaged, v_limit, w_s, w_c, w_e, p):
    """Eq. (12)-(20) of one follower at one instant, as planners.game.followers._follower_terms."""
    comfort = p[4] * (a * a)
    if engaged:  # eq. (16), the lateral cost eq. (5)-(7)
        dv = hv - fv if hx >= fx else fv - hv
        safety = _proximity(dv, abs(hx - fx) - p[6], p[2], p[3], p[5])
        v_ahead = hv if hx > fx else own_v
    else:  # eq. (13) against its own leader
        safety = _proximity(own_v - fv, own_x - fx - p[6], p[0], p[1], p[5])
        v_ahead = own_v
    d = fv - _minimum(v_limit, v_ahead)
    return w_s * safety + w_c * comfort + w_e * (d * d)


# numpy sums up to 128 numbers in one block (8 accumulators) and halves longer runs recursively; the
# kernels take horizons up to this length (a recursive kernel does not load back from numba's cache)
MAX_SAMPLES = 128


@njit(**_JIT)
def _pairwise_sum(buf, n):
    """numpy's sum of buf[:n] for n <= MAX_SAMPLES, in its pairwise order (8 accumulators from 8 on)."""
    if n < 8:
        res = 0.0
        for i in range(n):
            res += buf[i]
        return res
    r0, r1, r2, r3 = buf[0], buf[1], buf[2], buf[3]
    r4, r5, r6, r7 = buf[4], buf[5], buf[6], buf[7]
    i = 8
    while i < n - n % 8:
        r0 += buf[i]
        r1 += buf[i + 1]
        r2 += buf[i + 2]
        r3 += buf[i + 3]
        r4 += buf[i + 4]
        r5 += buf[i + 5]
        r6 += buf[i + 6]
        r7 += buf[i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += buf[i]
        i += 1
    return 0.0 + res  # numpy adds the block's sum to its identity: -0.0 comes out as 0.0


@njit(**_JIT)
def mean_costs_after(rows, engaged, host_x, host_v, host_a, host_cap, grid, t, p):
    """Horizon-averaged eq. (12)-(20) of every follower (m, n_a) after the host commits to
    ``host_a``: the numpy reference is ``follower_cost_batch_after(...)[0]``, summed over the
    horizon and divided by n_t. The horizon has at most MAX_SAMPLES instants (the caller checks)."""
    m, n_a, n_t = rows.shape[0], grid.size, t.size
    hx = np.empty(n_t)
    hv = np.empty(n_t)
    for i in range(n_t):
        hx[i], hv[i] = _predict(host_x, host_v, host_a, t[i], host_cap)
    out = np.empty((m, n_a))
    buf = np.empty(n_t)
    for j in range(m):
        x0, v0, w_s, w_c, w_e = rows[j, 0], rows[j, 1], rows[j, 2], rows[j, 3], rows[j, 4]
        leader_x, v_limit, v_cap, leader_v0, leader_v = rows[j, 5], rows[j, 7], rows[j, 8], rows[j, 9], rows[j, 10]
        has_leader = math.isfinite(leader_x)
        e = engaged[j]
        for k in range(n_a):
            a = grid[k]
            for i in range(n_t):
                fx, fv = _predict(x0, v0, a, t[i], v_cap)
                own_x = leader_x + leader_v0 * t[i] if has_leader else math.inf
                buf[i] = _follower_cost(hx[i], hv[i], fx, fv, a, own_x, leader_v, e, v_limit, w_s, w_c, w_e, p)
            out[j, k] = _pairwise_sum(buf, n_t) / n_t
    return out


@njit(**_JIT)
def best_responses(cost, grid, tie_tolerance):
    """The follower's tie rule row by row (planners.game.ties.smallest_best_responses): the acceleration of ``grid``
    with the lowest cost, near-ties to the smallest |a| and then the first; NaN for a row with no
    cost within the tie bound (a NaN minimum; the reference raises there, and so does the caller)."""
    m, n_a = cost.shape
    out = np.empty(m)
    for j in range(m):
        best = cost[j, 0]
        for k in range(1, n_a):
            best = _minimum(best, cost[j, k])
        bound = best + tie_tolerance * (1.0 + abs(best))
        pick = -1
        smallest = math.inf
        for k in range(n_a):
            if cost[j, k] <= bound:
                g = abs(grid[k])
                if pick < 0 or g < smallest:
                    pick, smallest = k, g
        out[j] = grid[pick] if pick >= 0 else math.nan
    return out


@njit(**_JIT)
def best_responses_after(rows, engaged, host_x, host_v, host_a, host_cap, grid, t, p, tie_tolerance):
    """:func:`best_responses` of :func:`mean_costs_after`, in one call."""
    return best_responses(mean_costs_after(rows, engaged, host_x, host_v, host_a, host_cap, grid, t, p), grid, tie_tolerance)


@njit(**_JIT)
def costs_now(rows, engaged, host_x, host_v, accels, p):
    """Eq. (12)-(20) of each follower at its current state having applied ``accels`` (m,): the
    numpy reference is ``follower_cost_now``."""
    m = rows.shape[0]
    out = np.empty(m)
    for j in range(m):
        leader_x = rows[j, 5]
        own_x = leader_x if math.isfinite(leader_x) else math.inf  # at t = 0 the leader is where it is
        out[j] = _follower_cost(host_x, host_v, rows[j, 0], rows[j, 1], accels[j], own_x, rows[j, 10], engaged[j], rows[j, 7], rows[j, 2], rows[j, 3], rows[j, 4], p)
    return out


@njit(**_JIT)
def predict_rows(x0, v0, accels, t, v_max):
    """Eq. (23) for row i = (x0[i], v0[i], accels[i]) at every instant of ``t``, one speed bound:
    (X, v_x) of shape (n, n_t), as planners.costs.predict_longitudinal on (n, 1) columns and (1, n_t)."""
    n, n_t = x0.size, t.size
    x = np.empty((n, n_t))
    v = np.empty((n, n_t))
    for i in range(n):
        for k in range(n_t):
            x[i, k], v[i, k] = _predict(x0[i], v0[i], accels[i], t[k], v_max)
    return x, v


# --- the potential field, eq. (26)-(31), around numpy's exp ------------------------------------
# numpy's exp may be a SIMD implementation whose last bit differs from the C library's, so the
# kernels compute everything but the exponentials, and numpy exponentiates between two calls.


@njit(**_JIT)
def road_exponents(y, marks, width, threshold, half_width):
    """Exponent -d + d^r + 0.5 W of eq. (30) per point and line (T, n_marks + 2): the lane marks
    (|Y - mark|), then the two edges (signed: Y, width - Y), as potential_field._road_terms orders them."""
    n, n_marks = y.size, marks.size
    out = np.empty((n, n_marks + 2))
    for i in range(n):
        for j in range(n_marks):
            out[i, j] = -abs(y[i] - marks[j]) + threshold + half_width
        out[i, n_marks] = -y[i] + threshold + half_width
        out[i, n_marks + 1] = -(width - y[i]) + threshold + half_width
    return out


@njit(**_JIT)
def vehicle_exponents(x, y, vx, vy, ax, ay, cv, eps):
    """Exponent of eq. (26) for m vehicles at T instants, (m, T), as VehicleFieldSource.field's fast
    path (every b = 1): -s + c v (k a_x dX^2 / sqrt(s)); ok is False when a point sits within
    s <= eps of a vehicle's centre (the reference then masks that singular point)."""
    m, n = vx.shape
    out = np.empty((m, n))
    ok = True
    for i in range(m):
        for k in range(n):
            dx = x[k] - vx[i, k]
            dy = y[k] - vy[i, k]
            sx = dx * dx * ax[i]
            s = dy * dy * ay[i] + sx
            if not s > eps:
                ok = False
            sign = -1.0 if dx < 0.0 else 1.0
            out[i, k] = sign * sx / math.sqrt(s) * cv[i, k] - s
    return out, ok


@njit(**_JIT)
def field_sums(x, y, road_exp, road_amp, marks, vx, vy, veh_exp, amp, ax, ay, cv, has_vehicles):
    """Value and gradient of eq. (31) at T points from the exponentials: the road lines' eq. (30)
    and, with ``has_vehicles``, the vehicles' eq. (26)-(29) (fast path, b = 1), summed as
    combined_potential_and_gradient sums them (lines in numpy's pairwise order, vehicles one after
    the other from 0.0). Returns (value, dP/dX, dP/dY), each (T,)."""
    n, n_lines = y.size, road_amp.size
    n_marks = marks.size
    value = np.empty(n)
    g_x = np.empty(n)
    g_y = np.empty(n)
    e_line = np.empty(n_lines)
    g_line = np.empty(n_lines)
    m = vx.shape[0]
    for k in range(n):
        for j in range(n_lines):
            e = road_amp[j] * road_exp[k, j]
            if j < n_marks:
                off = y[k] - marks[j]
                dd = 1.0 if off > 0.0 else (-1.0 if off < 0.0 else (0.0 if off == 0.0 else off))  # np.sign
            else:
                dd = 1.0 if j == n_marks else -1.0
            e_line[j] = e
            g_line[j] = -dd * e
        road_value = _pairwise_sum(e_line, n_lines)
        road_gy = _pairwise_sum(g_line, n_lines)
        if not has_vehicles:
            value[k], g_x[k], g_y[k] = road_value, 0.0, road_gy
            continue
        p_sum, gx_sum, gy_sum = 0.0, 0.0, 0.0
        for i in range(m):
            dx = x[k] - vx[i, k]
            dy = y[k] - vy[i, k]
            sx = dx * dx * ax[i]
            s = dy * dy * ay[i] + sx
            sign = -1.0 if dx < 0.0 else 1.0
            root = math.sqrt(s)
            p = veh_exp[i, k] * amp[i]
            ds_dx = dx * (2.0 * ax[i])
            ds_dy = dy * (2.0 * ay[i])
            half_sx = sx * 0.5
            s_root = s * root
            dxi_dx = (ds_dx / root - half_sx * ds_dx / s_root) * sign
            minus_dxi_dy = half_sx * ds_dy / s_root * sign
            gx = (ds_dx * -1.0 + dxi_dx * cv[i, k]) * p
            gy = (ds_dy * -1.0 - minus_dxi_dy * cv[i, k]) * p
            p_sum += p
            gx_sum += gx
            gy_sum += gy
        value[k] = road_value + p_sum
        g_x[k] = 0.0 + gx_sum
        g_y[k] = road_gy + gy_sum
    return value, g_x, g_y


# --- many scenes in one call (the vector environment, stackelberg_env.vector) ------------------


@njit(**_JIT)
def _scene_costs_short(rows, engaged, scene, hx, hv, grid, t, p):
    """:func:`best_responses_after_scenes`' horizon means for a horizon of fewer than 8 instants
    (numpy sums those one after the other from 0.0): the same operations per element, with what
    does not change along the grid or the horizon computed once (the grid innermost)."""
    m, n_a, n_t = rows.shape[0], grid.size, t.size
    out = np.empty((m, n_a))
    half_a = np.empty(n_a)
    comfort = np.empty(n_a)
    for k in range(n_a):
        half_a[k] = 0.5 * grid[k]
        comfort[k] = p[4] * (grid[k] * grid[k])
    ts0 = np.empty(n_a)
    acc = np.empty(n_a)
    for j in range(m):
        s = scene[j]
        x0, v0, w_s, w_c, w_e = rows[j, 0], rows[j, 1], rows[j, 2], rows[j, 3], rows[j, 4]
        leader_x, v_limit, v_cap, leader_v0, own_v = rows[j, 5], rows[j, 7], rows[j, 8], rows[j, 9], rows[j, 10]
        has_leader = math.isfinite(leader_x)
        e = engaged[j]
        v_max = _maximum(v_cap, v0)
        for k in range(n_a):
            a = grid[k]
            bound = v_max if a >= 0.0 else 0.0
            t_sat = (bound - v0) / a if a != 0.0 else math.inf
            ts0[k] = _maximum(t_sat, 0.0)
            acc[k] = 0.0
        target_own = _minimum(v_limit, own_v)
        for i in range(n_t):
            ti = t[i]
            own_x = leader_x + leader_v0 * ti if has_leader else math.inf
            h_x, h_v = hx[s, i], hv[s, i]
            for k in range(n_a):
                a = grid[k]
                t_move = _minimum(ti, ts0[k])
                fv = _minimum(_maximum(v0 + a * t_move, 0.0), v_max)
                fx = x0 + v0 * t_move + half_a[k] * (t_move * t_move) + fv * _maximum(ti - t_move, 0.0)
                if e:
                    dv = h_v - fv if h_x >= fx else fv - h_v
                    ds = _maximum(abs(h_x - fx) - p[6], 0.0)
                    closing = 1.0 if dv < 0.0 else 0.0
                    safety = p[2] * closing / (dv * dv + p[5]) + p[3] / (ds * ds + p[5])
                    d = fv - _minimum(v_limit, h_v if h_x > fx else own_v)
                else:
                    dv = own_v - fv
                    ds = _maximum(own_x - fx - p[6], 0.0)
                    closing = 1.0 if dv < 0.0 else 0.0
                    safety = p[0] * closing / (dv * dv + p[5]) + p[1] / (ds * ds + p[5])
                    d = fv - target_own
                acc[k] += w_s * safety + w_c * comfort[k] + w_e * (d * d)
        for k in range(n_a):
            out[j, k] = acc[k] / n_t
    return out


@njit(**_JIT)
def best_responses_after_scenes(rows, engaged, scene, hosts, grid, t, p, tie_tolerance):
    """:func:`best_responses_after` of followers from several scenes at once: row j belongs to
    scene ``scene[j]``, whose host now is ``hosts[scene[j]]`` = (X, v_x, a_x, speed bound). Each
    element is computed as the one-scene kernel computes it (the host's track per scene, then the
    same per-element arithmetic), so the result is that kernel's, scene by scene."""
    k_n, m, n_a, n_t = hosts.shape[0], rows.shape[0], grid.size, t.size
    hx = np.empty((k_n, n_t))
    hv = np.empty((k_n, n_t))
    for s in range(k_n):
        for i in range(n_t):
            hx[s, i], hv[s, i] = _predict(hosts[s, 0], hosts[s, 1], hosts[s, 2], t[i], hosts[s, 3])
    if n_t < 8:
        return best_responses(_scene_costs_short(rows, engaged, scene, hx, hv, grid, t, p), grid, tie_tolerance)
    out = np.empty((m, n_a))
    buf = np.empty(n_t)
    for j in range(m):
        s = scene[j]
        x0, v0, w_s, w_c, w_e = rows[j, 0], rows[j, 1], rows[j, 2], rows[j, 3], rows[j, 4]
        leader_x, v_limit, v_cap, leader_v0, leader_v = rows[j, 5], rows[j, 7], rows[j, 8], rows[j, 9], rows[j, 10]
        has_leader = math.isfinite(leader_x)
        e = engaged[j]
        for k in range(n_a):
            a = grid[k]
            for i in range(n_t):
                fx, fv = _predict(x0, v0, a, t[i], v_cap)
                own_x = leader_x + leader_v0 * t[i] if has_leader else math.inf
                buf[i] = _follower_cost(hx[s, i], hv[s, i], fx, fv, a, own_x, leader_v, e, v_limit, w_s, w_c, w_e, p)
            out[j, k] = _pairwise_sum(buf, n_t) / n_t
    return best_responses(out, grid, tie_tolerance)


@njit(**_JIT)
def costs_now_rows(rows, engaged, host_x, host_v, accels, p):
    """:func:`costs_now` with each row's own host state (host_x[j], host_v[j]): followers of several
    scenes in one call."""
    m = rows.shape[0]
    out = np.empty(m)
    for j in range(m):
        leader_x = rows[j, 5]
        own_x = leader_x if math.isfinite(leader_x) else math.inf
        out[j] = _follower_cost(host_x[j], host_v[j], rows[j, 0], rows[j, 1], accels[j], own_x, rows[j, 10], engaged[j], rows[j, 7], rows[j, 2], rows[j, 3], rows[j, 4], p)
    return out
