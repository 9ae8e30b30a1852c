"""More than one host (issue 25 part 2): scenarios, views, turn order, joint responses, records."""

import numpy as np
import pytest
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test, seed_test

import stackelberg_env as se
from planners import costs
from planners.game.joint import joint_best_response, joint_follower_costs
from planners.params import GameConfig
from stackelberg_env import raw_env
from stackelberg_env.agents.followers import StyleFollowerPolicy
from stackelberg_env.envs.driving import FollowerDriver
from stackelberg_env.envs.parallel import parallel_env
from stackelberg_env.rollout.episode import play_episode, run_episode
from stackelberg_env.rollout.metrics import lane_changes
from stackelberg_env.scenarios import Scenario, VehicleSpec, load_scenario, random_scenario
from stackelberg_env.scenarios.platoon import platoon_merge
from stackelberg_env.scenarios.random import START_RULE, _avoidable
from stackelberg_env.sim.commands import HostCommand
from stackelberg_env.sim.follower_setup import follower_cost_table
from stackelberg_env.sim.hosts import advance_hosts, host_view, turn_order, view_row
from stackelberg_env.sim.rewards import host_step_cost
from stackelberg_env.sim.world import advance, world_from_scenario

heterogeneous_spaces = pytest.mark.filterwarnings(
    "ignore:Agents have different action space sizes:UserWarning", "ignore:The class of action spaces is different:UserWarning"
)
TWO = dict(scenario="random", random_lanes=3, random_vehicles=10, random_hosts=2)


def test_marked_hosts_come_first_and_unmarked_scenes_keep_one_host():
    sc = Scenario("s", 2, (VehicleSpec("A", 1, 0.0, 10.0), VehicleSpec("B", 2, 0.0, 10.0, host=True), VehicleSpec("C", 1, 30.0, 10.0, host=True)))
    assert [v.name for v in sc.vehicles] == ["B", "C", "A"] and sc.n_hosts == 2
    assert random_scenario(3).n_hosts == 1 and se.scenarios.case1().n_hosts == 1
    with pytest.raises(ValueError, match="host must be True or False"):
        VehicleSpec("A", 1, 0.0, 10.0, host="yes")
    with pytest.raises(ValueError, match="'B' is a host"):
        Scenario("s", 2, (VehicleSpec("A", 1, 0.0, 10.0, host=True), VehicleSpec("B", 2, 0.0, 10.0, host=True, style="aggressive")))


def test_toml_host_field(tmp_path):
    path = tmp_path / "two.toml"
    path.write_text(
        'n_lanes = 2\n[[vehicles]]\nname = "V1"\nlane = 1\nx = 20.0\nspeed = 12.0\n'
        '[[vehicles]]\nname = "H"\nlane = 2\nx = 0.0\nspeed = 12.0\nhost = true\n'
        '[[vehicles]]\nname = "H2"\nlane = 1\nx = -20.0\nspeed = 12.0\nhost = true\n'
    )
    sc = load_scenario(path)
    assert [v.name for v in sc.hosts] == ["H", "H2"]
    assert raw_env(scenario=str(path)).possible_agents == ["host_0", "host_1", "vehicle_2"]


def test_random_hosts_keep_the_scene_and_its_start_rule():
    one, two = random_scenario(5, 3, 12), random_scenario(5, 3, 12, n_hosts=2)
    assert random_scenario(5, 3, 12, n_hosts=1) == one
    assert [v.name for v in two.hosts] == ["HV", "HV1"] and two.n_hosts == 2
    assert [(v.lane, v.x, v.speed) for v in two.vehicles] == [(v.lane, v.x, v.speed) for v in one.vehicles]
    for a in two.vehicles:
        for b in two.vehicles:
            if a is not b and a.lane == b.lane and a.x <= b.x:
                assert _avoidable(a.x, a.speed, b.x, b.speed, 4.8, two.min_headway)
    assert START_RULE.brake == 4.0
    with pytest.raises(ValueError, match="n_hosts must be an integer in \\[1, n_vehicles = 4\\]"):
        random_scenario(1, 3, 4, n_hosts=5)
    with pytest.raises(ValueError, match="random_hosts must be an integer in \\[1, 6\\]"):
        raw_env(scenario="random", random_hosts=0)


