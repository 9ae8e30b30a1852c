"""reproduce() writes the same files whether the figures are drawn here or on a pool of workers."""

import json

import pytest

from stackelberg_env.experiments import reproduce as reproduce_module
from stackelberg_env.experiments.reproduce import reproduce
from stackelberg_env.strict_json import loads_strict

# a shortened Section VI: two cases, one with two runs, so that the pool gets figure tasks of both
SHORT_RUNS = (
    ("case1", {"V2": "normal"}),
    ("case1", {"V2": "cautious"}),
    ("case3", {"V2": "normal", "V4": "normal"}),
)
EXPECTED_FIGURES = [
    "case1_paths.png", "case1_space_time.png", "case1_time_series.png", "case3_paths.png", "case3_space_time.png", "case3_time_series.png",
    "fig3_vehicle_field.png", "fig4_road_field.png", "fig5_combined_field.png", "fig6_styles.png",
]


def _without_timings(summary: dict) -> str:
    """summary.json's content without the wall-clock fields, key order kept."""
    runs = [{k: v for k, v in r.items() if k != "planner_ms_median"} for r in summary["runs"]]
    return json.dumps({"runs": runs, "figures": summary["figures"]}, indent=2)


@pytest.mark.slow
def test_one_and_two_workers_write_the_same_files(tmp_path, monkeypatch):
    monkeypatch.setattr(reproduce_module, "REPRODUCTION_RUNS", SHORT_RUNS)
    outputs = {}
    for workers in (1, 2, 3):  # no pool, a pool of one, a pool of two (out-of-order finishes)
        out = tmp_path / f"w{workers}"
        out.mkdir()
        summary = reproduce(out, quiet=True, workers=workers)
        assert summary["figures"] == EXPECTED_FIGURES
        written = loads_strict((out / "summary.json").read_text())
        assert written.pop("produced_by").endswith("stackelberg-sim reproduce") and written == summary
        assert sorted(p.name for p in out.glob("*.png")) == sorted(EXPECTED_FIGURES)
        outputs[workers] = (_without_timings(summary), {name: (out / name).read_bytes() for name in EXPECTED_FIGURES})
    assert [(r["case"], r["styles"]) for r in json.loads(outputs[1][0])["runs"]] == [(c, s) for c, s in SHORT_RUNS]
    for workers in (2, 3):
        assert outputs[workers][0] == outputs[1][0], workers
        for name in EXPECTED_FIGURES:
            assert outputs[workers][1][name] == outputs[1][1][name], (workers, name)


@pytest.mark.parametrize("workers", [0, -1, 1.5, True, "2"])
def test_workers_must_be_a_positive_integer(tmp_path, workers):
    with pytest.raises(ValueError, match="workers must be an integer >= 1"):
        reproduce(tmp_path, quiet=True, workers=workers)


def test_cli_rejects_a_bad_worker_count_in_one_line(tmp_path, capsys):
    from stackelberg_env.cli import main

    assert main(["reproduce", "--out", str(tmp_path / "out"), "--quiet", "--workers", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["error: --workers must be an integer >= 1 (processes), got 0"]


def test_the_cli_imports_light_so_the_pool_starts_first():
    """reproduce hands the pool its first task before the env stack is imported; that needs a light
    ``import stackelberg_env.cli`` (the package's names load on first use)."""
    import subprocess
    import sys

    code = "import sys, stackelberg_env.cli; print(sorted({'gymnasium', 'pettingzoo', 'matplotlib', 'planners.mpc'} & set(sys.modules)))"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"


def test_every_public_name_of_the_package_is_the_defining_modules_object():
    import importlib

    import stackelberg_env

    assert len(stackelberg_env.__all__) == 27  # 22 + EnvConfig, HostSpec, DecisionPlanner, vector_env, FollowerVectorEnv
    for name in stackelberg_env.__all__:
        assert getattr(stackelberg_env, name) is getattr(importlib.import_module(stackelberg_env._SOURCES[name]), name), name
    assert stackelberg_env.rollout.metrics.summarize is stackelberg_env.summarize  # subpackages as attributes, as before
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        stackelberg_env.nope


@pytest.mark.slow
def test_a_failing_episode_raises_its_error_with_the_pool_running(tmp_path, monkeypatch):
    from stackelberg_env.rollout import episode

    monkeypatch.setattr(reproduce_module, "REPRODUCTION_RUNS", SHORT_RUNS)
    real = episode.run_episode
    calls = []

    def third_fails(case, styles, *args, **kwargs):
        calls.append(case)
        if len(calls) == 3:
            raise RuntimeError("solver exploded")
        return real(case, styles, *args, **kwargs)

    monkeypatch.setattr(episode, "run_episode", third_fails)
    with pytest.raises(RuntimeError, match="solver exploded"):
        reproduce(tmp_path, quiet=True, workers=2)
    assert not (tmp_path / "summary.json").exists()
