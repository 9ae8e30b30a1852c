"""Host models (mobil) and follower models (idm, level-k): adapters from the World and closed loops.

Hand-built worlds use tests/sim/worlds.py: 3 lanes of 4 m, lane centres Y = 10 (lane 1, leftmost),
6 and 2 m, speed limit 20 m/s, cars 4 m long.
"""

import math

import numpy as np
import pytest

import stackelberg_env as se
from planners.idm import IDMParams, LaneCar, LaneNeighbours, decide_mobil
from planners.level_k import level_k_response
from planners.mpc import MPCConfig
from planners.params import GameConfig
from stackelberg_env.agents.followers import make_follower
from stackelberg_env.agents.followers.idm import IDMFollowerPolicy, leader_in_lane
from stackelberg_env.agents.followers.level_k import LevelKFollowerPolicy
from stackelberg_env.agents.followers.style import StyleFollowerPolicy
from stackelberg_env.agents.host import host_model_names, make_host
from stackelberg_env.agents.host.mobil import MobilHost, lane_neighbours_alongside_ahead
from stackelberg_env.rollout.metrics import lane_changes
from stackelberg_env.scenarios import Scenario, VehicleSpec, random_scenario
from stackelberg_env.sim.commands import HostCommand
from stackelberg_env.sim.perception import host_context
from tests.sim.worlds import car, centre, make_world

HOSTS = ("stackelberg", "nash", "level-k", "mobil")
FOLLOWERS = ("style", "idm", "level-k")


def test_every_model_is_registered():
    assert set(HOSTS) <= set(host_model_names())
    assert isinstance(make_host("mobil", GameConfig(), MPCConfig()), MobilHost)
    assert isinstance(make_follower("idm", GameConfig()), IDMFollowerPolicy)
    assert isinstance(make_follower("level-k", GameConfig()), LevelKFollowerPolicy)
    with pytest.raises(ValueError, match="mobil host: unknown options \\['k'\\]"):
        make_host("mobil", GameConfig(), MPCConfig(), k=2)
    with pytest.raises(ValueError, match="settle_tol must be a number > 0"):
        make_host("mobil", GameConfig(), MPCConfig(), settle_tol=0.0)
    with pytest.raises(ValueError, match="k must be an integer >= 0"):
        LevelKFollowerPolicy(GameConfig(), k=-1)


# --- every pair on the three cases and three random scenes --------------------------------------

SCENES = [("case1", 0), ("case2", 0), ("case3", 0), ("random", 0), ("random", 1), ("random", 2)]


@pytest.mark.slow
@pytest.mark.parametrize("host_model", HOSTS)
@pytest.mark.parametrize("follower_model", FOLLOWERS)
def test_every_pair_runs_the_cases_and_random_scenes(host_model, follower_model):
    game = GameConfig()
    for name, seed in SCENES:
        scenario = random_scenario(seed) if name == "random" else name
        # 4 s per scene: past the first lane-change decisions of every case, short enough for the suite
        tr = se.run_episode(scenario, seed=seed, host_model=host_model, follower_model=follower_model, max_steps=40)
        collided = [e for e in tr.events if e["kind"] == "collision"]
        assert tr.collision == bool(collided)  # collisions are reported as they happen, none hidden
        assert len(tr.t) == 40 or tr.terminated_at is not None
        applied = tr.a_x[np.isfinite(tr.a_x)]
        assert applied.size and applied.min() >= game.follower_accel_min - 1e-6 and applied.max() <= game.follower_accel_max + 1e-6
        assert np.all(np.isfinite(tr.x[:, 0])) and set(np.unique(tr.alpha)) <= {-1, 0, 1}


# --- mobil host ---------------------------------------------------------------------------------


def _two_lanes(leader_x: float, leader_v: float) -> Scenario:
    """Host in lane 2 at 18 m/s, one constant-speed leader ahead in lane 2, lane 1 empty."""
    return Scenario(
        "mobil_test", 2,
        (VehicleSpec("HV", 2, 0.0, 18.0), VehicleSpec("V1", 2, leader_x, leader_v, reactive=False)),
        duration_s=8.0,
    )


