"""The observation layouts researchers can choose (stackelberg_env.observations), on hand-built worlds.

3 lanes of 4 m: lane centres Y = 10 (lane 1), 6 (lane 2), 2 (lane 3) m (tests.sim.worlds).
Style numbers are Table II efficiency minus safety: aggressive 0.8 - 0.1, normal 0.2 - 0.5,
cautious 0.1 - 0.7.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planners.params import GameConfig

from stackelberg_env.observations.kinematics import KinematicsObservation, KinematicsObserver
from stackelberg_env.observations.default import OBS_HIGH, OBS_LOW, build_observation
from stackelberg_env.observations import make_observer, observation_spec
from stackelberg_env.observations.occupancy import OccupancyGridObservation, OccupancyGridObserver

from tests.sim.worlds import car, make_world

GAME = GameConfig()
AGGRESSIVE, NORMAL, CAUTIOUS = 0.7, -0.3, -0.6
ALL_FEATURES = ["presence", "x", "y", "vx", "vy", "heading", "lane", "length", "width", "style"]
ALL_CHANNELS = ["presence", "speed", "style", "lateral", "host", "road"]
SPECS = [
    "kinematics",
    {"type": "kinematics", "normalize": True},
    {"type": "kinematics", "vehicles_count": 4, "features": ALL_FEATURES},
    {"type": "kinematics", "vehicles_count": 3, "features": ["presence", "x", "lane", "style"], "absolute": True, "normalize": True},
    "occupancy_grid",
    {"type": "occupancy_grid", "cells": 7, "cell_length": 4.0, "cells_behind": 2, "lanes_around": 2, "channels": ALL_CHANNELS},
    {"type": "occupancy_grid", "channels": ALL_CHANNELS, "absolute": True, "normalize": True},
]


def _world(extra=()):
    return make_world(
        [
            car(100.0, y=6.3, v=15.0, phi=0.02),  # 0 host, lane 2, 0.3 m left of its centre
            car(130.0, 2, v=12.0, style="aggressive"),  # 1 own lane ahead
            car(80.0, 2, v=16.0, style="cautious"),  # 2 own lane behind
            car(102.0, 1, v=14.0),  # 3 left lane, dX = 2: the host's left follower
            car(120.0, 1, v=18.0),  # 4 left lane, farther ahead
            car(90.0, 1, v=17.0),  # 5 left lane behind
            car(400.0, 3, v=10.0),  # 6 right lane, 300 m ahead
            *extra,
        ]
    )


# -- kinematics ---------------------------------------------------------------


def test_default_is_todays_38_floats_bitwise():
    w = _world()
    obs = make_observer("kinematics")
    assert obs.size == 38 and dict(obs.slices) == {"own": slice(0, 6), "neighbours": slice(6, 30), "commitment": slice(30, 35), "host": slice(35, 38)}
    np.testing.assert_array_equal(obs.space_low, OBS_LOW)
    np.testing.assert_array_equal(obs.space_high, OBS_HIGH)
    for i in range(w.n):
        a = build_observation(w, i, (-1,), 1.5, -0.4, GAME)
        b = obs.build(w, i, (-1,), 1.5, -0.4, GAME)
        assert b.dtype == np.float32 and a.tobytes() == b.tobytes()


def test_general_builder_with_the_default_options_reproduces_the_default_table():
    """normalize=True goes through the general builder; back in raw units it is today's table."""
    w = _world()
    normalized = make_observer({"type": "kinematics", "normalize": True})
    for i in range(w.n):
        raw = normalized.to_raw(normalized.build(w, i, (1,), -2.0, 0.5, GAME))
        np.testing.assert_allclose(raw, build_observation(w, i, (1,), -2.0, 0.5, GAME), atol=1e-4)


