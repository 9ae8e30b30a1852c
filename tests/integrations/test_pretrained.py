"""The shipped pretrained followers: they load (weights only), act inside the action space, drive
without crashing, plug in from the CLI spec; a tiny training writes weights that load."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from stackelberg_env.envs.aec import raw_env
from stackelberg_env.integrations.pretrained import STYLES, PretrainedFollower, follower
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


def test_a_tiny_training_writes_weights_that_load(tmp_path):
    out = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "train_pretrained.py"), "--scenes", "1", "--dagger", "0", "--epochs", "1", "--styles", "cautious", "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=300, cwd=ROOT,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    policy = follower("cautious", path=tmp_path / "cautious.pt")
    assert policy(np.zeros(38, dtype=np.float32)).shape == (1,)
    from stackelberg_env.strict_json import loads_strict

    meta = loads_strict((tmp_path / "training.json").read_text())
    assert meta["seed"] == 0 and meta["runs"]["cautious"]["samples"] > 0
