"""The training examples run with small settings (the minibatch follows the batch) and log to CSV
(and TensorBoard where the library offers it)."""

import csv
import subprocess
import sys
from pathlib import Path

import pytest

from stackelberg_env.integrations.rllib import minibatch_size
from stackelberg_env.integrations.sb3 import ppo_batch_size

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("batch, expected", [(1, 1), (3, 1), (200, 50), (1024, 256), (2000, 256), (4000, 256)])
def test_the_rllib_minibatch_follows_the_batch(batch, expected):
    assert minibatch_size(batch) == expected <= batch


@pytest.mark.parametrize("batch, minibatch, match", [(0, None, "train_batch"), (200, 256, r"minibatch.*\[1, train_batch = 200\]"), (200, 0, "minibatch"), (True, None, "train_batch")])
def test_bad_rllib_batches_are_refused(batch, minibatch, match):
    with pytest.raises(ValueError, match=match):
        minibatch_size(batch, minibatch)


@pytest.mark.parametrize("n_steps, expected", [(2, 2), (200, 100), (1024, 128), (1000, 125), (7, 7)])
def test_the_sb3_minibatch_divides_the_rollout(n_steps, expected):
    b = ppo_batch_size(n_steps)
    assert b == expected and n_steps % b == 0


@pytest.mark.parametrize("n_steps, batch, match", [(1, None, "n_steps"), (200, 256, r"batch_size.*\[2, n_steps = 200\]"), (200, 1, "batch_size")])
def test_bad_sb3_batches_are_refused(n_steps, batch, match):
    with pytest.raises(ValueError, match=match):
        ppo_batch_size(n_steps, batch)


def _run(script: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(ROOT / "examples" / script), *args], capture_output=True, text=True, timeout=900, cwd=ROOT)


def test_a_bad_minibatch_is_one_error_line_and_exit_2():
    out = _run("train_followers_rllib.py", "--train-batch", "200", "--minibatch", "300")
    assert out.returncode == 2 and "error: minibatch must be an integer in [1, train_batch = 200]" in out.stderr


@pytest.mark.slow
def test_rllib_example_trains_with_a_batch_of_200_and_logs(tmp_path):
    out = _run("train_followers_rllib.py", "--train-batch", "200", "--env-steps", "200", "--eval-seeds", "1", "--out", str(tmp_path))
    assert out.returncode == 0, out.stderr[-2000:]
    with open(tmp_path / "progress.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 1 and int(rows[0]["env_steps"]) >= 200
    assert list((tmp_path / "tb").glob("events.out.tfevents.*"))


@pytest.mark.slow
def test_sb3_example_trains_one_rollout_of_200_and_logs(tmp_path):
    out = _run("train_follower.py", "--steps", "200", "--n-steps", "200", "--eval-seeds", "0", "--out", str(tmp_path / "f"))
    assert out.returncode == 0, out.stderr[-2000:]
    with open(tmp_path / "f_log" / "progress.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert rows and rows[-1]["time/total_timesteps"] == "200"