def test_normalized_values_by_hand():
    obs = make_observer({"type": "kinematics", "normalize": True})
    o = obs.build(_world(), 0, (), 0.0, 0.0, GAME)
    assert o[0] == pytest.approx(2 * 15 / 60 - 1)  # speed in [0, 60]
    assert o[3] == pytest.approx(2 * (2 - 1) / 4 - 1)  # lane 2 in [1, 5]
    np.testing.assert_allclose(o[6:10], [1.0, 30 / 200, -0.3 / 20, -3 / 60], atol=1e-6)  # own lane ahead
    # right lane: vehicle 6 is 300 m ahead (dX clipped to 200), nothing behind (presence 0 -> -1)
    np.testing.assert_allclose(o[26:30], [-1.0, 0.0, 0.0, 0.0], atol=1e-7)
    np.testing.assert_allclose(o[22:26], [1.0, 1.0, -4.3 / 20, -5 / 60], atol=1e-6)
    assert o.min() >= -1 and o.max() <= 1


def test_nearest_vehicles_with_every_feature_relative():
    """Nearest by Euclidean distance from the host (100, 6.3): V3 (2, 3.7), V5 (-10, 3.7), V2 (-20, -0.3)."""
    obs = make_observer({"type": "kinematics", "vehicles_count": 3, "features": ALL_FEATURES})
    w = _world()
    o = obs.build(w, 0, (), 0.0, 0.0, GAME)
    assert obs.size == 6 + 3 * 10 + 5 + 9
    vy_host = 15 * math.sin(0.02)
    rows = o[obs.slices["neighbours"]].reshape(3, 10)
    np.testing.assert_allclose(rows[0], [1, 2, 3.7, -1, -vy_host, -0.02, -1, 4, 2, NORMAL], atol=1e-5)
    np.testing.assert_allclose(rows[1], [1, -10, 3.7, 2, -vy_host, -0.02, -1, 4, 2, NORMAL], atol=1e-5)
    np.testing.assert_allclose(rows[2], [1, -20, -0.3, 1, -vy_host, -0.02, 0, 4, 2, CAUTIOUS], atol=1e-5)
    np.testing.assert_array_equal(o[obs.slices["host"]], np.zeros(9))  # the host's own view
    # the aggressive V1 (130, 6) sees the host 30 m behind, 0.3 m to its left, 3 m/s faster
    o1 = obs.build(w, 1, (), 0.0, 0.0, GAME)
    np.testing.assert_allclose(o1[obs.slices["host"]], [-30, 0.3, 3, vy_host, 0.02, 0, 4, 2, NORMAL], atol=1e-5)


def test_absolute_features_rows_beyond_the_scene_are_empty_and_gaps_are_clipped():
    obs = make_observer({"type": "kinematics", "vehicles_count": 8, "features": ["presence", "x", "lane", "vx"], "absolute": True})
    w = _world()
    o = obs.build(w, 1, (), 0.0, 0.0, GAME)
    np.testing.assert_allclose(o[obs.slices["own_position"]], [130, 6])
    rows = o[obs.slices["neighbours"]].reshape(8, 4)
    # from (130, 6): V4 (120, 10) d^2 = 116, V3 (102, 10) 800, host (100, 6.3) 900.09, V5 1616, V2 2500, V6 (400, 2) 72916
    np.testing.assert_allclose(rows[:6], [[1, 120, 1, 18], [1, 102, 1, 14], [1, 100, 2, 15], [1, 90, 1, 17], [1, 80, 2, 16], [1, 400, 3, 10]])
    np.testing.assert_array_equal(rows[6:], np.zeros((2, 4)))  # only six other vehicles
    np.testing.assert_allclose(o[obs.slices["host"]], [100, 2, 15])
    # relative: V6 is 270 m ahead of V1, clipped to the documented 200 m
    rel = make_observer({"type": "kinematics", "vehicles_count": 6, "features": ["x"]})
    assert rel.build(w, 1, (), 0.0, 0.0, GAME)[rel.slices["neighbours"]][-1] == 200.0


