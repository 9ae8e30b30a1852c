"""A custom observer's output is checked by the environment (shape, dtype, finiteness, its Box) at
reset and at every observation; the built-in observers are not re-checked."""

import numpy as np
import pytest

from stackelberg_env import FollowerEnv, HOST, raw_env
from stackelberg_env.envs.parallel import parallel_env
from stackelberg_env.observations import OutputCheck, is_builtin, make_observer


class Faulty:
    """The default observer with a fault injected from cycle ``after`` on (t >= after * dt), in the
    followers' rows only with ``followers_only``."""

    def __init__(self, fault, after=0, build_all=True, followers_only=False):
        inner = make_observer("kinematics")
        self.inner, self.fault, self.after, self.followers_only = inner, fault, after, followers_only
        self.space_low, self.space_high, self.slices = inner.space_low, inner.space_high, inner.slices
        if build_all:
            self.build_all = self._build_all

    def build(self, world, index, *args):
        obs = self.inner.build(world, index, *args)
        broken = world.t >= self.after * 0.1 - 1e-9 and not (self.followers_only and index == 0)
        return self.fault(obs.copy()) if broken else obs

    def _build_all(self, world, *args):
        rows = self.inner.build_all(world, *args)
        return self.fault(rows.copy()) if world.t >= self.after * 0.1 - 1e-9 else rows


def nan(obs):
    obs[3] = np.nan
    return obs


def too_high(obs):
    obs[0] = 1e6
    return obs


# (fault, what the message says of one observation, what it says of a build_all batch)
FAULTS = [
    (lambda obs: obs[:-1], r"shape \(37,\), not \(38,\) \(its space_low/space_high\)", r"shape \(7, 38\), not \(8, 38\)"),
    (lambda obs: obs.astype(np.float64), r"dtype float64, not float32 \(the Box's dtype\)", "dtype float64, not float32"),
    (nan, r"non-finite values at \[\[3\]\]", r"non-finite values at \[\[3, 0\], \[3, 1\]"),
    (too_high, r"1000000\.0 at \[0\], outside its Box \[0\.0, 60\.0\]", r"1000000\.0 at \[0, 0\], outside its Box \[0\.0, 60\.0\]"),
    (lambda obs: obs.tolist(), "a list, not a numpy array", "a list, not a numpy array"),
]
FAULT_IDS = ["shape", "dtype", "nan", "outside", "list"]


@pytest.mark.parametrize("fault, problem, _", FAULTS, ids=FAULT_IDS)
def test_a_faulty_observer_is_refused_at_reset(fault, problem, _):
    env = raw_env(scenario="case1", observation=Faulty(fault))
    with pytest.raises(ValueError, match=rf"observation: the custom observer Faulty returned {problem} for host_0 at t = 0 s"):
        env.reset(seed=0)


@pytest.mark.parametrize("fault, problem, batch_problem", FAULTS, ids=FAULT_IDS)
@pytest.mark.parametrize(
    "kwargs, build_all, whose",
    [
        (dict(scenario="case1"), True, "vehicle_1 at t = 0.2 s"),  # one by one (below the batch size)
        (dict(scenario="random", random_vehicles=8), False, "vehicle_1 at t = 0.2 s"),  # no build_all: one by one
        (dict(scenario="random", random_vehicles=8), True, r"build_all at t = 0.2 s \(8 rows, one per vehicle, host first\)"),
    ],
    ids=["small scene", "no build_all", "build_all"],
)
def test_a_fault_later_in_the_episode_is_caught_at_the_observation(fault, problem, batch_problem, kwargs, build_all, whose):
    env = raw_env(observation=Faulty(fault, after=2, build_all=build_all, followers_only=True), **kwargs)
    env.reset(seed=0)
    problem = batch_problem if "build_all" in whose else problem
    with pytest.raises(ValueError, match=rf"custom observer Faulty returned {problem}.* for {whose}"):
        for agent in env.agent_iter(max_iter=200):
            obs, _, term, trunc, _ = env.last()
            env.step(None if term or trunc else (np.zeros(4, dtype=np.float32) if agent == HOST else np.zeros(1, dtype=np.float32)))
    assert abs(env.world.t - 0.2) < 1e-9  # caught in the cycle the fault begins


def test_the_gym_and_parallel_views_check_too():
    with pytest.raises(ValueError, match="custom observer Faulty returned non-finite"):
        FollowerEnv("case1", "V2", observation=Faulty(nan)).reset(seed=0)
    with pytest.raises(ValueError, match="custom observer Faulty returned non-finite"):
        parallel_env(scenario="case1", observation=Faulty(nan)).reset(seed=0)


def test_a_correct_custom_observer_gives_the_default_observations():
    custom, default = raw_env(scenario="random", random_vehicles=8, observation=Faulty(lambda obs: obs)), raw_env(scenario="random", random_vehicles=8)
    for env in (custom, default):
        env.reset(seed=4)
        env.step(np.zeros(4, dtype=np.float32))
    for agent in custom.agents:
        np.testing.assert_array_equal(custom.observe(agent), default.observe(agent))


def test_an_unbounded_box_still_refuses_infinities():
    class Unbounded(Faulty):
        def __init__(self):
            super().__init__(lambda obs: np.full_like(obs, np.inf))
            self.space_high = np.full_like(self.inner.space_high, np.inf)

    with pytest.raises(ValueError, match="non-finite values"):
        raw_env(scenario="case1", observation=Unbounded()).reset(seed=0)


def test_only_the_built_in_observer_classes_skip_the_check():
    assert is_builtin(make_observer("kinematics")) and is_builtin(make_observer("occupancy_grid"))
    assert not is_builtin(Faulty(nan))
    check = OutputCheck(make_observer("kinematics"))
    with pytest.raises(ValueError, match="returned shape"):
        check(np.zeros(3, dtype=np.float32), "a test")
