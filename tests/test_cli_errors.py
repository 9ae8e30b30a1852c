"""No traceback reaches a user of ``stackelberg-sim``: every bad input is one ``error:`` line on
stderr naming the option or the file, exit code 2, before the run; a plugged-in policy that fails
during the run is one line naming the vehicle, the cycle and the time, exit code 1, and with
--json the run up to there is written with ``"stopped"``."""

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from stackelberg_env import cli
from stackelberg_env.cli import main as cli_main
from stackelberg_env.strict_json import loads_strict

POLICIES = """
import numpy as np

calls = [0]


def ok(obs):
    return np.array([0.0], dtype=np.float32)


def boom(obs):
    raise ZeroDivisionError("boom at the first call")


def late(obs):
    calls[0] += 1
    if calls[0] > 40:
        raise RuntimeError("late failure")
    return np.array([0.0], dtype=np.float32)


def gives_nan(obs):
    return np.array([np.nan], dtype=np.float32)


def two(a, b):
    return np.array([0.0], dtype=np.float32)


class NeedsArgs:
    def __init__(self, gain):
        self.gain = gain

    def __call__(self, obs):
        return np.array([0.0], dtype=np.float32)


not_callable = 3
"""

ALONE = """
n_lanes = 3
duration_s = 0.5
[[vehicles]]
name = "HV"
lane = 1
x = 0.0
speed = 20.0
[[vehicles]]
name = "V1"
lane = 3
x = -30.0
speed = 20.0
"""


@pytest.fixture
def scratch(tmp_path, monkeypatch):
    """A folder with policies, broken model files and broken scenarios, as the current folder."""
    (tmp_path / "c7pols.py").write_text(POLICIES)
    (tmp_path / "c7badimport.py").write_text("import c7_no_such_module_anywhere\n")
    (tmp_path / "notzip.zip").write_text("not a zip")
    zipfile.ZipFile(tmp_path / "empty.zip", "w").close()
    with zipfile.ZipFile(tmp_path / "nodata.zip", "w") as zf:
        zf.writestr("policy.pth", b"\x00")
    with zipfile.ZipFile(tmp_path / "baddata.zip", "w") as zf:
        zf.writestr("data", "{not json")
    (tmp_path / "folder.zip").mkdir()
    for name, text in {"nometa": None, "noid": '{"obs_scale": [1.0], "action_low": -4, "action_high": 3}', "badjson": "{bad"}.items():
        (tmp_path / name).mkdir()
        if text is not None:
            (tmp_path / name / "stackelberg_policy.json").write_text(text)
    (tmp_path / "latin1.toml").write_bytes(b'n_lanes = 3\nname = "caf\xe9"\n')
    (tmp_path / "syntax.toml").write_text("n_lanes = 3\n[[vehicles]\n")
    (tmp_path / "folder.toml").mkdir()
    (tmp_path / "alone.toml").write_text(ALONE)
    (tmp_path / "forever.toml").write_text(ALONE.replace("duration_s = 0.5", "duration_s = 1e308"))
    (tmp_path / "afile").write_text("x")
    (tmp_path / "adir").mkdir()
    (tmp_path / "pkgdir.py").mkdir()
    monkeypatch.chdir(tmp_path)
    yield tmp_path
    sys.modules.pop("c7pols", None)  # the next test imports its own copy (fresh call counter)


def _run(args, capsys):
    code = cli_main(args)
    out = capsys.readouterr()
    return code, out.out, out.err


