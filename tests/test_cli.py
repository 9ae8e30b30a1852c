"""The CLI as a user meets it: plugged-in followers from files and the current folder, the
per-step trajectory in the JSON, videos, the demo's table, and one-line errors for bad input."""

import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from stackelberg_env.cli import main as cli_main
from stackelberg_env.scenarios import load_scenario
from stackelberg_env.strict_json import loads_strict

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "scenarios"

POLICY = """
import numpy as np

def policy(obs):
    return np.array([-0.5], dtype=np.float32)
"""


def _run(args, capsys):
    code = cli_main(args)
    out = capsys.readouterr()
    return code, out.out, out.err.strip().splitlines()


def test_follower_from_a_file_path(tmp_path, capsys, monkeypatch):
    (tmp_path / "h9pol_file.py").write_text(POLICY)
    monkeypatch.chdir(tmp_path)
    out_json = tmp_path / "run.json"
    code, out, err = _run(["run", "case1", "--follower", "V2=./h9pol_file.py:policy", "--json", str(out_json), "--trajectory"], capsys)
    assert code == 0, err
    assert "followers plugged in: V2=./h9pol_file.py:policy" in out
    run = json.loads(out_json.read_text())
    assert run["followers"] == {"V2": "./h9pol_file.py:policy"}
    # the plugged policy brakes at -0.5 m/s^2 every cycle (until V2 would stop)
    j = run["trajectory"]["names"].index("V2")
    applied = [s["vehicles"]["V2"]["a_x"] for s in run["trajectory"]["steps"]]
    assert j == 2 and all(a == pytest.approx(-0.5) for a in applied[:20])


def test_follower_module_from_the_current_folder(tmp_path, capsys, monkeypatch):
    (tmp_path / "h9pol_cwd.py").write_text(POLICY)
    monkeypatch.chdir(tmp_path)
    code, out, err = _run(["run", "case1", "--follower", "V2=h9pol_cwd:policy", "--print-every", "5"], capsys)
    assert code == 0, err
    assert "followers plugged in: V2=h9pol_cwd:policy" in out
    # the folder was only searched for this import, not left on sys.path
    import sys

    assert str(tmp_path) not in sys.path


def test_trajectory_json_holds_every_step(tmp_path, capsys):
    out_json = tmp_path / "run.json"
    code, _, err = _run(["run", "case1", "--style", "V2=normal", "--json", str(out_json), "--trajectory"], capsys)
    assert code == 0, err
    tr = json.loads(out_json.read_text())["trajectory"]
    assert tr["names"] == ["HV", "V1", "V2"] and tr["styles"] == ["host", "normal", "normal"]
    steps = tr["steps"]
    assert len(steps) == 150  # Case 1: 15 s at dt = 0.1 s
    np.testing.assert_allclose([s["t"] for s in steps], 0.1 * np.arange(150), atol=1e-9)
    # Case 1 starts with HV at X = 0, 20 m/s in lane 2 (Section VI.A)
    assert steps[0]["vehicles"]["HV"]["x"] == 0.0 and steps[0]["vehicles"]["HV"]["v"] == 20.0
    assert steps[0]["host"]["lane"] == 2
    # the record is consistent with itself: X advances by about v dt each cycle
    x = np.array([s["vehicles"]["V1"]["x"] for s in steps])
    v = np.array([s["vehicles"]["V1"]["v"] for s in steps])
    np.testing.assert_allclose(np.diff(x), v[:-1] * 0.1, atol=0.02)
    # the normal V2 lets the host in: lane 1 at the end, after a decision alpha = -1 (left)
    assert steps[-1]["host"]["lane"] == 1 and any(s["host"]["alpha"] == -1 for s in steps)
    from planners.mpc import SOURCES

    assert {s["host"]["plan_source"] for s in steps} <= set(SOURCES)
    assert "lane 1 = leftmost" in tr["conventions"]


def test_video_gif_has_many_frames(tmp_path, capsys):
    gif = tmp_path / "v" / "case1.gif"
    code, out, err = _run(["run", "case1", "--video", str(gif), "--video-every", "5"], capsys)
    assert code == 0, err
    with Image.open(gif) as im:
        assert im.n_frames == 150 // 5 + 1  # a frame every 5 cycles and the final state
        assert im.info["duration"] == 500  # 5 cycles of 0.1 s: real time
    assert f"wrote {gif}" in out


