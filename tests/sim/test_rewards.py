"""Direct tests of stackelberg_env.sim.rewards: the host's eq. (11) and a follower's eq. (20) per step,
built by hand from the paper's formulas (and cross-checked against the planners.costs pieces).

3 lanes of 4 m, speed limit 20 m/s (tests.sim.worlds); the host (index 0) is in lane 2 at X = 100 m.
"""

import numpy as np
import pytest

from planners import costs
from planners.params import GameConfig
from styles import PRESETS

from stackelberg_env.sim.rewards import cruise_limit, follower_cost_table, follower_step_cost, host_step_cost

from tests.sim.worlds import SPEED_LIMIT, car, make_world

GAME = GameConfig(ahead_range=50.0, lane_speed_weight=0.5)  # the values the numbers below are written for
P = GAME.cost
W = GAME.host_weights


def lam(dv):
    """lambda of eq. (4)/(7)/(15): 1 when the gap closes (Delta v < 0)."""
    return 1.0 if dv < 0 else 0.0


def proximity(dv, ds, kv, ks):
    """The form of eq. (2)/(5)/(13), gap clipped at 0 (planners.costs' documented departure)."""
    return kv * lam(dv) / (dv**2 + P.upsilon) + ks / (max(ds, 0.0) ** 2 + P.upsilon)


def host_total(safety, comfort, efficiency):
    """Eq. (11) with the host's weights."""
    return W.safety * safety + W.comfort * comfort + W.efficiency * efficiency


def host_efficiency(v, v_bar):
    """Eq. (9) plus the lane-speed deficit term (planners.costs.lane_speed_deficit, our addition)."""
    return (v - v_bar) ** 2 + GAME.lane_speed_weight * (SPEED_LIMIT - v_bar) ** 2


def test_defaults_this_file_relies_on():
    assert (P.l_v, P.upsilon, GAME.ahead_range, GAME.interaction_range) == (5.0, 1.0, 50.0, 60.0)
    assert (W.safety, W.comfort, W.efficiency) == (0.4, 0.2, 0.4)


# --- host_step_cost: eq. (1)-(11) ---------------------------------------------------------------


@pytest.mark.parametrize("v_ahead", [12.0, 17.0])
def test_host_stay_cost_against_the_vehicle_ahead(v_ahead):
    # alpha = 0: safety is eq. (2)-(4) against the car 30 m ahead; comfort eq. (8) has no a_y term;
    # v_bar = min(v_max, v_ahead), eq. (10)
    w = make_world([car(100.0, 2, v=15.0), car(130.0, 2, v=v_ahead), car(95.0, 1, v=15.0)])
    a_x, a_y = 1.0, 0.3
    dv, ds = v_ahead - 15.0, 30.0 - P.l_v
    safety = proximity(dv, ds, P.kappa_v_log, P.kappa_s_log)
    comfort = P.kappa_ax * a_x**2
    v_bar = min(SPEED_LIMIT, v_ahead)
    expected = host_total(safety, comfort, host_efficiency(15.0, v_bar))
    got = host_step_cost(w, 0, a_x, a_y, GAME)
    assert got == pytest.approx(expected, rel=1e-12)
    # the same from the planners.costs pieces
    pieces = costs.host_cost(
        costs.host_safety(0, costs.host_longitudinal_safety(100.0, 15.0, 130.0, v_ahead, P), 0.0),
        costs.host_comfort(0, a_x, a_y, P),
        costs.efficiency_cost(15.0, costs.target_speed(SPEED_LIMIT, v_ahead))
        + GAME.lane_speed_weight * costs.lane_speed_deficit(SPEED_LIMIT, costs.target_speed(SPEED_LIMIT, v_ahead)),
        W,
    )
    assert got == pytest.approx(float(pieces), rel=1e-12)


def test_host_stay_cost_numbers_for_the_default_parameters():
    # written out: safety 2 / (9 + 1) + 4000 / (25^2 + 1); comfort 2 * 1^2; efficiency 3^2 + 0.5 * 8^2
    w = make_world([car(100.0, 2, v=15.0), car(130.0, 2, v=12.0)])
    expected = 0.4 * (0.2 + 4000.0 / 626.0) + 0.2 * 2.0 + 0.4 * 41.0
    assert host_step_cost(w, 0, 1.0, 0.3, GAME) == pytest.approx(expected, rel=1e-12)


