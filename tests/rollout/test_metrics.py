"""Direct tests of stackelberg_env.rollout.metrics on hand-built Trajectory objects.

Road: 3 lanes of 3.5 m; lane centres Y = (3 - lane + 0.5) * 3.5: lane 1 8.75 m, lane 2 5.25 m,
lane 3 1.75 m; the lane 2 / lane 1 boundary is at Y = 7.0 m.
"""

import numpy as np
import pytest

from stackelberg_env.rollout.metrics import TTC_NEVER, LaneChange, lane_changes, min_gap_and_ttc
from stackelberg_env.rollout.recorder import Trajectory
from stackelberg_env.scenarios import Scenario, VehicleSpec

DT = 0.1


def _scenario(*others: VehicleSpec) -> Scenario:
    # the host is 4.8 m x 1.8 m (VehicleSpec defaults)
    return Scenario("hand", 3, (VehicleSpec("HV", 2, 0.0, 10.0),) + others, lane_width=3.5)


def _trajectory(sc: Scenario, x, y, v, host_lane=None) -> Trajectory:
    x, y, v = (np.asarray(a, dtype=float) for a in (x, y, v))
    T, n = x.shape
    assert y.shape == v.shape == (T, n) and n == len(sc.vehicles)
    lanes = np.full(T, 2) if host_lane is None else np.asarray(host_lane)
    return Trajectory(
        scenario=sc,
        names=tuple(s.name for s in sc.vehicles),
        styles=("host",) + tuple(s.driving_style.name for s in sc.vehicles[1:]),
        t=DT * np.arange(T),
        x=x,
        y=y,
        v=v,
        phi=np.zeros((T, n)),
        a_x=np.zeros((T, n)),
        host_a_y=np.zeros(T),
        alpha=np.zeros(T, dtype=int),
        turn_signal=np.zeros(T, dtype=int),
        host_lane=lanes,
        intention=[()] * T,
        rewards=np.zeros((T, n)),
        plan_source=["optimal"] * T,
        predicted_responses=[{}] * T,
        collision=False,
        off_road=False,
        terminated_at=None,
    )


def _cols(*columns):
    return np.column_stack([np.asarray(c, dtype=float) for c in columns])


# --- min_gap_and_ttc ---------------------------------------------------------------------------


def test_gap_and_ttc_to_a_slower_car_ahead():
    # V1 (4.0 m long, 2.0 m wide) 20, 18, 16, 14 m ahead, 2 m/s slower, same lane.
    # bumper gap = dX - (4.8 + 4.0) / 2 = dX - 4.4 -> 15.6 .. 9.6; TTC = gap / 2 -> 7.8 .. 4.8
    sc = _scenario(VehicleSpec("V1", 2, 20.0, 8.0, length=4.0, width=2.0))
    x = _cols([0, 10, 20, 30], [20, 28, 36, 44])
    y = _cols([5.25] * 4, [5.25] * 4)
    v = _cols([10] * 4, [8] * 4)
    gap, ttc = min_gap_and_ttc(_trajectory(sc, x, y, v))
    assert gap == pytest.approx(14.0 - 4.4)
    assert ttc == pytest.approx((14.0 - 4.4) / 2.0)


def test_only_laterally_overlapping_vehicles_count():
    # V2 (4.8 x 1.8) runs in lane 3 (dY = 3.5, no overlap) right next to the host for three cycles:
    # it must not count although its |dX| is tiny. At the last cycle it is 1.79 m to the right
    # (< (1.8 + 1.8) / 2 = 1.8: overlapping), 8 m behind and 3 m/s faster:
    # gap = 8 - 4.8 = 3.2, TTC = 3.2 / 3.
    sc = _scenario(VehicleSpec("V1", 2, 20.0, 8.0, length=4.0, width=2.0), VehicleSpec("V2", 3, 1.0, 13.0))
    x = _cols([0, 10, 20, 30], [20, 28, 36, 44], [1, 11, 21, 22])
    y = _cols([5.25] * 4, [5.25] * 4, [1.75, 1.75, 1.75, 5.25 - 1.79])
    v = _cols([10] * 4, [8] * 4, [13] * 4)
    gap, ttc = min_gap_and_ttc(_trajectory(sc, x, y, v))
    assert gap == pytest.approx(3.2)
    assert ttc == pytest.approx(3.2 / 3.0)