def test_toml_styles_appear_in_the_table_and_examples_load(tmp_path, capsys):
    files = sorted(EXAMPLES.glob("*.toml"))
    assert len(files) >= 2
    for f in files:
        load_scenario(f)
    merge = EXAMPLES / "three_lane_merge.toml"
    out_json = tmp_path / "m.json"
    code, out, err = _run(["run", str(merge), "--style", "V3=normal", "--json", str(out_json)], capsys)
    assert code == 0, err
    run = json.loads(out_json.read_text())
    assert run["case"] == "three_lane_merge"
    # every follower's style as it ran: V1 the default, V2 the file's, V3 the CLI's override
    assert run["styles"] == {"V1": "normal", "V2": "aggressive", "V3": "normal"}
    assert "V1=normal, V2=aggressive, V3=normal" in out


def test_demo_prints_labelled_table_and_ends_with_a_newline(capsys):
    assert cli_main(["demo"]) == 0
    out = capsys.readouterr().out
    assert out.endswith("\n")
    lines = out.splitlines()
    header = next(i for i, ln in enumerate(lines) if "Accelerate" in ln and "Decelerate" in ln)
    assert "host" in lines[header] and "obstacle" in lines[header]
    assert lines[header + 1].split()[:2] == ["Change", "Lane"] and lines[header + 2].split()[0] == "Stay"
    # Table I: (host, obstacle) = (1, 6) for change lane / accelerate
    assert "(1, 6)" in lines[header + 1]


def test_help_documents_every_option(capsys):
    import argparse

    from stackelberg_env import cli

    for command in ("run", "demo", "bench", "reproduce"):
        assert cli_main([command, "--help"]) == 0
        text = capsys.readouterr().out
        assert "usage" in text
    # every option of run and bench has a help text
    parser_holder = {}
    original = argparse.ArgumentParser.parse_args

    def capture(self, *a, **k):
        parser_holder.setdefault("p", self)
        return original(self, *a, **k)

    argparse.ArgumentParser.parse_args = capture
    try:
        cli_main(["demo"])
    finally:
        argparse.ArgumentParser.parse_args = original
    capsys.readouterr()
    sub = next(a for a in parser_holder["p"]._actions if isinstance(a, argparse._SubParsersAction))
    for name in ("run", "bench", "reproduce"):
        for action in sub.choices[name]._actions:
            assert action.help, (name, action.option_strings)
    assert "random" in sub.choices["run"].format_help()
    assert cli.__doc__ and "--video" in cli.__doc__


def test_mp4_without_imageio_fails_before_the_run(tmp_path, capsys, monkeypatch):
    import sys

    import stackelberg_env.viz.video as video

    monkeypatch.setitem(sys.modules, "imageio", None)
    monkeypatch.setitem(sys.modules, "imageio.v2", None)
    ran = []
    monkeypatch.setattr(video, "record_env_episode", lambda *a, **k: ran.append(1))
    code, _, err = _run(["run", "case1", "--video", str(tmp_path / "a.mp4")], capsys)
    assert code == 2 and not ran
    assert len(err) == 1 and "imageio" in err[0]


def test_bad_inputs_print_one_line_and_exit_2(tmp_path, capsys, monkeypatch):
    (tmp_path / "h9pol_broken.py").write_text("def policy(obs):\n    return (\n")
    (tmp_path / "h9pol_ok.py").write_text(POLICY)
    monkeypatch.chdir(tmp_path)
    cases = [
        ["run", "case1", "--trajectory"],
        ["run", "case1", "--video", "out.avi"],
        ["run", "case1", "--video", "out"],
        ["run", "case1", "--video", "out.gif", "--video-every", "0"],
        ["run", "case1", "--print-every", "0"],
        ["run", "case1", "--follower", "V2=./missing.py:policy"],
        ["run", "case1", "--follower", "V2=./h9pol_broken.py:policy"],
        ["run", "case1", "--follower", "V2=h9pol_ok:nope"],
        ["run", "case1", "--follower", "V9=h9pol_ok:policy"],
        ["run", "case1", "--follower", "V2"],
        ["run", "case1", "--style", "V2"],
        ["run", "case1", "--style", "V2=reckless"],
        ["run", "case1", "--seed", "abc"],
        ["run", "case9"],
        ["run"],
        ["nosuchcommand"],
    ]
    for args in cases:
        code, _, err = _run(args, capsys)
        assert code == 2, args
        assert len(err) == 1 and err[0].startswith("error:"), (args, err)
    assert not (tmp_path / "out.gif").exists()


