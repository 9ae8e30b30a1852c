import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planners.idm import (
    IDMParams,
    LaneCar,
    MOBILParams,
    LaneNeighbours,
    MobilSide,
    acceleration,
    clip_command,
    decide_mobil,
    follow_leader,
    mobil_change,
    mobil_lane_change,
    side_accelerations,
)

TEXTBOOK = IDMParams()
HIGHWAY = IDMParams.highway_env()


# ---------------------------------------------------------------------------
# IDM, textbook parameters (a = 0.73, b = 1.67, delta = 4, T = 1.6 s, s0 = 2 m)
# ---------------------------------------------------------------------------


def test_textbook_defaults_are_treiber_2000():
    p = TEXTBOOK
    assert (p.max_accel, p.comfortable_decel, p.delta, p.time_headway, p.jam_distance, p.gap_offset) == (0.73, 1.67, 4.0, 1.6, 2.0, 0.0)


@pytest.mark.parametrize(
    "speed, desired, expected",
    [
        (0.0, 30.0, 0.73),  # standstill, free road: full a_max
        (15.0, 30.0, 0.73 * (1 - 1 / 16)),  # half the desired speed: (1/2)^4
        (30.0, 30.0, 0.0),  # at the desired speed
        (60.0, 30.0, 0.73 * (1 - 16)),  # twice the desired speed brakes hard
    ],
)
def test_free_road(speed, desired, expected):
    assert float(acceleration(speed, desired, math.inf, 0.0)) == pytest.approx(expected, rel=1e-12)


def test_standstill_at_jam_distance_holds_still():
    # v = 0: s* = s0, so a = a_max (1 - 0 - (s0 / s)^2)
    assert float(acceleration(0.0, 30.0, 2.0, 0.0)) == pytest.approx(0.0, abs=1e-12)
    assert float(acceleration(0.0, 30.0, 4.0, 0.0)) == pytest.approx(0.73 * 0.75, rel=1e-12)


def test_following_at_equal_speed():
    # v = 10, dv = 0: s* = 2 + 10 * 1.6 = 18; gap 36: (18/36)^2 = 1/4; (10/20)^4 = 1/16
    assert float(acceleration(10.0, 20.0, 36.0, 10.0)) == pytest.approx(0.73 * (1 - 1 / 16 - 1 / 4), rel=1e-12)


def test_approaching_a_slower_leader():
    # dv = +5: s* = 2 + 16 + 10 * 5 / (2 sqrt(0.73 * 1.67))
    s_star = 2 + 16 + 50 / (2 * math.sqrt(0.73 * 1.67))
    expected = 0.73 * (1 - (10 / 20) ** 4 - (s_star / 30) ** 2)
    assert float(acceleration(10.0, 20.0, 30.0, 5.0)) == pytest.approx(expected, rel=1e-12)


def test_dynamic_gap_clamp_only_in_the_textbook_form():
    # leader 20 m/s faster: v T + v dv / (2 sqrt(ab)) = 16 - 200 / (2 sqrt(1.2191)) < 0
    dynamic = 16 - 200 / (2 * math.sqrt(0.73 * 1.67))
    assert dynamic < 0
    clamped = float(acceleration(10.0, 20.0, 20.0, 30.0))
    assert clamped == pytest.approx(0.73 * (1 - 1 / 16 - (2 / 20) ** 2), rel=1e-12)
    unclamped = float(acceleration(10.0, 20.0, 20.0, 30.0, IDMParams(clamp_dynamic_gap=False)))
    assert unclamped == pytest.approx(0.73 * (1 - 1 / 16 - ((2 + dynamic) / 20) ** 2), rel=1e-12)


def test_vectorized_matches_scalar_calls():
    speeds = np.array([0.0, 5.0, 12.0, 25.0])[:, None]
    gaps = np.array([1.0, 8.0, 40.0, np.inf])[None, :]
    out = acceleration(speeds, 20.0, gaps, 10.0)
    assert out.shape == (4, 4)
    for i in range(4):
        for j in range(4):
            assert out[i, j] == float(acceleration(float(speeds[i, 0]), 20.0, float(gaps[0, j]), 10.0))


def test_no_leader_ignores_front_speed():
    assert float(acceleration(10.0, 20.0, math.inf, np.nan)) == float(acceleration(10.0, 20.0, math.inf, 3.0))


