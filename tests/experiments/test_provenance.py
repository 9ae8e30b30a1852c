"""Every JSON output carries a "provenance" object: versions, git commit, kernel backend, configs, scenario, seeds."""

from __future__ import annotations

import dataclasses
import subprocess

import pytest

from planners.mpc import MPCConfig
from planners.params import GameConfig
from stackelberg_env import provenance as prov_mod
from stackelberg_env.experiments import reproduce as rep
from stackelberg_env.experiments.sweep_spec import parse_spec
from stackelberg_env.experiments.sweep_store import open_dir
from stackelberg_env.provenance import provenance
from stackelberg_env.scenarios import random_scenario
from stackelberg_env.strict_json import dumps, loads_strict, write_json

KEYS = {"package", "python", "platform", "executable", "libraries", "kernel_backend", "config", "scenario", "seeds"}


def check_provenance(p: dict) -> None:
    assert KEYS <= set(p)
    assert p["package"]["name"] == "stackelberg-highway" and p["package"]["version"]
    for lib in ("numpy", "cvxpy", "clarabel"):
        assert isinstance(p["libraries"][lib], str) and p["libraries"][lib][0].isdigit()
    assert p["kernel_backend"] in ("numba", "numpy")
    assert set(GameConfig.__dataclass_fields__) == set(p["config"]["game"])
    assert set(MPCConfig.__dataclass_fields__) == set(p["config"]["mpc"])


def test_provenance_fields_and_strict_json():
    game = dataclasses.replace(GameConfig(), target_gap_time=float("inf"), n_samples=9)
    p = loads_strict(dumps(provenance(game=game, scenario=random_scenario(3), seeds=[3])))
    check_provenance(p)
    assert p["config"]["game"]["n_samples"] == 9 and p["config"]["game"]["target_gap_time"] is None  # inf -> null
    assert p["scenario"]["name"] == "random_3" and len(p["scenario"]["vehicles"]) == 6 and p["seeds"] == [3]
    assert p["python"].count(".") == 2
    commit = subprocess.run(["git", "-C", str(prov_mod.__file__.rsplit("/", 1)[0]), "rev-parse", "HEAD"], capture_output=True, text=True)
    if commit.returncode == 0:  # this checkout is a git one: the commit must be the checkout's
        assert p["package"]["git_commit"] == commit.stdout.strip()


def test_provenance_without_git(monkeypatch):
    def no_git(*args, **kwargs):
        raise FileNotFoundError("git")

    monkeypatch.setattr(prov_mod.subprocess, "run", no_git)
    p = provenance()
    assert p["package"]["git_commit"] is None and p["package"]["git_dirty"] is None


def test_write_json_provenance_hook(tmp_path):
    path = write_json(tmp_path / "a.json", {"x": float("nan")}, producer="test", provenance={"seeds": 1})
    data = loads_strict(path.read_text())
    assert data == {"produced_by": data["produced_by"], "x": None, "provenance": {"seeds": 1}}
    with pytest.raises(ValueError, match="provenance"):
        write_json(tmp_path / "b.json", [1, 2], provenance={"seeds": 1})


def test_reproduce_summary_has_provenance(tmp_path, monkeypatch):
    from stackelberg_env.rollout import episode, metrics

    monkeypatch.setattr(episode, "run_episode", lambda case, styles: None)
    monkeypatch.setattr(metrics, "summarize", lambda tr, case, styles: {"case": case, "styles": styles})
    monkeypatch.setattr(rep, "_render", lambda task: (task[0], task[1], [tmp_path / f"{task[0]}_{task[1]}.png"]))
    rep.reproduce(tmp_path, quiet=True, workers=1)
    p = loads_strict((tmp_path / "summary.json").read_text())["provenance"]
    check_provenance(p)
    assert p["seeds"] == {"reset_seed": 0} and len(p["scenario"]["runs"]) == len(rep.REPRODUCTION_RUNS)
    assert p["kernel_backend"] in ("numpy", "numba")


def test_sweep_spec_json_has_provenance(tmp_path):
    spec = parse_spec({"base": "case1", "duration_s": 1.0, "grid": {"V2.x": [-2.0, -2.5], "V2.lane": [2]}})
    results, timings, _ = open_dir(spec, tmp_path)
    results.close()
    timings.close()
    p = loads_strict((tmp_path / "spec.json").read_text())["provenance"]
    check_provenance(p)
    assert p["scenario"] == loads_strict(dumps(spec.normalized()))
    # a second open of the same folder (resume) still matches the fingerprint
    results, timings, _ = open_dir(spec, tmp_path)
    results.close()
    timings.close()


def test_bench_json_has_provenance(tmp_path, monkeypatch):
    import stackelberg_env.experiments.bench as bench

    monkeypatch.setattr(bench, "run_benchmark", lambda cfg, repeats: {"plan_ms_median": 1.0})
    monkeypatch.setattr(bench, "print_planner_table", lambda result: None)
    assert bench.main(["--planner-only", "--json", str(tmp_path / "b.json")]) == 0
    p = loads_strict((tmp_path / "b.json").read_text())["provenance"]
    check_provenance(p)
    assert p["config"]["mpc"]["n_p"] == 30 and p["config"]["mpc"]["n_c"] == 10
