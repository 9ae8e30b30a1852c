"""stackelberg-sim compare: scenes, rows, the differs-from-Stackelberg mark, the summary, files, resume, CLI."""

import csv

import pytest

from stackelberg_env.cli import main
from stackelberg_env.experiments import compare as cmp
from stackelberg_env.experiments.compare import COLUMNS, SUMMARY_COLUMNS, Scene, mark_differences, parse_scenes, run_compare, summarize
from stackelberg_env.experiments.reproduce import REPRODUCTION_RUNS
from stackelberg_env.rollout.episode import run_episode
from stackelberg_env.rollout.metrics import summarize as summarize_run


def test_scene_lists():
    scenes = parse_scenes("cases,random:3")
    assert len(scenes) == len(REPRODUCTION_RUNS) + 3
    assert scenes[0] == Scene("case1[V2=aggressive]", "case1", (("V2", "aggressive"),), 0)
    assert scenes[7].name == "case3[V2=aggressive+V4=normal]"
    assert [s.seed for s in scenes[-3:]] == [0, 1, 2] and scenes[-1].name == "random[seed=2]"
    assert len(parse_scenes("random:2,random:2")) == 2
    for bad in ("", "random:0", "random:x", "highway"):
        with pytest.raises(ValueError, match="--scenes"):
            parse_scenes(bad)
    with pytest.raises(ValueError, match="--host-models: 'psychic' is not one of"):
        cmp.compare_runs("stackelberg,psychic", "style", "cases")
    with pytest.raises(ValueError, match="--follower-model"):
        cmp.compare_runs("stackelberg", "telepathic", "cases")


