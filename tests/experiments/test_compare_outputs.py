"""compare's outputs: a valid summary.md with a legend, paired.csv, summary.json with provenance, a figure without empty panels."""

from __future__ import annotations

import csv

import pytest

from stackelberg_env.cli import main
from stackelberg_env.experiments import compare as cmp
from stackelberg_env.experiments.compare import COLUMNS, Scene, compare_figure, mark_differences, run_compare, summarize
from stackelberg_env.experiments.paired import PAIRED_COLUMNS, paired_differences
from stackelberg_env.strict_json import loads_strict

SPEED = {("stackelberg", 0): 18.0, ("stackelberg", 1): 16.0, ("nash", 0): 19.0, ("nash", 1): 16.5}


def fake_row(run):
    """A finished row without an episode; nash is faster on scene 0 and collides nowhere."""
    host, seed = run["host_model"], run["scene"].seed
    row = {k: None for k in COLUMNS}
    row.update(host_model=host, follower_model=run["follower_model"], scene=run["scene"].name, seed=seed)
    row.update(status="ok", steps=10, n_lane_changes=1, lane_changes="2->1", final_lane=1, faster_lane_at_start=True, faster_changes=seed,
               n_settled_changes=1, change_time_s=4.0, host_collision=False, collision=False, off_road=False, min_gap_m=5.0,
               min_ttc_s=999.0, host_mean_speed=SPEED.get((host, seed), 15.0), host_cost=1.0 + seed, followers_cost=2.0,
               outcome="2->1" if host != "nash" or seed else "none")
    return row


SCENES = [Scene(f"random[seed={s}]", None, (), s) for s in (0, 1)]


@pytest.fixture
def folder(tmp_path, monkeypatch):
    monkeypatch.setattr(cmp, "run_compare_point", fake_row)
    run_compare(["stackelberg", "nash"], "style", SCENES, tmp_path, workers=1, progress=False, figure=False, n_boot=200, boot_seed=1, decisions=False)
    return tmp_path


def test_summary_md_is_a_valid_table_with_every_abbreviation_explained(folder):
    text = (folder / "summary.md").read_text()
    table = text.split("\n\n")[0].splitlines()
    cells = [line.count("|") for line in table]
    assert len(set(cells)) == 1, f"rows with different cell counts: {cells}"  # 'f|avail' added a column
    heads = [h.strip() for h in table[0].strip("|").split("|")]
    assert len(heads) == len(cmp._SUMMARY_HEAD)
    legend = text.split("\n\n")[1]
    for h in heads:
        assert f"**{h}** = " in legend
    assert "## Paired differences against stackelberg" in text


def test_paired_csv_and_summary_json(folder):
    with open(folder / "paired.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == list(PAIRED_COLUMNS)
    speed = next(r for r in rows if r["outcome"] == "host_mean_speed")
    assert (speed["host_model"], speed["baseline"], speed["n_pairs"]) == ("nash", "stackelberg", "2")
    assert float(speed["mean_diff"]) == pytest.approx(((19.0 - 18.0) + (16.5 - 16.0)) / 2)  # by hand
    data = loads_strict((folder / "summary.json").read_text())
    assert data["produced_by"].endswith("stackelberg-sim compare")
    assert data["bootstrap"] == {"baseline": "stackelberg", "n_boot": 200, "level": 0.95, "seed": 1}
    assert [s["host_model"] for s in data["summary"]] == ["stackelberg", "nash"]
    assert len(data["paired"]) == len(rows)
    for name in ("summary.json", "spec.json"):
        p = loads_strict((folder / name).read_text())["provenance"]
        assert {"package", "python", "libraries", "kernel_backend", "config", "scenario", "seeds"} <= set(p)
        assert p["seeds"] == {"random[seed=0]": 0, "random[seed=1]": 1}
        assert [s["name"] for s in p["scenario"]["scenes"]] == ["random[seed=0]", "random[seed=1]"]


def _titles(fig):
    return [ax.get_title() for ax in fig.axes]


def test_figure_drops_empty_panels_and_shows_intervals():
    runs = cmp.compare_runs(["stackelberg", "nash"], "style", SCENES)
    rows = mark_differences([fake_row(r) for r in runs])
    summary = summarize(rows)
    fig = compare_figure(summary, rows, paired_differences(rows, n_boot=100))
    titles = _titles(fig)
    assert not any("collision" in t for t in titles)  # no collision anywhere: no panel
    differs = next(ax for ax in fig.axes if ax.get_title().startswith("outcome differs"))
    assert [t.get_text() for t in differs.get_xticklabels()] == ["nash"]  # no Stackelberg-vs-itself column
    assert any("95 % CI" in t for t in titles)
    paired_ax = next(ax for ax in fig.axes if "paired by scene" in ax.get_title())
    assert [t.get_text() for t in paired_ax.get_yticklabels()] == ["nash (style)"]
    rows[0]["collision"] = True
    fig2 = compare_figure(summarize(rows), rows)
    assert any("collision" in t for t in _titles(fig2))
    import matplotlib.pyplot as plt

    plt.close(fig)
    plt.close(fig2)


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--baseline", "mobil"], "error: --baseline must be one of the --host-models"),
        (["--bootstrap", "0"], "error: --bootstrap"),
        (["--level", "1.5"], "error: --level must be in (0, 1)"),
        (["--bootstrap-seed", "-1"], "error: --bootstrap-seed must be an integer >= 0"),
    ],
)
def test_cli_refuses_bad_bootstrap_options(tmp_path, capsys, extra, message):
    code = main(["compare", "--host-models", "stackelberg,nash", "--scenes", "random:1", "--out", str(tmp_path / "o"), "--quiet", *extra])
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(message) and len(err.splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_figure_shows_the_decision_shares():
    runs = cmp.compare_runs(["stackelberg", "nash"], "style", SCENES)
    rows = mark_differences([fake_row(r) for r in runs])
    shares = [{"baseline": "stackelberg", "model": "nash", "follower_model": "style", "scenes": 2, "errors": 0, "steps": 40,
               "differ": 0.3, "alpha_differ": 0.1, "accel_differ": 0.3, "intention_differ": 0.0}]
    fig = compare_figure(summarize(rows), rows, shares=shares)
    ax = next(a for a in fig.axes if a.get_title().startswith("host steps where the decision differs"))
    assert sorted(round(p.get_height(), 6) for p in ax.patches) == [0.0, 10.0, 30.0]  # lane, announced sides, a_x
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_provenance_of_many_scenes_lists_no_vehicles(monkeypatch):
    monkeypatch.setattr(cmp, "LISTED_SCENES", 1)
    runs = cmp.compare_runs(["stackelberg"], "style", "random:2:4:8")
    scenes = cmp._provenance(runs)["scenario"]["scenes"]
    assert [("vehicles" in s, s["n_lanes"], s["n_vehicles"], s["seed"]) for s in scenes] == [(False, 4, 8, 0), (False, 4, 8, 1)]
    monkeypatch.setattr(cmp, "LISTED_SCENES", 500)
    scenes = cmp._provenance(runs)["scenario"]["scenes"]
    assert [len(s["vehicles"]) for s in scenes] == [8, 8] and {v["style"] for v in scenes[0]["vehicles"][1:]} <= {"aggressive", "normal", "cautious"}
