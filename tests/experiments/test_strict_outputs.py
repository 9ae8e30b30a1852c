"""Every JSON the experiments layer writes is strict JSON (``loads_strict``) and says what produced it."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from stackelberg_env.experiments import compare as cmp
from stackelberg_env.experiments import reproduce as rep
from stackelberg_env.experiments.compare import COLUMNS, Scene, run_compare
from stackelberg_env.experiments.sweep_spec import parse_spec
from stackelberg_env.experiments.sweep_store import open_dir
from stackelberg_env.strict_json import loads_strict

ROOT = Path(__file__).resolve().parents[2]
# V2 in the host's lane 2 m behind it: both points are invalid (bumpers overlap), no episode runs
INVALID_ONLY = {"base": "case1", "duration_s": 1.0, "grid": {"V2.x": [-2.0, -2.5], "V2.lane": [2]}}


def fake_compare_row(run):
    """A finished compare row without running an episode (the layer's files are under test, not the models)."""
    row = {k: None for k in COLUMNS}
    row.update(host_model=run["host_model"], follower_model=run["follower_model"], scene=run["scene"].name, seed=run["scene"].seed)
    row.update(status="ok", steps=10, n_lane_changes=0, lane_changes="", final_lane=2, faster_lane_at_start=False, faster_changes=0,
               n_settled_changes=0, host_collision=False, collision=False, off_road=False, min_gap_m=5.0,
               min_ttc_s=999.0, host_mean_speed=20.0, host_cost=1.0, followers_cost=2.0, outcome="none")
    return row


def test_reproduce_summary_is_strict_and_says_who_wrote_it(tmp_path, monkeypatch):
    from stackelberg_env.rollout import episode, metrics

    # a run that never closed on anyone: TTC inf, no gap measured (nan); these must be null, not Infinity/NaN
    monkeypatch.setattr(episode, "run_episode", lambda case, styles: None)
    monkeypatch.setattr(metrics, "summarize", lambda tr, case, styles: {"case": case, "styles": styles, "min_ttc_s": float("inf"), "min_gap_m": float("nan")})
    monkeypatch.setattr(rep, "_render", lambda task: (task[0], task[1], [tmp_path / f"{task[0]}_{task[1]}.png"]))
    rep.reproduce(tmp_path, quiet=True, workers=1)
    data = loads_strict((tmp_path / "summary.json").read_text())
    assert data["produced_by"].endswith("stackelberg-sim reproduce")
    assert data["runs"][0]["min_ttc_s"] is None and data["runs"][0]["min_gap_m"] is None
    assert len(data["runs"]) == len(rep.REPRODUCTION_RUNS)


def test_sweep_spec_json_is_strict_and_says_who_wrote_it(tmp_path):
    spec = parse_spec(INVALID_ONLY)
    results, timings, _ = open_dir(spec, tmp_path)
    results.close()
    timings.close()
    meta = loads_strict((tmp_path / "spec.json").read_text())
    assert meta["produced_by"].endswith("stackelberg-sim sweep") and meta["fingerprint"] == spec.fingerprint()
    assert meta["n_points"] == 2


def test_compare_spec_json_is_strict(tmp_path, monkeypatch):
    monkeypatch.setattr(cmp, "run_compare_point", fake_compare_row)
    run_compare(["stackelberg"], "style", [Scene("random[seed=0]", None, (), 0)], tmp_path, workers=1, progress=False, figure=False)
    meta = loads_strict((tmp_path / "spec.json").read_text())
    assert meta["produced_by"].endswith("stackelberg-sim compare") and meta["host_models"] == ["stackelberg"]


def test_benchmark_json_is_strict(tmp_path, monkeypatch):
    import stackelberg_env.experiments.bench as bench

    monkeypatch.setattr(bench, "run_benchmark", lambda cfg, repeats: {"plan_ms_median": float("nan"), "cost_ratio_worst": float("inf")})
    monkeypatch.setattr(bench, "print_planner_table", lambda result: None)
    assert bench.main(["--planner-only", "--json", str(tmp_path / "b.json")]) == 0
    data = loads_strict((tmp_path / "b.json").read_text())
    assert data["plan_ms_median"] is None and data["cost_ratio_worst"] is None and "bench" in data["produced_by"]


def _json_dump_calls(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    return [
        f"{path.relative_to(ROOT)}:{node.lineno}"
        for node in ast.walk(tree)
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr in ("dump", "dumps")
        and isinstance(node.func.value, ast.Name) and node.func.value.id == "json"
    ]


WRITERS = sorted(ROOT.glob("examples/**/*.py")) + sorted(ROOT.glob("stackelberg_env/experiments/*.py")) + [
    ROOT / "planners" / "benchmark.py", ROOT / "stackelberg_env" / "viz" / "figures.py",
]


@pytest.mark.parametrize("path", WRITERS, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_plain_json_writer_is_left(path):
    """json.dump(s) writes NaN / Infinity; every JSON writer goes through strict_json instead."""
    assert _json_dump_calls(path) == []


@pytest.mark.parametrize("name", ["bench_reproduce.py", "calibration_map.py", "inference_study.py", "train_follower.py", "train_followers_rllib.py", "sweeps/bench_overhead.py"])
def test_examples_that_write_json_use_the_strict_writer(name):
    assert "write_json(" in (ROOT / "examples" / name).read_text()
