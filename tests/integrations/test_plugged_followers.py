"""Plugged-in followers, the policy response model, the Gymnasium view, the CLI and the RL smoke test."""

import json

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from stackelberg_env import raw_env
from stackelberg_env.cli import main as cli_main
from stackelberg_env.rollout.episode import run_episode
from stackelberg_env.envs.gym_follower import FollowerEnv
from stackelberg_env.rollout.metrics import lane_changes
from stackelberg_env.integrations.sb3 import load_policy
from stackelberg_env.sim.commands import HostCommand
from stackelberg_env.agents.responses import PolicyResponseModel
from stackelberg_env.agents.host.stackelberg import StackelbergPlanner
from stackelberg_env.agents.followers.style import StyleFollowerPolicy
from stackelberg_env.agents.followers.scripted import always_accelerate, always_brake
from stackelberg_env.envs.host_wrapper import StackelbergWrapper


def test_always_braking_follower_lets_the_host_in_despite_aggressive_label():
    tr = run_episode("case1", {"V2": "aggressive"}, follower_policies={"V2": always_brake})
    assert [(c.from_lane, c.to_lane) for c in lane_changes(tr)] == [(2, 1)]
    assert not tr.collision


def test_always_accelerating_follower_makes_the_host_stay_despite_normal_label():
    """The host stays in its lane while the hard-accelerating V2 is behind or alongside it; once V2
    (capped at the speed limit) has passed the slowing host, a change *behind* it is legitimate."""
    tr = run_episode("case1", {"V2": "normal"}, follower_policies={"V2": always_accelerate})
    assert not tr.collision
    j = tr.names.index("V2")
    v2_ahead = tr.x[:, j] - tr.x[:, 0] >= 5.0
    stayed = tr.host_lane == 2
    assert np.all(stayed[~v2_ahead])
    for c in lane_changes(tr):
        k = int(np.searchsorted(tr.t, c.t_start))
        assert v2_ahead[k]
    # with the built-in normal V2 it would have changed in front of V2 within 4 s
    normal = run_episode("case1", {"V2": "normal"})
    first = lane_changes(normal)[0]
    k = int(np.searchsorted(normal.t, first.t_start))
    assert first.t_start < 4.0 and normal.x[k, j] < normal.x[k, 0]


class StylePolicyFromObservation:
    """The built-in style follower written as an observation -> action policy.

    The observation carries the host's committed (or counterfactual) decision in
    slots 30-33; the rest of the situation is read from the live world.
    """

    def __init__(self, env, name):
        self.env, self.name = env, name
        self.inner = StyleFollowerPolicy(env.game)

    def __call__(self, obs):
        obs = np.asarray(obs)
        batch = np.atleast_2d(obs)
        w = self.env.world
        i = w.names.index(self.name)
        out = [self.inner.act(w, i, HostCommand(float(o[32]), float(o[33]), bool(o[30] > 0.5), bool(o[31] > 0.5))) for o in batch]
        return np.array(out, dtype=np.float32).reshape(-1, 1) if obs.ndim == 2 else np.array(out[:1], dtype=np.float32)


@pytest.mark.parametrize("case, styles, name", [("case1", {"V2": "normal"}, "V2"), ("case1", {"V2": "aggressive"}, "V2"), ("case3", {"V2": "normal", "V4": "aggressive"}, "V4")])
def test_policy_equal_to_style_model_gives_identical_host_decisions(case, styles, name):
    def decisions(use_policy_model):
        raw = raw_env(scenario=case, styles=styles)
        policy = StylePolicyFromObservation(raw, name)
        model = PolicyResponseModel({name: policy}) if use_policy_model else None
        planner = StackelbergPlanner(game=raw.game, mpc=raw.mpc_config, response_model=model)
        env = StackelbergWrapper(raw, planner=planner)
        env.reset(seed=0)
        out = []
        builtin = StyleFollowerPolicy(raw.game)
        while env.agents:
            agent = env.agent_selection
            obs, _, term, trunc, _ = env.last()
            if term or trunc:
                env.step(None)
                continue
            step = env.last_host_step
            if agent == env.agents[0]:
                out.append((step.decision.alpha, step.decision.accel, step.decision.intention))
            env.step(raw.encode_follower_action(builtin.act(raw.world, raw.index_of(agent), raw.committed)))
        return out, model

    ours, model = decisions(True)
    reference, _ = decisions(False)
    assert len(ours) == len(reference) > 50
    assert ours == reference
    assert model.calls > 0


