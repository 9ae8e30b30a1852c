"""The fused, memoized decision path gives exactly the numbers of the per-call reference.

``_reference_*`` below is the implementation of eq. (1)-(25) as it stood before the decision
game was fused (one batched eq. (23) prediction per step, a_y-independent parts memoized): one
``predict_longitudinal`` per vehicle and per cost term, everything recomputed on every call.
It is kept here, written out, as the independent oracle; equality is exact (same floats).
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planners import costs
from planners.params import GameConfig
from planners.game import Car, Follower, Side, Situation, decide, decide_on, follower_cost_grid, prepare_tables, side_cost_tables, stay_costs
from planners.game.matrix import _pessimistic_rows
from planners.game.predictions import within as _within
from styles import get_style
from tests.strategies import followers, situations


def _ref_const(car, t, v_max):
    return None if car is None else costs.predict_longitudinal(car.x, car.v, 0.0, t, max(v_max, car.v))


def _ref_lane_v(ahead, s, config, t):
    """Gap-aware eq. (10): the leader's speed where its gap to the host holding speed is below s0 + T v."""
    if ahead is None:
        return np.full_like(t, np.inf)
    gap = ahead[0] - (s.host.x + s.host.v * t) - config.cost.l_v
    if np.isinf(config.target_gap_time):
        return ahead[1]
    return np.where(gap < config.target_gap_min + config.target_gap_time * s.host.v, ahead[1], np.inf)


def _reference_stay(s, config):
    p, t, grid = config.cost, config.sample_times(), config.host_grid()
    xh, vh = costs.predict_longitudinal(s.host.x, s.host.v, grid[:, None], t[None, :], s.v_max)
    ahead = _ref_const(_within(s.ahead, s.host, config.ahead_range), t, s.v_max)
    if ahead is None:
        longitudinal, v_bar = np.zeros_like(xh), np.full_like(vh, s.v_max)
    else:
        longitudinal = costs.host_longitudinal_safety(xh, vh, ahead[0], ahead[1], p)
        v_bar = costs.target_speed(s.v_max, _ref_lane_v(ahead, s, config, t))
    eff = costs.efficiency_cost(vh, v_bar) + config.lane_speed_weight * costs.lane_speed_deficit(s.v_max, v_bar)
    total = costs.host_cost(costs.host_safety(0, longitudinal, 0.0), costs.host_comfort(0, grid[:, None], 0.0, p), eff, config.host_weights)
    return total.mean(axis=-1)


def _reference_follower(follower, hx, hv, t, grid, v_limit, config, engaged, v_cap=None):
    p = config.cost
    hx, hv = np.asarray(hx, dtype=float)[..., None, :], np.asarray(hv, dtype=float)[..., None, :]
    cap = v_limit if v_cap is None else v_cap
    fx, fv = costs.predict_longitudinal(follower.car.x, follower.car.v, grid[:, None], t[None, :], cap)
    own = _ref_const(follower.ahead, t, cap)
    own_v = np.full_like(t, np.inf) if own is None else own[1]
    comfort = costs.obstacle_comfort(grid[:, None], p)
    if engaged:
        lateral = costs.lateral_safety(hx, hv, fx, fv, p)
        v_ahead = np.where(hx > fx, hv, own_v)
        safety = costs.obstacle_safety(1, 0.0, lateral)
    else:
        lateral = np.zeros(np.broadcast_shapes(hx.shape, fx.shape))
        longitudinal = np.zeros_like(fx) if own is None else costs.host_longitudinal_safety(fx, fv, own[0], own[1], p)
        v_ahead, safety = own_v, costs.obstacle_safety(0, longitudinal, 0.0)
    total = costs.obstacle_cost(safety, comfort, costs.efficiency_cost(fv, costs.target_speed(v_limit, v_ahead)), follower.weights)
    return np.broadcast_to(total, np.broadcast_shapes(total.shape, lateral.shape)), lateral


def _reference_side(s, alpha, config, responses=None):
    side = s.side(alpha)
    p, t, grid = config.cost, config.sample_times(), config.host_grid()
    xh, vh = costs.predict_longitudinal(s.host.x, s.host.v, grid[:, None], t[None, :], s.v_max)
    a_y = config.nominal_lateral_accel if side.lateral_accel is None else side.lateral_accel
    comfort = costs.host_comfort(alpha, grid[:, None, None], a_y, p)
    ahead = _ref_const(_within(side.ahead, s.host, config.ahead_range), t, s.v_max)
    v_lane = _ref_lane_v(ahead, s, config, t)
    longitudinal = np.zeros_like(xh)
    if config.keep_longitudinal_safety:
        current = _ref_const(_within(s.ahead, s.host, config.ahead_range), t, s.v_max)
        before = t < config.lane_exit_time
        for traj, mask in ((current, before), (ahead, ~before)):
            if traj is not None:
                longitudinal = longitudinal + np.where(mask, costs.host_longitudinal_safety(xh, vh, traj[0], traj[1], p), 0.0)
    longitudinal = longitudinal[:, None, :]
    f = side.follower
    if f is None or abs(f.car.x - s.host.x) > config.interaction_range:
        fgrid, lateral = np.zeros(1), np.zeros((grid.size, 1, t.size))
        v_bar = costs.target_speed(s.v_max, v_lane)[None, None, :]
        f_mean = None
    else:
        if responses is None:
            fgrid = config.follower_grid()
            f_total, lateral = _reference_follower(f, xh, vh, t, fgrid, s.v_max, config, True)
            fx, fv = costs.predict_longitudinal(f.car.x, f.car.v, fgrid[:, None], t[None, :], s.v_max)
            fx, fv = fx[None], fv[None]
        else:
            fgrid = np.asarray(responses, dtype=float).reshape(grid.size)
            fx, fv = costs.predict_longitudinal(f.car.x, f.car.v, fgrid[:, None], t[None, :], s.v_max)
            fx, fv = fx[:, None, :], fv[:, None, :]
            lateral = costs.lateral_safety(xh[:, None, :], vh[:, None, :], fx, fv, p)
            f_total = np.zeros_like(lateral)
        ahead_mask = (fx - xh[:, None, :]) >= p.l_v
        v_bar = costs.target_speed(s.v_max, np.minimum(v_lane[None, None, :], np.where(ahead_mask, fv, np.inf)))
        f_mean = f_total.mean(axis=-1)
    eff = costs.efficiency_cost(vh[:, None, :], v_bar) + config.lane_speed_weight * costs.lane_speed_deficit(s.v_max, v_bar)
    leader = costs.host_cost(costs.host_safety(alpha, 0.0, lateral) + longitudinal, comfort, eff, config.host_weights).mean(axis=-1)
    f_mean = np.zeros_like(leader) if f_mean is None else f_mean
    worst, cols = _pessimistic_rows(leader, f_mean, config.tie_tolerance)
    return fgrid, leader, f_mean, worst, cols


