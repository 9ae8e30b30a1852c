"""The single-scene env's per-vehicle arithmetic, written once over (K, N) arrays of a :class:`Fleet`.

Each function is the batched twin of a single-scene function and computes every element with the
same IEEE operations in the same order (scalar ``max`` / ``min`` as Python's rules, numpy's
``maximum`` / ``minimum`` where the original uses them, the same tie rules: the lowest index
among equal distances), so scene k's result equals the original's on ``fleet.world(k)`` bit for
bit (the tests compare them). They cover the scenes without a lane change under way; the vector
env runs the single-scene functions on the others.

=====================  ====================================================================
here                   single-scene original
=====================  ====================================================================
lanes                  ``World.lanes`` (``RoadField.lane_of``)
own_leaders            :func:`stackelberg_env.sim.perception.own_leaders`
follower_rows          :func:`stackelberg_env.sim.follower_setup.follower_batch` (its rows)
safety_limits          :func:`stackelberg_env.agents.safety.safe_accel_limit` (+ ``planners.safety``)
capped                 :func:`stackelberg_env.agents.followers.style.capped`
advance                :func:`stackelberg_env.sim.world.advance` (no lane change under way)
collision_candidates   the broad phase of :func:`stackelberg_env.sim.world.collisions`
host_inside_road       the fast test of :func:`stackelberg_env.sim.world.off_road`
observations           :func:`stackelberg_env.observations.default.build_observations`
=====================  ====================================================================
"""

from __future__ import annotations

import numpy as np

from planners import kernels
from planners.game.followers import FollowerBatch, keep_packed
from planners.safety import SafetyRule

from stackelberg_env.observations.default import NEIGHBOUR_SLOTS, OBS_HIGH, OBS_LOW, OBS_SIZE, Obs
from stackelberg_env.sim.world import KAPPA_MAX
from stackelberg_env.vector.fleet import Fleet

__all__ = ["blockwise", "SubFleet", "lanes", "own_leaders", "follower_rows", "safety_limits", "capped", "advance", "collision_candidates", "host_inside_road", "observations"]

_BROAD_MARGIN = 1e-9  # stackelberg_env.sim.world._BROAD_MARGIN


def _compiled():
    """:mod:`stackelberg_env.vector._compiled` while numba is the backend of :mod:`planners.kernels`, else None."""
    if kernels.compiled() is None:
        return None
    import stackelberg_env.vector._compiled as compiled

    return compiled


def py_max(a, b):
    """Python's ``max(a, b)`` element by element: ``b`` only where ``b > a``."""
    return np.where(b > a, b, a)


def py_min(a, b):
    """Python's ``min(a, b)`` element by element: ``b`` only where ``b < a``."""
    return np.where(b < a, b, a)


def blockwise(fn, f: Fleet, *args: np.ndarray) -> np.ndarray:
    """``fn(block, *args of its scenes)`` for each :meth:`Fleet.blocks` block, joined along the
    scene axis: the same numbers as one call on all K scenes (every element is computed alone),
    with cache-sized temporaries."""
    if _compiled() is not None:  # the compiled twins hold no (scenes, N, N) temporaries: one call
        return fn(f, *args)
    parts = [fn(b, *(a[sl] for a in args)) for sl, b in f.blocks()]
    return parts[0] if len(parts) == 1 else np.concatenate(parts, axis=0)


class SubFleet:
    """Scenes ``scenes`` (an index array) of a :class:`Fleet`, copied, under the names the batched
    functions read (for the few scenes that restarted within a step)."""

    def __init__(self, fleet: Fleet, scenes: np.ndarray) -> None:
        self.k, self.n = int(scenes.size), fleet.n
        for name in ("x", "y", "v", "phi", "length", "width", "cruise_speed", "reactive", "present", "weights", "t", "dt", "speed_limit", "lane_width", "n_lanes"):
            setattr(self, name, getattr(fleet, name)[scenes])