def test_relative_heading_is_wrapped():
    obs = make_observer({"type": "kinematics", "vehicles_count": 1, "features": ["heading"]})
    w = make_world([car(0.0, 2, phi=3.0), car(10.0, 2, phi=-3.0)])
    # -3 - 3 = -6 rad is 2 pi - 6 = 0.283 rad
    assert obs.build(w, 0, (), 0.0, 0.0, GAME)[obs.slices["neighbours"]][0] == pytest.approx(2 * math.pi - 6.0, abs=1e-6)


# -- occupancy grid -----------------------------------------------------------


def test_grid_of_the_host_cell_by_cell():
    """Cells of 5 m, 5 behind: cell k holds dX in [5 (k - 5), 5 (k - 4)); rows = lanes 1, 2, 3."""
    obs = make_observer({"type": "occupancy_grid", "channels": ALL_CHANNELS})
    extra = [car(103.5, 1, v=20.0, style="aggressive")]  # 7: same cell as V3 (dX 3.5 > 2): V3 wins
    w = _world(extra)
    o = obs.build(w, 0, (), 0.0, 0.0, GAME)
    g = obs.grid_view(o)
    assert g.shape == (6, 3, 10) and obs.size == 6 + 5 + 3 + 180
    presence, speed, style, lateral, host, road = g
    expected = np.zeros((3, 10))
    expected[1, 1] = 1  # V2, dX -20 -> cell 1, own lane
    expected[0, 5] = 1  # V3 (and V7), dX 2 -> cell 5
    expected[0, 9] = 1  # V4, dX 20 -> cell 9
    expected[0, 3] = 1  # V5, dX -10 -> cell 3
    np.testing.assert_array_equal(presence, expected)  # V1 (dX 30) and V6 (dX 300) are outside
    assert (speed[1, 1], speed[0, 5], speed[0, 9], speed[0, 3]) == (1.0, -1.0, 3.0, 2.0)
    assert style[1, 1] == pytest.approx(CAUTIOUS) and style[0, 5] == pytest.approx(NORMAL)
    np.testing.assert_array_equal(speed[presence == 0], 0.0)
    np.testing.assert_array_equal(lateral, np.zeros((3, 10)))  # everyone on a centre line
    np.testing.assert_array_equal(host, np.zeros((3, 10)))  # the host is not in its own grid
    np.testing.assert_array_equal(road, np.ones((3, 10)))
    np.testing.assert_array_equal(o[obs.slices["host"]], np.zeros(3))
    np.testing.assert_allclose(o[obs.slices["own"]], [15, 0.02, 0.3, 2, 3, 1], atol=1e-6)


def test_grid_of_a_follower_in_the_leftmost_lane():
    """V3 (102, lane 1): the row left of lane 1 is off the road; the host is 2 m behind, one lane right."""
    obs = make_observer({"type": "occupancy_grid", "channels": ALL_CHANNELS})
    w = _world()
    o = obs.build(w, 3, (-1,), 1.0, 0.5, GAME)
    presence, speed, style, lateral, host, road = obs.grid_view(o)
    np.testing.assert_array_equal(road[0], 0.0)
    np.testing.assert_array_equal(road[1:], 1.0)
    np.testing.assert_array_equal(presence[0], 0.0)
    # host dX -2 -> cell floor(-0.4) + 5 = 4, row 2 (lane 2); V2 dX -22 -> cell 0, row 2;
    # V5 dX -12 -> cell 2, row 1; V4 dX 18 -> cell 8, row 1; V1 (dX 28) and V6 are outside
    assert host[2, 4] == 1.0 and host.sum() == 1.0
    assert (presence[2, 4], speed[2, 4], lateral[2, 4]) == (1.0, 1.0, pytest.approx(0.3))
    assert (presence[2, 0], speed[2, 0], style[2, 0]) == (1.0, 2.0, pytest.approx(CAUTIOUS))
    assert presence[1, 2] == 1.0 and presence[1, 8] == 1.0 and presence.sum() == 4.0
    np.testing.assert_allclose(o[obs.slices["host"]], [-2, -3.7, 1], atol=1e-6)
    np.testing.assert_allclose(o[obs.slices["commitment"]], [1, 0, 1.0, 0.5, 1])  # V3 is the left follower