def test_host_stay_cost_ignores_a_vehicle_beyond_ahead_range():
    # 51 m ahead > ahead_range = 50 m: no safety term, v_bar = v_max
    w = make_world([car(100.0, 2, v=15.0), car(151.0, 2, v=12.0)])
    expected = host_total(0.0, P.kappa_ax * 0.5**2, host_efficiency(15.0, SPEED_LIMIT))
    assert host_step_cost(w, 0, 0.5, 0.0, GAME) == pytest.approx(expected, rel=1e-12)


def _change_world(follower_x=92.0, follower_v=16.0):
    # own lane: a slow car 30 m ahead (irrelevant once the host signals); lane 1: the follower and a car 25 m ahead
    return make_world(
        [car(100.0, 2, v=15.0), car(130.0, 2, v=12.0), car(follower_x, 1, v=follower_v), car(125.0, 1, v=18.0)]
    )


def test_host_signalled_change_cost_host_in_front():
    # |alpha| = 1: safety is the lateral cost eq. (5)-(7) against the follower 8 m behind
    # (Delta v = v_hv - v_ov = -1, Delta s = 8 - l_v = 3); comfort has the a_y term; v_bar from lane 1's car ahead
    a_x, a_y = -0.5, 0.8
    safety = proximity(15.0 - 16.0, 8.0 - P.l_v, P.kappa_v_lat, P.kappa_s_lat)
    assert safety == pytest.approx(1.0 + 400.0)
    comfort = P.kappa_ax * a_x**2 + P.kappa_ay * a_y**2
    expected = host_total(safety, comfort, host_efficiency(15.0, min(SPEED_LIMIT, 18.0)))
    got = host_step_cost(_change_world(), -1, a_x, a_y, GAME)
    assert got == pytest.approx(expected, rel=1e-12)
    pieces = costs.host_cost(
        costs.host_safety(-1, 0.0, costs.lateral_safety(100.0, 15.0, 92.0, 16.0, P)),
        costs.host_comfort(-1, a_x, a_y, P),
        costs.efficiency_cost(15.0, 18.0) + GAME.lane_speed_weight * costs.lane_speed_deficit(SPEED_LIMIT, 18.0),
        W,
    )
    assert got == pytest.approx(float(pieces), rel=1e-12)


def test_host_signalled_change_cost_follower_alongside_in_front():
    # follower 3 m ahead (< l_v): front and rear swap, Delta v = v_ov - v_hv = -2, Delta s = 3 - 5 < 0 -> 0
    a_x, a_y = 0.0, -0.6
    safety = P.kappa_v_lat * 1.0 / (4.0 + P.upsilon) + P.kappa_s_lat / (0.0 + P.upsilon)
    expected = host_total(safety, P.kappa_ay * a_y**2, host_efficiency(15.0, 18.0))
    assert host_step_cost(_change_world(103.0, 13.0), -1, a_x, a_y, GAME) == pytest.approx(expected, rel=1e-12)


def test_host_signal_into_an_empty_lane_and_a_missing_lane():
    w = _change_world()
    # right lane 3 is empty: no safety term, v_bar = v_max
    expected = host_total(0.0, P.kappa_ax * 1.0 + P.kappa_ay * 0.25, host_efficiency(15.0, SPEED_LIMIT))
    assert host_step_cost(w, 1, 1.0, 0.5, GAME) == pytest.approx(expected, rel=1e-12)
    # in lane 1 there is no lane to the left: a left signal costs what keeping the lane costs (a_y drops out)
    w1 = make_world([car(100.0, 1, v=15.0), car(120.0, 1, v=14.0)])
    stay = host_total(
        proximity(-1.0, 20.0 - P.l_v, P.kappa_v_log, P.kappa_s_log), P.kappa_ax * 1.0, host_efficiency(15.0, 14.0)
    )
    assert host_step_cost(w1, -1, 1.0, 0.5, GAME) == pytest.approx(stay, rel=1e-12)
    assert host_step_cost(w1, 0, 1.0, 0.5, GAME) == pytest.approx(stay, rel=1e-12)


# --- follower_step_cost: eq. (12)-(20) ----------------------------------------------------------


def _follower_total(style, safety, a, efficiency):
    wt = PRESETS[style].weights
    return wt.safety * safety + wt.comfort * P.kappa_ax_ov * a**2 + wt.efficiency * efficiency