def test_run_json_carries_provenance_and_random_styles_are_printed(tmp_path, capsys):
    """The run file says what produced it and how (versions, configuration, the scenario that ran,
    the seed, the options); a random scene's table row shows its followers' styles (was ``{}``)."""
    from stackelberg_env.cli import main
    from stackelberg_env.scenarios import random_scenario
    from stackelberg_env.strict_json import loads_strict

    out = tmp_path / "run.json"
    assert main(["run", "random", "--seed", "3", "--json", str(out), "--print-every", "100"]) == 0
    printed = capsys.readouterr().out
    scene = random_scenario(3)
    expected = {v.name: v.driving_style.name for v in scene.vehicles[1:]}
    data = loads_strict(out.read_text())
    assert data["styles"] == expected
    assert f"V1={expected['V1']}" in printed
    prov = data["provenance"]
    assert prov["seeds"] == {"reset_seed": 3}
    assert [v["name"] for v in prov["scenario"]["vehicles"]] == [v.name for v in scene.vehicles]
    assert prov["options"]["host_model"] == "stackelberg" and prov["config"]["mpc"]["n_c"] == 20
    assert {"numpy", "cvxpy", "clarabel"} <= set(prov["libraries"])


HOST_FACTORY = """
from stackelberg_env.agents.host import StackelbergPlanner

class Counting(StackelbergPlanner):
    acts = [0]

    def act(self, world):
        Counting.acts[0] += 1
        return super().act(world)


def make(game, mpc, response_model=None):
    return Counting(game=game, mpc=mpc, response_model=response_model)
"""

FOLLOWER_FACTORY = """
calls = [0]


class Brake:
    \"\"\"A follower model: factory(game) -> object with act(world, index, command).\"\"\"

    def __init__(self, game):
        self.game = game

    def act(self, world, index, command):
        calls[0] += 1
        return -2.0
"""


def _loaded(prefix: str):
    import sys

    return [m for name, m in sys.modules.items() if name.startswith(prefix)]


def test_host_model_from_a_file_and_follower_model_from_a_module(tmp_path, capsys, monkeypatch):
    """--host-model ./file.py:factory and --follower-model module:factory drive the run, and the run
    file names them."""
    import sys

    from stackelberg_env.strict_json import loads_strict

    (tmp_path / "c29host.py").write_text(HOST_FACTORY)
    (tmp_path / "c29fol.py").write_text(FOLLOWER_FACTORY)
    monkeypatch.chdir(tmp_path)
    monkeypatch.delitem(sys.modules, "c29fol", raising=False)
    code, out, err = _run(["run", "case1", "--host-model", "./c29host.py:make", "--follower-model", "c29fol:Brake",
                           "--duration", "1", "--trajectory", "--json", "run.json", "--print-every", "100"], capsys)
    assert code == 0, err
    hosts = [m for m in _loaded("_host_model_factory_") if hasattr(m, "Counting")]
    assert hosts and max(m.Counting.acts[0] for m in hosts) >= 10  # the user's host acted every cycle
    assert sys.modules["c29fol"].calls[0] >= 10  # the user's followers acted
    run = loads_strict((tmp_path / "run.json").read_text())
    assert run["provenance"]["options"]["host_model"] == "./c29host.py:make"
    assert run["provenance"]["options"]["follower_model"] == "c29fol:Brake"
    steps = run["trajectory"]["steps"]
    assert len(steps) == 10  # --duration 1 at dt 0.1 s
    v1 = [s["vehicles"]["V1"]["a_x"] for s in steps]
    assert max(v1) < -1.0  # the brake model's -2 m/s^2 (the safety rule may only brake harder)


def test_set_changes_the_planner_configuration(tmp_path, capsys):
    from stackelberg_env.strict_json import loads_strict

    out = tmp_path / "run.json"
    code, _, err = _run(["run", "case1", "--set", "game.cost.l_v=4", "--set", "mpc.n_c=12", "--set", "game.safety.enabled=false",
                         "--duration", "0.5", "--json", str(out), "--print-every", "100"], capsys)
    assert code == 0, err
    config = loads_strict(out.read_text())["provenance"]["config"]
    assert config["game"]["cost"]["l_v"] == 4.0 and config["mpc"]["n_c"] == 12 and config["game"]["safety"]["enabled"] is False


def test_duration_sets_the_episode_length(tmp_path, capsys):
    from stackelberg_env.strict_json import loads_strict

    out = tmp_path / "run.json"
    assert _run(["run", "case1", "--duration", "1.5", "--json", str(out), "--print-every", "100"], capsys)[0] == 0
    assert loads_strict(out.read_text())["duration_s"] == 1.5


GRID_POLICY = """
import numpy as np

shapes = []


def policy(obs):
    shapes.append(np.shape(obs))
    return np.zeros(np.shape(obs)[:-1] + (1,), dtype=np.float32)
"""


