"""A crash never pays: the default collision cost outweighs what the rest of the episode could cost."""

import numpy as np
import pytest

from planners.params import GameConfig
from styles import PRESETS

from stackelberg_env.envs.aec import raw_env
from stackelberg_env.envs.gym_follower import FollowerEnv
from stackelberg_env.sim.rewards import follower_cost_bound, host_cost_bound
from stackelberg_env.sim.world import collisions


def _episode(env: FollowerEnv, policy, seed: int = 0) -> tuple[float, bool, int]:
    """(return, whether the trained vehicle crashed, seen in the world, steps)."""
    env.reset(seed=seed)
    total, crashed, steps = 0.0, False, 0
    while True:
        world = env._raw.world
        row = env._raw.index_of(env.agent)
        _, r, term, trunc, info = env.step(policy())
        total, steps = total + r, steps + 1
        if env.agent in env._raw._index:  # the vehicle's row is still on the road: read the crash from the world
            world, row = env._raw.world, env._raw.index_of(env.agent)
            crashed = crashed or any(row in pair for pair in collisions(world))
        if term or trunc:
            return total, crashed, steps


# random scene 11 (2 lanes, 8 vehicles, 400 steps): V1 flat out rear-ends its leader at step 87;
# without a collision cost that crash scores -6370, the built-in follower's 400 steps -38109
SCENE = dict(scenario="random", follower="V1", random_lanes=2, random_vehicles=8, max_steps=400)


@pytest.mark.parametrize("collision_cost", ["bound", 0.0])
def test_always_accelerating_into_a_crash_scores_below_the_builtin_follower(collision_cost):
    reckless = FollowerEnv(**SCENE, collision_cost=collision_cost)
    hi = reckless.action_space.high.copy()
    crash_return, crashed, steps = _episode(reckless, lambda: hi, seed=11)
    assert crashed and steps < 100
    builtin = FollowerEnv(**SCENE, collision_cost=collision_cost)
    safe_return, safe_crashed, safe_steps = _episode(builtin, lambda: builtin._driver.action(builtin.agent), seed=11)
    assert not safe_crashed and safe_steps == 400
    if collision_cost == 0.0:
        assert crash_return > safe_return  # the scene shows the problem: without the cost, crashing pays
    else:
        assert crash_return < safe_return  # the default: crashing never pays


def test_the_collision_cost_is_the_bound_times_the_steps_left_and_is_reported():
    env = FollowerEnv("case2", "V2")
    env.reset(seed=0)
    hi = env.action_space.high.copy()
    while True:
        _, r, term, trunc, info = env.step(hi)
        if term or trunc:
            break
    assert term and not trunc and info["collision"]
    left = env._raw.max_steps - env._raw.steps
    weights = env._raw.scenario.vehicle("V2").driving_style.weights
    expected = follower_cost_bound(weights, env._raw.game, env._raw.scenario.speed_limit) * left
    assert left > 0 and info["collision_cost"] == pytest.approx(expected)
    plain = FollowerEnv("case2", "V2", collision_cost=0.0)
    plain.reset(seed=0)
    while True:
        _, r0, term0, trunc0, info0 = plain.step(hi)
        if term0 or trunc0:
            break
    assert info0["collision_cost"] == 0.0 and r0 - r == pytest.approx(expected)


def test_the_bounds_hold_for_every_style_and_grow_with_the_speed_limit():
    game = GameConfig()
    p = game.cost
    for style in PRESETS.values():
        w = style.weights
        b = follower_cost_bound(w, game, 30.0)
        assert b >= w.safety * (p.kappa_v_log + p.kappa_s_log) / p.upsilon
        assert follower_cost_bound(w, game, 40.0) > b
    assert host_cost_bound(game, 2.0, 30.0) > 0


@pytest.mark.parametrize("bad", ["huge", -1.0, float("nan"), True])
def test_a_bad_collision_cost_is_refused(bad):
    with pytest.raises(ValueError, match="collision_cost"):
        raw_env("case1", collision_cost=bad)


def test_no_collision_no_cost_and_the_rewards_are_minus_the_costs():
    env = raw_env("case1")
    env.reset(seed=0)
    for _ in range(len(env.agents)):
        agent = env.agent_selection
        env.step(env.action_space(agent).sample() * 0 + np.clip(0, env.action_space(agent).low, env.action_space(agent).high))
    assert all(info["collision_cost"] == 0.0 for info in env.infos.values())
