"""Road geometry (planners/road.py, issue 26): (s, d) <-> (X, Y) round trips, arc length,
curvature, lanes that begin and end, and the checks of the road spec."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planners.road import LaneSpan, RoadGeometry, Segment, road_from_spec

S_BEND = RoadGeometry(3, 3.5, (Segment(100.0), Segment(200.0, 0.01), Segment(150.0, -0.005)), start=-20.0)
ARC = RoadGeometry(2, 3.5, (Segment(3000.0, 1.0 / 500.0),), start=-200.0)


@pytest.mark.parametrize("road", [S_BEND, ARC, RoadGeometry(2)], ids=["s_bend", "arc", "straight"])
def test_round_trip_s_d_to_plane_and_back(road):
    s = np.linspace(-300.0, 800.0, 301)
    d = np.linspace(-2.0, 9.0, 301)
    x, y = road.to_xy(s, d)
    back_s, back_d = road.to_frenet(x, y, s + 4.0)  # a hint a few metres off
    np.testing.assert_allclose(back_s, s, atol=1e-9)
    np.testing.assert_allclose(back_d, d, atol=1e-9)


def test_straight_road_is_the_identity_map():
    road = RoadGeometry(3, 3.5, spans=(LaneSpan(3, end=100.0),))
    s, d = np.array([-5.0, 0.0, 12.5]), np.array([1.0, 2.0, 9.0])
    x, y = road.to_xy(s, d)
    assert x.tolist() == s.tolist() and y.tolist() == d.tolist()
    assert not road.curved and road.heading(s).tolist() == [0.0] * 3


def test_the_pose_at_s_zero_is_the_origin_heading_x():
    x, y = S_BEND.to_xy(0.0, 0.0)
    assert abs(float(x)) < 1e-12 and abs(float(y)) < 1e-12 and float(S_BEND.heading(0.0)) == 0.0


@pytest.mark.parametrize("d", [0.0, 3.0, 7.0])
def test_arc_length_along_a_lane_is_ds_times_one_minus_kappa_d(d):
    s = np.linspace(0.0, 450.0, 90001)
    x, y = S_BEND.to_xy(s, np.full(s.shape, d))
    length = float(np.hypot(np.diff(x), np.diff(y)).sum())
    # pieces of S_BEND from s = 0: 80 m straight, 200 m at 0.01, 150 m at -0.005, then straight
    expected = 80.0 + 200.0 * (1.0 - 0.01 * d) + 150.0 * (1.0 + 0.005 * d) + 20.0
    assert length == pytest.approx(expected, rel=1e-6)


def test_heading_turns_at_the_curvature_and_the_radius_is_one_over_it():
    s = np.array([120.0, 150.0, 180.0])  # inside the 0.01 arc (s in [80, 280])
    h = S_BEND.heading(s)
    assert (h[2] - h[0]) / 60.0 == pytest.approx(0.01, rel=1e-12)
    x, y = S_BEND.to_xy(s, np.zeros(3))
    # the circle through three points of the reference line has radius 1 / kappa = 100 m
    a, b, c = (np.hypot(x[i] - x[j], y[i] - y[j]) for i, j in ((0, 1), (1, 2), (0, 2)))
    area = 0.5 * abs((x[1] - x[0]) * (y[2] - y[0]) - (x[2] - x[0]) * (y[1] - y[0]))
    assert a * b * c / (4.0 * area) == pytest.approx(100.0, rel=1e-9)
    assert S_BEND.curvature(np.array([50.0, 120.0, 300.0, 1000.0])).tolist() == [0.0, 0.01, -0.005, 0.0]


def test_frenet_jacobian_matches_finite_differences():
    s, d = np.array([150.0, 330.0]), np.array([2.0, 6.0])
    sx, sy, dx, dy = S_BEND.frenet_jacobian(s, d)
    x, y = S_BEND.to_xy(s, d)
    h = 1e-5
    for k, (ds_num, dd_num) in enumerate(((sx, dx), (sy, dy))):
        px, py = (x + h, y) if k == 0 else (x, y + h)
        mx, my = (x - h, y) if k == 0 else (x, y - h)
        s1, d1 = S_BEND.to_frenet(px, py, s)
        s0, d0 = S_BEND.to_frenet(mx, my, s)
        np.testing.assert_allclose((s1 - s0) / (2 * h), ds_num, rtol=1e-6)
        np.testing.assert_allclose((d1 - d0) / (2 * h), dd_num, rtol=1e-6, atol=1e-9)


def test_lanes_that_begin_and_end():
    road = RoadGeometry(3, 3.5, spans=(LaneSpan(3, begin=-50.0, end=200.0),))
    assert road.lanes_at(np.array([-60.0, 0.0, 200.0, 201.0])).tolist() == [2, 3, 3, 2]
    assert road.right_edge(np.array([-60.0, 0.0, 250.0])).tolist() == [3.5, 0.0, 3.5]
    assert road.lane_exists(3, 100.0) and not road.lane_exists(3, 250.0) and road.lane_exists(2, 250.0)
    assert road.lane_ends() == ((3, 200.0),)


def test_only_the_rightmost_lanes_may_end():
    with pytest.raises(ValueError, match="lane 3 must exist only where lane 2 does"):
        RoadGeometry(3, 3.5, spans=(LaneSpan(2, end=100.0),))
    with pytest.raises(ValueError, match="lane must be an integer >= 2"):
        LaneSpan(1, end=100.0)
    RoadGeometry(3, 3.5, spans=(LaneSpan(2, end=150.0), LaneSpan(3, end=100.0)))  # both ending: fine


@pytest.mark.parametrize(
    "spec, message",
    [
        ({"curvature": 0.1}, r"curvature must lie in \[-0.02, 0.02\]"),
        ({"curvature": "x"}, "road.curvature must be a finite number"),
        ({"bend": 1}, r"unknown keys \['bend'\]"),
        ({"curvature": 0.001, "segments": []}, "either 'curvature'"),
        ({"segments": [{"length": -5}]}, r"segments\[0\]: Segment.length must be > 0"),
        ({"lanes": [{"lane": 9, "end": 5}]}, "span of lane 9 on a road of 2 lanes"),
        ({"lanes": [{"lane": 2, "begin": 5, "end": 1}]}, "begin must be < end"),
        ("curvy", "road must be a mapping"),
        ({"lanes": 3}, "lanes must be a list"),
    ],
)
def test_bad_road_specs_name_the_field_and_the_range(spec, message):
    with pytest.raises(ValueError, match=message):
        road_from_spec(spec, 2, 3.5)


def test_road_spec_forms():
    assert road_from_spec(None, 2, 3.5) is None
    arc = road_from_spec({"curvature": 0.002}, 2, 3.5)
    assert arc.segments == (Segment(3000.0, 0.002),) and arc.start == -200.0 and arc.curved
    pieces = road_from_spec({"segments": [{"length": 50}, {"length": 80, "curvature": -0.01}], "start": 10}, 2, 3.5)
    assert [seg.curvature for seg in pieces.segments] == [0.0, -0.01] and pieces.start == 10.0
    drop = road_from_spec({"lanes": [{"lane": 2, "end": 300}]}, 2, 3.5)
    assert drop.spans == (LaneSpan(2, -math.inf, 300.0),) and not drop.curved