def test_lateral_overlap_threshold_is_strict_and_uses_both_widths():
    # V1 is 2.2 m wide: overlap when dY < (1.8 + 2.2) / 2 = 2.0
    sc = _scenario(VehicleSpec("V1", 1, 10.0, 10.0, width=2.2))
    for dy, counted in [(2.0, False), (1.99, True)]:
        tr = _trajectory(sc, _cols([0.0], [10.0]), _cols([5.25], [5.25 + dy]), _cols([10.0], [10.0]))
        gap, ttc = min_gap_and_ttc(tr)
        if counted:
            assert gap == pytest.approx(10.0 - 4.8) and ttc == TTC_NEVER  # same speed: never closing
        else:
            assert np.isnan(gap) and ttc == TTC_NEVER


def test_an_opening_gap_has_no_ttc_and_overlap_gives_zero_ttc():
    sc = _scenario(VehicleSpec("V1", 2, 12.0, 12.0))
    # V1 ahead and faster: gap 7.2 (12 - 4.8) at best, never closing
    tr = _trajectory(sc, _cols([0, 1], [12, 14]), _cols([5.25] * 2, [5.25] * 2), _cols([10, 10], [12, 12]))
    assert min_gap_and_ttc(tr) == (pytest.approx(12.0 - 4.8), TTC_NEVER)
    # overlapping footprints while closing: negative gap, TTC clipped to 0
    tr = _trajectory(sc, _cols([0, 1], [6, 4]), _cols([5.25] * 2, [5.25] * 2), _cols([10, 10], [8, 8]))
    gap, ttc = min_gap_and_ttc(tr)
    assert gap == pytest.approx(3.0 - 4.8) and ttc == 0.0


def test_vehicles_that_left_are_ignored_after_leaving():
    # V1 leaves the episode after cycle 0 (NaN); its row before that counts
    sc = _scenario(VehicleSpec("V1", 2, 30.0, 5.0))
    nan = np.nan
    x = _cols([0, 10, 20], [30, nan, nan])
    y = _cols([5.25] * 3, [5.25, nan, nan])
    v = _cols([10] * 3, [5, nan, nan])
    gap, ttc = min_gap_and_ttc(_trajectory(sc, x, y, v))
    assert gap == pytest.approx(30.0 - 4.8) and ttc == pytest.approx((30.0 - 4.8) / 5.0)


def test_host_alone_has_no_gap():
    sc = _scenario()
    gap, ttc = min_gap_and_ttc(_trajectory(sc, _cols([0, 1]), _cols([5.25, 5.25]), _cols([10, 10])))
    assert np.isnan(gap) and ttc == TTC_NEVER


# --- lane_changes ------------------------------------------------------------------------------

# host Y for a change from lane 2 (5.25) to lane 1 (8.75); the centre crosses Y = 7.0 at cycle 5
CHANGE_Y = [5.25, 5.25, 5.30, 5.60, 6.50, 7.50, 8.30, 8.60, 8.70, 8.75]
CHANGE_LANE = [2, 2, 2, 2, 2, 1, 1, 1, 1, 1]


def _host_only(y, lanes):
    n = len(y)
    x = _cols(np.arange(n) * 1.5)
    return _trajectory(_scenario(), x, _cols(y), _cols([10.0] * n), host_lane=lanes)


