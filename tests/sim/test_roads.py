"""The world on roads beyond a straight segment (issue 26): the straight road's bits unchanged,
the curvature in the kinematics, and the end-of-lane rule (event, safety cap, the host's game)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from planners.game import prepare_tables
from planners.params import GameConfig
from planners.potential_field import RoadField
from planners.road import LaneSpan, RoadGeometry, Segment

from stackelberg_env.agents.safety import safe_accel_limit
from stackelberg_env.envs.aec import raw_env
from stackelberg_env.rollout.episode import run_episode
from stackelberg_env.scenarios import case1, get_scenario, random_scenario
from stackelberg_env.sim.perception import host_context
from stackelberg_env.sim.world import advance, lane_end_ahead, lane_end_hits, world_from_scenario
from tests.sim.worlds import car, centre, make_world

ARC = RoadGeometry(3, 4.0, (Segment(2000.0, 1.0 / 300.0),), -100.0)
DROP = RoadGeometry(3, 4.0, spans=(LaneSpan(3, end=100.0),))


def _on(world, geometry):
    return replace(world, road=RoadField(world.road.n_lanes, lane_width=world.road.lane_width, vehicle_width=2.0, geometry=geometry))


def test_a_straight_road_with_a_geometry_steps_the_same_bits():
    w = make_world([car(0.0, 2, 20.0, phi=0.02), car(30.0, 2, 15.0), car(-5.0, 1, 12.0)])
    a_x = np.array([1.0, -0.5, 0.3])
    for geometry in (RoadGeometry(3, 4.0), RoadGeometry(3, 4.0, spans=(LaneSpan(3, end=500.0),))):
        plain, other = advance(w, a_x, 0.7, 0.1), advance(_on(w, geometry), a_x, 0.7, 0.1)
        for name in ("x", "y", "v", "phi"):
            assert getattr(plain, name).tobytes() == getattr(other, name).tobytes()


def test_an_episode_on_a_straight_road_spec_is_the_episode_without_one():
    """``road={}`` (the straight road as a spec) gives the recorded trajectory of no road at all, bit for bit."""
    a, b = run_episode("case1", {"V2": "normal"}, max_steps=40), run_episode("case1", {"V2": "normal"}, max_steps=40, road={})
    assert b.scenario.road is not None and not b.scenario.road.curved
    for name in ("x", "y", "v", "phi", "a_x", "host_a_y", "rewards"):
        assert getattr(a, name).tobytes() == getattr(b, name).tobytes(), name


def test_followers_follow_their_lane_on_a_bend_at_their_speed():
    w = _on(make_world([car(0.0, 2, 20.0), car(10.0, 1, 15.0), car(-10.0, 3, 15.0)]), ARC)
    nxt = advance(w, np.zeros(3), float(20.0**2 / 300.0 / (1 - centre(2) / 300.0)), 0.1)
    for i in (1, 2):
        d = float(w.y[i])
        assert float(nxt.y[i]) == d and float(nxt.phi[i]) == 0.0  # they keep the lane and the road's heading
        assert float(nxt.x[i] - w.x[i]) == pytest.approx(0.1 * 15.0 / (1.0 - d / 300.0), rel=1e-12)
        x0, y0 = ARC.to_xy(w.x[i], d)
        x1, y1 = ARC.to_xy(nxt.x[i], d)
        assert float(np.hypot(x1 - x0, y1 - y0)) == pytest.approx(1.5, rel=1e-5)  # 0.1 s at 15 m/s in the plane
    assert abs(float(nxt.phi[0])) < 1e-3  # the host's a_y held the bend: its heading to the road stays ~0


def test_the_host_that_does_not_steer_leaves_a_bend_outward():
    w = _on(make_world([car(0.0, 2, 20.0)]), ARC)
    for _ in range(20):
        w = advance(w, np.zeros(1), 0.0, 0.1)
    assert float(w.phi[0]) == pytest.approx(-2.0 * 20.0 / (300.0 - centre(2)) , rel=0.05)  # the road turned 2 s of kappa s' under it
    assert float(w.y[0]) < centre(2) - 1.0


def test_reaching_the_end_of_ones_lane_is_an_event_and_only_then():
    w = _on(make_world([car(0.0, 1, 10.0), car(97.8, 3, 5.0), car(98.0, 2, 5.0), car(101.0, v=5.0, y=centre(2) - 1.5)]), DROP)
    # V1 (lane 3, front bumper at 99.8) not yet; V2 in lane 2 goes on; V3's centre is in lane 2 although a corner is over lane 3
    assert lane_end_hits(w) == []
    w2 = advance(w, np.zeros(4), 0.0, 0.1)  # V1's front passes s = 100 in lane 3
    assert lane_end_hits(w2) == [1]
    assert lane_end_ahead(w, 1) == 100.0 and lane_end_ahead(w, 2) is None and lane_end_ahead(w, 0) is None


def test_the_safety_cap_stops_a_driver_before_the_end_of_its_lane():
    w = _on(make_world([car(-200.0, 1, 10.0), car(0.0, 3, 18.0)]), DROP)
    rule = GameConfig().safety
    gaps = []
    for _ in range(200):
        cap = safe_accel_limit(w, 1, rule, 0.1)
        w = advance(w, np.array([0.0, min(1.0, cap)]), 0.0, 0.1)  # it wants to accelerate; the cap says no
        assert lane_end_hits(w) == []
        gaps.append(100.0 - float(w.x[1]) - 2.0)
    assert float(w.v[1]) == 0.0 and 0.0 < gaps[-1] < 2.0


def test_the_hosts_game_sees_the_end_as_a_standing_car_and_a_deadline():
    config = GameConfig()
    weights = lambda j: config.host_weights  # noqa: E731
    near, far = (_on(make_world([car(x, 3, 18.0), car(x - 30.0, 2, 18.0)]), DROP) for x in (40.0, -120.0))
    s_near, s_far = host_context(near, config, weights).situation, host_context(far, config, weights).situation
    assert s_near.lane_ends == ((0, 100.0),) and s_near.ahead.v == 0.0 and s_near.ahead.x == pytest.approx(102.0)
    stay_near, stay_far = prepare_tables(s_near, config).stay, prepare_tables(s_far, config).stay
    assert stay_near.min() > stay_far.min() + 5.0  # staying costs more as the end comes near
    past = _on(make_world([car(120.0, 2, 18.0)]), DROP)
    s_past = host_context(past, config, weights).situation
    assert s_past.n_lanes == 2 and s_past.right is None and s_past.lane_ends == ()  # the lane has gone: no side to change to


def test_the_env_ends_a_vehicle_at_a_lane_end_like_a_crash():
    sc = get_scenario("lane_drop")
    env = raw_env(scenario=replace(sc, vehicles=(replace(sc.vehicles[0], x=150.0, speed=20.0),) + sc.vehicles[1:]))
    env.reset(seed=0)
    info = None
    for _ in range(40):
        for agent in env.agent_iter(env.num_agents):
            obs, reward, term, trunc, info = env.last()
            action = None if term or trunc else (np.array([2.0, 0.0, 0.0, 0.0], dtype=np.float32) if agent == "host_0" else np.array([0.0], dtype=np.float32))
            env.step(action)
        if not env.agents or env.terminations.get("host_0"):
            break
    assert env.infos["host_0"]["lane_end"] and env.infos["host_0"]["collision"] and env.terminations["host_0"]
    assert int(env.world.lanes()[0]) == 3 and float(env.world.x[0] + 2.4) > 180.0


def test_scenarios_refuse_a_start_in_a_lane_that_does_not_exist_there():
    sc = case1()
    with pytest.raises(ValueError, match=r"starts in lane 2 at x = 0.0, where that lane does not exist \(it exists for -inf <= s <= -10.0\)"):
        replace(sc, road={"lanes": [{"lane": 2, "end": -10.0}]})


def test_random_scenes_draw_the_same_vehicles_whatever_road_they_draw():
    base = random_scenario(7, 3, 8)
    assert random_scenario(7, 3, 8, road="straight") == base and base.road is None
    for kind in ("curve", "lane_drop", "any"):
        other = random_scenario(7, 3, 8, road=kind)
        assert other.vehicles == base.vehicles
    bend = random_scenario(7, 3, 8, road="curve").road
    assert bend.curved and 1 / 1000 <= abs(bend.segments[0].curvature) <= 1 / 300
    drop = random_scenario(7, 3, 8, road="lane_drop").road
    front = max([v.x for v in base.vehicles if v.lane == 3], default=0.0)
    assert drop.lane_ends()[0][0] == 3 and drop.lane_ends()[0][1] >= front + 60.0
    with pytest.raises(ValueError, match="road must be one of"):
        random_scenario(7, 3, 8, road="spiral")


def test_world_from_a_scenario_carries_its_road():
    w = world_from_scenario(replace(case1(), road={"curvature": 0.002}))
    assert w.road.curved and w.road.geometry.segments[0].curvature == 0.002


def test_in_a_lane_that_ends_the_host_announces_the_side_that_goes_on():
    from planners.game import decide

    config = GameConfig()
    w = _on(make_world([car(-150.0, 3, 15.0)]), DROP)  # nobody around, the end 250 m ahead: nothing to gain in lane 2 but time
    situation = host_context(w, config, lambda j: config.host_weights).situation
    assert situation.lane_ends == ((0, 100.0),)
    decision = decide(situation, config)
    assert -1 in decision.intention
    free = host_context(make_world([car(-150.0, 3, 15.0)]), config, lambda j: config.host_weights).situation
    assert decide(free, config).intention == ()  # the same road without the end: no reason to signal


def test_cli_runs_on_a_bend(tmp_path, capsys):
    from stackelberg_env.cli import main
    from stackelberg_env.strict_json import loads_strict

    out = tmp_path / "run.json"
    assert main(["run", "case1", "--road", "curvature=0.002", "--duration", "1", "--json", str(out)]) == 0
    run = loads_strict(out.read_text())
    assert run["provenance"]["scenario"]["road"]["segments"][0]["curvature"] == 0.002


def test_a_corner_over_a_lane_beyond_its_end_is_off_the_road():
    from stackelberg_env.sim.world import off_road

    inside = _on(make_world([car(120.0, v=10.0, y=centre(2) - 1.5)]), DROP)  # lane 2, its right corners at 3.5 m < 4 m
    assert off_road(inside, 0)
    before = _on(make_world([car(50.0, v=10.0, y=centre(2) - 1.5)]), DROP)  # the same, where lane 3 still exists
    assert not off_road(before, 0) and not off_road(_on(make_world([car(120.0, 2, 10.0)]), DROP), 0)


RAMP = RoadGeometry(3, 4.0, spans=(LaneSpan(3, begin=50.0, end=300.0),))


def test_a_lane_is_open_for_a_change_only_where_it_is_there_for_the_whole_change():
    from stackelberg_env.sim.world import lane_exists_at, lane_open_for_change

    # V1..V4 in lane 2 at 10 m/s: before the ramp lane begins, on it, near its end, after its end
    w = _on(make_world([car(-300.0, 1, 10.0), car(20.0, 2), car(100.0, 2), car(270.0, 2), car(320.0, 2)]), RAMP)
    assert [lane_exists_at(w, i, 3) for i in range(1, 5)] == [False, True, True, False]
    # a change at 10 m/s takes SIGNAL_TIME + change_duration(4 m), so it needs about 40 m of lane
    assert [lane_open_for_change(w, i, 3) for i in range(1, 5)] == [False, True, False, False]
    assert all(lane_open_for_change(w, i, 1) for i in range(1, 5))  # lanes that go on
    assert not lane_open_for_change(w, 1, 0) and not lane_open_for_change(w, 1, 4)  # off the cross-section


def test_no_change_starts_toward_a_lane_that_is_not_there_and_built_ins_call_it_unsafe():
    from stackelberg_env.agents.safety import change_is_safe
    from stackelberg_env.sim.world import begin_lane_changes

    w = _on(make_world([car(-300.0, 1, 10.0), car(20.0, 2), car(100.0, 2), car(270.0, 2)]), RAMP)
    rule = GameConfig().safety
    assert [change_is_safe(w, i, 1, rule) for i in (1, 2, 3)] == [False, True, False]
    assert not change_is_safe(w, 1, 1, replace(rule, enabled=False))  # a missing lane is never safe
    out = begin_lane_changes(w, {1: 1, 2: 1, 3: 1})  # a learned policy's commands: ignored where the lane is missing
    assert out.maneuver(1) is None and out.maneuver(2) is not None and out.maneuver(2).to_lane == 3
    assert out.maneuver(3) is not None  # the lane exists there; whether it is wise is the policy's business


def test_the_built_in_lane_choices_see_the_end_of_a_lane():
    from styles import resolve_style

    from stackelberg_env.agents.followers.lanes import style_lane_costs
    from stackelberg_env.agents.followers.mobil import MobilFollowerPolicy
    from stackelberg_env.sim.commands import HostCommand

    game, weights = GameConfig(), resolve_style("normal").weights
    far = _on(make_world([car(-300.0, 1, 15.0), car(-100.0, 3, 15.0)]), DROP)
    near = _on(make_world([car(-300.0, 1, 15.0), car(60.0, 3, 15.0)]), DROP)
    cost_far, cost_near = style_lane_costs(far, 1, game, weights), style_lane_costs(near, 1, game, weights)
    assert cost_near[0] > cost_far[0] and cost_near[0] > cost_near[-1]  # staying costs more as the end nears
    assert set(cost_near) == {-1, 0}  # no lane to the right
    mobil = MobilFollowerPolicy(game)
    assert mobil.act(near, 1, HostCommand()) < -1.0 < mobil.act(far, 1, HostCommand())  # IDM brakes for the end


@pytest.mark.parametrize("model, seeds", [("style", (1, 3, 13)), ("mobil", (10, 11, 15))])
def test_lane_changing_traffic_never_drives_into_a_lane_that_is_not_there(model, seeds):
    """Random lane-drop roads where built-in followers once changed into the dropped lane past its
    end (and hit it): read from the trajectory, no vehicle's centre is ever in a lane that does not
    exist at its s, and no lane-end event happens."""
    for seed in seeds:
        sc = random_scenario(seed, 3, 12, road="lane_drop")
        tr = run_episode(sc, follower_lane_changes=True, follower_model=model)
        g = tr.scenario.road
        assert g is not None and g.spans
        assert [e for e in tr.events if e["kind"] == "lane_end"] == []
        for ti in range(len(tr.t)):
            for j in range(1, len(tr.names)):
                lane = int(tr.lanes[ti, j])
                assert lane == 0 or g.lane_exists(lane, float(tr.x[ti, j])), (seed, tr.names[j], float(tr.t[ti]))


def test_the_hosts_field_holds_the_end_of_a_lane_its_side_is_still_over():
    from stackelberg_env.agents.host.stackelberg import _lanes_under

    half_over = _on(make_world([car(0.0, v=12.0, y=4.5), car(-300.0, 1)]), DROP)  # 4 m lanes: centre in lane 2, right side over lane 3
    assert _lanes_under(half_over, 0) == [2, 3]
    assert _lanes_under(_on(make_world([car(0.0, 2, 12.0), car(-300.0, 1)]), DROP), 0) == [2]


def test_a_host_that_leaves_an_ending_lane_late_gets_all_of_it_out_in_time():
    """Random lane-drop scene 1079 of the safety scan (two hosts): HV1 decides to leave lane 3 about
    60 m before its end; once its centre crossed the mark its right side was still over lane 3 at
    the end, off the road. The field now holds that lane's end too: no event, read from the world."""
    sc = random_scenario(1079, 3, 13, n_hosts=2, road="any")
    assert sc.road is not None and sc.road.spans and sc.vehicles[1].name == "HV1" and sc.vehicles[1].lane == 3
    tr = run_episode(sc)
    assert tr.events == [] and not tr.off_road and not tr.collision
    j = tr.names.index("HV1")
    assert tr.lanes[-1, j] in (1, 2)


def test_a_host_pushed_toward_the_edge_of_a_lane_that_ends_stays_on_the_road():
    """Road safety scan, seed 1208 (one host in the lane that ends, lane-changing style traffic):
    a follower changes in a few metres behind the host and its field pushed the host past the
    right edge; the keep-clear rule now counts the road's edge as a side. Read from the world."""
    sc = random_scenario(1208, 3, 19, road="any")
    assert sc.road is not None and sc.road.spans and sc.vehicles[0].lane == 3
    tr = run_episode(sc, follower_lane_changes=True)
    assert tr.events == [] and not tr.off_road
    assert float(np.min(tr.y[:, 0])) > 0.5 * float(tr.scenario.vehicles[0].width)  # its right side stayed on the road