def test_follower_engaged_cost_host_in_front():
    # follower 1 in lane 1, 8 m behind the host, which announces lane 1: eq. (16) lateral safety
    # against the host; v^max = the speed limit; v_bar = min(v^max, host speed) as the host is ahead
    w = make_world([car(100.0, 2, v=15.0), car(92.0, 1, v=16.0), car(125.0, 1, v=18.0)])
    safety = proximity(15.0 - 16.0, 8.0 - P.l_v, P.kappa_v_lat, P.kappa_s_lat)
    expected = _follower_total("normal", safety, -1.0, (16.0 - 15.0) ** 2)
    assert expected == pytest.approx(0.5 * 401.0 + 0.3 * 2.0 + 0.2 * 1.0)
    assert follower_step_cost(w, 1, (-1,), -1.0, GAME) == pytest.approx(expected, rel=1e-12)


def test_follower_engaged_cost_follower_alongside_in_front():
    # follower 3 m ahead of the host: swapped lateral term; the host is behind, so v_bar = min(20, own ahead 18)
    w = make_world([car(100.0, 2, v=15.0), car(103.0, 1, v=13.0, style="cautious"), car(125.0, 1, v=18.0)])
    safety = P.kappa_v_lat / (4.0 + P.upsilon) + P.kappa_s_lat / P.upsilon
    expected = _follower_total("cautious", safety, 1.0, (13.0 - 18.0) ** 2)
    assert follower_step_cost(w, 1, (-1,), 1.0, GAME) == pytest.approx(expected, rel=1e-12)


def test_follower_not_engaged_cost_against_its_own_leader():
    # no announcement: eq. (13)-(15) against its own lane's car ahead (opening gap: lambda = 0);
    # v^max = cruise_limit = max(v, desired) = 16; v_bar = min(16, 18) = 16
    w = make_world([car(100.0, 2, v=15.0), car(92.0, 1, v=16.0), car(125.0, 1, v=18.0)])
    safety = proximity(18.0 - 16.0, 125.0 - 92.0 - P.l_v, P.kappa_v_log, P.kappa_s_log)
    assert safety == pytest.approx(4000.0 / 785.0)
    expected = _follower_total("normal", safety, -1.0, 0.0)
    assert follower_step_cost(w, 1, (), -1.0, GAME) == pytest.approx(expected, rel=1e-12)
    # announcing the other side does not engage it either
    assert follower_step_cost(w, 1, (1,), -1.0, GAME) == pytest.approx(expected, rel=1e-12)


def test_follower_behind_the_host_in_its_lane_treats_the_host_as_its_leader():
    # aggressive follower 10 m behind the host in lane 2, closing at 2 m/s; desired speed 18
    w = make_world([car(100.0, 2, v=15.0), car(90.0, 2, v=17.0, style="aggressive", cruise=18.0)])
    safety = proximity(15.0 - 17.0, 10.0 - P.l_v, P.kappa_v_log, P.kappa_s_log)
    v_bar = min(18.0, 15.0)
    expected = _follower_total("aggressive", safety, 0.5, (17.0 - v_bar) ** 2)
    assert follower_step_cost(w, 1, (), 0.5, GAME) == pytest.approx(expected, rel=1e-12)


def test_follower_step_cost_is_its_cost_table_at_the_applied_acceleration_and_t0():
    w = make_world([car(100.0, 2, v=15.0), car(92.0, 1, v=16.0), car(125.0, 1, v=18.0)])
    accels = GAME.follower_grid()
    for intention in [(), (-1,)]:
        table, engaged = follower_cost_table(w, 1, intention, np.array([100.0]), np.array([15.0]), np.zeros(1), accels, GAME)
        assert table.shape == (accels.size, 1) and engaged == (intention == (-1,))
        for k, a in enumerate(accels):
            assert follower_step_cost(w, 1, intention, float(a), GAME) == pytest.approx(table[k, 0], rel=1e-12)


def test_follower_cost_table_predicts_with_constant_acceleration():
    # t = 1 s, a = -1: the follower is at 92 + 16 - 0.5 = 107.5 m doing 15 m/s; its leader at constant
    # speed is at 125 + 18 = 143 m: Delta s = 143 - 107.5 - 5 = 30.5, Delta v = 3 (no closing term)
    w = make_world([car(100.0, 2, v=15.0), car(92.0, 1, v=16.0), car(125.0, 1, v=18.0)])
    t = np.array([0.0, 1.0])
    table, engaged = follower_cost_table(w, 1, (), np.array([100.0, 115.0]), np.array([15.0, 15.0]), t, np.array([-1.0]), GAME)
    assert not engaged
    expected_t1 = _follower_total("normal", P.kappa_s_log / (30.5**2 + P.upsilon), -1.0, (15.0 - 16.0) ** 2)
    assert table[0, 1] == pytest.approx(expected_t1, rel=1e-12)


