"""Direct tests of stackelberg_env.sim.perception: neighbours, the side follower and the host's Situation.

3 lanes of 4 m (tests.sim.worlds); GameConfig defaults l_v = 5 m, interaction_range = 60 m.
"""

import pytest

from planners.params import CostParams, GameConfig
from planners.stackelberg import Car
from styles import PRESETS

from stackelberg_env.sim.perception import follower_engaged, host_context, nearest_ahead, nearest_behind, side_follower

from tests.sim.worlds import car, make_world

GAME = GameConfig()


def test_defaults_this_file_relies_on():
    assert (GAME.cost.l_v, GAME.interaction_range) == (5.0, 60.0)


# --- nearest_ahead / nearest_behind ------------------------------------------------------------


@pytest.fixture
def lane_2_queue():
    # lane 2: 0 at X=0, 1 at 10, 2 at 30, 3 at -8, 4 at 0.0 in lane 1 (other lane), 5 at 3 in lane 2
    return make_world([car(0.0, 2), car(10.0, 2), car(30.0, 2), car(-8.0, 2), car(0.0, 1), car(3.0, 2)])


def test_nearest_ahead_is_the_smallest_positive_dx_in_that_lane(lane_2_queue):
    w = lane_2_queue
    assert nearest_ahead(w, 2, 0.0, exclude=(0,)) == 5  # dX = 3 beats 10 and 30
    assert nearest_ahead(w, 2, 0.0, exclude=(0, 5)) == 1
    assert nearest_ahead(w, 2, 0.0, exclude=(0,), min_dx=3.01) == 1
    assert nearest_ahead(w, 2, 0.0, exclude=(0,), min_dx=3.0) == 5  # dX = min_dx exactly counts (dX >= min_dx, as documented)
    assert nearest_ahead(w, 2, 0.0, exclude=(0,), min_dx=2.99) == 5
    assert nearest_ahead(w, 2, 0.0, exclude=(0,), min_dx=25.0) == 2
    assert nearest_ahead(w, 2, 30.0, exclude=(0,)) is None  # nothing beyond the last car
    assert nearest_ahead(w, 1, -1.0) == 4  # other lane
    assert nearest_ahead(w, 3, -100.0) is None  # empty lane


def test_nearest_ahead_without_exclude_finds_itself_never(lane_2_queue):
    # dx > 0 strictly: a vehicle at the query position is not ahead of it
    assert nearest_ahead(lane_2_queue, 2, 10.0) == 2


def test_nearest_behind_includes_alongside(lane_2_queue):
    w = lane_2_queue
    assert nearest_behind(w, 2, 0.0, exclude=(0,)) == 3  # dX = -8
    assert nearest_behind(w, 2, 0.0) == 0  # dX = 0 counts as behind (alongside)
    assert nearest_behind(w, 2, 12.0, exclude=(0,)) == 1
    assert nearest_behind(w, 2, 12.0, exclude=(0, 1)) == 5
    assert nearest_behind(w, 2, -9.0) is None
    assert nearest_behind(w, 1, 5.0) == 4


# --- side_follower -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "target_dx, expected",
    [
        ((3.0, -10.0), 0),  # alongside (3 < l_v) and nearer by |dX| than the one behind
        ((-3.0, 4.99), 0),  # |-3| < |4.99|
        ((4.99, -3.0), 1),
        ((5.0, -10.0), 1),  # dX = l_v is ahead, not a follower
        ((6.0, -60.0), 1),  # |dX| = interaction_range is still in range
        ((6.0, -60.01), None),  # out of range, the other is ahead
        ((0.0, -2.0), 0),  # exactly alongside
    ],
)
def test_side_follower_nearest_by_abs_dx_among_behind_or_alongside(target_dx, expected):
    hx = 100.0
    rows = [car(hx, 2)] + [car(hx + dx, 1) for dx in target_dx] + [car(hx + 1.0, 3), car(hx - 20.0, 2)]
    w = make_world(rows)
    got = side_follower(w, 0, 1, GAME)
    assert got == (None if expected is None else 1 + expected)
    # the lane-3 car alongside and the lane-2 car behind never play lane 1's follower
    assert side_follower(w, 0, 3, GAME) == 1 + len(target_dx)


