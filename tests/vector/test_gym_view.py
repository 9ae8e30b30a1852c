"""The Gymnasium vector view of one follower (FollowerVectorEnv) equals FollowerEnv scene by scene,
and the short PPO example trains on it (a tiny budget, seconds)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from stackelberg_env.envs.gym_follower import FollowerEnv
from stackelberg_env.vector.gym import FollowerVectorEnv, SB3VecEnv

from tests.example_modules import load_example
from tests.vector.reference import assert_same


def test_sub_env_k_is_follower_env_on_scene_k():
    """Same actions, same observations, rewards and ends bit for bit, through a truncation and the
    autoreset to the next scene of each generator (the Stackelberg host plays both)."""
    k_n, steps = 3, 24
    kw = dict(random_vehicles=6, max_steps=10, reward_scale=0.5, normalize_actions=True)
    venv = FollowerVectorEnv(k_n, "random", follower="V1", **kw)
    singles = [FollowerEnv("random", "V1", **kw) for _ in range(k_n)]
    rng = np.random.default_rng(0)
    obs, _ = venv.reset(seed=7)
    for k, e in enumerate(singles):
        o, _ = e.reset(seed=7 + k)
        assert_same(obs[k], o, f"reset obs {k}")
    assert venv.observation_space.contains(obs)
    ends = 0
    for step in range(steps):
        actions = rng.uniform(-1, 1, size=(k_n, 1)).astype(np.float32)
        obs, reward, term, trunc, info = venv.step(actions)
        for k, e in enumerate(singles):
            o, r, te, tr, _ = e.step(actions[k])
            assert (reward[k], term[k], trunc[k]) == (r, te, tr), (step, k)
            if te or tr:
                ends += 1
                assert info["_final_obs"][k]
                assert_same(info["final_obs"][k], o, f"final obs {step} {k}")
                o, _ = e.reset()
            assert_same(obs[k], o, f"obs {step} {k}")
    assert ends >= k_n


def test_bad_follower_and_actions_are_refused():
    with pytest.raises(ValueError, match="follower must be a follower of every scene"):
        FollowerVectorEnv(2, "random", follower="V5", random_vehicles=(3, 8), host_model="scripted")
    env = FollowerVectorEnv(2, "random", follower="V1", random_vehicles=4, host_model="scripted", normalize_actions=True)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"must lie in \[-1, 1\]"):
        env.step(np.array([[0.0], [1.5]]))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros((3, 1)))


def test_sb3_adapter_reports_terminal_observations():
    env = FollowerVectorEnv(4, "random", follower="V1", random_vehicles=5, host_model="scripted", max_steps=3)
    vec = SB3VecEnv(env)
    vec.seed(3)
    obs = vec.reset()
    assert obs.shape == (4, 38)
    for _ in range(3):
        vec.step_async(np.zeros((4, 1), dtype=np.float32))
        obs, reward, dones, infos = vec.step_wait()
    assert dones.all() and all(i["TimeLimit.truncated"] and i["terminal_observation"].shape == (38,) for i in infos)


@pytest.mark.slow
def test_ppo_example_trains_with_a_tiny_budget(tmp_path):
    example = load_example("vector_ppo.py")
    summary = example.main(["--envs", "4", "--timesteps", "128", "--n-steps", "16", "--vehicles", "5", "--eval-steps", "3", "--out", str(tmp_path)])
    assert summary["timesteps"] >= 128
    written = json.loads((tmp_path / "summary.json").read_text())
    assert written["timesteps"] == summary["timesteps"] and "provenance" in written
    assert (tmp_path / "model.zip").stat().st_size > 0