# (arguments, what the one error line must name)
BAD_INPUTS = [
    # plugged-in followers that cannot be policies
    (["run", "case1", "--follower", "V2=c7pols:NeedsArgs"], ["--follower V2=c7pols:NeedsArgs", "constructor arguments"]),
    (["run", "case1", "--follower", "V2=os:getcwd"], ["--follower V2=os:getcwd", "policy(observation)"]),
    (["run", "case1", "--follower", "V2=c7pols:two"], ["--follower V2=c7pols:two", "policy(observation)"]),
    (["run", "case1", "--follower", "V2=c7pols:not_callable"], ["--follower V2=c7pols:not_callable", "not callable"]),
    (["run", "case1", "--follower", "V2=./c7badimport.py:ok"], ["c7badimport.py", "failed to import", "c7_no_such_module_anywhere"]),
    (["run", "case1", "--follower", "V2=:ok"], ["--follower V2=:ok", "MODULE:CALLABLE"]),
    (["run", "case1", "--follower", "V2=c7pols:"], ["--follower V2=c7pols:", "MODULE:CALLABLE"]),
    (["run", "case1", "--follower", "V2=c7_no_such_module:ok"], ["c7_no_such_module", "no such module"]),
    (["run", "case1", "--follower", "V2=c7pols:nope"], ["c7pols", "'nope'"]),
    (["run", "case1", "--follower", "V2=./missing.py:ok"], ["missing.py", "does not exist"]),
    (["run", "case1", "--follower", "V2=./adir:ok"], ["./adir", "ending in .py", "dotted module name"]),
    (["run", "case1", "--follower", "V2=./pkgdir.py:ok"], ["pkgdir.py", "folder"]),
    (["run", "case1", "--follower", "V2=rllib:afile"], ["afile", "stackelberg_policy.json"]),
    (["run", "case1", "--follower", "V2=c7pols:ok", "--follower", "V2=c7pols:ok"], ["--follower V2", "twice"]),
    (["run", "case1", "--follower", "V9=c7pols:ok"], ["--follower V9", "V1", "V2"]),
    (["run", "case1", "--follower", "HV=c7pols:ok"], ["--follower HV", "followers are"]),
    (["run", "case1", "--follower", "=c7pols:ok"], ["--follower", "vehicle name"]),
    (["run", "case1", "--follower", "V2"], ["--follower", "NAME=VALUE"]),
    # saved models that are not models
    (["run", "case1", "--follower", "V2=notzip.zip"], ["notzip.zip", "not a zip"]),
    (["run", "case1", "--follower", "V2=empty.zip"], ["empty.zip", "'data'"]),
    (["run", "case1", "--follower", "V2=nodata.zip"], ["nodata.zip", "'data'"]),
    (["run", "case1", "--follower", "V2=baddata.zip"], ["baddata.zip", "JSON"]),
    (["run", "case1", "--follower", "V2=folder.zip"], ["folder.zip", "folder"]),
    (["run", "case1", "--follower", "V2=missing.zip"], ["missing.zip", "does not exist"]),
    (["run", "case1", "--follower", "V2=rllib:nometa"], ["nometa", "stackelberg_policy.json"]),
    (["run", "case1", "--follower", "V2=rllib:noid"], ["stackelberg_policy.json", "policy_id"]),
    (["run", "case1", "--follower", "V2=rllib:badjson"], ["badjson", "stackelberg_policy.json", "JSON"]),
    (["run", "case1", "--follower", "V2=rllib:"], ["rllib:CHECKPOINT_DIR"]),
    (["run", "case1", "--follower", "V2=rllib:nometa@reckless"], ["reckless", "style"]),
    # host options
    (["run", "case1", "--k", "3"], ["--k", "level-k"]),
    (["run", "case1", "--host-model", "level-k", "--k", "0"], ["--k", "[1, 100]"]),
    (["run", "case1", "--host-model", "level-k", "--k", "100000"], ["--k", "[1, 100]"]),
    (["run", "case1", "--host-model", "bogus"], ["host_model", "stackelberg"]),
    (["run", "case1", "--follower-model", "bogus"], ["follower_model", "style"]),
    (["run", "case1", "--host-model", "mobil", "--k", "2"], ["--k", "level-k"]),
    (["run", "case1", "--host-model", "nash", "--infer-styles"], ["infer_styles", "stackelberg"]),
    # plugged-in host and follower models (module:factory, ./file.py:factory)
    (["run", "case1", "--host-model", "./c7pols.py:ok"], ["--host-model ./c7pols.py:ok", "factory failed"]),
    (["run", "case1", "--host-model", "c7pols:not_callable"], ["--host-model c7pols:not_callable", "not callable"]),
    (["run", "case1", "--host-model", "c7pols:nope"], ["--host-model c7pols:nope", "'nope'"]),
    (["run", "case1", "--host-model", "c7_no_such_module:make"], ["--host-model c7_no_such_module:make", "no such module"]),
    (["run", "case1", "--host-model", "./c7badimport.py:make"], ["--host-model", "failed to import", "c7_no_such_module_anywhere"]),
    (["run", "case1", "--host-model", "c7pols:"], ["--host-model c7pols:", "MODULE:CALLABLE"]),
    (["run", "case1", "--follower-model", "./missing.py:make"], ["--follower-model ./missing.py:make", "does not exist"]),
    (["run", "case1", "--follower-model", "c7pols:ok"], ["--follower-model c7pols:ok", "not a follower model", "act(world, index, command)"]),
    (["run", "case1", "--follower-model", "c7pols:NeedsArgs"], ["--follower-model c7pols:NeedsArgs", "not a follower model"]),
    # --set, --duration, --observation
    (["run", "case1", "--set", "game.nope=1"], ["--set game.nope=1", "game keys are", "game.cost.l_v"]),
    (["run", "case1", "--set", "mpc.n_c=abc"], ["--set mpc.n_c=abc", "int"]),
    (["run", "case1", "--set", "mpc.n_c=0"], ["--set mpc.n_c=0", "[1, 1000]"]),
    (["run", "case1", "--set", "mpc.n_c=40"], ["--set", "n_c", "n_p"]),
    (["run", "case1", "--set", "game.cost.l_v=nan"], ["--set game.cost.l_v=nan", "finite"]),
    (["run", "case1", "--set", "speed=3"], ["--set speed=3", "game.<field>", "mpc.<field>"]),
    (["run", "case1", "--set", "mpc.n_c"], ["--set", "NAME=VALUE"]),
    (["run", "case1", "--set", "=4"], ["--set", "the key name"]),
    (["run", "case1", "--set", "mpc.n_c=10", "--set", "mpc.n_c=12"], ["--set mpc.n_c", "twice", "each key once"]),
    (["run", "case1", "--set", "mpc.dt=0.05"], ["--set mpc.dt=0.05", "0.1 s"]),
    (["run", "case1", "--duration", "0"], ["--duration", "[0.1, 3600]"]),
    (["run", "case1", "--duration", "nan"], ["--duration", "[0.1, 3600]"]),
    (["run", "case1", "--duration", "1e9"], ["--duration", "[0.1, 3600]"]),
    (["run", "case1", "--duration", "abc"], ["argument --duration", "abc"]),
    (["run", "case1", "--observation", "grid"], ["--observation grid", "kinematics", "occupancy_grid"]),
    (["run", "case1", "--observation", "{bad"], ["--observation {bad", "JSON"]),
    (["run", "case1", "--observation", '{"type": "occupancy_grid", "cellz": 3}'], ["--observation", "cellz", "cells"]),
    # figure formats, bench
    (["reproduce", "--format", "jpg", "--out", "r"], ["--format", "png", "pdf", "svg"]),
    (["bench", "--quick", "--repeats", "0"], ["--repeats", ">= 1"]),
    (["bench", "--n-c", "31"], ["--n-c", "[1, 30]"]),
    # scenarios and styles
    (["run", "case9"], ["case9", "case1"]),
    (["run", "missing.toml"], ["missing.toml", "does not exist"]),
    (["run", "folder.toml"], ["folder.toml", "folder"]),
    (["run", "latin1.toml"], ["latin1.toml", "UTF-8", "line 2"]),
    (["run", "syntax.toml"], ["syntax.toml", "line 2"]),
    (["run", "forever.toml"], ["forever.toml", "duration_s", "3600"]),
    (["run", "case1", "--style", "V2=reckless"], ["reckless", "aggressive"]),
    (["run", "case1", "--style", "V2=normal", "--style", "V2=aggressive"], ["--style V2", "twice"]),
    (["run", "case1", "--style", "V9=normal"], ["V9", "HV"]),
    (["run", "case1", "--style", "=normal"], ["--style", "vehicle name"]),
    (["run", "case1", "--style", "V2"], ["--style", "NAME=VALUE"]),
    # numbers
    (["run", "case1", "--seed", "-1"], ["--seed", ">= 0"]),
    (["run", "case1", "--seed", "abc"], ["--seed", "abc"]),
    (["run", "case1", "--print-every", "0"], ["--print-every", "> 0"]),
    (["run", "case1", "--print-every", "-2"], ["--print-every", "> 0"]),
    (["run", "case1", "--print-every", "nan"], ["--print-every", "finite"]),
    (["run", "case1", "--print-every", "inf"], ["--print-every", "finite"]),
    (["run", "case1", "--video", "v.gif", "--video-every", "100000"], ["--video-every", "[1, 100]", "150 cycles"]),
    (["run", "case1", "--video", "v.gif", "--video-every", "0"], ["--video-every", "[1, 100]"]),
    (["run", "case1", "--video", "v.gif", "--video-every", "-3"], ["--video-every", "[1, 100]"]),
    (["reproduce", "--workers", "0", "--out", "r"], ["--workers", ">= 1"]),
    # output paths
    (["run", "case1", "--video", "/proc/c7.gif"], ["--video /proc/c7.gif", "cannot write"]),
    (["run", "case1", "--video", "v.avi"], ["v.avi", ".gif"]),
    (["run", "case1", "--video", ""], ["--video", "empty"]),
    (["run", "case1", "--video", "adir"], ["adir", "suffix"]),
    (["run", "case1", "--video", "afile/v.gif"], ["--video afile/v.gif", "afile is a file"]),
    (["run", "case1", "--json", ""], ["--json", "empty"]),
    (["run", "case1", "--json", "adir"], ["--json adir", "folder"]),
    (["run", "case1", "--json", "afile/run.json"], ["--json afile/run.json", "afile is a file"]),
    (["run", "case1", "--json", "afile/deeper/run.json"], ["--json afile/deeper/run.json", "afile is a file"]),
    (["run", "case1", "--json", "/proc/c7/run.json"], ["--json /proc/c7/run.json"]),
    (["run", "case1", "--trajectory"], ["--trajectory", "--json"]),
    (["reproduce", "--out", ""], ["--out", "empty"]),
    (["reproduce", "--out", "afile"], ["--out afile", "is a file"]),
    (["reproduce", "--out", "afile/sub"], ["--out afile/sub", "afile is a file"]),
    (["bench", "--json", ""], ["--json", "empty"]),
    (["bench", "--json", "afile/b.json"], ["--json afile/b.json", "afile is a file"]),
    # roads (issue 26)
    (["run", "case1", "--road", "curvature=x"], ["--road", "curvature=0.002"]),
    (["run", "case1", "--road", "curvature=0.5"], ["--road", "curvature must lie in"]),
    (["run", "case1", "--road", "{\"bend\": 1}"], ["--road", "unknown keys ['bend']"]),
    (["run", "case1", "--road", "{\"lanes\": [{\"lane\": 2, \"end\": -5}]}"], ["lane 2", "does not exist"]),
    # the command line itself
    (["run"], ["scenario"]),
    (["nosuchcommand"], ["nosuchcommand"]),
    (["run", "case1", "--no-such-option"], ["--no-such-option"]),
]