def test_view_puts_the_host_first_and_gives_the_other_hosts_commitment():
    sc = platoon_merge()
    w = world_from_scenario(sc)
    view = host_view(w, 1, [0, 1], {0: -1, 1: 0})
    assert view.names[0] == "HV2" and view.names[1] == "HV" and list(view.names[2:]) == list(w.names[2:])
    np.testing.assert_array_equal(view.x, w.x[[1, 0, 2, 3, 4]])
    m = view.maneuver(1)  # HV committed to the left lane: it heads for lane 1 in HV2's view
    assert m is not None and (m.from_lane, m.to_lane) == (2, 1) and not m.signalling(view.t)
    assert view.other_lanes()[1] == 1 and view.maneuver(0) is None
    assert host_view(w, 0, [0], {}) is w  # one host: the world itself
    assert view_row(0, 1) == 1 and view_row(1, 1) == 0 and view_row(3, 1) == 3
    assert turn_order(w, [1, 0]) == [0, 1]  # front to back


def test_advance_hosts_turns_every_host_and_equals_advance_with_one():
    w = world_from_scenario(platoon_merge())
    a_x = np.array([0.5, -0.5, 0.0, 0.2, 0.0])
    one = advance_hosts(w, a_x, {0: 1.0}, 0.1)
    ref = advance(w, a_x, 1.0, 0.1)
    np.testing.assert_array_equal(one.phi, ref.phi)
    two = advance_hosts(w, a_x, {0: 1.0, 1: -1.5}, 0.1)
    assert two.phi[0] == pytest.approx(0.1 * 1.0 / 16.0) and two.phi[1] == pytest.approx(-0.1 * 1.5 / 16.0)
    assert two.phi[2] == 0.0 and two.phi[3] == 0.0
    np.testing.assert_array_equal(two.x, ref.x)


def test_on_a_bend_every_host_moves_as_it_would_in_row_0():
    """advance_hosts on a curved road: host row 1 takes the host's bend step (its heading turns in
    the plane, the road's tangent under it), the same numbers as advancing its view, where it is
    row 0; before, every host's heading was stepped as on a straight road and two-host scenes on
    bends of 300 m left the road within 3 s."""
    import dataclasses

    base = platoon_merge()
    w = world_from_scenario(dataclasses.replace(base, road={"curvature": 1 / 300}))
    assert w.road.curved
    a_x = np.array([0.5, -0.5, 0.0, 0.2, 0.0])
    two = advance_hosts(w, a_x, {0: 1.0, 1: -1.5}, 0.1)
    lone = advance(w, a_x, 1.0, 0.1)
    assert (two.x[0], two.y[0], two.phi[0]) == (lone.x[0], lone.y[0], lone.phi[0])
    view = host_view(w, 1, [0, 1])
    stepped = advance(view, a_x[[1, 0, 2, 3, 4]], -1.5, 0.1)
    assert (two.x[1], two.y[1], two.phi[1]) == (stepped.x[0], stepped.y[0], stepped.phi[0])
    sc = random_scenario(1139, 3, 12, n_hosts=2, road="any")
    assert sc.road.curved
    tr = run_episode(sc, max_steps=60)
    assert tr.events == [] and not tr.off_road


def test_hosts_act_first_front_to_back_and_followers_see_their_commitments():
    env = raw_env(scenario="platoon_merge")
    env.reset(seed=0)
    order = []
    for agent in env.agent_iter(max_iter=len(env.agents)):
        order.append(agent)
        if agent == "host_0":
            env.step(env.encode_host_action(HostCommand(0.0, 0.0, True, False)))
        elif agent == "host_1":
            assert env.command_of("host_0").left  # host_0 has committed this cycle
            env.step(env.encode_host_action(HostCommand(-1.0, 0.0, False, False)))
        else:
            env.step(env.encode_follower_action(0.0))
    assert order == ["host_0", "host_1", "vehicle_2", "vehicle_3", "vehicle_4"]
    assert env.infos["host_0"]["intention"] == [-1] and env.infos["host_1"]["intention"] == []
    assert env.applied_a_x["host_1"] == -1.0
    assert env.infos["vehicle_3"]["engaged"] and env.infos["vehicle_3"]["concerning_host"] == "host_0"  # V2 behind the gap
    # each host's reward is its eq. (11) in its own view, read from the world after the step
    w = env.world
    for agent, row, cmd in (("host_0", 0, env.command_of("host_0")), ("host_1", 1, env.command_of("host_1"))):
        view = host_view(w, row, [0, 1], {0: -1, 1: 0})
        assert env.rewards[agent] == pytest.approx(-host_step_cost(view, cmd.signal, cmd.a_x, cmd.a_y, env.game))


