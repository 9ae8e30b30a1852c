"""The shipped pretrained followers: they load (weights only), act inside the action space (grid
values, capped by the safety rule read from the observation), drive without crashing, plug in from
the CLI spec; a tiny training writes weights that load."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from stackelberg_env.envs.aec import raw_env
from planners.params import GameConfig
from planners.safety import max_safe_accel

from stackelberg_env.agents.safety import safe_accel_limit
from stackelberg_env.integrations.pretrained import STYLES, PretrainedFollower, follower, network_state, observed_safety_cap
from stackelberg_env.integrations.sb3 import parse_follower_specs
from stackelberg_env.rollout.episode import run_episode

ROOT = Path(__file__).resolve().parents[2]


class NotWeights:
    """An object a weights-only load must refuse to build."""


@pytest.mark.parametrize("style", STYLES)
def test_the_shipped_weights_load_and_act_inside_the_space(style):
    policy = follower(style)
    env = raw_env("random", random_vehicles=6)
    env.reset(seed=5)
    space = env.action_space("vehicle_1")
    obs = np.stack([env.observe(a) for a in env.agents[1:]])
    batch = policy(obs)
    assert batch.shape == (len(obs), 1) and batch.dtype == np.float32
    for o, a in zip(obs, batch):
        single = policy(o)
        assert single.shape == (1,) and space.contains(single)
        np.testing.assert_array_equal(single, a)


@pytest.mark.parametrize("style", STYLES)
def test_a_pretrained_follower_drives_case1_without_a_crash(style):
    tr = run_episode("case1", styles={"V2": style}, follower_policies={"V2": follower(style)})
    assert not tr.collision and len(tr.t) > 100


def test_the_cli_spec_gives_the_policy_and_bad_ones_are_named():
    got = parse_follower_specs(["V2=pretrained:aggressive"])
    assert isinstance(got["V2"], PretrainedFollower) and got["V2"].style == "aggressive"
    with pytest.raises(ValueError, match=r"--follower V2=pretrained:fast: .*style must be one of \['aggressive', 'normal', 'cautious'\]"):
        parse_follower_specs(["V2=pretrained:fast"])


def test_a_file_holding_more_than_tensors_is_refused(tmp_path):
    import torch

    bad = tmp_path / "bad.pt"
    torch.save({"0.weight": NotWeights()}, bad)
    with pytest.raises(ValueError, match="not a weights file"):
        follower("normal", path=bad)


@pytest.mark.parametrize("style", STYLES)
def test_the_shipped_policies_act_by_their_head_and_cap(style):
    """A grid head chooses grid values; a regression head any value in the bounds; with the shield
    on, the action is the network's capped by the rule read from the observation."""
    policy = follower(style)
    grid = GameConfig().follower_grid()
    env = raw_env("random", random_vehicles=8)
    env.reset(seed=3)
    obs = np.stack([env.observe(a) for a in env.agents[1:]]).astype(np.float64)
    raw = policy.raw_action(obs)
    if policy.grid is not None and not policy.expected:
        assert np.all(np.min(np.abs(raw[:, None] - grid[None, :]), axis=1) == 0.0)
    assert np.all((raw >= grid[0] - 1e-9) & (raw <= grid[-1] + 1e-9))
    capped = np.maximum(np.minimum(raw, observed_safety_cap(obs)), grid[0]) if policy.shield else raw
    np.testing.assert_allclose(policy(obs)[:, 0], capped, atol=1e-6)