@pytest.mark.parametrize("args, named", BAD_INPUTS, ids=[" ".join(a)[:60] for a, _ in BAD_INPUTS])
def test_bad_input_is_one_error_line_and_exit_2(args, named, scratch, capsys, monkeypatch):
    started = []
    monkeypatch.setattr(cli, "_play", lambda *a, **k: started.append(1), raising=False)  # nothing may run
    monkeypatch.setattr(cli, "reproduce", lambda *a, **k: started.append(1))
    code, _, err = _run(args, capsys)
    lines = err.strip().splitlines()
    assert code == 2, (args, err)
    assert len(lines) == 1 and lines[0].startswith("error: "), (args, err)
    assert "Traceback" not in err
    for word in named:
        assert word in lines[0], (args, word, lines[0])
    assert not started, args
    assert not (scratch / "v.gif").exists() and not (scratch / "r").exists()


def test_ctrl_c_is_one_line_and_exit_130(scratch, capsys, monkeypatch):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "_play", interrupted, raising=False)
    code, _, err = _run(["run", "case1"], capsys)
    assert code == 130 and err.strip().splitlines() == ["error: interrupted (Ctrl-C)"]


def test_bad_kernels_variable_names_it_and_the_allowed_values(monkeypatch, capsys):
    monkeypatch.setenv("STACKELBERG_KERNELS", "bogus")
    code, _, err = _run(["run", "case1"], capsys)
    assert code == 2 and "Traceback" not in err
    assert err.strip().splitlines() == ["error: STACKELBERG_KERNELS must be one of auto, numba, numpy; got 'bogus'"]


