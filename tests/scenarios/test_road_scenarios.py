"""The scenes on roads beyond a straight segment (issue 26) and their outcomes with the defaults of
Cases 1-3: the merge, the lane drop, and Cases 1-3 on a bend of radius 500 m."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from stackelberg_env.experiments.reproduce import REPRODUCTION_RUNS
from stackelberg_env.rollout.episode import run_episode
from stackelberg_env.rollout.metrics import lane_changes
from stackelberg_env.scenarios import get_scenario, load_scenario
from stackelberg_env.scenarios.roads import DROP_END, MERGE_END

ROOT = Path(__file__).resolve().parents[2]


def merge_outcome(tr, other: str, lane: int) -> dict:
    """Read from the recorded world: when the host's centre first enters ``lane``, is it ahead of or
    behind ``other``; the farthest X it reached in the lane that ends; collisions and lane ends."""
    j = tr.names.index(other)
    entered = np.flatnonzero(tr.host_lane <= lane)
    k = int(entered[0]) if entered.size else None
    ramp = tr.host_lane > lane
    return {
        "order": None if k is None else ("ahead" if tr.x[k, 0] > tr.x[k, j] else "behind"),
        "farthest_in_ending_lane": float(np.max(tr.x[ramp, 0] + 0.5 * tr.scenario.host.length)) if ramp.any() else -np.inf,
        "collision": tr.collision,
        "lane_end": tr.lane_end,
    }


@pytest.mark.parametrize("style, order", [("aggressive", "behind"), ("cautious", "ahead")])
def test_merge_behind_an_aggressive_mainline_car_ahead_of_a_cautious_one(style, order):
    tr = run_episode("merge", styles={"V1": style})
    out = merge_outcome(tr, "V1", 2)
    assert out["order"] == order
    assert out["farthest_in_ending_lane"] < MERGE_END  # never at the end of the ramp
    assert not out["collision"] and not out["lane_end"] and tr.events == []


def test_the_merge_scene_is_a_ramp_that_ends():
    sc = get_scenario("merge")
    assert sc.road.lane_ends() == ((3, MERGE_END),) and sc.host.lane == 3 and sc.vehicle("V1").lane == 2
    assert not sc.road.lane_exists(3, -200.0)  # the ramp joins from the right at s = -150 m


@pytest.mark.slow
def test_merge_with_a_normal_mainline_car_and_on_a_bend():
    for road in (None, {"curvature": 1.0 / 500.0}):
        for style, order in (("normal", "ahead"), ("aggressive", "behind"), ("cautious", "ahead")):
            tr = run_episode("merge", styles={"V1": style}, road=road)
            out = merge_outcome(tr, "V1", 2)
            assert (out["order"], out["collision"], out["lane_end"]) == (order, False, False), (road, style)
            assert out["farthest_in_ending_lane"] < MERGE_END


@pytest.mark.slow
@pytest.mark.parametrize("style", ["aggressive", "normal", "cautious"])
def test_lane_drop_the_host_leaves_the_ending_lane_in_time(style):
    tr = run_episode("lane_drop", styles={"V2": style})
    out = merge_outcome(tr, "V2", 2)
    assert out["order"] is not None and out["farthest_in_ending_lane"] < DROP_END
    assert not out["collision"] and not out["lane_end"]
    v1 = tr.names.index("V1")  # the slower car ahead in the ending lane stops before the end, it does not reach it
    assert float(np.nanmax(tr.x[:, v1])) + 2.4 < DROP_END and float(tr.v[-1, v1]) < 0.5


def _signature(tr) -> tuple:
    return tuple((c.from_lane, c.to_lane) for c in lane_changes(tr)), int(tr.host_lane[-1]), tr.collision


@pytest.mark.slow
@pytest.mark.parametrize("curvature", [1.0 / 500.0, -1.0 / 500.0], ids=["left_bend", "right_bend"])
def test_cases_1_to_3_on_a_bend_keep_the_nine_outcomes(curvature):
    """The nine Section VI outcomes on an arc of radius 500 m equal the straight road's, and each
    lane change starts within 0.3 s of the straight road's."""
    for case, styles in REPRODUCTION_RUNS:
        straight = run_episode(case, styles)
        bent = run_episode(case, styles, road={"curvature": curvature})
        assert _signature(bent) == _signature(straight), (case, styles)
        for a, b in zip(lane_changes(straight), lane_changes(bent)):
            assert abs(a.t_start - b.t_start) <= 0.3 + 1e-9, (case, styles, a.t_start, b.t_start)


def test_a_toml_road_loads():
    sc = load_scenario(ROOT / "examples" / "scenarios" / "on_ramp_bend.toml")
    assert sc.road.curved and sc.road.segments[0].curvature == 0.00125 and sc.road.lane_ends() == ((3, 200.0),)


def test_a_bad_toml_road_names_the_file_and_the_field(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text('n_lanes = 2\n[road]\ncurvature = 0.5\n[[vehicles]]\nname = "HV"\nlane = 2\nx = 0.0\nspeed = 10.0\n')
    with pytest.raises(ValueError, match=r"bad.toml: scenario 'bad': road: Segment: curvature must lie in"):
        load_scenario(p)
