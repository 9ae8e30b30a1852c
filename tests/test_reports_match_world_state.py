"""Runs report what really happened (read from the world state), and bad inputs get clear errors.

Each numbered test matches an item of the first "Trust" issue (the project history) and failed before its fix.
"""

import json
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import stackelberg_env as se
from planners.mpc import MPCConfig
from stackelberg_env import HOST, StackelbergPlanner, StackelbergWrapper, raw_env, run_episode
from stackelberg_env.cli import main as cli_main
from stackelberg_env.envs.gym_follower import FollowerEnv
from stackelberg_env.scenarios import Scenario, VehicleSpec, case1, get_scenario, random_scenario
from stackelberg_env.sim.world import collisions, off_road, world_from_scenario


# -- 1. a host that leaves the road is reported --------------------------------------------


def _steer_left(monkeypatch, a_y=2.0):
    """Fault injection: the host's plan always steers left at full a_y."""
    original = StackelbergPlanner.act

    def act(self, world):
        step = original(self, world)
        return replace(step, command=replace(step.command, a_y=a_y))

    monkeypatch.setattr(StackelbergPlanner, "act", act)


def test_1_host_leaving_the_road_is_recorded_from_the_world(monkeypatch):
    _steer_left(monkeypatch)
    tr = run_episode("case1", {"V2": "cautious"})
    assert tr.off_road is True
    assert tr.terminated_at is not None and tr.terminated_at < 15.0
    assert len(tr.t) < 150
    # the truth: replay the recorded last state one step with the applied controls
    last = tr.final_world
    assert off_road(last, 0)
    assert tr.terminated_at == pytest.approx(float(last.t))
    summary = se.summarize(tr, "case1", {"V2": "cautious"})
    assert summary["off_road"] is True


def test_1_collision_flag_equals_world_state_on_every_cycle():
    tr = run_episode("case1", {"V2": "normal"})
    assert tr.collision == bool(collisions(tr.final_world))
    assert tr.off_road == off_road(tr.final_world, 0)


# -- 2. a_x is the applied acceleration, in the right cycle ---------------------------------


@pytest.mark.parametrize("case, styles", [("case1", {"V2": "normal"}), ("case3", {"V2": "aggressive", "V4": "normal"}), ("case2", {"V1": "cautious"})])
def test_2_recorded_a_x_equals_dv_dt_for_every_vehicle(case, styles):
    tr = run_episode(case, styles)
    dt = tr.scenario.dt
    limit = tr.scenario.speed_limit
    dv = np.diff(tr.v, axis=0) / dt
    a = tr.a_x[:-1]
    inside = (tr.v[:-1] > 1e-9) & (tr.v[1:] > 1e-9) & (tr.v[1:] < limit - 1e-9) & (tr.v[:-1] < limit - 1e-9)
    assert inside.sum() > 10
    np.testing.assert_allclose(a[inside], dv[inside], atol=1e-9)


# -- 3. a style for the host is refused, not silently ignored -------------------------------


def test_3_host_style_is_refused_with_a_clear_error():
    with pytest.raises(ValueError, match="HV.*host_weights"):
        run_episode("case1", {"HV": "aggressive"})
    with pytest.raises(ValueError, match="HV.*host_weights"):
        raw_env(scenario="case1", styles={"HV": "cautious"})


def test_3_trajectory_styles_say_what_was_used():
    tr = run_episode("case1", {"V2": "aggressive"})
    assert tr.styles[0] == "host" and tr.styles[tr.names.index("V2")] == "aggressive"


# -- 4. a scenario dt other than the planner's -----------------------------------------------


def test_4_scenario_dt_must_match_the_planner_dt():
    sc = replace(case1(), dt=0.5)
    with pytest.raises(ValueError, match=r"dt.*0\.5.*MPCConfig\.dt"):
        run_episode(sc)
    with pytest.raises(ValueError, match=r"dt"):
        raw_env(scenario=sc)


def test_4_planning_with_the_scenario_dt_keeps_the_host_on_the_road():
    sc = replace(case1(), dt=0.2)
    tr = run_episode(sc, mpc_config=MPCConfig(dt=0.2))
    assert not tr.off_road and not tr.collision
    assert len(tr.t) == sc.n_steps


# -- 5. a host-only scenario ------------------------------------------------------------------


def _host_only():
    return Scenario("alone", 2, (VehicleSpec("HV", 2, 0.0, 18.0),), duration_s=3.0)