@pytest.mark.parametrize("policy, cycle", [("boom", 0), ("late", 2)])
def test_a_failing_policy_is_one_line_exit_1_and_the_run_up_to_there(policy, cycle, scratch, capsys):
    out_json = scratch / "run.json"
    code, out, err = _run(["run", "case1", "--follower", f"V2=c7pols:{policy}", "--json", str(out_json)], capsys)
    assert code == 1 and "Traceback" not in err
    first = err.strip().splitlines()[0]
    assert first.startswith(f"error: the policy of V2 (c7pols:{policy}) failed at cycle {cycle} (t = {0.1 * cycle:.2f} s): ")
    assert ("ZeroDivisionError: boom at the first call" if policy == "boom" else "RuntimeError: late failure") in first
    run = loads_strict(out_json.read_text())
    assert run["stopped"]["reason"] == "policy_failed" and run["stopped"]["vehicle"] == "V2"
    assert run["stopped"]["cycle"] == cycle == run["cycles_completed"] == len(run["trajectory"]["steps"])
    assert run["stopped"]["exception"] == ("ZeroDivisionError" if policy == "boom" else "RuntimeError")
    if cycle:  # the outcome of the cycles played, read from their record
        assert run["duration_s"] == pytest.approx(0.1 * cycle)
        assert [s["t"] for s in run["trajectory"]["steps"]] == pytest.approx([0.0, 0.1])