def lanes(f: Fleet) -> np.ndarray:
    """(K, N) lane of every column (1 = leftmost), as ``RoadField.lane_of``."""
    idx = f.n_lanes[:, None] - np.floor(f.y / f.lane_width[:, None]).astype(int)
    return np.minimum(np.maximum(idx, 1), f.n_lanes[:, None])


def own_leaders(f: Fleet, lane: np.ndarray, skip_host: np.ndarray) -> np.ndarray:
    """(K, N) column of each vehicle's nearest vehicle strictly ahead in its own lane (-1: none),
    the host left out where ``skip_host`` (K, N): ``own_leaders`` / ``nearest_ahead`` (ties: lowest index)."""
    mod = _compiled()
    if mod is not None:
        return mod.own_leaders(f.x, lane, f.present, skip_host)
    dx = f.x[:, None, :] - f.x[:, :, None]  # [k, i, j] = X_j - X_i
    ok = (lane[:, None, :] == lane[:, :, None]) & (dx > 0.0) & f.present[:, None, :]
    n = f.n
    ok[:, np.arange(n), np.arange(n)] = False
    ok[:, :, 0] &= ~skip_host
    masked = np.where(ok, dx, np.inf)
    return np.where(masked.min(axis=2) < np.inf, masked.argmin(axis=2), -1)


def follower_rows(f: Fleet, scenes: np.ndarray, cols: np.ndarray, engaged: np.ndarray, leader: np.ndarray) -> FollowerBatch:
    """The :class:`~planners.game.FollowerBatch` rows of the followers at (``scenes[r]``, ``cols[r]``)
    as ``follower_batch`` sets them up: state, own leader (inf for none), Table II weights, v^max of
    eq. (19) (the limit while engaged, else max(v, cruise) capped by it, at least 1e-6) and the
    speed bound. engaged, leader : (K, N) arrays read at those places."""
    mod = _compiled()
    if mod is not None:
        rows, e = mod.follower_rows(f.x, f.v, f.speed_limit, f.cruise_speed, f.weights, engaged, leader, scenes.astype(np.int64), cols.astype(np.int64))
        rows.flags.writeable = e.flags.writeable = False
        names = ("x", "v", "safety", "comfort", "efficiency", "ahead_x", "ahead_v", "v_limit", "v_cap")
        return keep_packed(FollowerBatch(engaged=e, **{n: rows[:, i] for i, n in enumerate(names)}), rows, e)
    x, v = f.x[scenes, cols], f.v[scenes, cols]
    limit = f.speed_limit[scenes]
    e = engaged[scenes, cols]
    j = leader[scenes, cols]
    has = j >= 0
    jj = np.where(has, j, 0)
    ahead_x = np.where(has, f.x[scenes, jj], np.inf)
    ahead_v = np.where(has, f.v[scenes, jj], np.inf)
    cruise = np.maximum(np.minimum(np.maximum(v, f.cruise_speed[scenes, cols]), limit), 1e-6)
    w = f.weights[scenes, cols]
    return FollowerBatch(
        x=x, v=v, safety=np.ascontiguousarray(w[:, 0]), comfort=np.ascontiguousarray(w[:, 1]), efficiency=np.ascontiguousarray(w[:, 2]),
        ahead_x=ahead_x, ahead_v=ahead_v, engaged=e, v_limit=np.where(e, limit, cruise), v_cap=limit.astype(float),
    )


def _trig(f: Fleet) -> tuple[np.ndarray, np.ndarray]:
    """(cos, sin) of ``f.phi``: a whole Fleet's kept ones (:meth:`Fleet.trig`), a block's computed."""
    return f.trig() if isinstance(f, Fleet) else (np.cos(f.phi), np.sin(f.phi))


def _extents(f: Fleet) -> tuple[np.ndarray, np.ndarray]:
    """(X, Y) half extents of every footprint (``agents.safety._extents``)."""
    cos, sin = _trig(f)
    c, s = np.abs(cos), np.abs(sin)
    hl, hw = 0.5 * f.length, 0.5 * f.width
    return hl * c + hw * s, hl * s + hw * c


