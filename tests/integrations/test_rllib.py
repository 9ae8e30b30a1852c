"""RLlib integration: the features and training reward, RLlib's PettingZoo wrapper on varying scenes,
one tiny PPO iteration, and a checkpoint plugged in as a follower."""

import logging

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

from stackelberg_env.envs.parallel import parallel_env
from stackelberg_env.integrations import rllib as R
from stackelberg_env.integrations.sb3 import load_policy
from stackelberg_env.rollout.episode import run_episode
from stackelberg_env.observations.default import OBS_HIGH, OBS_LOW
from styles import get_style

pytestmark = pytest.mark.slow  # RLlib: a Ray instance and a PPO iteration

SMALL = dict(random_lanes=2, random_vehicles=(3, 4), max_steps=30)


def test_features_scale_to_bounds_and_append_the_style_weights():
    scale = np.maximum(np.abs(OBS_LOW), np.abs(OBS_HIGH))
    obs = np.vstack([OBS_HIGH, OBS_LOW, 0.5 * OBS_HIGH]).astype(np.float32)
    feats = R.follower_features(obs, "cautious", scale)
    w = get_style("cautious").weights
    assert feats.shape == (3, obs.shape[1] + 3) and feats.dtype == np.float32
    np.testing.assert_allclose(feats[:, -3:], [[w.safety, w.comfort, w.efficiency]] * 3)
    np.testing.assert_allclose(feats[0, :-3], OBS_HIGH / scale, rtol=1e-6)
    assert np.all(np.abs(feats[:, :-3]) <= 1.0)
    np.testing.assert_allclose(feats[2, :-3], 0.5 * OBS_HIGH / scale, rtol=1e-6)
    np.testing.assert_array_equal(R.follower_features(obs[2], "cautious", scale), feats[2])
    with pytest.raises(ValueError, match="observation must have 38"):
        R.follower_features(np.zeros(5), "normal", scale)


def test_feature_env_passes_parallel_api_test_and_keeps_the_reward():
    env = R.FollowerFeatureEnv(parallel_env(scenario="random", random_lanes=2, random_vehicles=8), reward_scale=0.5, collision_penalty=-100.0)
    parallel_api_test(env, num_cycles=100)
    plain = parallel_env(scenario="random", random_lanes=2, random_vehicles=8)
    crashes = 0
    for seed in range(6):
        env.reset(seed=seed)
        plain.reset(seed=seed)
        while env.agents:
            # every other follower flat out, the rest braking hard: some run into their leaders
            actions = {a: np.array([3.0 if int(a.split("_")[1]) % 2 else -4.0], dtype=np.float32) for a in env.agents}
            _, r, _, _, info = env.step(actions)
            _, r0, _, _, info0 = plain.step(actions)
            for a in r:
                crashed = info0[a]["collision"]
                crashes += crashed
                assert r[a] == pytest.approx(0.5 * (r0[a] - 100.0 * crashed))
    assert crashes > 0


def test_feature_env_refuses_bad_training_options():
    with pytest.raises(ValueError, match="collision_penalty"):
        R.FollowerFeatureEnv(parallel_env(scenario="case3"), collision_penalty=5.0)
    with pytest.raises(ValueError, match="reward_scale"):
        R.FollowerFeatureEnv(parallel_env(scenario="case3"), reward_scale=0.0)


def test_rllib_wrapper_knows_every_possible_agent_whatever_the_first_scene():
    env = R.make_rllib_env({"random_lanes": 2, "random_vehicles": [3, 9]})
    expected = [f"vehicle_{i}" for i in range(1, 9)]
    assert env.possible_agents == expected
    assert sorted(env.observation_space.spaces) == sorted(expected) == sorted(env.action_space.spaces)
    for seed in range(8):
        obs, _ = env.reset(seed=seed)
        assert set(obs) == set(env.agents) and set(obs) <= set(expected)
        for o in obs.values():
            assert env.get_observation_space(next(iter(obs))).contains(o)
        obs, rew, term, trunc, _ = env.step({a: np.array([0.0], dtype=np.float32) for a in obs})
        assert "__all__" in term and "__all__" in trunc


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    """One tiny PPO iteration through RLlib's own PettingZoo wrapper, saved with its policy metadata."""
    import ray

    ray.init(num_cpus=2, include_dashboard=False, logging_level=logging.ERROR, configure_logging=False)
    try:
        algo = R.ppo_config(SMALL, train_batch=120, minibatch=60, epochs=1, hidden=(16, 16)).build_algo()
        result = algo.train()
        path = tmp_path_factory.mktemp("rllib") / "checkpoint"
        algo.save_to_path(str(path))
        probe = R.make_rllib_env(SMALL).par_env
        R.write_policy_meta(path, probe.obs_scale, -4.0, 3.0)
        algo.stop()
    finally:
        ray.shutdown()
    return path, result