def test_one_settled_lane_change():
    # start: the last cycle before the crossing within 0.2 m of lane 2's centre: cycle 2 (|5.30 - 5.25| = 0.05;
    # cycle 3 is 0.35 off). end: the first cycle after it within 0.2 m of 8.75: cycle 7 (0.15; cycle 6 is 0.45 off)
    changes = lane_changes(_host_only(CHANGE_Y, CHANGE_LANE))
    assert changes == [LaneChange(pytest.approx(0.2), pytest.approx(0.7), pytest.approx(7 * 1.5), 2, 1, True)]


def test_settle_tolerance_is_a_parameter():
    # with 0.5 m: start at cycle 3 (0.35), end at cycle 6 (0.45)
    (c,) = lane_changes(_host_only(CHANGE_Y, CHANGE_LANE), settle_tol=0.5)
    assert (c.t_start, c.t_end, c.x_end) == (pytest.approx(0.3), pytest.approx(0.6), pytest.approx(6 * 1.5))


def test_unsettled_lane_change_ends_at_the_last_cycle():
    y, lanes = CHANGE_Y[:7], CHANGE_LANE[:7]  # stops at 8.30, 0.45 m short of the centre line
    (c,) = lane_changes(_host_only(y, lanes))
    assert not c.settled
    assert (c.t_start, c.t_end, c.x_end, c.from_lane, c.to_lane) == (pytest.approx(0.2), pytest.approx(0.6), pytest.approx(9.0), 2, 1)


def test_change_and_back_gives_two_changes_in_order():
    back_y = CHANGE_Y + [8.75, 8.60, 7.90, 6.80, 5.90, 5.35, 5.25]
    back_lane = CHANGE_LANE + [1, 1, 1, 2, 2, 2, 2]
    first, second = lane_changes(_host_only(back_y, back_lane))
    assert (first.from_lane, first.to_lane, second.from_lane, second.to_lane) == (2, 1, 1, 2)
    # second crossing at cycle 13; start: last cycle before within 0.2 of 8.75: cycle 11 (8.60);
    # end: first from 13 on within 0.2 of 5.25: cycle 15 (5.35)
    assert (second.t_start, second.t_end, second.settled) == (pytest.approx(1.1), pytest.approx(1.5), True)


def test_no_lane_change():
    assert lane_changes(_host_only([5.25, 5.6, 5.0, 5.25], [2, 2, 2, 2])) == []


# --- lane_changes of any vehicle ---------------------------------------------------------------


def test_lane_changes_of_a_follower_from_the_recorded_lanes():
    # V1 moves from lane 3 (Y 1.75) to lane 2 (Y 5.25), crossing Y = 3.5 between rows 3 and 4; it
    # leaves the scene (lane 0) at row 8
    sc = _scenario(VehicleSpec("V1", 3, 20.0, 10.0))
    y1 = [1.75, 1.75, 2.5, 3.4, 3.6, 4.5, 5.25, 5.25, np.nan, np.nan]
    T = len(y1)
    tr = _trajectory(sc, _cols(np.arange(T), 20.0 + np.arange(T)), _cols([5.25] * T, y1), np.full((T, 2), 10.0))
    tr.lanes = np.array([[2, 3]] * 4 + [[2, 2]] * 4 + [[2, 0]] * 2)
    tr.signals = np.zeros((T, 2), dtype=int)
    assert lane_changes(tr) == []  # the host's (by default) as before
    (change,) = lane_changes(tr, vehicle="V1")
    assert (change.from_lane, change.to_lane, change.settled) == (3, 2, True)
    assert change.t_start == pytest.approx(0.1) and change.t_end == pytest.approx(0.6)
    assert lane_changes(tr, vehicle=1) == [change]
    with pytest.raises(ValueError, match=r"vehicle must be one of \['HV', 'V1'\]"):
        lane_changes(tr, vehicle="V9")
    with pytest.raises(ValueError, match="vehicle must be one of"):
        lane_changes(tr, vehicle=2)