def _stopping(v: np.ndarray, brake: float, dt: float) -> np.ndarray:
    v = py_max(v, 0.0)
    return v * v / (2.0 * brake) + 0.5 * v * dt


def max_safe_accel(gap: np.ndarray, v_rear: np.ndarray, v_front: np.ndarray, dt: float, rule: SafetyRule) -> np.ndarray:
    """:func:`planners.safety.max_safe_accel` element by element (the rule enabled)."""
    gap1 = gap + dt * (v_front - v_rear)
    vf1 = py_max(v_front - rule.brake * dt, 0.0)
    budget = gap1 + _stopping(vf1, rule.brake, dt) - rule.margin - rule.brake * dt * dt / 8.0
    blocked = (gap1 < rule.margin) | (budget < 0.0)
    b, h = rule.brake, 0.5 * dt
    with np.errstate(invalid="ignore"):
        v_ok = b * (-h + np.sqrt(h * h + 2.0 * np.where(blocked, 0.0, budget) / b))
    v_ok = py_max(v_ok, vf1)
    return np.where(blocked, -rule.brake, py_max((v_ok - v_rear) / dt, -rule.brake))


def safety_limits(f: Fleet, rule: SafetyRule) -> np.ndarray:
    """(K, N) ``safe_accel_limit`` of every column (no lane change under way): the minimum of
    :func:`max_safe_accel` over its path leaders, inf without any or with the rule off."""
    if not rule.enabled:
        return np.full((f.k, f.n), np.inf)
    mod = _compiled()
    if mod is not None:
        cos, sin = _trig(f)
        return mod.safety_limits(f.x, f.y, f.v, f.length, f.width, cos, sin, f.present, float(rule.dt), float(rule.brake), float(rule.margin), float(rule.lateral_margin))
    ex, ey = _extents(f)
    speed = f.v * _trig(f)[0]
    dx = f.x[:, None, :] - f.x[:, :, None]  # X_j - X_i
    lead = (f.x[:, None, :] > f.x[:, :, None]) & f.present[:, None, :]
    lead &= np.abs(f.y[:, None, :] - f.y[:, :, None]) < ey[:, :, None] + ey[:, None, :] + rule.lateral_margin
    gap = dx - ex[:, :, None] - ex[:, None, :]
    vr = np.broadcast_to(speed[:, :, None], gap.shape)
    vf = np.broadcast_to(speed[:, None, :], gap.shape)
    limit = np.full(gap.shape, np.inf)
    if lead.any():
        limit[lead] = max_safe_accel(gap[lead], vr[lead], vf[lead], rule.dt, rule)
    return limit.min(axis=2)


def capped(a_x: np.ndarray, limit: np.ndarray, a_min: float) -> np.ndarray:
    """``style.capped``: ``a_x`` where it is within ``limit``, else max(limit, a_min)."""
    return np.where(a_x <= limit, a_x, py_max(limit, a_min))


def advance(f: Fleet, a_x: np.ndarray, host_a_y: np.ndarray, scenes: np.ndarray, v_min: float = 1.0, kappa_max: float = KAPPA_MAX) -> None:
    """:func:`~stackelberg_env.sim.world.advance` of the scenes ``scenes`` (none with a lane change
    under way), in place: eq. (35) for everyone, the host's heading rate limited. ``scenes`` may
    be a slice (all scenes: views instead of copies, the same arithmetic)."""
    mod = _compiled()
    if mod is not None and isinstance(f, Fleet) and isinstance(scenes, slice) and scenes == slice(None):
        cos, sin = f.trig()
        a = np.ascontiguousarray(a_x, dtype=float)
        mod.advance(f.x, f.y, f.v, f.phi, f.t, f.dt, f.speed_limit, cos, sin, a, np.ascontiguousarray(host_a_y, dtype=float), float(v_min), float(kappa_max))
        return
    x, y, v, phi = f.x[scenes], f.y[scenes], f.v[scenes], f.phi[scenes]
    dt = f.dt[scenes]
    step = dt[:, None] * v
    cos, sin = f.trig() if isinstance(scenes, slice) and scenes == slice(None) else (np.cos(phi), np.sin(phi))
    x_new = x + step * cos
    y_new = y + step * sin
    v0 = v[:, 0]
    limit = np.abs(v0) * kappa_max
    rate = py_min(py_max(host_a_y[scenes] / py_max(v0, v_min), -limit), limit)
    phi_new = phi + 0.0
    phi_new[:, 0] = phi[:, 0] + dt * rate
    v_new = np.minimum(np.maximum(v + dt[:, None] * a_x[scenes], 0.0), f.speed_limit[scenes][:, None])
    f.x[scenes], f.y[scenes], f.v[scenes], f.phi[scenes] = x_new, y_new, v_new, phi_new
    f.t[scenes] = f.t[scenes] + dt


