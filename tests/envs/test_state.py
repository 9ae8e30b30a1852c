"""``state()`` / ``state_space``: the global state for centralized critics, a documented function of the world."""

import numpy as np
import pytest

from stackelberg_env.envs.aec import raw_env
from stackelberg_env.envs.parallel import parallel_env
from stackelberg_env.envs.state import SLOT_FEATURES


def _expected(raw) -> np.ndarray:
    """The layout of the env card (stackelberg_env.envs.state), written again from the world."""
    w, agents = raw.world, raw.possible_agents
    out = []
    for agent in agents:
        if agent not in raw._index:
            out += [0.0] * 7
            continue
        i = raw._index[agent]
        q = raw.game.host_weights if i == 0 else w.styles[i].weights
        out += [1.0, w.x[i] - w.x[0], w.y[i], w.v[i], q.safety, q.comfort, q.efficiency]
    c = raw.committed
    out += [c.a_x, c.a_y, float(c.left), float(c.right), raw.steps / raw.max_steps]
    return np.array(out, dtype=np.float32)


def test_the_aec_state_lies_in_its_space_and_is_the_world_read_out():
    env = raw_env("case1")
    env.reset(seed=0)
    assert env.state_space.shape == (7 * len(env.possible_agents) + 5,) and env.state_space.dtype == np.float32
    for _ in range(3 * len(env.agents)):
        agent = env.agent_selection
        space = env.action_space(agent)
        env.step(np.clip(np.full(space.shape, 0.7, dtype=np.float32), space.low, space.high))
        s = env.state()
        assert s.dtype == np.float32 and env.state_space.contains(s)
        np.testing.assert_array_equal(s, _expected(env))
    assert env.state()[-1] == pytest.approx(3 / env.max_steps)
    assert env.committed.right or env.committed.left  # 0.7 > 0.5 announces both sides the road has


def test_the_parallel_state_has_absent_agents_as_zero_slots():
    env = parallel_env("random", random_vehicles=(3, 8))
    sizes = set()
    for seed in range(6):
        env.reset(seed=seed)
        s = env.state()
        assert env.state_space.contains(s)
        np.testing.assert_array_equal(s, _expected(env.raw))
        present = s[0 : 7 * len(env.raw.possible_agents) : len(SLOT_FEATURES)]  # host slot included
        assert present.sum() == len(env.raw.scenario.vehicles)
        sizes.add(int(present.sum()))
        env.step({a: np.array([1.0], dtype=np.float32) for a in env.agents})
        np.testing.assert_array_equal(env.state(), _expected(env.raw))
    assert len(sizes) > 1


def test_state_before_reset_is_refused():
    with pytest.raises(RuntimeError, match="reset"):
        raw_env("case1").state()