def test_a_follower_engaged_by_one_host_answers_as_the_single_host_game():
    game = GameConfig()
    w = world_from_scenario(se.scenarios.case1())
    style = StyleFollowerPolicy(game)
    command = HostCommand(1.0, 0.0, True, False)
    t, grid = game.sample_times(), game.follower_grid()
    hx, hv = costs.predict_longitudinal(w.x[0], w.v[0], command.a_x, t, w.speed_limit)
    table, engaged = follower_cost_table(w, 2, command.intention, hx, hv, t, grid, game)
    assert engaged
    lim = float(w.speed_limit)
    joint = joint_follower_costs((w.x[2], w.v[2], lim), w.styles[2].weights, None, lim, [(w.x[0], w.v[0], 1.0, lim)], t, grid, game)
    np.testing.assert_allclose(joint, table.mean(axis=-1), rtol=1e-12, atol=1e-12)
    assert style.responses(w, command)[2] == joint_best_response((w.x[2], w.v[2], lim), w.styles[2].weights, None, lim, [(w.x[0], w.v[0], 1.0, lim)], t, grid, game)


def _sandwich():
    """A follower in lane 2 between two hosts in lanes 1 and 3 (4 m ahead and 4 m behind), both
    announcing into lane 2: each host's nearest vehicle there (behind or less than l_v ahead) is it."""
    return Scenario("sandwich", 3, (
        VehicleSpec("HA", 1, 4.0, 15.0, host=True), VehicleSpec("HB", 3, -4.0, 15.0, host=True),
        VehicleSpec("F", 2, 0.0, 15.0, style="cautious"),
    ))


def test_a_follower_engaged_by_two_hosts_best_responds_to_both():
    env = raw_env(scenario=_sandwich())
    env.reset(seed=0)
    env.step(env.encode_host_action(HostCommand(2.0, 0.0, False, True)))  # HA (front) speeds up, right into lane 2
    env.step(env.encode_host_action(HostCommand(-2.0, 0.0, True, False)))  # HB brakes, left into lane 2
    assert env.engaging_rows(2) == [0, 1]
    game, w = env.game, env.world
    t, grid, lim = game.sample_times(), game.follower_grid(), float(w.speed_limit)
    hosts = [(w.x[0], w.v[0], 2.0, lim), (w.x[1], w.v[1], -2.0, lim)]
    cost = joint_follower_costs((w.x[2], w.v[2], lim), w.styles[2].weights, None, lim, hosts, t, grid, game)
    # the joint cost is the sum of the two lateral terms plus one comfort and one efficiency term
    fx, fv = costs.predict_longitudinal(w.x[2], w.v[2], grid[:, None], t[None, :], lim)
    lat = sum(costs.lateral_safety(*costs.predict_longitudinal(h[0], h[1], h[2], t, lim), fx, fv, game.cost) for h in hosts)
    q = w.styles[2].weights
    v_ahead = np.minimum(*(np.where(costs.predict_longitudinal(h[0], h[1], h[2], t, lim)[0] > fx, costs.predict_longitudinal(h[0], h[1], h[2], t, lim)[1], np.inf) for h in hosts))
    by_hand = (q.safety * lat + q.comfort * game.cost.kappa_ax_ov * grid[:, None] ** 2 + q.efficiency * (fv - np.minimum(lim, v_ahead)) ** 2).mean(axis=-1)
    np.testing.assert_allclose(cost, by_hand, rtol=1e-12)
    best = float(grid[np.argmin(cost)])
    single = [StyleFollowerPolicy(game).responses(host_view(w, k, [0, 1], {0: 1, 1: -1}), env.command_of(a))[2] for k, a in ((0, "host_0"), (1, "host_1"))]
    # alone, HA would make F drop back and HB would make it pull ahead; with both it keeps between them
    assert single[0] < best < single[1]
    applied = FollowerDriver(env).action("vehicle_2")
    assert float(applied[0]) == pytest.approx(min(best, float(applied[0])))  # the safety rule may only lower it
    assert float(applied[0]) == pytest.approx(StyleFollowerPolicy(game).joint_act(w, 2, {0: env.command_of("host_0"), 1: env.command_of("host_1")}))