SCENES = [Scene("case1[V2=aggressive]", "case1", (("V2", "aggressive"),), 0), Scene("case1[V2=normal]", "case1", (("V2", "normal"),), 0)]


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("compare")
    summary = run_compare(["stackelberg", "mobil"], "style", SCENES, out, workers=1, progress=False)
    with open(out / "compare.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    return out, summary, rows


@pytest.mark.slow
def test_stackelberg_rows_equal_the_reproduction(tiny):
    _, _, rows = tiny
    for scene, row in zip(SCENES, rows[:2]):
        assert (row["host_model"], row["follower_model"], row["scene"], row["status"]) == ("stackelberg", "style", scene.name, "ok")
        tr = run_episode(scene.case, dict(scene.styles))
        ref = summarize_run(tr, scene.case, dict(scene.styles))
        assert float(row["host_mean_speed"]) == pytest.approx(float(tr.v[:, 0].mean()), abs=1e-6)
        assert float(row["host_cost"]) == pytest.approx(-float(tr.rewards[:, 0].sum()), abs=1e-5)
        assert row["lane_changes"] == ";".join(f"{c['from_lane']}->{c['to_lane']}" for c in ref["lane_changes"])
        assert int(row["final_lane"]) == ref["final_lane"] and row["collision"] == "false" and not ref["collision"]
        assert float(row["min_gap_m"]) == pytest.approx(ref["min_gap_m"], abs=1e-3)
        assert float(row["min_ttc_s"]) == pytest.approx(ref["min_ttc_s"], abs=1e-3)
        assert int(row["steps"]) == 150  # Case 1 lasts 15 s at dt = 0.1 s
    # Section VI: aggressive V2 keeps the host in lane 2; normal V2 lets it into lane 1
    assert rows[0]["outcome"] == "none" and rows[1]["outcome"] == "2->1"
    # Case 1 by hand: lane 2 is bounded by V1 (15 m/s, 50 m ahead = ahead_range), lane 1 is free (20 m/s):
    # a faster lane exists at t = 0 and the 2->1 change goes into it
    assert [r["faster_lane_at_start"] for r in rows[:2]] == ["true", "true"]
    assert [r["faster_changes"] for r in rows[:2]] == ["0", "1"]
    assert rows[0]["change_time_s"] == "" and float(rows[1]["change_time_s"]) > 0


@pytest.mark.slow
def test_files_and_columns(tiny):
    out, summary, rows = tiny
    with open(out / "compare.csv", newline="") as fh:
        assert next(csv.reader(fh)) == list(COLUMNS)
    assert [(r["host_model"], r["scene"]) for r in rows] == [(h, s.name) for h in ("stackelberg", "mobil") for s in SCENES]
    assert all(r["differs_from_stackelberg"] in ("true", "false") for r in rows)
    assert [r["differs_from_stackelberg"] for r in rows[:2]] == ["false", "false"]
    for r in rows[2:]:  # the mobil rows: marked exactly where their outcome is not the Stackelberg one
        ref = next(s for s in rows[:2] if s["scene"] == r["scene"])
        assert r["differs_from_stackelberg"] == ("true" if r["outcome"] != ref["outcome"] else "false")
    with open(out / "summary.csv", newline="") as fh:
        assert next(csv.reader(fh)) == list(SUMMARY_COLUMNS)
    assert [(s["host_model"], s["runs"], s["errors"]) for s in summary] == [("stackelberg", 2, 0), ("mobil", 2, 0)]
    assert summary[0]["faster_change_rate"] == 0.5 and summary[0]["differs_from_stackelberg"] == 0
    assert (out / "summary.md").read_text().startswith("| host | followers |")
    assert (out / "compare.png").stat().st_size > 10_000


@pytest.mark.slow
def test_a_rerun_resumes_without_recomputing(tiny, monkeypatch):
    out, summary, _ = tiny
    before = (out / "compare.csv").read_bytes()

    def boom(run):
        raise AssertionError("nothing should be recomputed")

    monkeypatch.setattr(cmp, "run_compare_point", boom)
    again = run_compare(["stackelberg", "mobil"], "style", SCENES, out, workers=1, progress=False, figure=False)
    assert again == summary and (out / "compare.csv").read_bytes() == before
    with pytest.raises(ValueError, match="holds a different comparison: host models stackelberg,mobil != stackelberg"):
        run_compare(["stackelberg"], "style", SCENES, out, workers=1, progress=False, figure=False)


def _row(host, scene, outcome, follower="style", status="ok", **kw):
    base = {k: None for k in COLUMNS}
    base.update(host_model=host, follower_model=follower, scene=scene, outcome=outcome, status=status)
    base.update(kw)
    return base


def test_differs_from_stackelberg_on_hand_made_rows():
    rows = [
        _row("stackelberg", "A", "2->1"),
        _row("nash", "A", "none"),
        _row("mobil", "A", "2->1"),
        _row("mobil", "A", "2->1;collision", follower="idm"),  # no Stackelberg row with idm followers
        _row("stackelberg", "B", None, status="error: boom"),
        _row("nash", "B", "none"),
        _row("stackelberg", "C", "2->1;1->2"),
        _row("level-k", "C", "2->1"),
    ]
    marked = mark_differences(rows)
    assert [r["differs_from_stackelberg"] for r in marked] == [False, True, False, None, None, None, False, True]
    assert rows[1]["differs_from_stackelberg"] is None  # the input is not modified


def test_summary_on_hand_made_rows():
    common = dict(host_collision=False, collision=False, host_cost=10.0, followers_cost=4.0, differs_from_stackelberg=False)
    rows = [
        _row("nash", "A", "2->1", faster_changes=1, faster_lane_at_start=True, n_settled_changes=1, change_time_s=2.0, min_ttc_s=1.0, **common),
        _row("nash", "B", "none", faster_changes=0, faster_lane_at_start=False, n_settled_changes=0, change_time_s=None, min_ttc_s=5.0, **common),
        _row("nash", "C", "2->1;1->2", faster_changes=2, faster_lane_at_start=True, n_settled_changes=2, change_time_s=3.0, min_ttc_s=999.0,
             **{**common, "host_collision": True, "collision": True, "host_cost": 40.0, "differs_from_stackelberg": True}),
        _row("nash", "D", None, status="error: x"),
    ]
    (s,) = summarize(rows)
    assert (s["runs"], s["errors"], s["host_collisions"], s["collisions"]) == (4, 1, 1, 1)
    assert s["faster_change_rate"] == pytest.approx(2 / 3) and s["faster_change_rate_when_available"] == 1.0
    assert s["change_time_mean_s"] == pytest.approx((2.0 + 2 * 3.0) / 3)  # mean over the three settled changes
    assert (s["min_ttc_min_s"], s["min_ttc_median_s"], s["ttc_below_3s_rate"]) == (1.0, 5.0, pytest.approx(1 / 3))
    assert s["host_cost_mean"] == 20.0 and s["followers_cost_mean"] == 4.0 and s["host_speed_mean"] is None
    assert (s["differs_from_stackelberg"], s["differs_rate"]) == (1, pytest.approx(1 / 3))


def test_cli_errors_are_one_line(tmp_path, capsys):
    assert main(["compare", "--host-models", "psychic", "--out", str(tmp_path / "o")]) == 2
    assert "not one of" in capsys.readouterr().err
    assert main(["compare", "--scenes", "random:x", "--out", str(tmp_path / "o")]) == 2
    (tmp_path / "f").write_text("")
    assert main(["compare", "--scenes", "random:1", "--out", str(tmp_path / "f")]) == 2
    assert "is a file" in capsys.readouterr().err


USER_HOST = '''
from stackelberg_env.agents.host import make_host


def make(game, mpc, response_model=None, **options):
    return make_host("stackelberg", game, mpc, response_model=response_model, **options)
'''


@pytest.mark.slow
def test_user_models_from_files_run_in_worker_processes(tmp_path, monkeypatch):
    """A ./file.py:factory host (the built-in leader under another name) gives the built-in's rows,
    also in forkserver workers that must load the file again; the name is the file's absolute path."""
    (tmp_path / "myhost.py").write_text(USER_HOST)
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "out"
    run_compare(["stackelberg", "./myhost.py:make"], "style", SCENES, out, workers=2, progress=False)
    with open(out / "compare.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    spec = f"{tmp_path / 'myhost.py'}:make"
    assert [r["host_model"] for r in rows] == ["stackelberg", "stackelberg", spec, spec]
    assert all(r["status"] == "ok" for r in rows)
    for own, mine in zip(rows[:2], rows[2:]):
        assert {k: v for k, v in own.items() if k != "host_model"} == {k: v for k, v in mine.items() if k != "host_model"}


def test_a_bad_user_model_fails_before_any_run(tmp_path):
    (tmp_path / "broken.py").write_text("def make(game, mpc, response_model=None):\n    return 42\n")
    with pytest.raises(ValueError, match="--host-model .*broken.py:make: factory.*returned a int"):
        cmp.compare_runs(f"stackelberg,{tmp_path / 'broken.py'}:make", "style", "cases")
    with pytest.raises(ValueError, match="--follower-model"):
        cmp.compare_runs("stackelberg", f"{tmp_path / 'missing.py'}:make", "cases")


def test_follower_lane_changes_reach_every_episode_and_the_fingerprint(monkeypatch):
    runs = cmp.compare_runs("stackelberg,nash", "style", SCENES, follower_lane_changes=True)
    assert all(r["follower_lane_changes"] is True for r in runs)
    assert cmp._what(runs, 2)["follower_lane_changes"] is True
    assert "follower_lane_changes" not in cmp._what(cmp.compare_runs("stackelberg", "style", SCENES), 2)  # old folders resume
    seen = []
    monkeypatch.setattr("stackelberg_env.rollout.episode.run_episode", lambda *a, **kw: seen.append(kw["follower_lane_changes"]) or (_ for _ in ()).throw(RuntimeError("stop")))
    row = cmp.run_compare_point(runs[0])
    assert seen == [True] and row["status"].startswith("error: RuntimeError")
    with pytest.raises(ValueError, match="follower_lane_changes must be True or False"):
        cmp.compare_runs("stackelberg", "style", SCENES, follower_lane_changes="yes")