def _reference_choice(s, config, responses=None):
    """(alpha*, a_x*, leader cost) of eq. (21) from the reference tables."""
    responses = responses or {}
    grid = config.host_grid()
    stay = _reference_stay(s, config)
    options = {0: (float(stay.min()), float(grid[int(np.argmin(stay))]))}
    for alpha in (-1, 1):
        if s.side(alpha) is not None:
            worst = _reference_side(s, alpha, config, responses.get(alpha))[3]
            options[alpha] = (float(worst.min()), float(grid[int(np.argmin(worst))]))
    best = 0
    for alpha in (-1, 1):
        if alpha in options and options[alpha][0] < options[best][0]:
            best = alpha
    return best, options[best][1], options[best][0]


CONFIGS = (GameConfig(), GameConfig(target_gap_time=float("inf")), GameConfig(target_gap_time=0.5, target_gap_min=10.0))


@settings(max_examples=150, deadline=None)
@given(situations(), st.sampled_from(CONFIGS))
def test_stay_and_side_tables_equal_reference_exactly(s, config):
    np.testing.assert_array_equal(stay_costs(s, config), _reference_stay(s, config))
    for alpha in (-1, 1):
        if s.side(alpha) is None:
            continue
        table = side_cost_tables(s, alpha, config)
        fgrid, leader, follower, worst, cols = _reference_side(s, alpha, config)
        for got, want in ((table.follower_accels, fgrid), (table.leader, leader), (table.follower, follower), (table.worst_case, worst), (table.response_index, cols)):
            np.testing.assert_array_equal(got, want)


@settings(max_examples=150, deadline=None)
@given(situations(), st.floats(0.05, 2.5), st.floats(0.05, 2.5))
def test_memoized_redecision_equals_reference(s, a_left, a_right):
    """Fig. 7: deciding again with new a_y feedback reuses the memo and still matches the reference."""
    config = GameConfig()
    first = decide(s, config)
    assert (first.alpha, first.accel, first.leader_cost) == _reference_choice(s, config)
    again = Situation(
        s.host, s.lane, s.n_lanes, s.v_max, s.ahead,
        None if s.left is None else Side(s.left.follower, s.left.ahead, a_left),
        None if s.right is None else Side(s.right.follower, s.right.ahead, a_right),
    )
    second = decide(again, config)
    assert (second.alpha, second.accel, second.leader_cost) == _reference_choice(again, config)
    prepared = decide_on(prepare_tables(s, config), again)
    assert (prepared.alpha, prepared.accel, prepared.option_costs) == (second.alpha, second.accel, second.option_costs)


@settings(max_examples=60, deadline=None)
@given(situations(), st.lists(st.floats(-4, 3), min_size=13, max_size=13))
def test_external_responses_equal_reference(s, response):
    config = GameConfig()
    responses = {a: np.array(response) for a in (-1, 1) if s.side(a) is not None}
    d = decide(s, config, responses)
    assert (d.alpha, d.accel, d.leader_cost) == _reference_choice(s, config, responses)


@settings(max_examples=100, deadline=None)
@given(followers.filter(lambda f: f is not None), st.booleans(), st.floats(5, 40), st.floats(-4, 2))
def test_follower_cost_grid_equals_reference(follower, engaged, v_limit, host_accel):
    config = GameConfig()
    t, grid = config.sample_times(), config.follower_grid()
    hx, hv = costs.predict_longitudinal(0.0, 20.0, host_accel, t, 40.0)
    got = follower_cost_grid(follower, hx, hv, t, grid, v_limit, config, engaged, v_cap=40.0)
    want = _reference_follower(follower, hx, hv, t, grid, v_limit, config, engaged, v_cap=40.0)
    for g, w in zip(got, want):
        np.testing.assert_array_equal(g, w)


def test_memo_arrays_are_read_only():
    s = Situation(Car(0.0, 20.0), 2, 2, 30.0, Car(30.0, 15.0), left=Side(Follower(Car(-10.0, 22.0), get_style("normal").weights)))
    d = decide(s)
    with pytest.raises(ValueError):
        d.tables[-1].follower[0, 0] = 1.0