def test_follower_cost_table_with_other_weights():
    w = make_world([car(100.0, 2, v=15.0), car(92.0, 1, v=16.0), car(125.0, 1, v=18.0)])
    wt = PRESETS["aggressive"].weights
    table, _ = follower_cost_table(w, 1, (-1,), np.array([100.0]), np.array([15.0]), np.zeros(1), np.array([2.0]), GAME, weights=wt)
    safety = proximity(-1.0, 3.0, P.kappa_v_lat, P.kappa_s_lat)
    expected = wt.safety * safety + wt.comfort * P.kappa_ax_ov * 4.0 + wt.efficiency * 1.0
    assert table[0, 0] == pytest.approx(expected, rel=1e-12)


# --- cruise_limit: v^max of eq. (19) -------------------------------------------------------------


@pytest.mark.parametrize(
    "v, desired, engaged, expected",
    [
        (12.0, 15.0, False, 15.0),  # slower than it wants: its desired speed
        (18.0, 15.0, False, 18.0),  # faster than it wants: it keeps its speed
        (19.0, 25.0, False, 20.0),  # capped by the limit
        (0.0, 0.0, False, 1e-6),  # floored just above 0
        (12.0, 15.0, True, 20.0),  # engaged: the lane's speed limit
        (0.0, 0.0, True, 20.0),
    ],
)
def test_cruise_limit(v, desired, engaged, expected):
    w = make_world([car(100.0, 2, v=15.0), car(50.0, 1, v=v, cruise=desired)])
    assert cruise_limit(w, 1, engaged) == pytest.approx(expected, rel=1e-12, abs=0)


# --- the follower set-up kept with the snapshot --------------------------------------------


def test_follower_batch_is_kept_per_snapshot_and_per_config(monkeypatch):
    from dataclasses import replace

    from stackelberg_env.sim import follower_setup as setup

    made = []
    real = setup._batch_of
    monkeypatch.setattr(setup, "_batch_of", lambda *a: made.append(a[1].tolist()) or real(*a))
    # a follower 30 m behind the host in the left lane: engaged when the host announces left, unless
    # the interaction range is shorter than 30 m
    w = make_world([car(100.0, 2), car(70.0, 1), car(130.0, 1)])
    near = GameConfig()
    far_only = replace(near, interaction_range=20.0)
    kept = setup.follower_batch(w, [1, 2], (-1,), near)
    assert kept.engaged.tolist() == [True, False]
    assert setup.follower_batch(w, [2], (-1,), near).x.tolist() == [130.0]  # rows of the kept set-up
    assert made == [[1, 2]]  # the snapshot's followers were set up once, for both calls
    assert setup.follower_batch(w, [1, 2], (-1,), far_only).engaged.tolist() == [False, False]  # another config
    assert setup.follower_batch(w, [1, 2], (), near).engaged.tolist() == [False, False]  # another intention
    assert len(made) == 3
    # a new snapshot (even with equal numbers) sets up afresh and gets the same values
    fresh = setup.follower_batch(replace(w), [1, 2], (-1,), near)
    assert len(made) == 4
    for name in ("x", "v", "safety", "ahead_x", "ahead_v", "engaged", "v_limit"):
        np.testing.assert_array_equal(getattr(fresh, name), getattr(kept, name))


def test_kept_follower_set_up_cannot_be_changed_by_a_caller():
    from stackelberg_env.sim.rewards import follower_cost_tables

    w = make_world([car(100.0, 2), car(70.0, 1), car(130.0, 1)])
    t, grid = GAME.sample_times(), GAME.follower_grid()
    hx, hv = costs.predict_longitudinal(100.0, 15.0, 0.0, t, SPEED_LIMIT)
    _, engaged = follower_cost_tables(w, [1, 2], (-1,), hx, hv, t, grid, GAME)
    with pytest.raises(ValueError):
        engaged[:] = ~engaged  # read-only: it is what later rewards on this snapshot are computed from


def test_responses_ignore_a_non_reactive_follower_whose_row_has_no_minimum():
    import dataclasses

    from stackelberg_env.agents.followers.style import StyleFollowerPolicy
    from stackelberg_env.sim.commands import HostCommand

    w = make_world([car(100.0, 2), car(70.0, 2), car(150.0, 1)])
    w = dataclasses.replace(w, v=np.array([15.0, 12.0, np.nan]), reactive=(True, True, False))
    with np.errstate(invalid="ignore"):
        out = StyleFollowerPolicy(GAME).responses(w, HostCommand())
    assert out[2] == 0.0 and np.isfinite(out[1])