def test_grid_geometry_options_and_absolute_speed():
    obs = make_observer({"type": "occupancy_grid", "cells": 4, "cell_length": 10.0, "cells_behind": 0, "lanes_around": 0, "channels": ["speed"], "absolute": True})
    w = make_world([car(0.0, 2, v=10.0), car(0.0, 2, v=7.0), car(39.9, 2, v=9.0), car(40.0, 2, v=8.0), car(-0.1, 2, v=6.0)])
    g = obs.grid_view(obs.build(w, 0, (), 0.0, 0.0, GAME))
    # dX 0 is the left edge of cell 0; 39.9 in cell 3; 40 and -0.1 are outside
    np.testing.assert_array_equal(g, [[[7.0, 0.0, 0.0, 9.0]]])


# -- every type ---------------------------------------------------------------


@pytest.mark.parametrize("spec", SPECS, ids=str)
def test_every_type_carries_the_hosts_commitment(spec):
    obs = make_observer(spec)
    w = _world()
    sl = obs.slices["commitment"]
    announced = obs.build(w, 3, (-1,), 1.5, -0.4, GAME)
    quiet = obs.build(w, 3, (), -2.0, 0.3, GAME)
    np.testing.assert_allclose(obs.to_raw(announced)[sl], [1, 0, 1.5, -0.4, 1], atol=1e-5)
    np.testing.assert_allclose(obs.to_raw(quiet)[sl], [0, 0, -2.0, 0.3, 0], atol=1e-5)
    rest = np.ones(obs.size, dtype=bool)
    rest[sl] = False
    np.testing.assert_array_equal(announced[rest], quiet[rest])  # the commitment changes nothing else
    right = obs.build(w, 3, (1,), 0.0, 0.0, GAME)
    np.testing.assert_allclose(obs.to_raw(right)[sl][:2], [0, 1], atol=1e-6)


vehicle_rows = st.tuples(
    st.floats(-1e5, 1e5), st.integers(1, 3), st.floats(-3.0, 3.0), st.floats(0.0, 80.0), st.floats(-7.0, 7.0),
    st.sampled_from(["aggressive", "normal", "cautious"]), st.floats(2.0, 30.0),
)


@settings(max_examples=25, deadline=None)
@given(st.lists(vehicle_rows, min_size=1, max_size=7), st.floats(-20, 20), st.floats(-20, 20))
def test_every_observation_lies_in_its_space(rows, a_x, a_y):
    """Far gaps, speeds above 60 m/s, headings beyond pi, long vehicles: clipped into the Box."""
    w = make_world([car(x, y=(3 - lane + 0.5) * 4.0 + dy, v=v, phi=phi, style=s, length=length) for x, lane, dy, v, phi, s, length in rows])
    for spec in SPECS:
        obs = make_observer(spec)
        for i in range(w.n):
            o = obs.build(w, i, (-1, 1), a_x, a_y, GAME)
            assert o.dtype == np.float32 and o.shape == obs.space_low.shape
            assert np.all(o >= obs.space_low) and np.all(o <= obs.space_high), spec