def test_platoon_merge_the_first_to_commit_goes_first():
    tr = run_episode("platoon_merge")
    assert not tr.collision and tr.hosts == ("HV", "HV2")
    first, second = lane_changes(tr, vehicle="HV"), lane_changes(tr, vehicle="HV2")
    assert first and second and (first[0].from_lane, first[0].to_lane) == (2, 1) == (second[0].from_lane, second[0].to_lane)
    assert second[0].t_start > first[0].t_start + 2.0  # HV2 waits while HV takes the gap
    # the per-host records are read from the world state: each host's lane column
    for k, name in enumerate(tr.hosts):
        np.testing.assert_array_equal(tr.host_decisions[name]["lane"], tr.lanes[:, k])
    assert tr.final_world.lanes()[0] == 1 and tr.final_world.names[:2] == ("HV", "HV2")
    # alone, HV2 takes the gap at once: it waited because HV committed first
    alone = Scenario("alone", 2, tuple(v for v in platoon_merge().vehicles if v.name != "HV"))
    assert lane_changes(run_episode(alone), vehicle="HV2")[0].t_start < 1.0


@heterogeneous_spaces
@pytest.mark.parametrize("kwargs", [dict(scenario="platoon_merge"), dict(TWO, follower_lane_changes=True)])
def test_api_and_seed_tests_with_two_hosts(kwargs):
    api_test(se.env(clip_actions=True, **kwargs), num_cycles=40)
    seed_test(lambda: se.env(clip_actions=True, **kwargs), num_cycles=40)


@pytest.mark.parametrize("kwargs", [dict(scenario="platoon_merge"), dict(TWO, follower_lane_changes=True)])
def test_parallel_api_and_seed_tests_with_two_hosts(kwargs):
    env = parallel_env(max_steps=40, **kwargs)
    assert not any(a.startswith("host_") for a in env.possible_agents)
    parallel_api_test(env, num_cycles=40)
    parallel_seed_test(lambda: parallel_env(max_steps=40, **kwargs))


def test_two_host_runs_are_deterministic_and_report_each_host():
    env_kwargs = dict(scenario="random", random_lanes=4, random_vehicles=14, random_hosts=2, follower_lane_changes=True, max_steps=60)
    runs = [play_episode(raw_env(**env_kwargs), seed=4) for _ in range(2)]
    np.testing.assert_array_equal(runs[0].x, runs[1].x)
    np.testing.assert_array_equal(runs[0].lanes, runs[1].lanes)
    tr = runs[0]
    assert tr.hosts == ("HV", "HV1") and tr.styles[:2] == ("host", "host")
    for k, name in enumerate(tr.hosts):
        rec = tr.host_decisions[name]
        assert rec["alpha"].shape == tr.t.shape
        np.testing.assert_array_equal(rec["turn_signal"], tr.signals[:, k])
    np.testing.assert_array_equal(tr.host_decisions["HV"]["alpha"], tr.alpha)


def test_run_summary_reports_each_host_from_the_world_state(tmp_path):
    import json

    from stackelberg_env.cli import main

    out = tmp_path / "pm.json"
    assert main(["run", "platoon_merge", "--json", str(out)]) == 0
    run = json.loads(out.read_text())
    assert set(run["hosts"]) == {"HV", "HV2"} and "HV2" not in run["styles"] and "HV2" not in run["follower_accel_range"]
    tr = run_episode("platoon_merge")
    for k, name in enumerate(tr.hosts):
        final = tr.final_world.lanes()[k]
        assert run["hosts"][name]["final_lane"] == int(tr.lanes[-1, k]) and abs(int(final) - int(tr.lanes[-1, k])) <= 1
        assert [c["t_start"] for c in run["hosts"][name]["lane_changes"]] == [round(c.t_start, 3) for c in lane_changes(tr, vehicle=name)]
    assert run["hosts"]["HV2"]["lane_changes"][0]["t_start"] > run["hosts"]["HV"]["lane_changes"][0]["t_start"]