def test_a_grid_policy_decodes_the_largest_logit_or_the_softmax_mean():
    grid = GameConfig().follower_grid()
    w1, b1 = np.zeros((2, 38)), np.zeros(2)
    w2, b2 = np.zeros((grid.size, 2)), np.zeros(grid.size)
    b2[8], b2[9] = 5.0, 5.0 + np.log(3.0)  # logits favour 0.5 m/s^2 three to one over 0.0
    state = {"layers": [(w1, b1), (w2, b2)], "grid": grid, "shield": False, "expected": False}
    assert PretrainedFollower("normal", state)(np.zeros(38))[0] == pytest.approx(0.5)
    mean = PretrainedFollower("normal", {**state, "expected": True})(np.zeros(38))[0]
    z = np.exp(b2 - b2.max())
    assert mean == pytest.approx(float(z @ grid / z.sum()), abs=1e-6) and 0.3 < mean < 0.5


def test_the_observed_safety_cap_is_the_world_rule_on_a_scene():
    """Where the world's rule limits a follower, the cap read from its observation gives the same limit."""
    env = raw_env("random", random_vehicles=10, random_lanes=2)
    env.reset(seed=7)
    rule = env.game.safety
    checked = 0
    for agent in env.agents[1:]:
        i = env.index_of(agent)
        world_cap = safe_accel_limit(env.world, i, rule)
        obs_cap = observed_safety_cap(env.observe(agent), rule)[0]
        if np.isfinite(world_cap):
            checked += 1
            assert obs_cap == pytest.approx(world_cap, abs=1e-3)
    assert checked >= 3


def test_the_cap_brakes_when_the_leader_is_close_and_ignores_a_leader_elsewhere():
    obs = np.zeros(38)
    obs[0] = 15.0
    assert observed_safety_cap(obs)[0] == np.inf  # nobody ahead
    obs[6:10] = (1.0, 8.0, 0.0, -5.0)  # own lane ahead, 3.2 m bumper gap, closing at 5 m/s
    rule = GameConfig().safety
    assert observed_safety_cap(obs)[0] == pytest.approx(max_safe_accel(8.0 - 4.8, 15.0, 10.0, rule.dt, rule)) and observed_safety_cap(obs)[0] < 0
    side = np.zeros(38)
    side[0], side[35:38] = 15.0, (6.0, 3.5, -5.0)  # the host a lane away: not in the path
    assert observed_safety_cap(side)[0] == np.inf
    side[36] = 1.0  # the host moving in
    assert observed_safety_cap(side)[0] < 0


def test_a_state_of_the_wrong_form_is_named():
    with pytest.raises(ValueError, match="weight and bias of each Linear layer"):
        network_state({"0.weight": np.zeros((4, 38))})
    with pytest.raises(ValueError, match="one per 'grid' value"):
        network_state({"0.weight": np.zeros((4, 38)), "0.bias": np.zeros(4), "2.weight": np.zeros((3, 4)), "2.bias": np.zeros(3), "grid": np.zeros(15)})


@pytest.mark.parametrize("head", ["grid", pytest.param("regression", marks=pytest.mark.slow)])
def test_a_tiny_training_writes_weights_that_load(tmp_path, head):
    out = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "train_pretrained.py"), "--scenes", "1", "--dagger", "1", "--dagger-scenes", "1", "--epochs", "1", "--max-steps", "20",
         "--hidden", "16", "--head", head, "--styles", "cautious", "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=300, cwd=ROOT,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    policy = follower("cautious", path=tmp_path / "cautious.pt")
    assert (policy.grid is not None) == (head == "grid") and policy.shield
    assert policy(np.zeros(38, dtype=np.float32)).shape == (1,)
    from stackelberg_env.strict_json import loads_strict

    meta = loads_strict((tmp_path / "training.json").read_text())
    assert meta["seed"] == 0 and meta["runs"]["cautious"]["samples"] > 0 and meta["network"]["head"] == head
    assert meta["provenance"]["seeds"] == {"torch_seed": 0, "training_scene_seeds": [0, 1]}


def test_bad_training_options_are_one_error_line():
    out = subprocess.run([sys.executable, str(ROOT / "examples" / "train_pretrained.py"), "--hidden", "0"], capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert out.returncode == 2 and "every --hidden size >= 1" in out.stderr