def test_observation_reaches_a_plugged_in_policy(tmp_path, capsys, monkeypatch):
    """--observation occupancy_grid: a policy trained on grids gets grids (itself and in the host's anticipation)."""
    import sys

    import stackelberg_env as se

    (tmp_path / "c29grid.py").write_text(GRID_POLICY)
    monkeypatch.chdir(tmp_path)
    monkeypatch.delitem(sys.modules, "c29grid", raising=False)
    spec = '{"type": "occupancy_grid", "cells": 12}'
    code, _, err = _run(["run", "case1", "--observation", spec, "--follower", "V2=c29grid:policy", "--duration", "0.5", "--print-every", "100"], capsys)
    assert code == 0, err
    size = se.raw_env(scenario="case1", observation={"type": "occupancy_grid", "cells": 12}).observation_space("vehicle_2").shape[0]
    shapes = sys.modules["c29grid"].shapes
    assert size != 38 and shapes and {s[-1] for s in shapes} == {size}


def test_usage_lists_every_subcommand_and_run_help_the_model_names(capsys):
    from stackelberg_env.agents.followers import follower_model_names
    from stackelberg_env.agents.host import host_model_names

    import argparse

    from stackelberg_env.cli import _parser

    assert cli_main(["--help"]) == 0
    text = capsys.readouterr().out
    sub = next(a for a in _parser()._actions if isinstance(a, argparse._SubParsersAction))
    assert {"reproduce", "run", "demo", "bench", "sweep", "compare"} <= set(sub.choices)
    for command in sub.choices:  # every subcommand has its line in the usage text
        assert f"stackelberg-sim {command}" in text, command
    assert cli_main(["run", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert f"host decision model: {', '.join(host_model_names())}" in text
    assert f"--follower: {', '.join(follower_model_names())}" in text
    for option in ("--observation", "--duration", "--set", "module:factory"):
        assert option in text


def test_bench_quick_leaves_out_the_slow_baselines(tmp_path, capsys, monkeypatch):
    """--quick times our planner only (the DE and SLSQP baselines take minutes), and says so."""
    import stackelberg_env.experiments.bench as bench
    from stackelberg_env.strict_json import loads_strict

    def baselines(*a, **k):
        raise AssertionError("--quick ran the DE / SLSQP baselines")

    monkeypatch.setattr(bench, "run_benchmark", baselines)
    out = tmp_path / "b.json"
    assert cli_main(["bench", "--quick", "--planner-only", "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "no DE / SLSQP" in printed
    result = loads_strict(out.read_text())
    assert result["quick"] is True and len(result["instances"]) == 6 and result["plan_ms_median"] > 0


OVERTAKER = """name = "overtaker"
n_lanes = 3
duration_s = 12.0
[[vehicles]]
name = "HV"
lane = 3
x = 0.0
speed = 18.0
[[vehicles]]
name = "V1"
lane = 2
x = 60.0
speed = 12.0
reactive = false
[[vehicles]]
name = "V2"
lane = 2
x = 30.0
speed = 18.0
style = "aggressive"
"""


def test_run_with_lane_changing_followers_records_their_lanes(tmp_path, capsys):
    """--follower-lane-changes: the run file says so, and its trajectory holds every vehicle's lane
    and turn signal, read from the recorded world (V2, behind a slow V1, overtakes by lane 1)."""
    scene, out = tmp_path / "overtaker.toml", tmp_path / "run.json"
    scene.write_text(OVERTAKER)
    code, _, err = _run(["run", str(scene), "--follower-lane-changes", "--json", str(out), "--trajectory"], capsys)
    assert code == 0, err
    data = loads_strict(out.read_text())
    assert data["provenance"]["options"]["follower_lane_changes"] is True
    steps = data["trajectory"]["steps"]
    assert {s["vehicles"]["V2"]["lane"] for s in steps} == {1, 2}
    assert {s["vehicles"]["V2"]["signal"] for s in steps} == {-1, 0}  # signals left before it moves
    for s in steps:  # the recorded lane is the one of the recorded y (lane width 3.5 m, 3 lanes, lane 1 leftmost)
        v = s["vehicles"]["V2"]
        assert v["lane"] == 3 - int(v["y"] // 3.5), (s["t"], v)
    code, _, err = _run(["run", str(scene), "--json", str(out), "--trajectory"], capsys)
    assert code == 0, err
    steps = loads_strict(out.read_text())["trajectory"]["steps"]
    assert {s["vehicles"]["V2"]["lane"] for s in steps} == {2}  # without the option every follower keeps its lane
