"""Followers that change lanes: the lateral profile, perception while straddling, the footprint."""

import numpy as np
import pytest

from planners.params import GameConfig

from stackelberg_env.sim.perception import host_neighbours, lane_neighbours, nearest_ahead, nearest_behind, own_leaders, side_follower
from stackelberg_env.sim.world import (
    LATERAL_ACCEL_COMFORT, MIN_CHANGE_DURATION, SIGNAL_TIME, LaneManeuver, advance, begin_lane_changes, collisions,
)
from stackelberg_env.observations.default import NEIGHBOUR_SLOTS, build_observation, build_observations
from tests.sim.worlds import car, centre, make_world

DT = 0.1


def _drive(world, steps):
    out = [world]
    for _ in range(steps):
        out.append(advance(out[-1], np.zeros(out[-1].n), 0.0, DT))
    return out


def test_a_change_is_a_signal_then_a_smooth_lateral_motion_within_comfort_bounds():
    w = make_world([car(0.0, 2, v=15.0), car(40.0, 2, v=15.0)])
    w = begin_lane_changes(w, {1: -1})  # V1 to the left: lane 1
    m = w.maneuver(1)
    assert (m.from_lane, m.to_lane, m.direction) == (2, 1, -1) and w.signals() == [0, -1]
    worlds = _drive(w, 80)
    y = np.array([x.y[1] for x in worlds])
    t = np.array([x.t for x in worlds])
    # the signal is on for SIGNAL_TIME before any lateral motion
    assert np.all(y[t <= SIGNAL_TIME + 1e-9] == centre(2))
    assert all(x.signals()[1] == -1 for x in worlds if x.t < SIGNAL_TIME + m.duration - 1e-9)
    # never a jump: the lateral speed and acceleration of the sampled path stay within the profile's bounds
    dy = np.diff(y) / DT
    assert np.max(np.abs(dy)) <= 1.875 * 4.0 / m.duration + 1e-6
    assert np.max(np.abs(np.diff(dy) / DT)) <= LATERAL_ACCEL_COMFORT + 0.05
    assert m.duration >= MIN_CHANGE_DURATION
    # it ends on the target lane's centre, heading straight, signal off
    assert y[-1] == pytest.approx(centre(1)) and worlds[-1].phi[1] == 0.0 and worlds[-1].maneuver(1) is None
    assert worlds[-1].lanes()[1] == 1
    # while moving it heads where it goes (the footprint turns with it)
    mid = worlds[int(round((SIGNAL_TIME + m.duration / 2) / DT))]
    assert mid.phi[1] > 0.05  # to the left is +Y


def test_a_command_cancels_only_a_change_still_signalling_and_lanes_off_the_road_are_ignored():
    w = make_world([car(0.0, 2, v=15.0), car(40.0, 1, v=15.0), car(80.0, 3, v=15.0), car(120.0, 2, v=2.0)])
    w = begin_lane_changes(w, {1: -1, 2: 1, 3: 1, 0: 1})  # off the road, off the road, too slow, the host
    assert w.signals() == [0, 0, 0, 0]
    w = begin_lane_changes(make_world([car(0.0, 2, v=15.0), car(40.0, 2, v=15.0)]), {1: 1})
    assert begin_lane_changes(w, {1: 0}).maneuver(1) is None  # cancelled in the signal phase
    moving = _drive(w, 15)[-1]
    assert begin_lane_changes(moving, {1: 0}).maneuver(1) is not None  # completed once it moves


def _straddling(x=40.0, u=0.5):
    """V1 half-way from lane 2 to lane 1 (it started at t = 0)."""
    m = LaneManeuver(2, 1, 0.0, centre(2), centre(1), 4.0)
    t = SIGNAL_TIME + u * m.duration
    y, _ = m.lateral(t)
    return make_world([car(0.0, 2, v=15.0), car(x, y=y, v=15.0, maneuver=m), car(0.0, 1, v=15.0, style="aggressive"), car(-30.0, 2)], t=t)


def test_a_straddling_vehicle_is_leader_and_follower_in_both_lanes():
    w = _straddling()
    assert w.other_lanes()[1] in (1, 2) and {w.lanes()[1], w.other_lanes()[1]} == {1, 2}
    for lane in (1, 2):
        assert nearest_ahead(w, lane, 0.0, exclude=(0, 2)) == 1
        assert nearest_behind(w, lane, 80.0) == 1
    # both the host (lane 2) and V2 (lane 1) have it as their leader; its own leaders come from both lanes
    assert own_leaders(w, np.array([0, 2, 3]), np.array([False, False, False])).tolist() == [1, 1, 0]
    # the vectorized neighbour table and the default observation agree with the searches
    table = lane_neighbours(w, NEIGHBOUR_SLOTS)
    lanes = w.lanes()
    for i in range(w.n):
        for k, (offset, where) in enumerate(NEIGHBOUR_SLOTS):
            target = lanes[i] + offset
            find = nearest_ahead if where == "ahead" else nearest_behind
            expected = find(w, target, float(w.x[i]), exclude=(i,)) if 1 <= target <= 3 else None
            assert table[i, k] == (-1 if expected is None else expected)
    game = GameConfig()
    rows = build_observations(w, (), 0.0, 0.0, game)
    for i in range(w.n):
        np.testing.assert_array_equal(rows[i], build_observation(w, i, (), 0.0, 0.0, game))