def test_mobil_host_changes_to_a_free_lane_past_a_slow_leader():
    tr = se.run_episode(_two_lanes(30.0, 10.0), host_model="mobil")
    changes = lane_changes(tr)
    assert [(c.from_lane, c.to_lane) for c in changes] == [(2, 1)] and changes[0].settled
    assert not tr.collision
    # the rule is evaluated at t = 0 (the free lane pays at once) and the change is announced
    assert tr.alpha[0] == -1 and tr.intention[0] == (-1,)


def test_mobil_host_keeps_its_lane_behind_a_fast_leader():
    # leader at the speed limit (the host's desired speed) far ahead: the IDM gain of the empty lane is ~0 < a_th
    tr = se.run_episode(_two_lanes(60.0, 20.0), host_model="mobil")
    assert lane_changes(tr) == [] and np.all(tr.alpha == 0) and np.all(tr.host_lane == 2)
    assert tr.a_x[0, 0] > 0  # IDM accelerates toward the 20 m/s limit


def test_mobil_decision_is_decide_mobil_on_the_world_neighbours():
    # host lane 2 at 15 m/s; lane 2: V1 ahead (x=25); lane 1: V2 ahead (x=40), V3 behind (x=-15); lane 3: V4 behind only
    w = make_world([car(0.0, 2, 15.0), car(25.0, 2, 12.0), car(40.0, 1, 18.0), car(-15.0, 1, 14.0), car(-30.0, 3, 16.0)])
    neighbours = lane_neighbours_alongside_ahead
    assert neighbours(w, 2) == (1, None) and neighbours(w, 1) == (2, 3) and neighbours(w, 3) == (None, 4)
    host = MobilHost(GameConfig(), MPCConfig())
    step = host.act(w)

    def lc(x, v):  # desired speed: the cruise speed (here the initial speed), 4 m long
        return LaneCar(x, v, v, 4.0)

    expected = decide_mobil(
        LaneCar(0.0, 15.0, 20.0, 4.0),  # the host wants the speed limit
        LaneNeighbours(lc(25.0, 12.0), None),
        LaneNeighbours(lc(40.0, 18.0), lc(-15.0, 14.0)),
        LaneNeighbours(None, lc(-30.0, 16.0)),
    )
    assert (step.decision.alpha, step.decision.option_costs) == (expected.alpha, expected.option_costs)
    g = GameConfig()
    assert step.decision.accel == pytest.approx(min(max(expected.accel, g.host_accel_min), g.host_accel_max))


def test_mobil_is_not_reevaluated_between_intervals():
    # a slow leader appears ahead right after the first evaluation: the host only reacts at t = 1 s
    host = MobilHost(GameConfig(), MPCConfig())
    free = make_world([car(0.0, 2, 18.0), car(-40.0, 1, 18.0)])  # nothing ahead anywhere: no gain
    assert host.act(free).decision.alpha == 0
    blocked = lambda t: make_world([car(0.0, 2, 18.0), car(20.0, 2, 8.0)], t=t)  # noqa: E731
    assert host.act(blocked(0.5)).decision.alpha == 0
    assert host.act(blocked(1.0)).decision.alpha in (-1, 1)


# --- idm follower -------------------------------------------------------------------------------


def _idm_by_hand(v, v0, gap, v_front, a=0.73, b=1.67, T=1.6, s0=2.0):
    """Treiber et al. (2000) IDM written out: a [1 - (v/v0)^4 - (s*/s)^2], s* = s0 + max(0, vT + v dv / (2 sqrt(ab)))."""
    if gap is None:
        return a * (1 - (v / v0) ** 4)
    s_star = s0 + max(0.0, v * T + v * (v - v_front) / (2 * math.sqrt(a * b)))
    return a * (1 - (v / v0) ** 4 - (s_star / gap) ** 2)