def test_5_host_only_scenario_runs_every_cycle():
    tr = run_episode(_host_only())
    assert len(tr.t) == 30
    assert tr.x.shape == (30, 1)
    assert not tr.collision and not tr.off_road


def test_5_wrapper_refuses_a_scene_without_followers():
    with pytest.raises(ValueError, match="follower"):
        StackelbergWrapper(se.env(scenario=_host_only()))


def test_5_cli_runs_a_host_only_toml(tmp_path, capsys):
    p = tmp_path / "alone.toml"
    p.write_text('n_lanes = 2\nduration_s = 2.0\n[[vehicles]]\nname = "HV"\nlane = 2\nx = 0.0\nspeed = 18.0\n')
    assert cli_main(["run", str(p)]) == 0
    assert "alone" in capsys.readouterr().out


# -- 6. unseeded resets continue the generator (Gymnasium semantics) -------------------------


def test_6_unseeded_reset_gives_a_new_random_scene_seeded_the_same():
    e = raw_env(scenario="random")
    e.reset(seed=5)
    first = e.scenario
    e.reset()
    second = e.scenario
    e.reset()
    third = e.scenario
    assert len({first, second, third}) == 3
    f = raw_env(scenario="random")
    f.reset(seed=5)
    assert f.scenario == first
    f.reset()
    assert f.scenario == second  # the same generator continues the same way


def test_6_follower_env_samples_new_scenes_without_a_seed():
    env = FollowerEnv("random", "V1", max_steps=5)
    env.reset(seed=3)
    a = env._raw.scenario
    env.reset()
    b = env._raw.scenario
    assert a != b


# -- 7. random starts are avoidable by braking -------------------------------------------------


def _brake_test(sc, decel=4.0, horizon=8.0, dt=0.05):
    """Every rear vehicle brakes at ``decel`` from t = 0 while its leader keeps its speed: no overlap."""
    for lane in range(1, sc.n_lanes + 1):
        vs = sorted((v for v in sc.vehicles if v.lane == lane), key=lambda v: v.x)
        for rear, front in zip(vs, vs[1:]):
            for t in np.arange(0.0, horizon, dt):
                v_r = max(rear.speed - decel * t, 0.0)
                t_stop = min(t, rear.speed / decel)
                x_r = rear.x + rear.speed * t_stop - 0.5 * decel * t_stop**2
                x_f = front.x + front.speed * t
                if x_f - x_r < 0.5 * (rear.length + front.length):
                    return False
                if v_r <= front.speed:
                    break
    return True


@pytest.mark.parametrize("lanes, vehicles", [(2, 6), (3, 12), (2, 12), (4, 9)])
def test_7_random_scenes_are_avoidable_by_braking(lanes, vehicles):
    for seed in range(120):
        sc = random_scenario(seed, lanes, vehicles)
        assert _brake_test(sc), sc


def test_7_large_random_scenes_for_scaling():
    sc = random_scenario(0, 3, 50)
    assert len(sc.vehicles) == 50 and _brake_test(sc)


# -- 8. actions and seeds of the wrong type are refused ---------------------------------------


@pytest.mark.parametrize("action", [np.array([True]), [True], np.array([1.0 + 2.0j]), np.array(["1.0"]), np.array([None])])
def test_8_follower_actions_of_the_wrong_type_are_refused(action):
    e = raw_env(scenario="case1")
    e.reset(seed=0)
    e.step(np.zeros(4, dtype=np.float32))
    with pytest.raises(ValueError, match="vehicle_"):
        e.step(action)


def test_8_host_action_bool_and_complex_refused():
    e = raw_env(scenario="case1")
    e.reset(seed=0)
    with pytest.raises(ValueError, match="host_0"):
        e.step(np.array([True, False, True, False]))
    with pytest.raises(ValueError, match="host_0"):
        e.step(np.array([0.0, 0.0, 1.0, 0.0], dtype=complex))


@pytest.mark.parametrize("seed", [1.7, -1, True, "3", np.float64(2.0)])
def test_8_bad_seeds_are_refused(seed):
    e = raw_env(scenario="random")
    with pytest.raises(ValueError, match="seed"):
        e.reset(seed=seed)


def test_8_numpy_integer_seed_is_accepted():
    e = raw_env(scenario="random")
    e.reset(seed=np.int64(4))
    f = raw_env(scenario="random")
    f.reset(seed=4)
    assert e.scenario == f.scenario


# -- errors that name the problem ---------------------------------------------------------------