def test_batched_policy_is_called_once_per_option():
    calls = []

    def batched(obs):
        calls.append(np.asarray(obs).shape)
        return always_brake(obs)

    raw = raw_env(scenario="case1")
    raw.reset()
    model = PolicyResponseModel({"V2": batched})
    grid = raw.game.host_grid()
    r = model.predict_responses(raw.world, 2, -1, grid, 0.8, raw.game)
    assert calls == [(grid.size, 38)] and np.allclose(r, -2.0)

    def single(obs):
        if np.asarray(obs).ndim == 2:
            raise ValueError("one at a time")
        return np.array([1.0])

    model = PolicyResponseModel({"V2": single})
    assert np.allclose(model.predict_responses(raw.world, 2, -1, grid, 0.8, raw.game), 1.0)


@pytest.mark.filterwarnings("ignore:.*recommend using a symmetric and normalized space.*")
@pytest.mark.filterwarnings("ignore:.*Not able to test alternative render modes.*")
@pytest.mark.parametrize("normalize", [False, True])
def test_single_agent_view_passes_gymnasium_check_env(normalize):
    env = FollowerEnv("case1", "V2", reward_style="aggressive", normalize_actions=normalize)
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=3)
    total, steps = 0.0, 0
    while True:
        obs, r, term, trunc, _ = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs) and np.isfinite(r)
        total += r
        steps += 1
        if term or trunc:
            break
    assert steps == 150 or term
    with pytest.raises(ValueError, match="follower must be one of"):
        FollowerEnv("case1", "V7")


def test_cli_run_with_plugged_follower(tmp_path, capsys):
    out = tmp_path / "run.json"
    assert cli_main(["run", "case1", "--style", "V2=aggressive", "--follower", "V2=stackelberg_env.agents.followers.scripted:always_brake", "--json", str(out)]) == 0
    run = json.loads(out.read_text())
    assert run["case"] == "case1" and run["styles"] == {"V2": "aggressive"}
    assert [(c["from_lane"], c["to_lane"]) for c in run["lane_changes"]] == [(2, 1)]
    for key in ("final_lane", "collision", "min_gap_m", "min_ttc_s", "duration_s", "planner_ms_median"):
        assert key in run
    assert "t [s]" in capsys.readouterr().out


def test_bad_policy_specs():
    with pytest.raises(ValueError, match="module:callable"):
        load_policy("not_a_spec")
    with pytest.raises(ValueError, match="cannot import"):
        load_policy("no_such_module_xyz:policy")
    with pytest.raises(ValueError, match="does not exist"):
        load_policy("/nonexistent/model.zip")
    with pytest.raises(ValueError, match="no follower"):
        run_episode("case1", follower_policies={"V9": always_brake})


@pytest.mark.slow
def test_sb3_training_smoke(tmp_path):
    """A few hundred PPO steps on the Gymnasium view, save, reload, and drive V2 with it."""
    import stable_baselines3 as sb3  # the rl extra; the README's test command installs it
    env = FollowerEnv("case1", "V2", reward_style="aggressive", normalize_actions=True)
    model = sb3.PPO("MlpPolicy", env, n_steps=128, batch_size=64, n_epochs=2, seed=0, device="cpu")
    model.learn(total_timesteps=256)
    path = tmp_path / "follower.zip"
    model.save(path)
    policy = load_policy(str(path))
    tr = run_episode("case1", {"V2": "aggressive"}, follower_policies={"V2": policy}, max_steps=30)
    assert len(tr.t) == 30
    a = tr.a_x[:, tr.names.index("V2")]
    assert np.all(np.isfinite(a)) and a.min() >= -4.0 and a.max() <= 3.0
