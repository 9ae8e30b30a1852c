"""Built-in lane-changing followers: the safety gate, the "mobil" model, the style-weighted choice."""

import numpy as np
import pytest

from planners.idm import IDMParams, MobilFollowerParams, MobilSide, mobil_follower_choice
from planners.params import GameConfig

from stackelberg_env.agents.followers import make_follower
from stackelberg_env.agents.followers.lanes import style_lane_costs
from stackelberg_env.agents.safety import _band_leaders, change_is_safe, path_leaders, safe_accel_limit
from stackelberg_env.envs.aec import raw_env
from stackelberg_env.envs.driving import FollowerDriver
from stackelberg_env.scenarios import get_scenario, random_scenario
from stackelberg_env.sim.commands import HostCommand
from stackelberg_env.sim.world import begin_lane_changes, collisions
from tests.sim.worlds import car, make_world

GAME = GameConfig()
RULE = GAME.safety


def test_the_gate_refuses_a_gap_the_rule_calls_unsafe_for_the_changer_or_its_new_follower():
    # V1 in lane 2 wants lane 1; V2 in lane 1 is the new follower (behind) and V3 the new leader
    def world(rear_x, rear_v, front_x, front_v):
        return make_world([car(-200.0, 3), car(0.0, 2, v=15.0), car(rear_x, 1, v=rear_v), car(front_x, 1, v=front_v)])

    assert change_is_safe(world(-40.0, 15.0, 40.0, 15.0), 1, -1, RULE)
    assert not change_is_safe(world(-8.0, 25.0, 40.0, 15.0), 1, -1, RULE)  # fast car just behind
    assert not change_is_safe(world(-40.0, 15.0, 6.0, 5.0), 1, -1, RULE)  # slow car just ahead
    assert not change_is_safe(world(-1.0, 15.0, 40.0, 15.0), 1, -1, RULE)  # alongside
    assert not change_is_safe(make_world([car(0.0, 1), car(10.0, 1, v=15.0)]), 1, -1, RULE)  # no lane 0
    # the band swept includes the origin lane: a leader there too close for the rule blocks the change
    w = make_world([car(-200.0, 3), car(0.0, 2, v=20.0), car(25.0, 2, v=12.0)])
    assert not change_is_safe(w, 1, -1, RULE)


def test_a_signalling_vehicle_is_in_the_path_of_the_target_lanes_drivers_from_the_signal_on():
    w = make_world([car(-200.0, 3), car(20.0, 2, v=10.0), car(0.0, 1, v=15.0)])
    assert path_leaders(w, 2, RULE) == [] and safe_accel_limit(w, 2, RULE) == np.inf
    signalled = begin_lane_changes(w, {1: -1})
    assert [j for j, _ in path_leaders(signalled, 2, RULE)] == [1]
    assert safe_accel_limit(signalled, 2, RULE) < np.inf
    # and the changer keeps the target lane's vehicle ahead in its own path
    ahead = begin_lane_changes(make_world([car(-200.0, 3), car(0.0, 2, v=15.0), car(30.0, 1, v=10.0)]), {1: -1})
    assert [j for j, _ in path_leaders(ahead, 1, RULE)] == [2]


def test_mobil_follower_choice_and_presets():
    free = MobilSide(0.0, 1.0, 0.0, 0.0, 0.0, 0.0)  # gains 1 m/s^2, nobody else affected
    p = MobilFollowerParams()
    assert mobil_follower_choice({-1: free, 1: free}, 15.0, p) == -1  # a tie goes left
    assert mobil_follower_choice({-1: free, 1: free}, 15.0, MobilFollowerParams.keep_right()) == 1
    braking = MobilSide(0.0, 1.0, 0.0, -5.0, 0.0, 0.0)  # the new follower would brake at 5 > b_safe
    assert mobil_follower_choice({-1: braking}, 15.0, p) == 0
    small = MobilSide(0.0, 0.05, 0.0, 0.0, 0.0, 0.0)  # below a_th
    assert mobil_follower_choice({1: small}, 15.0, p) == 0
    he = MobilFollowerParams.highway_env()
    assert he.mobil.politeness == 0.0 and he.mobil.max_braking_imposed == 2.0 and he.idm == IDMParams.highway_env()
    assert mobil_follower_choice({-1: free}, 0.5, he) == 0  # below highway-env's 1 m/s
    with pytest.raises(ValueError, match="right_bias"):
        MobilFollowerParams(right_bias=-0.1)
    with pytest.raises(ValueError, match="idm"):
        MobilFollowerParams(idm="fast")