def test_the_collision_check_sees_the_straddling_footprint():
    w = _straddling(x=2.0)  # V1 half-way into lane 1, just ahead of V2 (lane 1, X = 0) and of the host
    assert (1, 2) in collisions(w) and (0, 1) in collisions(w)
    m = w.maneuver(1)
    early = make_world([car(0.0, 2, v=15.0), car(2.0, y=m.lateral(SIGNAL_TIME + 0.05 * m.duration)[0], v=15.0, maneuver=m), car(0.0, 1, v=15.0)],
                       t=SIGNAL_TIME + 0.05 * m.duration)
    assert (1, 2) not in collisions(early) and (0, 1) in collisions(early)


def test_the_host_game_follower_changes_with_a_signal_into_or_out_of_its_target_lane():
    game = GameConfig()
    # host in lane 2; V1 (lane 1) and V2 (lane 3) just behind it are the followers of its two sides
    base = [car(0.0, 2, v=15.0), car(-10.0, 1, v=15.0), car(-5.0, 3, v=15.0)]
    w = make_world(base)
    assert side_follower(w, 0, 1, game) == 1 and side_follower(w, 0, 3, game) == 2
    out_of = begin_lane_changes(w, {1: 1})  # V1 signals out of the host's left lane
    assert side_follower(out_of, 0, 1, game) is None
    into = make_world(base + [car(-20.0, 3, v=15.0)])
    assert side_follower(into, 0, 3, game) == 2
    into = begin_lane_changes(into, {2: -1})  # V2 signals from lane 3 into the host's lane: V3 now plays lane 3
    assert side_follower(into, 0, 3, game) == 3
    assert host_neighbours(into, game).sides[1][0] == 3
    # a vehicle ahead that signals into the host's lane is its vehicle ahead from the signal on
    ahead = begin_lane_changes(make_world([car(0.0, 2, v=15.0), car(30.0, 1, v=15.0)]), {1: 1})
    assert host_neighbours(ahead, game).ahead == 1
    assert host_neighbours(make_world([car(0.0, 2, v=15.0), car(30.0, 1, v=15.0)]), game).ahead is None


def test_the_occupancy_grid_shows_a_straddling_vehicle_in_both_lanes():
    from stackelberg_env.observations import make_observer

    w = _straddling(x=12.0)
    obs = make_observer({"type": "occupancy_grid", "channels": ("presence", "lateral")})
    game = GameConfig()
    for i in (0, 2):  # the host (lane 2) and V2 (lane 1) both see V1 in their own lane row
        grid = obs.grid_view(obs.build(w, i, (), 0.0, 0.0, game))
        row_of = {lane: lane - int(w.lanes()[i]) + obs.spec.lanes_around for lane in (1, 2)}
        cell = obs.cell_of(w, i, 1)[1]
        assert grid[0, row_of[1], cell] == 1.0 and grid[0, row_of[2], cell] == 1.0
        for lane in (1, 2):  # its lateral offset, from each lane's centre line
            assert grid[1, row_of[lane], cell] == pytest.approx(float(w.y[1]) - centre(lane))
    np.testing.assert_array_equal(obs.build_all(w, (), 0.0, 0.0, game)[2], obs.build(w, 2, (), 0.0, 0.0, game))
    np.testing.assert_array_equal(obs.build_all(w, (), 0.0, 0.0, game)[0], obs.build(w, 0, (), 0.0, 0.0, game))


def test_the_mobil_host_sees_a_straddling_vehicle_in_both_lanes():
    from stackelberg_env.agents.host.mobil import lane_neighbours_alongside_ahead

    w = _straddling(x=12.0)
    # the host (lane 2) and V2 (lane 1) both have it ahead in their own lanes, wherever its centre is
    assert lane_neighbours_alongside_ahead(w, 2, host=0)[0] == 1
    assert lane_neighbours_alongside_ahead(w, 1, host=2)[0] == 1
    assert lane_neighbours_alongside_ahead(w, 2, host=3)[0] == 0  # V3 behind the host in lane 2
