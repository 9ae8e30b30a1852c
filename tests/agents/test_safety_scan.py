"""examples/safety_scan.py: scene sizes, attribution of a real collision, the table and the JSON."""

import importlib.util
from pathlib import Path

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


def test_a_start_no_braking_can_save_is_attributed_to_nobody(tmp_path, capsys):
    """Scene 1014: V6 brakes at 4 m/s^2 from t = 0 in front of V1, 7.8 m behind and 5.6 m/s faster;
    V1 brakes at the bound throughout and still touches V6 at 1.5 s."""
    record = scan.scan_scene(1014)
    assert [(c["rear"], c["front"], c["kind"], c["rear_braked_at_bound"], c["at_fault"]) for c in record["collisions"]] == [
        ("V1", "V6", "rear-end", True, None)
    ]
    summary = scan.summarize([record, {"seed": 0, "n_lanes": 3, "n_vehicles": 12, "collisions": [], "off_road": []}])
    assert summary == {"scenes": 2, "collisions": 1, "caused_by_host": 0, "caused_by_followers": 0, "unavoidable": 1, "off_road": 0}


def test_main_writes_strict_json_without_timings(tmp_path, capsys):
    out = tmp_path / "scan.json"
    assert scan.main(["--scenes", "1", "--first-seed", "1000", "--json", str(out)]) == 0
    data = loads_strict(out.read_text())
    assert data["produced_by"].endswith("examples/safety_scan.py")
    assert data["summary"]["scenes"] == 1 and [s["seed"] for s in data["scenes"]] == [1000]
    assert "elapsed" not in out.read_text() and "time" not in " ".join(data["summary"])
    assert "collisions" in capsys.readouterr().out
    assert scan.main(["--first-seed", "-1"]) == 2