def test_idm_follower_ignores_announcements():
    # V1 in lane 1 behind the host (lane 2), its own leader V2 30 m ahead
    w = make_world([car(0.0, 2, 16.0), car(-6.0, 1, 14.0, cruise=16.0), car(24.0, 1, 12.0)])
    pol = IDMFollowerPolicy(GameConfig())
    quiet = pol.act(w, 1, HostCommand(a_x=1.0))
    assert pol.act(w, 1, HostCommand(a_x=-3.0, left=True)) == quiet
    assert quiet == pytest.approx(_idm_by_hand(14.0, 16.0, 30.0 - 4.0, 12.0))


def test_idm_follower_brakes_for_the_host_once_it_is_in_its_lane():
    pol = IDMFollowerPolicy(GameConfig())
    # host 10 m ahead of V1, still in lane 2 (Y = 6) or already in lane 1 (Y = 9.2 > the 8 m boundary)
    beside = make_world([car(10.0, y=centre(2) + 1.5, v=12.0), car(0.0, 1, 15.0)])
    inside = make_world([car(10.0, y=centre(1) - 0.8, v=12.0), car(0.0, 1, 15.0)])
    assert leader_in_lane(beside, 1) is None and leader_in_lane(inside, 1) == 0
    assert pol.act(beside, 1, HostCommand(left=True)) == pytest.approx(_idm_by_hand(15.0, 15.0, None, 0.0))  # = 0: cruising
    braking = pol.act(inside, 1, HostCommand())
    assert braking == pytest.approx(max(_idm_by_hand(15.0, 15.0, 6.0, 12.0), GameConfig().follower_accel_min))
    assert braking <= -3.0
    assert pol.act(make_world([car(10.0, 1, 12.0), car(0.0, 1, 15.0, reactive=False)]), 1, HostCommand()) == 0.0


# --- level-k follower ---------------------------------------------------------------------------


def _case1_world():
    # Case 1-like: host lane 2 at 20 m/s, slow V1 40 m ahead, V2 in lane 1 10 m behind; V3 far ahead in lane 1
    return make_world([car(10.0, 2, 20.0), car(50.0, 2, 15.0, reactive=False), car(0.0, 1, 12.0, style="aggressive"), car(150.0, 1, 15.0)], n_lanes=2)


@pytest.mark.parametrize("k", [0, 1, 2, 3])
def test_level_k_side_follower_plays_level_k_response(k):
    w = _case1_world()
    g = GameConfig()
    pol = LevelKFollowerPolicy(g, k=k)
    ctx = host_context(w, g, lambda j: w.styles[j].weights)
    assert ctx.followers == {-1: 2}
    expected = level_k_response(ctx.situation, -1, g, k=k)
    assert pol.act(w, 2, HostCommand()) == expected
    assert pol.act(w, 2, HostCommand(a_x=-2.0, left=True)) == expected  # the announcement does not matter
    if k == 0:
        assert expected == 0.0  # level 0 keeps its speed


def test_level_k_other_vehicles_fall_back_to_style():
    w = _case1_world()
    g = GameConfig()
    pol, style = LevelKFollowerPolicy(g), StyleFollowerPolicy(g)
    cmd = HostCommand(a_x=0.5, left=True)
    assert pol.act(w, 3, cmd) == style.act(w, 3, cmd)
    assert pol.act(w, 1, cmd) == 0.0  # V1 is not reactive


def test_host_info_names_the_solution_concept():
    from stackelberg_env.rollout.recorder import host_info

    w = _case1_world()
    g, m = GameConfig(), MPCConfig()
    nash = host_info(make_host("nash", g, m).act(w), w.names)
    assert nash["solution"] in ("pure_nash", "security") and "k" not in nash
    assert host_info(make_host("level-k", g, m, k=3).act(w), w.names)["k"] == 3
    plain = host_info(make_host("stackelberg", g, m).act(w), w.names)
    assert "solution" not in plain and "k" not in plain
