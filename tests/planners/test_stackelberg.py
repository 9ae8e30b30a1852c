import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planners import costs
from planners.params import GameConfig
from planners.stackelberg import (
    Car,
    Follower,
    Side,
    Situation,
    decide,
    follower_cost_grid,
    side_cost_tables,
    solve_matrix_game,
    stay_costs,
)
from styles import get_style
from tests.strategies import bimatrix_games

# Table I: rows (Change Lane, Stay), columns (Accelerate, Decelerate)
TABLE_I_HOST = [[1, 3], [2, 4]]
TABLE_I_OBSTACLE = [[6, 4], [3, 5]]


def test_table_i_equilibrium_is_stay_accelerate():
    r = solve_matrix_game(TABLE_I_HOST, TABLE_I_OBSTACLE)
    assert (r.leader_action, r.follower_action) == (1, 0)
    assert (r.leader_cost, r.follower_cost) == (2.0, 3.0)
    assert isinstance(r.leader_action, int) and isinstance(r.follower_cost, float)


def test_table_i_follower_best_responses():
    # after Change Lane the obstacle vehicle decelerates (4 < 6); after Stay it accelerates (3 < 5)
    for row, expected in ((0, 1), (1, 0)):
        single = solve_matrix_game([TABLE_I_HOST[row]], [TABLE_I_OBSTACLE[row]])
        assert single.follower_action == expected


def test_pessimistic_tie_breaking():
    # follower indifferent after row 0: leader must assume the worse column (cost 10), so it picks row 1
    leader = [[0, 10], [5, 5]]
    follower = [[1, 1], [0, 2]]
    r = solve_matrix_game(leader, follower)
    assert r.leader_action == 1 and r.leader_cost == 5.0


def _brute_force(leader, follower):
    """Independent pessimistic Stackelberg search, written plainly."""
    m, n = len(leader), len(leader[0])
    best = None
    for i in range(m):
        fmin = min(follower[i])
        responses = [j for j in range(n) if follower[i][j] == fmin]
        worst_j = responses[0]
        for j in responses:
            if leader[i][j] > leader[i][worst_j]:
                worst_j = j
        if best is None or leader[i][worst_j] < best[2]:
            best = (i, worst_j, leader[i][worst_j])
    return best


matrices = bimatrix_games(6, 6)


@settings(max_examples=300, deadline=None)
@given(matrices)
def test_matches_brute_force_on_random_games_with_ties(games):
    leader, follower = games
    r = solve_matrix_game(leader, follower)
    i, j, cost = _brute_force(leader, follower)
    assert (r.leader_action, r.follower_action, r.leader_cost) == (i, j, float(cost))
    assert r.follower_cost == follower[i][j]


@pytest.mark.parametrize(
    "leader, follower, match",
    [
        ([[1, 2]], [[1, 2], [3, 4]], "same shape"),
        ([1, 2], [1, 2], "2-D"),
        ([[1, np.nan]], [[1, 2]], "finite"),
        (np.zeros((0, 2)), np.zeros((0, 2)), "non-empty"),
    ],
)
def test_bad_matrix_inputs(leader, follower, match):
    with pytest.raises(ValueError, match=match):
        solve_matrix_game(leader, follower)


def _case1_like(style: str, gap: float = 12.0) -> Situation:
    """Host 20 m/s in lane 2 of 2, slower V1 ahead; V2 (12 m/s) behind in lane 1."""
    follower = Follower(Car(0.0, 12.0), get_style(style).weights, name="V2")
    return Situation(Car(gap, 20.0), lane=2, n_lanes=2, v_max=22.0, ahead=Car(gap + 40.0, 15.0), left=Side(follower=follower))


def _engaged_response(style: str) -> float:
    cfg = GameConfig()
    s = _case1_like(style)
    t = cfg.sample_times()
    hx, hv = costs.predict_longitudinal(s.host.x, s.host.v, 0.0, t, s.v_max)
    grid = cfg.follower_grid()
    total, _ = follower_cost_grid(s.left.follower, hx, hv, t, grid, s.v_max, cfg, engaged=True)
    return float(grid[np.argmin(total.mean(axis=-1))])


def test_style_ordering_of_best_responses():
    a, n, c = (_engaged_response(s) for s in ("aggressive", "normal", "cautious"))
    assert a > n > c


def test_game_response_is_the_followers_grid_argmin():
    cfg = GameConfig()
    s = _case1_like("normal")
    table = side_cost_tables(s, -1, cfg)
    for row in range(table.host_accels.size):
        fcost = table.follower[row]
        chosen = table.response_index[row]
        assert fcost[chosen] <= fcost.min() + 1e-9 * (1 + abs(fcost.min()))


@settings(max_examples=60, deadline=None)
@given(
    gap=st.floats(-20, 60),
    v_host=st.floats(5, 22),
    v_obstacle=st.floats(0, 22),
    v_ahead=st.floats(0, 22),
    style=st.sampled_from(["aggressive", "normal", "cautious"]),
)
def test_decision_is_the_pessimistic_optimum_of_its_tables(gap, v_host, v_obstacle, v_ahead, style):
    cfg = GameConfig()
    s = Situation(
        Car(gap, v_host), 2, 2, 22.0, ahead=Car(gap + 30.0, v_ahead), left=Side(Follower(Car(0.0, v_obstacle), get_style(style).weights))
    )
    d = decide(s, cfg)
    stay = stay_costs(s, cfg)
    options = {0: stay.min(), -1: d.tables[-1].worst_case.min()}
    assert d.leader_cost == pytest.approx(min(options.values()))
    assert d.alpha in (0, -1) and d.option_costs[d.alpha] == pytest.approx(d.leader_cost)
    # brute force of eq. (21) on the left table
    t = d.tables[-1]
    for row in range(t.host_accels.size):
        br = t.follower[row] <= t.follower[row].min() + 1e-9 * (1 + abs(t.follower[row].min()))
        assert t.worst_case[row] == pytest.approx(t.leader[row][br].max())
    assert cfg.host_accel_min <= d.accel <= cfg.host_accel_max


def test_alpha_restricted_to_existing_lanes():
    s = _case1_like("normal")
    d = decide(s)
    assert set(d.option_costs) == {0, -1}
    with pytest.raises(ValueError, match="off the road"):
        side_cost_tables(s, 1, GameConfig())


def test_three_lane_middle_has_two_followers():
    w = get_style("normal").weights
    s = Situation(
        Car(0.0, 20.0), 2, 3, 22.0, ahead=Car(30.0, 15.0),
        left=Side(Follower(Car(-2.0, 12.0), w)), right=Side(Follower(Car(3.0, 13.0), w)),
    )
    d = decide(s)
    assert set(d.option_costs) == {0, -1, 1}
    assert set(d.responses) == {-1, 1}


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(lane=3, n_lanes=2), "Situation.lane"),
        (dict(n_lanes=0), "Situation.n_lanes"),
        (dict(v_max=-1.0), "Situation.v_max"),
    ],
)
def test_bad_situations(kwargs, match):
    base = dict(host=Car(0.0, 10.0), lane=1, n_lanes=1, v_max=20.0)
    base.update(kwargs)
    with pytest.raises(ValueError, match=match):
        Situation(**base)


def test_bad_car_fields():
    with pytest.raises(ValueError, match="Car.v"):
        Car(0.0, -1.0)
    with pytest.raises(ValueError, match="Car.x"):
        Car(float("inf"), 1.0)


def test_missing_side_for_existing_lane_is_rejected():
    with pytest.raises(ValueError, match="Situation.left"):
        Situation(Car(0.0, 10.0), lane=2, n_lanes=2, v_max=20.0)