def collision_candidates(f: Fleet) -> np.ndarray:
    """(K,) bool: scene k has a pair of present vehicles whose bounding boxes (with the broad
    phase's margin) meet; only those scenes can have a collision (the exact test decides)."""
    cos, sin = _trig(f)
    mod = _compiled()
    if mod is not None:
        return mod.collision_candidates(f.x, f.y, f.phi, f.length, f.width, cos, sin, f.present, _BROAD_MARGIN)
    c, s = np.abs(cos), np.abs(sin)
    hl, hw = 0.5 * f.length, 0.5 * f.width
    ex = hl * c + hw * s + _BROAD_MARGIN
    ey = hl * s + hw * c + _BROAD_MARGIN
    near = np.abs(f.y[:, :, None] - f.y[:, None, :]) <= ey[:, :, None] + ey[:, None, :]
    near &= np.abs(f.x[:, :, None] - f.x[:, None, :]) <= ex[:, :, None] + ex[:, None, :]
    near &= f.present[:, :, None] & f.present[:, None, :]
    n = f.n
    near[:, np.arange(n), np.arange(n)] = False
    return near.any(axis=(1, 2)) | ~np.isfinite(f.phi).all(axis=1)


def host_inside_road(f: Fleet) -> np.ndarray:
    """(K,) bool: the host's bounding box lies inside the road (then ``off_road`` is False without
    its corners; elsewhere the caller asks ``off_road`` itself)."""
    phi, y = f.phi[:, 0], f.y[:, 0]
    extent = 0.5 * f.length[:, 0] * np.abs(np.sin(phi)) + 0.5 * f.width[:, 0] * np.abs(np.cos(phi)) + _BROAD_MARGIN
    return np.isfinite(phi) & (y - extent > 0.0) & (y + extent < f.n_lanes * f.lane_width)


_LOW64, _HIGH64 = OBS_LOW.astype(np.float64), OBS_HIGH.astype(np.float64)  # the float32 bounds exactly