def test_side_follower_respects_config_and_other_hosts():
    w = make_world([car(100.0, 2), car(107.0, 1), car(60.0, 1)])
    assert side_follower(w, 0, 1, GAME) == 2  # 107 is 7 m ahead (>= l_v = 5), 60 is 40 m behind
    wider = GameConfig(cost=CostParams(l_v=8.0), interaction_range=30.0)
    assert side_follower(w, 0, 1, wider) == 1  # 7 < 8 now, and 40 > 30 is out of range
    # host index other than 0: vehicle 2 (lane 1, X=60) asks about lane 2: the car at 100 is 40 ahead
    assert side_follower(w, 2, 2, GAME) is None


# --- host_context ------------------------------------------------------------------------------


def _busy_world():
    # host 0 in lane 2 at X=100, v=15
    return make_world(
        [
            car(100.0, 2, v=15.0),
            car(130.0, 2, v=12.0),  # 1: own lane ahead
            car(80.0, 2, v=14.0),  # 2: own lane behind (no role)
            car(102.0, 1, v=14.0, style="aggressive"),  # 3: left, dX = 2 -> left follower
            car(120.0, 1, v=16.0),  # 4: left, dX = 20 -> left ahead and the follower's ahead
            car(90.0, 1, v=17.0),  # 5: left, |dX| = 10, farther than 3
            car(106.0, 3, v=13.0),  # 6: right, dX = 6 >= l_v -> right ahead (not a follower)
            car(50.0, 3, v=18.0, style="cautious"),  # 7: right, dX = -50 -> right follower
        ]
    )


def _weights_of(w):
    return lambda j: w.styles[j].weights


def test_host_context_in_the_middle_lane():
    w = _busy_world()
    ctx = host_context(w, GAME, _weights_of(w), lateral_accel={-1: 0.7, 1: 1.1})
    s = ctx.situation
    assert (s.lane, s.n_lanes, s.v_max) == (2, 3, 20.0)
    assert s.host == Car(100.0, 15.0)
    assert s.ahead == Car(130.0, 12.0)
    assert ctx.followers == {-1: 3, 1: 7}

    left = s.left
    assert left.follower.car == Car(102.0, 14.0)
    assert left.follower.weights == PRESETS["aggressive"].weights
    assert left.follower.name == "V3"
    assert left.follower.ahead == Car(120.0, 16.0)  # nearest ahead of X=102 in lane 1 other than host and itself
    assert left.ahead == Car(120.0, 16.0)  # nearest more than l_v ahead of the host, follower excluded
    assert left.lateral_accel == 0.7

    right = s.right
    assert right.follower.car == Car(50.0, 18.0)
    assert right.follower.weights == PRESETS["cautious"].weights
    assert right.follower.ahead == Car(106.0, 13.0)
    assert right.ahead == Car(106.0, 13.0)
    assert right.lateral_accel == 1.1


def test_host_context_side_ahead_excludes_the_follower():
    # left lane: X = 104 (dX = 4 < l_v: the follower, nearer than X = 90), X = 110 (dX = 10)
    w = make_world([car(100.0, 2), car(104.0, 1), car(110.0, 1), car(90.0, 1)])
    ctx = host_context(w, GAME, _weights_of(w))
    assert ctx.followers == {-1: 1}
    assert ctx.situation.left.ahead == Car(110.0, 10.0)
    assert ctx.situation.left.follower.ahead == Car(110.0, 10.0)
    assert ctx.situation.left.lateral_accel is None
    assert ctx.situation.right.follower is None and ctx.situation.right.ahead is None  # empty lane 3


def test_host_context_side_ahead_skips_a_second_car_alongside():
    # left lane: X = 99 (dX = -1: the follower), X = 103 (dX = 3: alongside, neither the follower nor
    # "at least l_v in front"), X = 115 (dX = 15: the side's ahead); the follower's own ahead is X = 103
    w = make_world([car(100.0, 2), car(99.0, 1), car(103.0, 1, v=12.0), car(115.0, 1, v=13.0)])
    ctx = host_context(w, GAME, _weights_of(w))
    assert ctx.followers == {-1: 1}
    assert ctx.situation.left.ahead == Car(115.0, 13.0)
    assert ctx.situation.left.follower.ahead == Car(103.0, 12.0)


