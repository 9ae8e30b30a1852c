"""The safety rule on worlds (stackelberg_env.agents.safety) and the two dense scenes it fixes.

The dense scenes are the issue's random_scenario(1011, 3, 12) and random_scenario(1002, 2, 12) (a
scan of 60 dense scenes with 2-3 lanes and 12 vehicles) as the generator drew them before its start
rule was tightened (tests/agents/dense_scenes.py); the 500-scene scan is examples/safety_scan.py.
Hand-built worlds: tests/sim/worlds.py (3 lanes of 4 m, centres Y = 10, 6, 2 m; cars 4 x 2 m).
"""

import math

import numpy as np
import pytest

from planners.params import GameConfig
from planners.safety import SafetyRule, max_safe_accel
from stackelberg_env import run_episode
from stackelberg_env.agents.followers import make_follower
from stackelberg_env.agents.safety import path_leaders, safe_accel_limit
from tests.agents.dense_scenes import SCENES
from stackelberg_env.sim.commands import HostCommand
from stackelberg_env.sim.world import world_from_scenario
from tests.sim.worlds import car, make_world

RULE = SafetyRule()


def test_path_leaders_are_the_vehicles_ahead_whose_lateral_extent_overlaps():
    w = make_world([
        car(0.0, 2, 15.0),             # host
        car(20.0, 2, 10.0),            # ahead, same lane
        car(30.0, 1, 10.0),            # ahead, next lane: not in the path
        car(-10.0, 2, 20.0),           # behind
        car(12.0, y=8.1, v=10.0),      # straddling towards the host's lane: 2.1 m off, extents 1 + 1 + 0.2 margin
    ])
    assert path_leaders(w, 0, RULE) == [(1, 16.0), (4, 8.0)]
    assert [j for j, _ in path_leaders(w, 3, RULE)] == [0, 1, 4]
    # a host straddling lanes 1 and 2 has the leaders of both lanes in its path
    w2 = make_world([car(0.0, y=8.0, v=15.0), car(20.0, 2, 10.0), car(30.0, 1, 10.0)])
    assert [j for j, _ in path_leaders(w2, 0, RULE)] == [1, 2]


def test_limit_is_the_tightest_leader_and_inf_without_any():
    w = make_world([car(0.0, 2, 18.0), car(14.0, 2, 10.0), car(40.0, 2, 5.0), car(0.0, 1, 10.0)])
    expected = min(max_safe_accel(10.0, 18.0, 10.0, 0.1, RULE), max_safe_accel(36.0, 18.0, 5.0, 0.1, RULE))
    assert safe_accel_limit(w, 0, RULE) == expected
    assert safe_accel_limit(w, 3, RULE) == math.inf
    assert safe_accel_limit(w, 0, SafetyRule(enabled=False)) == math.inf


@pytest.mark.parametrize("model", ["style", "idm", "level-k"])
def test_built_in_followers_brake_when_a_stop_behind_their_leader_is_at_stake(model):
    # the scene of the issue at t = 0: the cautious V9 is 7.54 m behind V10 and 2.2 m/s faster, the
    # host (lane 2) announces a change into V9's lane; its best response of eq. (22) was +3 m/s^2
    world = world_from_scenario(SCENES[(1002, 2, 12)])
    v9 = world.names.index("V9")
    policy = make_follower(model, GameConfig())
    assert policy.act(world, v9, HostCommand(left=True)) == -4.0


def test_dense_scene_1002_followers_do_not_collide():
    """Before the rule: the cautious V9, engaged by the host's announcement (eq. (12) then weighs only
    the lateral term against the host), accelerated at +3 into V10 and hit it at 1.6 s."""
    tr = run_episode(SCENES[(1002, 2, 12)], max_steps=60)
    assert tr.events == []
    v9 = tr.names.index("V9")
    assert np.nanmax(tr.a_x[:12, v9]) <= 0.0


