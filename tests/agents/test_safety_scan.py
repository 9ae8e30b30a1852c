"""examples/safety_scan.py: scene sizes, attribution of a real collision, the table and the JSON."""

import importlib.util
from pathlib import Path

import pytest

from stackelberg_env.strict_json import loads_strict

_PATH = Path(__file__).resolve().parents[2] / "examples" / "safety_scan.py"
_spec = importlib.util.spec_from_file_location("safety_scan", _PATH)
scan = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(scan)


def test_scene_sizes_are_those_of_the_random_env_ranges():
    sizes = [scan.scene_size(s) for s in range(1000, 1040)]
    assert all(3 <= lanes <= 5 and 12 <= n <= 30 for lanes, n in sizes)
    assert sizes == [scan.scene_size(s) for s in range(1000, 1040)]
    assert scan.scene_size(1014) == (5, 20)


def _chain_start():
    """V6 must brake at 4 m/s^2 from t = 0 for V7 just ahead of it; V1, 7.8 m behind V6 and 5.6 m/s
    faster, brakes at the bound throughout and still reaches it (the start the random scenes'
    rule now refuses: before, random_scenario(1014, 5, 20) held such a pair)."""
    from stackelberg_env.scenarios import Scenario, VehicleSpec

    vehicles = (
        VehicleSpec("HV", 2, 0.0, 15.0),
        VehicleSpec("V1", 1, 79.6, 19.6, style="normal"),
        VehicleSpec("V6", 1, 92.2, 14.0, style="normal"),
        VehicleSpec("V7", 1, 100.0, 10.0, style="normal"),
    )
    return Scenario("chain", 2, vehicles, duration_s=5.0)


def test_a_start_no_braking_can_save_is_attributed_to_nobody(tmp_path, capsys):
    from stackelberg_env import run_episode

    record = scan.scan_run(run_episode(_chain_start()))
    assert [(c["rear"], c["front"], c["kind"], c["rear_braked_at_bound"], c["at_fault"]) for c in record["collisions"]] == [
        ("V1", "V6", "rear-end", True, None)
    ]
    summary = scan.summarize([{"seed": -1, **record}, {"seed": 0, "n_lanes": 3, "n_vehicles": 12, "collisions": [], "off_road": []}])
    assert summary == {"scenes": 2, "collisions": 1, "caused_by_host": 0, "caused_by_followers": 0, "unavoidable": 1, "off_road": 0, "lane_end": 0, "follower_lane_changes": 0, "two_host_scenes": 0, "host_lane_changes": 0}


def test_random_starts_are_in_the_safety_rules_safe_set():
    """The random scenes' start rule refuses the chain start above, and every pair of one lane of a
    dense random scene can brake at the bound behind a leader that brakes at the bound."""
    from planners.safety import is_admissible
    from stackelberg_env.scenarios import BRAKING_BOUND, random_scenario
    from stackelberg_env.scenarios.random import START_RULE

    v1, v6 = _chain_start().vehicles[1:3]
    assert not is_admissible(-BRAKING_BOUND, v6.x - v1.x - 4.8, v1.speed, v6.speed, 0.1, START_RULE)
    for seed in range(1000, 1020):
        lanes, n = scan.scene_size(seed)
        sc = random_scenario(seed, lanes, n)
        for lane in range(1, lanes + 1):
            row = sorted((v for v in sc.vehicles if v.lane == lane), key=lambda v: v.x)
            for rear, front in zip(row, row[1:]):
                gap = front.x - rear.x - 0.5 * (rear.length + front.length)
                assert is_admissible(-BRAKING_BOUND, gap, rear.speed, front.speed, 0.1, START_RULE), (seed, rear.name, front.name)


@pytest.mark.slow
def test_main_writes_strict_json_without_timings(tmp_path, capsys):
    out = tmp_path / "scan.json"
    assert scan.main(["--scenes", "1", "--first-seed", "1000", "--json", str(out)]) == 0
    data = loads_strict(out.read_text())
    assert data["produced_by"].endswith("examples/safety_scan.py")
    assert data["summary"]["scenes"] == 1 and [s["seed"] for s in data["scenes"]] == [1000]
    assert "elapsed" not in out.read_text() and "time" not in " ".join(data["summary"])
    assert "collisions" in capsys.readouterr().out
    assert scan.main(["--first-seed", "-1"]) == 2


def test_a_scene_with_two_hosts_is_scanned_and_counted():
    record = scan.scan_scene(1001, lane_changes=True, hosts="mixed")
    assert record["n_hosts"] == 2 and scan.hosts_of(1000, "mixed") == 1 and scan.hosts_of(7, 2) == 2
    summary = scan.summarize([record])
    assert summary["two_host_scenes"] == 1 and summary["host_lane_changes"] == record["host_lane_changes"]


def test_lane_ends_are_counted_and_a_lane_drop_road_is_scanned():
    s = scan.summarize([{"collisions": [], "off_road": [], "lane_end": [{"t": 1.0, "kind": "lane_end", "vehicles": ["V3"]}]}])
    assert s["lane_end"] == 1 and s["collisions"] == 0
    assert "lane ends" in scan._table(s)
    row = scan.scan_scene(1, lane_changes=True, road="lane_drop")
    assert row["road"] == "lane_drop" and row["lane_end"] == [] and row["collisions"] == []