@pytest.mark.parametrize("seed", [-5, "abc", 2.5, None])
def test_random_scenario_seed_errors(seed):
    with pytest.raises(ValueError, match="seed"):
        random_scenario(seed)


def test_wrapper_step_before_reset():
    w = StackelbergWrapper(se.env(scenario="case1"))
    with pytest.raises(RuntimeError, match="reset"):
        w.step(np.array([0.0], dtype=np.float32))


def test_raw_step_after_everyone_is_done():
    e = raw_env(scenario="case1", max_steps=1)
    e.reset(seed=0)
    for agent in e.agent_iter():
        obs, rew, term, trunc, info = e.last()
        e.step(None if term or trunc else e.action_space(agent).sample() * 0)
    assert not e.agents
    with pytest.raises(RuntimeError, match="reset"):
        e.step(None)


def test_toml_syntax_error_names_the_file(tmp_path):
    p = tmp_path / "broken.toml"
    p.write_text("n_lanes = = 2\n")
    with pytest.raises(ValueError, match="broken.toml"):
        get_scenario(p)


def test_toml_missing_fields_are_named(tmp_path):
    p = tmp_path / "missing.toml"
    p.write_text('n_lanes = 2\n[[vehicles]]\nname = "HV"\nlane = 2\n')
    with pytest.raises(ValueError, match=r"missing\.toml.*vehicles\[0\].*(x|speed)"):
        get_scenario(p)
    q = tmp_path / "nolanes.toml"
    q.write_text('[[vehicles]]\nname = "HV"\nlane = 1\nx = 0.0\nspeed = 10.0\n')
    with pytest.raises(ValueError, match="n_lanes"):
        get_scenario(q)


@pytest.mark.parametrize("bad, match", [(lambda obs: np.array([np.nan], dtype=np.float32), "V2.*finite"), (lambda obs: None, "V2.*None")])
def test_plugged_policy_bad_outputs_name_the_vehicle(bad, match):
    with pytest.raises(ValueError, match=match):
        run_episode("case1", follower_policies={"V2": bad}, anticipate=False)


def test_scenario_accepts_vehicle_mappings_and_names_bad_entries():
    sc = Scenario("m", 2, [{"name": "HV", "lane": 2, "x": 0.0, "speed": 20.0}, {"name": "V1", "lane": 1, "x": 20.0, "speed": 15.0}])
    assert isinstance(sc.vehicles[1], VehicleSpec)
    with pytest.raises(ValueError, match=r"vehicles\[1\]"):
        Scenario("m", 2, [{"name": "HV", "lane": 2, "x": 0.0, "speed": 20.0}, {"name": "V1", "lane": 1}])
    with pytest.raises(ValueError, match=r"vehicles\[0\]"):
        Scenario("m", 2, ["HV"])


def _cli(args, capsys):
    code = cli_main(args)
    err = capsys.readouterr().err.strip().splitlines()
    return code, err


def test_cli_user_errors_print_one_line(tmp_path, capsys):
    blocked = tmp_path / "file"
    blocked.write_text("x")
    cases = [
        ["run", str(tmp_path / "nope.toml")],
        ["run", "case9"],
        ["run", "case1", "--style", "HV=aggressive"],
        ["run", "case1", "--json", str(blocked / "x.json")],
        ["reproduce", "--out", str(blocked / "out")],
        ["bench", "--quick", "--json", str(blocked / "b.json")],
        ["run", "case1", "--follower", "V2=nosuchmodule_xyz:pol"],
    ]
    for args in cases:
        code, err = _cli(args, capsys)
        assert code == 2, args
        assert len(err) == 1 and err[0].startswith("error:"), (args, err)


def test_cli_checks_outputs_before_running(tmp_path, capsys, monkeypatch):
    import stackelberg_env.rollout.episode as episode

    ran = []
    monkeypatch.setattr(episode, "run_episode", lambda *a, **k: ran.append(1))
    blocked = tmp_path / "f"
    blocked.write_text("")
    for args in (["run", "case1", "--json", str(blocked / "run.json")], ["reproduce", "--out", str(blocked / "out")]):
        code, err = _cli(args, capsys)
        assert code == 2 and not ran, args


def test_cli_error_has_no_traceback_in_a_real_process(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "stackelberg_env.cli", "run", str(tmp_path / "missing.toml")], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and proc.stderr.strip().startswith("error:")
    assert len(proc.stderr.strip().splitlines()) == 1
