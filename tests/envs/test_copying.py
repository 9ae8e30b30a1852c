"""Environments pickle and deep-copy: a copy branches off (stepping it leaves the original as it
was) and continues bit-identically to the original under the same actions."""

import copy
import pickle

import numpy as np
import pytest

from stackelberg_env.envs.aec import raw_env
from stackelberg_env.envs.gym_follower import FollowerEnv
from stackelberg_env.envs.parallel import parallel_env

COPIES = {"deepcopy": copy.deepcopy, "pickle": lambda e: pickle.loads(pickle.dumps(e))}


def _world_bits(env) -> tuple:
    raw = env if isinstance(env, raw_env) else (env.raw if hasattr(env, "raw") else env._raw)
    w = raw.world
    return (w.t, w.x.tobytes(), w.y.tobytes(), w.v.tobytes())


def _aec_actions(env, k):
    """k AEC steps with actions that depend only on the step count and the agent."""
    out = []
    for j in range(k):
        agent = env.agent_selection
        space = env.action_space(agent)
        done = env.terminations[agent] or env.truncations[agent]
        action = None if done else np.clip(np.full(space.shape, np.sin(j + len(agent)), dtype=np.float32), space.low, space.high)
        env.step(action)
        out.append((agent, env.observe(agent).tobytes() if agent in env.agents else None, dict(env.rewards)))
    return out


def _parallel_steps(env, k):
    out = []
    for j in range(k):
        if not env.agents:
            break
        actions = {a: np.array([np.sin(j + i)], dtype=np.float32) for i, a in enumerate(env.agents)}
        obs, rew, term, trunc, info = env.step(actions)
        out.append(({a: o.tobytes() for a, o in obs.items()}, rew, term, trunc))
    return out


def _follower_steps(env, k):
    out = []
    for j in range(k):
        obs, r, term, trunc, info = env.step(np.array([np.sin(j)], dtype=np.float32))
        out.append((obs.tobytes(), r, term, trunc))
        if term or trunc:
            break
    return out


CASES = {
    "aec": (lambda: raw_env("case1"), lambda e: e.reset(seed=3), _aec_actions),
    "parallel": (lambda: parallel_env("random", random_vehicles=(3, 6)), lambda e: e.reset(seed=3), _parallel_steps),
    "follower": (lambda: FollowerEnv("case1", "V2"), lambda e: e.reset(seed=3), _follower_steps),
}


@pytest.mark.parametrize("how", list(COPIES))
@pytest.mark.parametrize("kind", list(CASES))
def test_a_copy_branches_off_and_continues_bit_identically(kind, how):
    make, reset, run = CASES[kind]
    original = make()
    reset(original)
    run(original, 7)
    branch = COPIES[how](original)
    before = _world_bits(original)
    run(branch, 12)  # the branch goes its own way ...
    assert _world_bits(original) == before  # ... and the original did not move
    twin = COPIES[how](original)
    assert run(original, 12) == run(twin, 12)
    assert _world_bits(original) == _world_bits(twin)