def test_a_failing_policy_leaves_the_video_up_to_there(scratch, capsys):
    code, out, err = _run(["run", "case1", "--follower", "V2=c7pols:late", "--video", "part.gif"], capsys)
    assert code == 1 and "Traceback" not in err and len(err.strip().splitlines()) == 1
    from PIL import Image

    with Image.open(scratch / "part.gif") as gif:
        assert gif.n_frames == 2  # the frames of cycles 0 and 1, rendered after the host's decision
    assert "wrote part.gif (2 frames, up to cycle 2)" in out


def test_a_policy_returning_nan_is_a_policy_failure(scratch, capsys):
    code, _, err = _run(["run", "case1", "--follower", "V2=c7pols:gives_nan", "--no-anticipate"], capsys)
    assert code == 1 and "Traceback" not in err
    assert err.strip().splitlines() == ["error: the policy of V2 (c7pols:gives_nan) failed at cycle 0 (t = 0.00 s): ValueError: returned [nan]: an action must be finite"]


def test_run_json_is_strict_with_null_where_nothing_was_measured(scratch, capsys):
    out_json = scratch / "alone.json"
    code, _, err = _run(["run", "alone.toml", "--json", str(out_json), "--trajectory"], capsys)
    assert code == 0, err
    run = loads_strict(out_json.read_text())  # refuses NaN
    assert run["min_gap_m"] is None  # no vehicle ever shared the host's lane
    assert run["produced_by"].endswith("stackelberg-sim run alone.toml")
    assert len(run["trajectory"]["steps"]) == 5


def test_an_existing_output_file_is_kept_when_checked(scratch, capsys, monkeypatch):
    """The write check of --json opens an existing file for appending: its content stays until the run writes it."""
    monkeypatch.setattr(cli, "_play", lambda *a, **k: (_ for _ in ()).throw(ValueError("stop here")), raising=False)
    (scratch / "old.json").write_text("old")
    code, _, err = _run(["run", "case1", "--json", "old.json"], capsys)
    assert code == 2 and "stop here" in err
    assert (scratch / "old.json").read_text() == "old"
    assert not (scratch / "new.json").exists()
    code, _, _ = _run(["run", "case1", "--json", "new.json"], capsys)
    assert code == 2 and not (scratch / "new.json").exists()  # the probe file is removed again


def _process(args, cwd, **env):
    full = {**os.environ, **env, "PYTHONPATH": str(Path(cli.__file__).resolve().parents[1])}
    script = Path(sys.executable).with_name("stackelberg-sim")  # the installed command, as a user runs it
    command = [str(script)] if script.exists() else [sys.executable, "-m", "stackelberg_env.cli"]
    return subprocess.run([*command, *args], cwd=cwd, env=full, capture_output=True, text=True, timeout=300)


def test_no_traceback_reaches_the_process(scratch):
    bad = _process(["run", "case1", "--follower", "V2=os:getcwd"], scratch)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
    assert bad.stderr.startswith("error: --follower V2=os:getcwd") and len(bad.stderr.strip().splitlines()) == 1
    env = _process(["run", "case1"], scratch, STACKELBERG_KERNELS="bogus")
    assert env.returncode == 2 and env.stderr.strip() == "error: STACKELBERG_KERNELS must be one of auto, numba, numpy; got 'bogus'"
    failing = _process(["run", "case1", "--follower", "V2=c7pols:boom"], scratch)
    assert failing.returncode == 1 and "Traceback" not in failing.stderr
    assert failing.stderr.strip().splitlines() == ["error: the policy of V2 (c7pols:boom) failed at cycle 0 (t = 0.00 s): ZeroDivisionError: boom at the first call"]