def test_a_follower_engaged_by_two_hosts_is_rewarded_with_its_joint_cost():
    from stackelberg_env.agents.followers.style import joint_setup

    env = raw_env(scenario=_sandwich(), collision_cost=0)
    env.reset(seed=0)
    env.step(env.encode_host_action(HostCommand(2.0, 0.0, False, True)))
    env.step(env.encode_host_action(HostCommand(-2.0, 0.0, True, False)))
    env.step(env.encode_follower_action(-1.0))
    w = env.world  # after the step; both hosts still engage F
    assert env.engaging_rows(2) == [0, 1]
    setup = joint_setup(w, 2, {0: env.command_of("host_0"), 1: env.command_of("host_1")})
    expected = -joint_follower_costs(*setup, np.zeros(1), np.array([-1.0]), env.game)[0]
    assert env.rewards["vehicle_2"] == pytest.approx(expected)
    single = -follower_cost_table(w, 2, (1,), np.array([w.x[0]]), np.array([w.v[0]]), np.zeros(1), np.array([-1.0]), env.game)[0][0, 0]
    assert env.rewards["vehicle_2"] < single  # two hosts beside it cost more than one


def test_the_one_follower_gym_env_runs_a_two_host_scene():
    from stackelberg_env.envs.gym_follower import FollowerEnv

    with pytest.raises(ValueError, match=r"followers \['V1', 'V2', 'V3'\], got 'HV2'"):
        FollowerEnv("platoon_merge", follower="HV2")
    env = FollowerEnv("platoon_merge", follower="V2", max_steps=20)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    steps = 0
    while True:
        obs, reward, term, trunc, info = env.step(np.zeros(1, dtype=np.float32))
        steps += 1
        assert np.isfinite(reward) and info["concerning_host"] in ("host_0", "host_1")
        if not (term or trunc):  # the wrapper's "host" is the decision of the follower's concerning host
            assert info["host"] == env._env._host_infos[info["concerning_host"]]
        if term or trunc:
            break
    assert steps == 20 and env._raw.world.names[:2] == ("HV", "HV2")


def test_the_global_state_gives_every_host_the_host_weights():
    env = raw_env(scenario="platoon_merge")
    env.reset(seed=0)
    s, q = env.state(), env.game.host_weights
    for slot in (0, 1):
        assert tuple(s[7 * slot + 4 : 7 * slot + 7]) == pytest.approx((q.safety, q.comfort, q.efficiency))
    assert s[7 * 1 + 1] == pytest.approx(env.world.x[1] - env.world.x[0])
    f = env.world.styles[3].weights  # a follower keeps its style's weights
    assert tuple(s[7 * 3 + 4 : 7 * 3 + 7]) == pytest.approx((f.safety, f.comfort, f.efficiency))


def test_a_host_takes_no_follower_model():
    assert set(raw_env(scenario="platoon_merge", follower_model="idm").follower_models) == {"V1", "V2", "V3"}
    with pytest.raises(ValueError, match=r"no follower 'HV2'; followers are \['V1', 'V2', 'V3'\]"):
        raw_env(scenario="platoon_merge", follower_model={"HV2": "idm"})


def test_a_sweep_point_of_a_two_host_scene_keeps_its_hosts():
    from stackelberg_env.experiments.sweep_spec import build_point

    built, _, _, _ = build_point(platoon_merge(), {"HV2.x": -30.0, "V2.style": "aggressive"})
    assert [v.name for v in built.hosts] == ["HV", "HV2"] and built.vehicle("HV2").x == -30.0
    assert built.vehicle("V2").style == "aggressive"
    with pytest.raises(ValueError, match="'HV2' is a host"):
        build_point(platoon_merge(), {"HV2.style": "aggressive"})