def test_the_mobil_follower_overtakes_a_slow_leader_into_a_free_lane_only_when_it_is_safe():
    policy = make_follower("mobil", GAME)
    cmd = HostCommand()
    slow = [car(-300.0, 3), car(0.0, 2, v=20.0, cruise=25.0), car(45.0, 2, v=12.0)]
    w = make_world(slow, t=0.9)  # t / dt + index = 10: a decision instant of V1
    assert policy.lane_command(w, 1, cmd) in (-1, 1)
    w = make_world([car(-300.0, 3, v=20.0), car(0.0, 2, v=20.0, cruise=25.0), car(45.0, 2, v=12.0), car(-6.0, 1, v=24.0), car(-6.0, 3, v=24.0)], t=0.9)
    assert policy.lane_command(w, 1, cmd) == 0  # both target lanes have a fast car right behind
    # not at other instants, not the non-reactive
    assert policy.lane_command(make_world(slow, t=0.5), 1, cmd) == 0
    still = [car(-300.0, 3), car(0.0, 2, v=20.0, cruise=25.0, reactive=False), car(45.0, 2, v=12.0)]
    assert policy.lane_command(make_world(still, t=0.9), 1, cmd) == 0


def test_style_lane_costs_make_aggressive_accept_a_gap_cautious_refuses():
    # V1 behind a slower leader; the left lane is free ahead but has a car 12 m behind
    w = make_world([car(-300.0, 3), car(0.0, 2, v=18.0, cruise=24.0), car(30.0, 2, v=14.0), car(-12.0, 1, v=18.0)])
    costs = {s: style_lane_costs(w, 1, GAME, make_world([car(0.0, 2, style=s)]).styles[0].weights) for s in ("aggressive", "normal", "cautious")}
    assert costs["aggressive"][-1] < costs["aggressive"][0]
    assert costs["cautious"][-1] > costs["cautious"][0]


def _changes(style, seed, n=14, steps=100):
    """Changes started in one seeded random scene (every follower of ``style``) and the bumper gap to
    the nearest vehicle in the band each one sweeps, checked against the safety gate on the way."""
    base = random_scenario(seed, 3, n)
    env = raw_env(scenario=get_scenario(base, {v.name: style for v in base.vehicles[1:]}), follower_lane_changes=True, max_steps=steps)
    env.reset(seed=seed)
    driver, gaps, crashes = FollowerDriver(env), [], 0
    while env.agents:
        agent = env.agent_selection
        if env.terminations[agent] or env.truncations[agent]:
            env.step(None)
            continue
        if agent == "host_0":  # the host keeps its lane, braking as the rule requires
            env.step(np.array([max(min(0.0, safe_accel_limit(env.world, 0, RULE)), -4.0), 0, 0, 0], dtype=np.float32))
            continue
        before = env.world
        env.step(driver.action(agent))
        if env.world is before:
            continue
        crashes += len(collisions(env.world))
        for i, m in enumerate(env.world.maneuvers):
            if m is not None and abs(m.t_signal - before.t) < 1e-9:
                assert change_is_safe(before, i, m.direction, RULE)
                band = m.band(0.5 * float(before.width[i]))
                found = [g for _, g in _band_leaders(before, i, band, RULE)] + [g for _, g in _band_leaders(before, i, band, RULE, behind=True)]
                gaps.append(min(found, default=np.inf))
    return gaps, crashes


def test_styles_differ_visibly_aggressive_changes_more_and_accepts_smaller_gaps():
    found = {}
    for style in ("aggressive", "cautious"):
        runs = [_changes(style, seed) for seed in range(6)]
        found[style] = np.array([g for gaps, _ in runs for g in gaps])
        assert sum(c for _, c in runs) == 0  # no collision among built-in drivers
    aggressive, cautious = found["aggressive"], found["cautious"]
    assert aggressive.size > 1.2 * cautious.size > 0
    assert aggressive.min() < cautious.min()
    assert np.median(aggressive[np.isfinite(aggressive)]) < np.median(cautious[np.isfinite(cautious)])