def test_dense_scene_1011_host_brakes_at_the_bound_until_the_unavoidable_contact():
    """Before the rule: the host braked, then chose +2 m/s^2 at 0.6 s, 1.6 m behind the braking V4
    (eq. (2) saturates once every predicted gap is closed, so braking bought no safety).

    With the rule the host brakes at 4 m/s^2 from t = 0. The contact cannot be avoided by braking:
    V4 brakes at 4 m/s^2 from t = 0 too (behind V2, which brakes behind V11), so the closing speed of
    3.51 m/s stays and the 3.7 m gap is gone after 1.05 s; nor by steering (|a_y| <= 2 m/s^2 moves
    the host < 1.2 m sideways in 1.05 s, less than the 1.8 m that clears V4).
    """
    tr = run_episode(SCENES[(1011, 3, 12)], max_steps=30)
    hv, v4 = 0, tr.names.index("V4")
    k = int(np.flatnonzero(~np.isnan(tr.a_x[:, hv]))[-1])
    assert np.all(tr.a_x[: k + 1, hv] == -4.0)
    assert np.all(tr.a_x[: k + 1, v4] == -4.0)
    gap0 = tr.x[0, v4] - tr.x[0, hv] - 4.8
    closing = tr.v[0, hv] - tr.v[0, v4]
    assert gap0 / closing < 1.1
    assert [e["vehicles"] for e in tr.events] in ([], [["HV", "V4"]])


def test_lateral_guard_steers_back_from_a_car_alongside_only():
    from stackelberg_env.agents.safety import lateral_guard

    # host 0.8 m right of its lane-2 centre (Y = 5.2), drifting right; a car alongside in lane 3
    beside = make_world([car(0.0, y=5.2, v=15.0, phi=-0.02), car(1.0, 3, 15.0)])
    assert lateral_guard(beside, 0, -1.0, 2.0) == pytest.approx(min(max(-2.0 * -0.8 - 2.5 * 15.0 * math.sin(-0.02), -2.0), 2.0))
    assert lateral_guard(beside, 1, -1.0, 2.0) == -1.0  # changing right on purpose: the game's call
    # nobody alongside (the car is 30 m ahead), or the host on its centre line and steady: unchanged
    assert lateral_guard(make_world([car(0.0, y=5.2, v=15.0, phi=-0.02), car(30.0, 3, 15.0)]), 0, -1.0, 2.0) == -1.0
    assert lateral_guard(make_world([car(0.0, 2, 15.0), car(1.0, 3, 15.0)]), 0, -0.5, 2.0) == -0.5


def test_lateral_guard_keeps_the_host_off_the_roads_edge():
    from stackelberg_env.agents.safety import lateral_guard

    # 4 m lanes: the host in lane 3 (the rightmost, centre Y = 2.0) 0.5 m toward the edge, drifting
    # there, nobody near: the edge counts as a side it may not drift to
    drifting = make_world([car(0.0, y=1.5, v=15.0, phi=-0.02), car(-200.0, 1, 15.0)])
    assert lateral_guard(drifting, 0, -1.0, 2.0) == pytest.approx(-2.0 * -0.5 - 2.5 * 15.0 * math.sin(-0.02))
    # within the deadband its sideways motion alone does not trigger it (a change arriving in lane 3)
    assert lateral_guard(make_world([car(0.0, y=1.8, v=15.0, phi=-0.02), car(-200.0, 1, 15.0)]), 0, -1.0, 2.0) == -1.0
    # in the middle lane with nobody alongside: unchanged, as before
    assert lateral_guard(make_world([car(0.0, y=5.5, v=15.0, phi=-0.02), car(-200.0, 1, 15.0)]), 0, -1.0, 2.0) == -1.0


@pytest.mark.parametrize("seed, lanes, n", [(1032, 3, 25), (1285, 4, 29)])
def test_dense_scenes_where_the_field_pushed_the_host_into_a_car_alongside(seed, lanes, n):
    """Before the keep-clear rule the host, keeping its lane, drifted 1.5 m sideways (the potential
    field of a close car ahead / a fast car behind in its lane) into a car alongside (t = 1.6 s and
    1.9 s; scenes of examples/safety_scan.py)."""
    tr = run_episode(SCENES[seed, lanes, n], max_steps=30)
    assert tr.events == []
