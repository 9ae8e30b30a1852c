"""compare --scenes: TOML files and folders, random:N[:LANES[:VEHICLES]] with ranges, contested:N."""

from __future__ import annotations

from pathlib import Path

import pytest

from stackelberg_env.cli import main
from stackelberg_env.experiments.compare import Scene, parse_scenes
from stackelberg_env.scenarios import load_scenario, random_scenario

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples" / "scenarios"


def test_random_n_keeps_its_meaning():
    scenes = parse_scenes("random:3")
    assert scenes == [Scene(f"random[seed={s}]", None, (), s) for s in range(3)]
    assert scenes[1].scenario() == random_scenario(1)  # 3 lanes, 6 vehicles as before


def test_random_with_lane_and_vehicle_ranges():
    scenes = parse_scenes("random:40:3-5:12-20")
    assert len(scenes) == 40
    sizes = {(s.n_lanes, s.n_vehicles) for s in scenes}
    assert all(3 <= lanes <= 5 and 12 <= n <= 20 for lanes, n in sizes)
    assert len({lanes for lanes, _ in sizes}) == 3  # every lane count of the range is drawn in 40 scenes
    first = scenes[0]
    assert first.name == f"random[seed=0,lanes={first.n_lanes},vehicles={first.n_vehicles}]"
    sc = first.scenario()
    assert sc.n_lanes == first.n_lanes and len(sc.vehicles) == first.n_vehicles
    assert parse_scenes("random:40:3-5:12-20") == scenes  # seeded: the same scenes every time
    fixed = parse_scenes("random:2:4:10")
    assert [(s.n_lanes, s.n_vehicles) for s in fixed] == [(4, 10), (4, 10)]


@pytest.mark.parametrize(
    "bad, message",
    [
        ("random:0", r"N in 'random:0' must be an integer in \[1, 100000\]"),
        ("random:5:1-3", r"LANES in 'random:5:1-3' must be in \[2, 5\]"),
        ("random:5:3:200", r"VEHICLES in 'random:5:3:200' must be in \[2, 100\]"),
        ("random:5:4-3", r"LANES in .random:5:4-3. must be in \[2, 5\] with A <= B"),
        ("random:5:x", r"LANES .* an integer or a range A-B"),
        ("random:5:3:6:7", r"random takes .random:N\[:LANES\[:VEHICLES\]\]."),
        ("highway", r"each item must be one of"),
        ("contested:x", r"N in 'contested:x'"),
    ],
)
def test_bad_scene_specs_name_the_part(bad, message):
    with pytest.raises(ValueError, match="--scenes: " + message):
        parse_scenes(bad)


def test_toml_files_and_folders(tmp_path):
    one = EXAMPLES / "two_lane_overtake.toml"
    scenes = parse_scenes(str(one))
    assert scenes == [Scene(f"file[{one}]", None, (), 0, path=str(one))]
    assert scenes[0].scenario() == load_scenario(one)
    folder = parse_scenes(str(EXAMPLES))
    assert [s.path for s in folder] == [str(p) for p in sorted(EXAMPLES.glob("*.toml"))]
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="holds no .toml scenario files"):
        parse_scenes(str(tmp_path / "empty"))
    bad = tmp_path / "bad.toml"
    bad.write_text("n_lanes = 2\n")
    with pytest.raises(ValueError, match=r"--scenes: .*bad.toml: needs a \[\[vehicles\]\] array"):
        parse_scenes(f"cases,{bad}")
    with pytest.raises(ValueError, match="does not exist"):
        parse_scenes(str(tmp_path / "missing.toml"))


def test_cli_reports_a_bad_scene_spec_in_one_line(tmp_path, capsys):
    assert main(["compare", "--scenes", "random:5:9", "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: --scenes: LANES") and len(err.splitlines()) == 1