def test_one_ppo_iteration_trains_the_shared_policy(checkpoint):
    path, result = checkpoint
    assert result["num_env_steps_sampled_lifetime"] >= 120
    sampled = result["env_runners"]["num_module_steps_sampled"]
    assert list(sampled) == [R.POLICY_ID] and sampled[R.POLICY_ID] >= 120  # every follower -> one module
    assert (path / "learner_group" / "learner" / "rl_module" / R.POLICY_ID).is_dir()


def test_checkpoint_plugs_in_as_a_follower(checkpoint):
    from ray.rllib.utils.spaces.space_utils import unsquash_action
    from gymnasium.spaces import Box
    import torch

    path, _ = checkpoint
    policy = load_policy(f"rllib:{path}@aggressive")
    obs = np.vstack([np.clip(np.random.default_rng(k).normal(size=38) * 10, OBS_LOW, OBS_HIGH) for k in range(4)]).astype(np.float32)
    batch = policy(obs)
    assert batch.shape == (4, 1) and batch.dtype == np.float32 and np.all((batch >= -4.0) & (batch <= 3.0))
    np.testing.assert_allclose(policy(obs[1]), batch[1], atol=1e-6)  # one row vs a batch: BLAS rounding
    # RLlib's own un-squashing of the module's mean action gives the same accelerations
    feats = R.follower_features(obs, "aggressive", policy.obs_scale)
    with torch.no_grad():
        dist = policy.module.forward_inference({"obs": torch.from_numpy(feats)})["action_dist_inputs"].numpy()
    space = Box(np.array([-4.0], np.float32), np.array([3.0], np.float32))
    expected = np.vstack([unsquash_action(d[:1], space) for d in dist])
    np.testing.assert_allclose(batch, expected, rtol=1e-6, atol=1e-6)
    # the style enters the input, so another style may act differently but the same style does not
    np.testing.assert_array_equal(policy.with_style("aggressive")(obs), batch)
    tr = run_episode("case1", follower_policies={"V2": policy}, max_steps=15)
    assert tr.rewards.shape[0] == 15 and np.isfinite(tr.rewards).all()


@pytest.mark.parametrize("spec, match", [("rllib:", "rllib:CHECKPOINT_DIR"), ("rllib:/nonexistent/dir", "stackelberg_policy.json"), ("rllib:x@nosuchstyle", "style")])
def test_bad_rllib_specs_are_refused(spec, match):
    with pytest.raises(ValueError, match=match):
        load_policy(spec)


def test_default_layout_keeps_near_gaps_resolved_and_clips_far_ones():
    from gymnasium.spaces import Box
    from stackelberg_env.observations.default import Obs

    scale = R.observation_scale(Box(OBS_LOW, OBS_HIGH, dtype=np.float32))
    obs = np.zeros(38, dtype=np.float32)
    obs[Obs.NEIGHBOURS + 1] = 5.0  # own lane ahead, 5 m
    obs[Obs.NEIGHBOURS + 4 + 1] = -120.0  # own lane behind, 120 m
    obs[Obs.SPEED] = 15.0
    obs[Obs.HOST_DX] = 25.0
    f = R.follower_features(obs, "normal", scale)
    assert f[Obs.NEIGHBOURS + 1] == pytest.approx(5.0 / 50.0)
    assert f[Obs.NEIGHBOURS + 5] == -1.0
    assert f[Obs.SPEED] == pytest.approx(0.5) and f[Obs.HOST_DX] == pytest.approx(0.5)
    # another layout falls back to its bounds
    other = Box(-2.0 * np.ones(4, np.float32), 4.0 * np.ones(4, np.float32))
    np.testing.assert_array_equal(R.observation_scale(other), [4.0] * 4)