def test_host_context_side_ahead_beyond_l_v_is_not_the_followers_business():
    # left lane: X = 90 (follower, dX = -10) and X = 105.5 (dX = 5.5 >= l_v: the side's ahead)
    w = make_world([car(100.0, 2), car(90.0, 1), car(105.5, 1, v=11.0)])
    ctx = host_context(w, GAME, _weights_of(w))
    assert ctx.followers == {-1: 1}
    assert ctx.situation.left.ahead == Car(105.5, 11.0)
    assert ctx.situation.left.follower.ahead == Car(105.5, 11.0)


@pytest.mark.parametrize(
    "n_lanes, lane, has_left, has_right",
    [(3, 1, False, True), (3, 2, True, True), (3, 3, True, False), (1, 1, False, False), (2, 2, True, False)],
)
def test_host_context_sides_exist_exactly_for_existing_lanes(n_lanes, lane, has_left, has_right):
    w = make_world([car(0.0, lane)], n_lanes=n_lanes)
    ctx = host_context(w, GAME, _weights_of(w))
    s = ctx.situation
    assert (s.left is not None, s.right is not None) == (has_left, has_right)
    assert s.lane == lane and s.n_lanes == n_lanes and s.ahead is None
    for side in (s.left, s.right):
        if side is not None:  # an empty lane: a side with nobody in it
            assert side.follower is None and side.ahead is None
    assert ctx.followers == {}


def test_host_context_of_another_host_index():
    # vehicle 1 (lane 1, X=50) as the host: its right lane (2) holds vehicle 0 at dX = -50
    w = make_world([car(100.0, 2, v=15.0), car(150.0, 1, v=12.0)])
    ctx = host_context(w, GAME, _weights_of(w), host=1)
    assert ctx.situation.host == Car(150.0, 12.0) and ctx.situation.lane == 1
    assert ctx.situation.left is None
    assert ctx.followers == {1: 0}
    assert ctx.situation.right.follower.car == Car(100.0, 15.0)


# --- follower_engaged --------------------------------------------------------------------------


def test_follower_engaged_only_for_the_announced_sides_follower():
    w = _busy_world()
    assert follower_engaged(w, 3, (-1,), GAME) and not follower_engaged(w, 3, (1,), GAME)
    assert follower_engaged(w, 7, (1,), GAME) and not follower_engaged(w, 7, (-1,), GAME)
    assert follower_engaged(w, 3, (-1, 1), GAME) and follower_engaged(w, 7, (-1, 1), GAME)
    for j in (1, 2, 4, 5, 6):  # not a side follower
        assert not follower_engaged(w, j, (-1, 1), GAME)
    assert not follower_engaged(w, 0, (-1, 1), GAME)  # the host never
    assert not follower_engaged(w, 3, (), GAME)


# --- own_leaders: nearest_ahead for many vehicles at once ----------------------------------


@pytest.mark.parametrize("n", [2, 5, 12, 13, 40])  # both sides of the scalar / vectorized switch
def test_own_leaders_is_nearest_ahead_of_each_vehicle(n):
    import numpy as np

    from stackelberg_env.sim.perception import own_leaders

    rng = np.random.default_rng(n)
    for _ in range(30):
        # positions on a coarse grid, so that vehicles at equal X (ties) are common
        cars = [car(float(rng.integers(0, 2 * n)) * 2.5, int(rng.integers(1, 4))) for _ in range(n)]
        w = make_world(cars)
        idx = np.arange(n)
        skip = rng.random(n) < 0.5
        got = own_leaders(w, idx, skip)
        expected = [nearest_ahead(w, int(w.lanes()[i]), float(w.x[i]), exclude=(i, 0) if s else (i,)) for i, s in zip(idx, skip)]
        assert got.tolist() == [-1 if j is None else j for j in expected]
