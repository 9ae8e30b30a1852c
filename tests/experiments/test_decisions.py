"""Decision-level comparison: every model's decision in the states of one baseline run."""

from __future__ import annotations

import csv

import pytest

from planners.mpc import MPCConfig
from planners.nash import decide_nash
from planners.params import GameConfig
from stackelberg_env.agents.host import StackelbergPlanner, make_host
from stackelberg_env.envs.aec import raw_env
from stackelberg_env.experiments import compare as cmp
from stackelberg_env.experiments import decisions as dec
from stackelberg_env.experiments.compare import Scene, run_compare, summarize_decisions
from stackelberg_env.experiments.contested import contested_scenario, first_decisions
from stackelberg_env.experiments.decisions import DecisionProbe, decide_all, decision_shares
from stackelberg_env.rollout.episode import run_episode
from stackelberg_env.strict_json import loads_strict

from .test_compare_outputs import fake_row


def test_shares_on_constructed_records():
    # four steps: equal; a_x differs; lane and a_x differ; only the signal differs
    records = [
        {"stackelberg": (0, 1.0, ()), "nash": (0, 1.0, ())},
        {"stackelberg": (0, 1.0, ()), "nash": (0, -2.0, ())},
        {"stackelberg": (-1, 0.5, (-1,)), "nash": (0, -4.0, (-1,))},
        {"stackelberg": (0, 0.0, (-1,)), "nash": (0, 0.0, ())},
    ]
    shares = decision_shares(records, "stackelberg", "nash")
    assert shares == {"steps": 4, "differ": 0.5, "alpha_differ": 0.25, "accel_differ": 0.5, "intention_differ": 0.25}
    assert decision_shares(records, "stackelberg", "stackelberg")["differ"] == 0.0
    assert decision_shares([], "stackelberg", "nash")["differ"] is None


def test_probe_uses_the_inputs_the_host_decides_on():
    """The probe's Nash decision at a step is the one a Nash host makes from its own inputs in that state."""
    env = raw_env(scenario="case1", styles={"V2": "normal"})
    env.reset(seed=0)
    calls = []

    def spy(situation, game, predicted):
        d = decide_nash(situation, game, predicted)
        calls.append((d.alpha, d.accel, tuple(sorted(d.intention))))
        return d

    game = GameConfig()
    nash_host = StackelbergPlanner(game=game, mpc=MPCConfig(), decision_model=spy)
    probed = decide_all(env.world, make_host("stackelberg", game, MPCConfig()), ["stackelberg", "nash"])
    nash_host.act(env.world)
    assert probed["nash"] == calls[0]  # the first round of the Nash host's Fig. 7 loop


def test_contested_state_differs_and_a_model_never_differs_from_itself():
    scenario = contested_scenario(0)
    first = first_decisions(scenario, 0)
    assert first["stackelberg"][0] != first["nash"][0]  # the family's defining property, from the game's own tables
    probe = DecisionProbe(make_host("stackelberg", GameConfig(), MPCConfig()), ["stackelberg", "nash"])
    run_episode(scenario, seed=0, host_model=probe, max_steps=4)
    assert len(probe.records) == 4 and probe.records[0] == {k: first[k] for k in ("stackelberg", "nash")}
    shares = decision_shares(probe.records, "stackelberg", "nash")
    assert shares["alpha_differ"] >= 0.25 and shares["differ"] >= shares["alpha_differ"]
    assert decision_shares(probe.records, "stackelberg", "stackelberg")["differ"] == 0.0


@pytest.mark.slow
def test_contested_family_is_seeded_and_checked():
    assert contested_scenario(1) == contested_scenario.__wrapped__(1)  # the same scene when drawn again
    with pytest.raises(ValueError, match="seed must be an integer >= 0"):
        contested_scenario(-1)


def fake_decisions(run):
    """Scene 0: 10 probed steps, nash differs in 2; scene 1: 30 steps, differs in 3."""
    steps, differ = (10, 2) if run["scene"].seed == 0 else (30, 3)
    return [{"baseline": run["baseline"], "model": m, "follower_model": run["follower_model"], "scene": run["scene"].name, "status": "ok",
             "steps": steps, "differ": differ / steps, "alpha_differ": differ / steps, "accel_differ": 0.0, "intention_differ": 0.0}
            for m in run["models"] if m != run["baseline"]]


def test_compare_writes_decisions_pooled_over_steps(tmp_path, monkeypatch):
    monkeypatch.setattr(cmp, "run_compare_point", fake_row)
    monkeypatch.setattr(dec, "run_decision_point", fake_decisions)
    scenes = [Scene(f"random[seed={s}]", None, (), s) for s in (0, 1)]
    run_compare(["stackelberg", "nash"], "style", scenes, tmp_path, workers=1, progress=False, figure=False, n_boot=50)
    with open(tmp_path / "decisions.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["model"], r["scene"], r["steps"]) for r in rows] == [("nash", "random[seed=0]", "10"), ("nash", "random[seed=1]", "30")]
    shares = loads_strict((tmp_path / "summary.json").read_text())["decisions"]
    assert len(shares) == 1 and shares[0]["steps"] == 40
    assert shares[0]["differ"] == pytest.approx((2 + 3) / 40)  # pooled over host steps, by hand
    assert "## Decisions against stackelberg in the same states" in (tmp_path / "summary.md").read_text()
    # rerun: nothing to probe again
    monkeypatch.setattr(dec, "run_decision_point", lambda run: pytest.fail("probed again"))
    run_compare(["stackelberg", "nash"], "style", scenes, tmp_path, workers=1, progress=False, figure=False, n_boot=50)


def test_summarize_decisions_skips_failed_runs():
    rows = [
        {"baseline": "stackelberg", "model": "nash", "follower_model": "style", "scene": "a", "status": "ok", "steps": 10, "differ": 0.5,
         "alpha_differ": 0.1, "accel_differ": 0.5, "intention_differ": 0.0},
        {"baseline": "stackelberg", "model": "nash", "follower_model": "style", "scene": "b", "status": "error: x", "steps": 0, "differ": None,
         "alpha_differ": None, "accel_differ": None, "intention_differ": None},
    ]
    (s,) = summarize_decisions(rows)
    assert (s["scenes"], s["errors"], s["steps"], s["differ"], s["alpha_differ"]) == (2, 1, 10, 0.5, 0.1)


@pytest.mark.slow
def test_contested_scenes_in_a_real_comparison(tmp_path):
    """On contested scenes the probed Stackelberg run shows the t = 0 lane disagreement in every scene."""
    run_compare(["stackelberg", "nash"], "style", "contested:2", tmp_path, workers=1, progress=False, figure=False, n_boot=100)
    with open(tmp_path / "decisions.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["scene"] for r in rows] == ["contested[seed=0]", "contested[seed=1]"]
    for r in rows:
        assert r["status"] == "ok" and float(r["alpha_differ"]) * int(r["steps"]) >= 1 - 1e-6
    with open(tmp_path / "compare.csv", newline="") as fh:
        assert {r["status"] for r in csv.DictReader(fh)} == {"ok"}
    scenes = loads_strict((tmp_path / "spec.json").read_text())["provenance"]["scenario"]["scenes"]
    assert [s["family"] for s in scenes] == ["contested", "contested"] and len(scenes[0]["vehicles"]) >= 4