def test_bounds_are_the_documented_ones():
    k = make_observer({"type": "kinematics", "vehicles_count": 1, "features": ALL_FEATURES})
    row = k.slices["neighbours"]
    np.testing.assert_allclose(k.space_low[row], [0, -200, -20, -60, -120, -math.pi, -4, 0, 0, -1], rtol=1e-6)
    np.testing.assert_allclose(k.space_high[row], [1, 200, 20, 60, 120, math.pi, 4, 25, 5, 1], rtol=1e-6)
    a = make_observer({"type": "kinematics", "vehicles_count": 1, "features": ALL_FEATURES, "absolute": True})
    np.testing.assert_allclose(a.space_low[a.slices["neighbours"]], [0, -1000, -10, 0, -60, -math.pi, 0, 0, 0, -1], rtol=1e-6)
    g = make_observer({"type": "occupancy_grid", "channels": ALL_CHANNELS})
    low, high = g.grid_view(g.space_low), g.grid_view(g.space_high)
    np.testing.assert_array_equal(low[:, 0, 0], [0, -60, -1, -5, 0, 0])
    np.testing.assert_array_equal(high[:, 2, 9], [1, 60, 1, 5, 1, 1])
    n = make_observer({"type": "occupancy_grid", "normalize": True})
    assert np.all(n.space_low == -1) and np.all(n.space_high == 1)


# -- specs and validation -----------------------------------------------------


def test_spec_forms_resolve_to_the_same_observer():
    assert observation_spec(None) == observation_spec("kinematics") == KinematicsObservation()
    assert observation_spec({"type": "occupancy_grid", "channels": ["presence"]}) == OccupancyGridObservation(channels=("presence",))
    assert isinstance(make_observer(OccupancyGridObservation(cells=3)), OccupancyGridObserver)
    assert OccupancyGridObservation(cells=7).cells_behind == 3
    custom = KinematicsObserver(KinematicsObservation(vehicles_count=2))
    assert make_observer(custom) is custom


@pytest.mark.parametrize(
    "spec, field",
    [
        ("grid", "observation must be one of"),
        ({"cells": 3}, r"observation\['type'\]"),
        ({"type": "kinematics", "cells": 3}, r"does not take \['cells'\]"),
        ({"type": "kinematics", "vehicles_count": 0}, r"vehicles_count must be None or an integer in \[1, 100\]"),
        ({"type": "kinematics", "vehicles_count": True}, "vehicles_count"),
        ({"type": "kinematics", "vehicles_count": 2.5}, "vehicles_count"),
        ({"type": "kinematics", "features": ["x", "speed"]}, r"features must be a non-empty sequence of distinct names from \['presence'"),
        ({"type": "kinematics", "features": ["x", "x"]}, "features"),
        ({"type": "kinematics", "features": []}, "features"),
        ({"type": "kinematics", "features": "x"}, "features"),
        ({"type": "kinematics", "normalize": "yes"}, "normalize must be True or False"),
        ({"type": "occupancy_grid", "cells": 0}, r"cells must be an integer in \[1, 400\]"),
        ({"type": "occupancy_grid", "cell_length": -1.0}, r"cell_length must be a finite number > 0 \[m\]"),
        ({"type": "occupancy_grid", "cell_length": float("nan")}, "cell_length"),
        ({"type": "occupancy_grid", "cells": 4, "cells_behind": 5}, r"cells_behind must be an integer in \[0, 4\]"),
        ({"type": "occupancy_grid", "lanes_around": 5}, r"lanes_around must be an integer in \[0, 4\]"),
        ({"type": "occupancy_grid", "channels": ["presence", "colour"]}, r"channels must be a non-empty sequence of distinct names from \['presence'"),
        ({"type": "occupancy_grid", "absolute": 1}, "absolute must be True or False"),
        (42, "observation must be"),
    ],
)
def test_invalid_specs_name_the_field_and_the_allowed_values(spec, field):
    with pytest.raises(ValueError, match=field):
        make_observer(spec)


def test_a_custom_observer_must_expose_the_commitment():
    class NoCommitment:
        space_low = np.zeros(2, dtype=np.float32)
        space_high = np.ones(2, dtype=np.float32)
        slices = {"own": slice(0, 2)}

        def build(self, world, index, intention, a_x, a_y, game):
            return np.zeros(2, dtype=np.float32)

    with pytest.raises(ValueError, match=r"slices\['commitment'\]"):
        make_observer(NoCommitment())
