"""Compare and sweep on the roads of issue 26: ``--scenes roads`` and ``bend:R``, a sweep based on the merge."""

from __future__ import annotations

import pytest

from stackelberg_env.experiments.compare import parse_scenes, run_compare_point
from stackelberg_env.experiments.sweep_spec import parse_spec


def test_roads_and_bend_scene_items():
    roads = parse_scenes("roads")
    assert [s.name for s in roads] == [f"{c}[{k}={st}]" for c, k in (("merge", "V1"), ("lane_drop", "V2")) for st in ("aggressive", "normal", "cautious")]
    bend = parse_scenes("bend:500")
    assert len(bend) == 9 and bend[0].name == "case1[V2=aggressive]@R500" and dict(bend[0].road) == {"curvature": 1 / 500}
    with pytest.raises(ValueError, match=r"R in 'bend:20' must be an integer radius in \[50, 100000\]"):
        parse_scenes("bend:20")


def test_a_compare_run_on_a_bend_drives_on_the_bend():
    scene = parse_scenes("bend:400")[1]  # case1 with a normal V2
    row = run_compare_point({"host_model": "stackelberg", "follower_model": "style", "scene": scene, "host_options": {}})
    assert row["status"] == "ok" and row["collision"] is False
    assert row["lane_changes"].startswith("2->1") and row["final_lane"] == 1


def test_a_sweep_can_be_based_on_the_merge():
    spec = parse_spec({"base": "merge", "grid": {"V1.x": [0.0, 2.0], "V1.style": ["aggressive", "cautious"]}})
    assert spec.base.road.lane_ends() == ((3, 200.0),) and len(spec.points()) == 4