def test_closer_leader_never_allows_more_acceleration():
    gaps = np.linspace(-6.0, 200.0, 800)  # overlaps included
    for params in (TEXTBOOK, HIGHWAY):
        a = acceleration(15.0, 25.0, gaps, 10.0, params)
        assert np.all(np.diff(a) >= -1e-12)


def test_overlap_stays_finite_and_brakes():
    a = float(acceleration(10.0, 20.0, -0.5, 10.0))
    assert math.isfinite(a) and a < -100
    # s floored at 1 cm: s* = 2 + 16 = 18, a = 0.73 (1 - 1/16 - (18 / 0.01)^2)
    assert a == pytest.approx(0.73 * (1 - 1 / 16 - 1800.0**2), rel=1e-12)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(speed=-1.0), "speed"),
        (dict(speed=np.nan), "speed"),
        (dict(desired_speed=0.0), "desired_speed"),
        (dict(gap=np.nan), "gap"),
        (dict(gap=-np.inf), "gap"),
        (dict(front_speed=-2.0), "front_speed"),
        (dict(front_speed=np.nan), "front_speed"),
    ],
)
def test_bad_idm_inputs(kwargs, match):
    args = dict(speed=10.0, desired_speed=20.0, gap=30.0, front_speed=10.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        acceleration(**args)


@pytest.mark.parametrize(
    "field, value",
    [("max_accel", 0.0), ("comfortable_decel", -1.0), ("delta", 0.0), ("time_headway", -0.1), ("jam_distance", np.inf),
     ("gap_offset", -1.0), ("clamp_dynamic_gap", 1), ("command_limit", 0.0), ("max_accel", True)],
)
def test_bad_idm_params(field, value):
    with pytest.raises(ValueError, match=f"IDMParams.{field}"):
        IDMParams(**{field: value})


# ---------------------------------------------------------------------------
# IDM, highway-env preset
# ---------------------------------------------------------------------------


def test_highway_env_preset_values():
    p = HIGHWAY
    assert (p.max_accel, p.comfortable_decel, p.delta, p.time_headway) == (3.0, 5.0, 4.0, 1.5)
    assert (p.jam_distance, p.gap_offset, p.clamp_dynamic_gap, p.command_limit) == (10.0, 5.0, False, 6.0)


@pytest.mark.parametrize(
    "speed, desired, gap, front, expected",
    [
        # centre distance 40 = d* = 10 + 20 * 1.5, dv = 0: a = 3 (0 - 1)
        (20.0, 20.0, 35.0, 20.0, -3.0),
        # standstill at centre distance 10 (5 m bumper to bumper): a = 3 (1 - 0 - 1)
        (0.0, 20.0, 5.0, 0.0, 0.0),
        # d* = 10 + 15 = 25, centre distance 20: a = 3 (1 - 1/16 - 25/16)
        (10.0, 20.0, 15.0, 10.0, -1.875),
    ],
)
def test_highway_env_hand_values(speed, desired, gap, front, expected):
    assert float(acceleration(speed, desired, gap, front, HIGHWAY)) == pytest.approx(expected, rel=1e-12, abs=1e-12)


def _not_zero(x, eps=1e-2):
    if abs(x) > eps:
        return x
    return eps if x >= 0 else -eps


def _highway_env_idm(ego_x, ego_v, target_speed, front_x=None, front_v=None):
    """highway-env IDMVehicle.acceleration for aligned cars on a straight lane, rewritten from its formulas."""
    acc = 3.0 * (1 - np.power(max(ego_v, 0) / abs(_not_zero(target_speed)), 4.0))
    if front_x is not None:
        d = front_x - ego_x  # lane_distance_to: difference of the centres' longitudinal coordinates
        ego_vel = np.array([ego_v, 0.0])
        front_vel = np.array([front_v, 0.0])
        dv = np.dot(ego_vel - front_vel, np.array([1.0, 0.0]))
        d_star = (5.0 + 5.0) + ego_v * 1.5 + ego_v * dv / (2 * np.sqrt(-3.0 * -5.0))
        acc -= 3.0 * np.power(d_star / _not_zero(d), 2)
    return acc


@settings(max_examples=200, deadline=None)
@given(
    ego_v=st.floats(0, 40),
    target=st.floats(0.5, 40),
    distance=st.floats(0, 150),  # highway-env's leaders are never behind (s_front >= s)
    front_v=st.floats(0, 40),
)
def test_highway_env_preset_matches_its_formula(ego_v, target, distance, front_v):
    ours = float(acceleration(ego_v, target, distance - 5.0, front_v, HIGHWAY))
    theirs = _highway_env_idm(0.0, ego_v, target, distance, front_v)
    assert ours == pytest.approx(theirs, rel=1e-9, abs=1e-9)


def test_highway_env_preset_on_a_grid_and_free_road():
    for ego_v in (0.0, 3.0, 17.5, 30.0):
        for target in (10.0, 25.0, 31.0):
            assert float(acceleration(ego_v, target, np.inf, 0.0, HIGHWAY)) == pytest.approx(_highway_env_idm(0.0, ego_v, target), rel=1e-12, abs=1e-12)
            for front_x in (0.004, 7.0, 12.0, 40.0, 90.0):
                for front_v in (0.0, 15.0, 35.0):
                    ours = float(acceleration(ego_v, target, front_x - 5.0, front_v, HIGHWAY))
                    assert ours == pytest.approx(_highway_env_idm(0.0, ego_v, target, front_x, front_v), rel=1e-12, abs=1e-12)


def test_highway_env_vehicle_length_sets_the_offset_only():
    p = IDMParams.highway_env(vehicle_length=4.0)
    assert p.gap_offset == 4.0 and p.jam_distance == 10.0
    with pytest.raises(ValueError, match="vehicle_length"):
        IDMParams.highway_env(vehicle_length=-1.0)


def test_clip_command():
    assert clip_command([-9.0, -3.0, 0.0, 7.0], HIGHWAY).tolist() == [-6.0, -3.0, 0.0, 6.0]
    assert clip_command(-9.0, TEXTBOOK) == -9.0


# ---------------------------------------------------------------------------
# MOBIL
# ---------------------------------------------------------------------------

HW_MOBIL = MOBILParams.highway_env()


def test_mobil_presets():
    assert (HW_MOBIL.politeness, HW_MOBIL.min_accel_gain, HW_MOBIL.max_braking_imposed, HW_MOBIL.min_speed) == (0.0, 0.2, 2.0, 1.0)
    d = MOBILParams()
    assert (d.politeness, d.min_accel_gain, d.max_braking_imposed) == (0.5, 0.1, 4.0)


@pytest.mark.parametrize(
    "accels, expected",
    [
        ((0.0, 0.2, 0.0, 0.0, 0.0, 0.0), True),  # gain exactly a_th = 0.2: highway-env changes
        ((0.0, 0.1875, 0.0, 0.0, 0.0, 0.0), False),  # just below the threshold
        ((-1.0, 1.0, 0.0, -2.0, 0.0, 0.0), True),  # new follower brakes exactly b_safe = 2: allowed
        ((-1.0, 1.0, 0.0, -2.0625, 0.0, 0.0), False),  # harder than b_safe: vetoed
        ((-1.0, 1.0, 1.0, -1.5, -3.0, 2.0), True),  # politeness 0: the others' gains do not count
    ],
)
def test_mobil_highway_env_rule(accels, expected):
    assert bool(mobil_change(*accels, params=HW_MOBIL)) is expected


def test_mobil_politeness():
    # self gain +0.5; new follower -0.5; old follower +0.25
    accels = (-1.0, -0.5, 0.0, -0.5, -0.25, 0.0)
    # p = 0.5: 0.5 + 0.5 * (-0.25) = 0.375 >= 0.1
    assert bool(mobil_change(*accels, params=MOBILParams(politeness=0.5)))
    # new follower -1 instead: p = 1 gives 0.5 - 1 + 0.25 = -0.25 < 0.1; p = 0 gives 0.5
    harsh = (-1.0, -0.5, 0.0, -1.0, -0.25, 0.0)
    assert not bool(mobil_change(*harsh, params=MOBILParams(politeness=1.0)))
    assert bool(mobil_change(*harsh, params=MOBILParams(politeness=0.0)))


def test_mobil_min_speed_and_vectorization():
    out = mobil_change([0.0, 0.0, 0.0], [1.0, 1.0, 0.0], 0.0, 0.0, 0.0, 0.0, HW_MOBIL, speed=[0.5, 1.0, 20.0])
    assert out.tolist() == [False, True, False]


def test_mobil_rejects_non_finite():
    with pytest.raises(ValueError, match="new_follower_accel_after"):
        mobil_change(0.0, 1.0, 0.0, np.nan, 0.0, 0.0)


@pytest.mark.parametrize(
    "kwargs, match",
    [(dict(politeness=1.5), "politeness"), (dict(min_accel_gain=-0.1), "min_accel_gain"),
     (dict(max_braking_imposed=np.inf), "max_braking_imposed"), (dict(decision_interval=0.0), "decision_interval")],
)
def test_bad_mobil_params(kwargs, match):
    with pytest.raises(ValueError, match=f"MOBILParams.{match}"):
        MOBILParams(**kwargs)


def test_side_accelerations_hand_computed():
    # highway-env preset, all 5 m cars at their desired 20 m/s: free road gives 0,
    # a leader 40 m ahead (centre to centre) at equal speed gives -3 (see the IDM hand values).
    host = LaneCar(0.0, 20.0, 20.0)
    old_ahead = LaneCar(40.0, 20.0, 20.0)
    close_behind = LaneCar(-40.0, 20.0, 20.0)
    side = side_accelerations(host, old_ahead, None, None, close_behind, HIGHWAY)
    assert side == pytest.approx(MobilSide(-3.0, 0.0, 0.0, -3.0, 0.0, 0.0))
    # the new follower would have to brake at 3 > 2: vetoed although the host gains 3
    assert mobil_lane_change(side, None, 20.0, HW_MOBIL) == 0
    # 60 m behind: 3 (40/60)^2 = 4/3 <= 2, so the change is safe and the host gains 3
    far_behind = LaneCar(-60.0, 20.0, 20.0)
    side = side_accelerations(host, old_ahead, None, None, far_behind, HIGHWAY)
    assert side.new_follower_accel_after == pytest.approx(-4.0 / 3.0)
    assert mobil_lane_change(side, None, 20.0, HW_MOBIL) == -1
    assert mobil_lane_change(None, side, 20.0, HW_MOBIL) == 1


def test_side_accelerations_old_follower_and_lengths():
    # a 6 m host, a 4 m old follower 30 m behind (centres): the gap is 30 - (6 + 4) / 2 = 25 m
    host = LaneCar(0.0, 10.0, 20.0, length=6.0)
    behind = LaneCar(-30.0, 10.0, 20.0, length=4.0)
    side = side_accelerations(host, None, behind, None, None, TEXTBOOK)
    assert side.old_follower_accel == pytest.approx(float(acceleration(10.0, 20.0, 25.0, 10.0)))
    assert side.old_follower_accel_after == pytest.approx(float(acceleration(10.0, 20.0, np.inf, 0.0)))
    assert side.new_follower_accel == 0.0 and side.new_follower_accel_after == 0.0
    # with a current leader 50 m ahead (4 m long), the old follower then follows it: gap 80 - 4 = 76
    ahead = LaneCar(50.0, 15.0, 20.0, length=4.0)
    side = side_accelerations(host, ahead, behind, None, None, TEXTBOOK)
    assert side.old_follower_accel_after == pytest.approx(float(acceleration(10.0, 20.0, 76.0, 15.0)))
    assert side.self_accel == pytest.approx(float(acceleration(10.0, 20.0, 45.0, 15.0)))


def test_both_sides_pass_right_wins_as_in_highway_env():
    good = MobilSide(-1.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    bad = MobilSide(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert mobil_lane_change(good, good, 20.0, HW_MOBIL) == 1
    assert mobil_lane_change(good, bad, 20.0, HW_MOBIL) == -1
    assert mobil_lane_change(bad, bad, 20.0, HW_MOBIL) == 0
    assert mobil_lane_change(good, good, 0.5, HW_MOBIL) == 0  # below highway-env's 1 m/s


def _highway_env_mobil(host, old_ahead, old_behind, new_ahead, new_behind):
    """highway-env IDMVehicle.mobil (no route), rewritten: cars are (x, v, target_speed) tuples or None."""

    def acc(ego, front):
        if ego is None:
            return 0.0
        if front is None:
            return _highway_env_idm(ego[0], ego[1], ego[2])
        return _highway_env_idm(ego[0], ego[1], ego[2], front[0], front[1])

    new_following_a = acc(new_behind, new_ahead)
    new_following_pred_a = acc(new_behind, host)
    if new_following_pred_a < -2.0:
        return False
    self_pred_a = acc(host, new_ahead)
    self_a = acc(host, old_ahead)
    old_following_a = acc(old_behind, host)
    old_following_pred_a = acc(old_behind, old_ahead)
    jerk = self_pred_a - self_a + 0.0 * (new_following_pred_a - new_following_a + old_following_pred_a - old_following_a)
    return not jerk < 0.2


car = st.tuples(st.floats(0, 35), st.floats(5, 35))


@settings(max_examples=150, deadline=None)
@given(
    host_v=st.floats(1, 35),
    host_target=st.floats(5, 35),
    old_ahead=st.none() | car,
    old_behind=st.none() | car,
    new_ahead=st.none() | car,
    new_behind=st.none() | car,
)
def test_mobil_pipeline_matches_highway_env(host_v, host_target, old_ahead, old_behind, new_ahead, new_behind):
    # offsets make "ahead" cars ahead and "behind" cars behind the host at x = 0
    def place(c, sign):
        return None if c is None else (sign * (6.0 + 3.0 * c[0]), c[1], c[1] + 2.0)

    cars = {"oa": place(old_ahead, 1), "ob": place(old_behind, -1), "na": place(new_ahead, 1), "nb": place(new_behind, -1)}
    host = (0.0, host_v, host_target)
    lane = {k: None if c is None else LaneCar(c[0], c[1], c[2]) for k, c in cars.items()}
    side = side_accelerations(LaneCar(*host), lane["oa"], lane["ob"], lane["na"], lane["nb"], HIGHWAY)
    ours = bool(mobil_change(*side, params=HW_MOBIL, speed=host_v))
    assert ours is _highway_env_mobil(host, cars["oa"], cars["ob"], cars["na"], cars["nb"])


def test_decide_mobil_hand_computed():
    # highway-env presets; leader 40 m ahead at equal speed: host IDM -3 (see the hand values);
    # left lane: follower 60 m behind (brakes 4/3 <= 2, safe), gain 0 - (-3) = 3 >= 0.2
    # right lane: follower 40 m behind (would brake 3 > 2, unsafe), same gain
    host = LaneCar(0.0, 20.0, 20.0)
    current = LaneNeighbours(ahead=LaneCar(40.0, 20.0, 20.0))
    left = LaneNeighbours(behind=LaneCar(-60.0, 20.0, 20.0))
    right = LaneNeighbours(behind=LaneCar(-40.0, 20.0, 20.0))
    d = decide_mobil(host, current, left, right, HIGHWAY, HW_MOBIL)
    assert d.model == "mobil" and set(d.details) == {"sides", "safe"}
    assert (d.alpha, d.turn_signal, d.intention) == (-1, -1, (-1,))
    # while changing: min(IDM in the current lane -3, free target lane 0)
    assert d.accel == pytest.approx(-3.0)
    assert d.option_costs == pytest.approx({0: 0.0, -1: -3.0, 1: -3.0})
    assert d.details["safe"] == {-1: True, 1: False} and d.leader_cost == pytest.approx(-3.0)
    assert d.responses == {} and d.tables == {}
    # both sides safe: highway-env's order makes the right lane win
    d = decide_mobil(host, current, left, left, HIGHWAY, HW_MOBIL)
    assert d.alpha == 1
    # nothing to gain: keep the lane, free-road IDM
    d = decide_mobil(host, LaneNeighbours(), left, None, HIGHWAY, HW_MOBIL)
    assert (d.alpha, d.accel, d.intention, d.leader_cost) == (0, 0.0, (), 0.0)


def test_decide_mobil_clips_the_command():
    # centre distance 12 m at 20 m/s: IDM far below -6, highway-env's ACC_MAX clips it
    host = LaneCar(0.0, 20.0, 20.0)
    d = decide_mobil(host, LaneNeighbours(ahead=LaneCar(12.0, 20.0, 20.0)), None, None, HIGHWAY, HW_MOBIL)
    assert d.alpha == 0 and d.accel == -6.0


def test_follow_leader():
    me = LaneCar(0.0, 20.0, 20.0)
    assert follow_leader(me, LaneCar(40.0, 20.0, 20.0), HIGHWAY) == pytest.approx(-3.0)  # hand value above
    assert follow_leader(me, None, HIGHWAY) == 0.0  # at its desired speed on a free road
    assert follow_leader(None, me, HIGHWAY) == 0.0  # a missing vehicle