def observations(f: Fleet, lane: np.ndarray, commands: np.ndarray, engaged: np.ndarray) -> np.ndarray:
    """(K, N, 38) float32 :func:`~stackelberg_env.observations.default.build_observations` of every
    scene (no lane change under way); rows of absent columns are zeros.

    commands : (K, 4) the committed [left, right, a_x, a_y]; engaged : (K, N) bool."""
    mod = _compiled()
    if mod is not None:
        return mod.observations(f.x, f.y, f.v, f.phi, lane, f.present, f.n_lanes, f.lane_width, np.ascontiguousarray(commands, dtype=float), engaged, _LOW64, _HIGH64)
    k, n = f.k, f.n
    obs = np.zeros((OBS_SIZE, k, n))  # feature-major while it is filled (each feature one contiguous block)
    centre = (f.n_lanes[:, None] - lane.astype(float) + 0.5) * f.lane_width[:, None]
    obs[0], obs[1], obs[2] = f.v, f.phi, f.y - centre
    obs[Obs.LANE] = lane
    obs[Obs.N_LANES] = f.n_lanes[:, None]
    obs[Obs.IS_HOST, :, 0] = 1.0
    state = (f.x, f.y, f.v)
    dx = f.x[:, None, :] - f.x[:, :, None]  # [k, i, j] = X_j - X_i
    others = f.present[:, None, :] & ~np.eye(n, dtype=bool)[None]
    dlane = lane[:, None, :] - lane[:, :, None]
    ahead_side, behind_side = dx > 0.0, dx <= 0.0
    scene = np.arange(k)[:, None]
    for s, (offset, where) in enumerate(NEIGHBOUR_SLOTS):
        ahead = where == "ahead"
        ok = (ahead_side if ahead else behind_side) & (dlane == offset) & others
        masked = np.where(ok, dx if ahead else -dx, np.inf)
        best = masked.argmin(axis=2)
        found = masked.min(axis=2) < np.inf
        start = Obs.NEIGHBOURS + 4 * s
        obs[start] = found
        for c, q in enumerate(state):
            obs[start + 1 + c] = np.where(found, q[scene, best] - q, 0.0)
    obs[Obs.HOST_LEFT : Obs.ENGAGED] = commands.T[:, :, None]
    obs[Obs.ENGAGED] = engaged
    for c, q in enumerate(state):
        obs[Obs.HOST_DX + c, :, 1:] = q[:, :1] - q[:, 1:]
    obs = np.minimum(np.maximum(obs, _LOW64[:, None, None]), _HIGH64[:, None, None])  # build_observations' clip
    out = np.ascontiguousarray(obs.transpose(1, 2, 0), dtype=np.float32)
    out[~f.present] = 0.0
    return out


def host_costs(f: Fleet, leader: np.ndarray, a_x: np.ndarray, a_y: np.ndarray, game) -> np.ndarray:
    """(K,) :func:`~stackelberg_env.sim.rewards.host_step_cost` of every scene whose host announces
    no single side (signal 0) and where no lane change is under way: eq. (1)-(11) with alpha = 0,
    the vehicle ahead (``leader[:, 0]``, :func:`own_leaders` of the host) within ``ahead_range``,
    v_bar of eq. (10) bounded by it as the decision game bounds it. The cost functions are
    :mod:`planners.costs`' own, called on arrays (the same operations as on the floats there)."""
    from planners import costs

    p = game.cost
    mod = _compiled()
    if mod is not None:
        w = game.host_weights
        params = np.array([p.l_v, p.kappa_v_log, p.kappa_s_log, p.upsilon, p.kappa_ax, p.kappa_ay])
        return mod.host_costs(
            f.x, f.v, f.speed_limit, leader, np.ascontiguousarray(a_x, dtype=float), np.ascontiguousarray(a_y, dtype=float), params,
            np.array([w.safety, w.comfort, w.efficiency], dtype=float), float(game.ahead_range), float(game.target_gap_min), float(game.target_gap_time), float(game.lane_speed_weight),
        )
    hx, hv = f.x[:, 0], f.v[:, 0]
    j = leader[:, 0]
    has = j >= 0
    jj = np.where(has, j, 0)
    lx, lv = f.x[np.arange(f.k), jj], f.v[np.arange(f.k), jj]
    has &= lx - hx <= game.ahead_range
    lx, lv = np.where(has, lx, hx + 1e3), np.where(has, lv, hv)  # placeholders where there is no lead
    safety = np.where(has, costs.host_longitudinal_safety(hx, hv, lx, lv, p), 0.0)
    v_max = f.speed_limit
    bound = costs.gap_bounded_leader_speed(lx - hx - p.l_v, lv, hv, game.target_gap_min, game.target_gap_time)
    v_bar = np.where(has, costs.target_speed(v_max, bound), v_max)
    comfort = costs.host_comfort(np.zeros(f.k), a_x, a_y, p)
    efficiency = costs.efficiency_cost(hv, v_bar) + game.lane_speed_weight * costs.lane_speed_deficit(v_max, v_bar)
    return costs.host_cost(safety, comfort, efficiency, game.host_weights)
