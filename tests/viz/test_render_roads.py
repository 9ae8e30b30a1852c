"""Frames and figures draw the real road (issue 26): bends bend, lanes end at a barrier, the view's
map is invertible, and a video's frames keep one size on a bend."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from stackelberg_env.envs.render_road import RoadView
from stackelberg_env.scenarios import case1, get_scenario
from stackelberg_env.sim.world import world_from_scenario
from stackelberg_env.viz.render import HOST_COLOUR, render_frame
from stackelberg_env.viz.road_figures import road_paths_figure

EDGE = np.array([235, 235, 235], dtype=np.uint8)
BARRIER = np.array([230, 60, 50], dtype=np.uint8)
OPTIONS = {"hud": False, "labels": False, "plan": False, "scale_bar": False}


def _top_edge_row(frame: np.ndarray, col: int) -> int:
    """The first row of column ``col`` holding the road's edge colour (the left edge, lane 1's side)."""
    return int(np.flatnonzero((frame[:, col] == EDGE).all(axis=-1))[0])


@pytest.mark.parametrize("curvature, sign", [(None, 0), (1.0 / 300.0, -1), (-1.0 / 300.0, 1)])
def test_the_road_edge_bends_with_the_road(curvature, sign):
    sc = case1() if curvature is None else replace(case1(), road={"curvature": curvature})
    frame = render_frame(world_from_scenario(sc), options=OPTIONS)
    host_col, ahead_col = int(0.2 * frame.shape[1]), frame.shape[1] - 5
    shift = _top_edge_row(frame, ahead_col) - _top_edge_row(frame, host_col)
    if sign == 0:
        assert shift == 0
    else:  # a left bend rises ahead of the host (rows grow downward), a right bend falls
        assert np.sign(shift) == sign and abs(shift) > 20
    assert int((frame == np.array(HOST_COLOUR, dtype=np.uint8)).all(axis=-1).sum()) > 500


def test_a_lane_end_is_drawn_as_a_barrier_where_it_is():
    sc = get_scenario("merge")
    near = replace(sc, vehicles=(replace(sc.vehicles[0], x=180.0),) + sc.vehicles[1:])
    frame = render_frame(world_from_scenario(near), options=OPTIONS)
    cols = np.flatnonzero((frame == BARRIER).all(axis=-1).any(axis=0))
    # the view shows 18 m behind the host and 72 m ahead: the end at s = 200 is 20 m ahead, 38 m from the left edge
    assert cols.size and abs(cols.mean() / frame.shape[1] * 90.0 - 38.0) < 1.0
    far = render_frame(world_from_scenario(sc), options=OPTIONS)
    assert not (far == BARRIER).all(axis=-1).any()  # 200 m ahead: out of view


def test_the_view_map_is_invertible_near_the_road():
    sc = replace(case1(), road={"segments": [{"length": 50.0, "curvature": 0.004}, {"length": 300.0, "curvature": -0.003}]})
    view = RoadView(sc.road, 30.0)
    s, d = np.linspace(-10.0, 150.0, 50), np.linspace(-1.0, 8.0, 50)
    u, w = view.local(s, d)
    back = view.road(u, w)
    np.testing.assert_allclose(back[0], s, atol=1e-8)
    np.testing.assert_allclose(back[1], d, atol=1e-8)
    assert view.local(np.array([30.0]), np.array([2.0]))[0][0] == pytest.approx(30.0)  # the host's s stays at its place


def test_video_frames_on_a_bend_keep_one_size_and_the_figure_draws_the_paths():
    from stackelberg_env.viz.video import record_episode

    tr, frames = record_episode("case1", {"V2": "normal"}, every=10, max_steps=30, road={"curvature": 1.0 / 400.0})
    assert len({f.shape for f in frames}) == 1 and len(frames) == 4
    fig = road_paths_figure("case1 on a bend", [("V2 normal", tr)])
    lines = [line for line in fig.axes[0].get_lines() if line.get_label() == "HV (host)"]
    x, y = lines[0].get_data()
    gx, gy = tr.scenario.road.to_xy(tr.x[:, 0], tr.y[:, 0] + (0 - 1.0) * 0.2)  # the host's path, drawn 0.2 m off per vehicle
    np.testing.assert_allclose(x, gx)
    np.testing.assert_allclose(y, gy)
