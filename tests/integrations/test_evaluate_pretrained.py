"""examples/evaluate_pretrained.py: its cost split is read from the episode (the comfort term is
eq. (17) of the accelerations the trajectory records, the terms add up to the cost), and the
printed table and JSON carry the same numbers."""

import numpy as np
import pytest

from stackelberg_env.integrations.pretrained import follower
from stackelberg_env.rollout.episode import run_episode
from stackelberg_env.strict_json import loads_strict
from tests.example_modules import load_example


@pytest.fixture(scope="module")
def ev():
    return load_example("evaluate_pretrained.py")


@pytest.mark.parametrize("plugged", [False, True])
def test_the_cost_split_is_the_episodes(ev, plugged):
    scene, seed = ev.held_out_scene(0, {"V1": "cautious"})
    policy = follower("cautious") if plugged else None
    row = ev.run(scene, seed, policy)
    tr = run_episode(scene, follower_policies=None if policy is None else {"V1": policy}, seed=seed)
    assert row["cost"] == pytest.approx(-float(np.nansum(tr.rewards[:, 1])))
    weights = tr.scenario.vehicles[1].driving_style.weights
    from planners.params import GameConfig

    comfort = weights.comfort * GameConfig().cost.kappa_ax_ov * float(np.nansum(tr.a_x[:, 1] ** 2))
    assert row["terms"]["comfort"] == pytest.approx(comfort, rel=1e-9, abs=1e-9)
    assert sum(row["terms"].values()) == pytest.approx(row["cost"])
    assert row["terms"]["efficiency"] >= 0


def test_a_one_scene_run_prints_and_writes_the_same_numbers(ev, tmp_path, capsys):
    out = tmp_path / "eval.json"
    ev.main(["--scenes", "1", "--styles", "cautious", "--out", str(out)])
    got = loads_strict(out.read_text())
    r = got["results"]["cautious"]
    assert got["held_out"] and got["seeds"] == [2**31 - 1, 2**31 - 1] and "provenance" in got
    assert r["cost_ratio"] == pytest.approx(r["pretrained"]["V1_cost_mean"] / r["built-in"]["V1_cost_mean"])
    printed = capsys.readouterr().out
    assert f"{r['pretrained']['V1_cost_mean']:12.1f}" in printed and ("NOT met" in printed) == (not r["targets_met"])
