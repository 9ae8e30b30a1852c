import functools
import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planners.games import HostDecisionModel, LaneGame, SideGame, announce, lane_game
from planners.level_k import decide_level_k, level_k_actions, level_k_profile, level_k_response
from planners.nash import decide_nash, nash_profile, pure_nash_equilibria, security_strategy, solve_nash_game
from planners.params import GameConfig
from planners.stackelberg import Car, Follower, HostDecision, Side, Situation, decide, solve_matrix_game, stay_costs
from styles import get_style
from tests.strategies import bimatrix_games

# Table I: rows (Change Lane, Stay), columns (Accelerate, Decelerate)
TABLE_I_HOST = [[1, 3], [2, 4]]
TABLE_I_OBSTACLE = [[6, 4], [3, 5]]
CHANGE, STAY = 0, 1
ACCELERATE, DECELERATE = 0, 1

MATCHING_PENNIES_LEADER = [[0, 1], [1, 0]]  # the leader wants to match
MATCHING_PENNIES_FOLLOWER = [[1, 0], [0, 1]]  # the follower wants to differ


# ---------------------------------------------------------------------------
# Bimatrix games
# ---------------------------------------------------------------------------


def test_table_i_pure_equilibria_by_hand():
    # (Change, Acc): obstacle prefers Dec after Change (4 < 6)          -> no
    # (Change, Dec): host 3 <= 4 in column Dec, obstacle 4 <= 6 in row Change -> yes
    # (Stay, Acc): host prefers Change in column Acc (1 < 2)            -> no
    # (Stay, Dec): host prefers Change in column Dec (3 < 4)            -> no
    assert pure_nash_equilibria(TABLE_I_HOST, TABLE_I_OBSTACLE) == [(CHANGE, DECELERATE)]
    r = solve_nash_game(TABLE_I_HOST, TABLE_I_OBSTACLE)
    assert (r.leader_action, r.follower_action, r.leader_cost, r.follower_cost, r.fallback) == (CHANGE, DECELERATE, 3.0, 4.0, False)
    # the Stackelberg leader (Stay, Acc: cost 2) does better than in the simultaneous game (3)
    assert solve_matrix_game(TABLE_I_HOST, TABLE_I_OBSTACLE).leader_cost == 2.0 < r.leader_cost


@pytest.mark.parametrize(
    "leader, follower, equilibria, selected",
    [
        ([[1, 5], [5, 2]], [[1, 5], [5, 2]], [(0, 0), (1, 1)], (0, 0)),  # lowest leader cost (1 < 2)
        ([[4, 5], [5, 1]], [[1, 5], [5, 1]], [(0, 0), (1, 1)], (1, 1)),  # lowest leader cost is not the first
        ([[1, 5], [5, 1]], [[1, 5], [5, 1]], [(0, 0), (1, 1)], (0, 0)),  # equal leader costs: lowest row
        ([[1, 1]], [[0, 0]], [(0, 0), (0, 1)], (0, 0)),  # same row: lowest column
    ],
)
def test_selection_among_several_equilibria(leader, follower, equilibria, selected):
    assert pure_nash_equilibria(leader, follower) == equilibria
    r = solve_nash_game(leader, follower)
    assert (r.leader_action, r.follower_action) == selected and not r.fallback
    assert r.equilibria == tuple(equilibria)


def test_matching_pennies_falls_back_to_the_security_strategy():
    assert pure_nash_equilibria(MATCHING_PENNIES_LEADER, MATCHING_PENNIES_FOLLOWER) == []
    r = solve_nash_game(MATCHING_PENNIES_LEADER, MATCHING_PENNIES_FOLLOWER)
    # both rows risk 1; lowest row 0; the follower answers row 0 with column 1 (0 < 1)
    assert (r.leader_action, r.follower_action, r.leader_cost, r.fallback, r.equilibria) == (0, 1, 1.0, True, ())


def test_fallback_without_ties():
    leader, follower = [[0, 3], [2, 1]], [[1, 0], [0, 1]]
    # by hand: every cell has a profitable deviation; row worst cases are 3 and 2 -> row 1
    assert pure_nash_equilibria(leader, follower) == []
    assert security_strategy(leader) == (1, 2.0)
    r = solve_nash_game(leader, follower)
    assert (r.leader_action, r.follower_action, r.leader_cost, r.follower_cost, r.fallback) == (1, 0, 2.0, 0.0, True)


def _brute_force_equilibria(leader, follower):
    m, n = len(leader), len(leader[0])
    return [
        (i, j)
        for i in range(m)
        for j in range(n)
        if all(leader[i][j] <= leader[k][j] for k in range(m)) and all(follower[i][j] <= follower[i][k] for k in range(n))
    ]


games = bimatrix_games(5, 5)


@settings(max_examples=300, deadline=None)
@given(games)
def test_equilibria_match_brute_force(game):
    leader, follower = game
    expected = _brute_force_equilibria(leader, follower)
    assert pure_nash_equilibria(leader, follower) == expected
    r = solve_nash_game(leader, follower)
    assert r.fallback is (not expected)
    if expected:
        assert r.leader_cost == min(leader[i][j] for i, j in expected)


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 4), st.integers(2, 4), st.data())
def test_stackelberg_leader_never_worse_than_at_a_nash_equilibrium(m, n, data):
    # with unique follower best responses every NE row is a Stackelberg candidate
    leader = [data.draw(st.lists(st.integers(0, 9), min_size=n, max_size=n)) for _ in range(m)]
    follower = [data.draw(st.permutations(range(n))) for _ in range(m)]
    stackelberg = solve_matrix_game(leader, follower).leader_cost
    for i, j in pure_nash_equilibria(leader, follower):
        assert stackelberg <= leader[i][j]


def test_level_k_on_table_i_by_hand():
    # level 0 = (Stay, Decelerate)
    # L1 answers Dec: column Dec costs (3, 4) -> Change.   F1 answers Stay: row Stay (3, 5) -> Acc
    # L2 answers Acc: column Acc costs (1, 2) -> Change.   F2 answers Change: row Change (6, 4) -> Dec
    expected = {0: (STAY, DECELERATE), 1: (CHANGE, ACCELERATE), 2: (CHANGE, DECELERATE), 3: (CHANGE, DECELERATE)}
    for k, actions in expected.items():
        assert level_k_actions(TABLE_I_HOST, TABLE_I_OBSTACLE, k, STAY, DECELERATE) == actions


def test_level_k_cycles_on_matching_pennies():
    # from (0, 0): leader 0, 0, 1, 1, 0 and follower 0, 1, 1, 0, 0 for k = 0..4 (period 4)
    got = [level_k_actions(MATCHING_PENNIES_LEADER, MATCHING_PENNIES_FOLLOWER, k, 0, 0) for k in range(9)]
    leader = [0, 0, 1, 1] * 2 + [0]
    follower = [0, 1, 1, 0] * 2 + [0]
    assert got == list(zip(leader, follower))


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: pure_nash_equilibria([[1, 2]], [[1, 2], [3, 4]]), "same shape"),
        (lambda: pure_nash_equilibria([1, 2], [1, 2]), "2-D"),
        (lambda: solve_nash_game([[np.nan]], [[1.0]]), "finite"),
        (lambda: pure_nash_equilibria([[1]], [[1]], tolerance=-1.0), "tolerance"),
        (lambda: level_k_actions(TABLE_I_HOST, TABLE_I_OBSTACLE, -1, 0, 0), "k must"),
        (lambda: level_k_actions(TABLE_I_HOST, TABLE_I_OBSTACLE, True, 0, 0), "k must"),
        (lambda: level_k_actions(TABLE_I_HOST, TABLE_I_OBSTACLE, 1, 2, 0), "level-0"),
    ],
)
def test_bad_game_inputs(call, match):
    with pytest.raises(ValueError, match=match):
        call()


# ---------------------------------------------------------------------------
# The lane game, written by hand
# ---------------------------------------------------------------------------


def _hand_lane_game(leader, engaged, idle, stay=(5.0, 5.0)):
    """Host rows a_x in (0, 1), one left follower with actions (0, 1)."""
    side = SideGame(-1, np.array([0.0, 1.0]), np.array(leader, float), np.array(engaged, float), np.array(idle, float), True)
    return LaneGame(np.array([0.0, 1.0]), np.array(stay, float), {-1: side})


HAND = dict(leader=[[4, 9], [9, 3]], engaged=[[0, 1], [2, 0.5]], idle=[2, 1])


def test_lane_game_level_k_by_hand():
    game = _hand_lane_game(**HAND)
    # k=0: host (0, row 0), follower col 0
    # k=1: host vs col 0: stay 5, left (4, 9) -> (-1, row 0), cost 4; follower vs stay: idle (2, 1) -> col 1
    # k=2: host vs col 1: left (9, 3) -> (-1, row 1), cost 3;    follower vs (-1, row 0): (0, 1) -> col 0
    # k=3: host vs col 0 -> (-1, row 0), cost 4;                  follower vs (-1, row 1): (2, 0.5) -> col 1
    expected = {0: ((0, 0, 5.0, 0), 0), 1: ((-1, 0, 4.0, 0), 1), 2: ((-1, 1, 3.0, 1), 0), 3: ((-1, 0, 4.0, 0), 1)}
    for k, ((alpha, row, cost, assumed), follower_col) in expected.items():
        profile, cols = level_k_profile(game, k)
        assert (profile.alpha, profile.row, profile.host_cost, profile.cols[-1]) == (alpha, row, cost, assumed)
        assert cols == {-1: follower_col}


def test_lane_game_nash_selects_the_cheaper_of_two_equilibria():
    game = _hand_lane_game(**HAND)
    # host stays: follower idles at col 1, host would rather go left at row 1 (3 < 5): no equilibrium
    # (-1, row 0): follower -> col 0; host's best vs col 0 is min(5, 4, 9) = 4 = its cost: equilibrium
    # (-1, row 1): follower -> col 1; host's best vs col 1 is min(5, 9, 3) = 3 = its cost: equilibrium
    profile, count, fallback = nash_profile(game)
    assert (profile.alpha, profile.row, profile.cols, profile.host_cost, count, fallback) == (-1, 1, {-1: 1}, 3.0, 2, False)


def test_lane_game_without_equilibrium_uses_the_security_strategy():
    # matching pennies in the left block, staying costs 10
    game = _hand_lane_game(leader=[[0, 1], [1, 0]], engaged=[[1, 0], [0, 1]], idle=[0, 1], stay=(10.0, 10.0))
    profile, count, fallback = nash_profile(game)
    # worst cases: stay 10; left rows (1, 1) -> (-1, row 0) risking 1; the follower answers row 0 with col 1
    assert (profile.alpha, profile.row, profile.cols, profile.host_cost, count, fallback) == (-1, 0, {-1: 1}, 1.0, 0, True)


def _brute_force_lane_equilibria(game):
    """All pure NE of a two-side lane game by checking every unilateral deviation."""
    n_h = game.host_accels.size
    alphas = [0, -1, 1]

    def host_cost(alpha, row, cl, cr):
        return game.stay[row] if alpha == 0 else game.sides[alpha].leader[row, cl if alpha == -1 else cr]

    def follower_cost(side, alpha, row, col):
        s = game.sides[side]
        return s.engaged[row, col] if alpha == side else s.idle[col]

    found = []
    n_l, n_r = game.sides[-1].follower_accels.size, game.sides[1].follower_accels.size
    for alpha, row, cl, cr in itertools.product(alphas, range(n_h), range(n_l), range(n_r)):
        h = host_cost(alpha, row, cl, cr)
        if any(host_cost(a, r, cl, cr) < h for a in alphas for r in range(n_h)):
            continue
        if any(follower_cost(-1, alpha, row, c) < follower_cost(-1, alpha, row, cl) for c in range(n_l)):
            continue
        if any(follower_cost(1, alpha, row, c) < follower_cost(1, alpha, row, cr) for c in range(n_r)):
            continue
        found.append((h, alpha, row, cl, cr))
    return found


small_costs = st.integers(0, 6).map(float)


@settings(max_examples=150, deadline=None)
@given(st.data())
def test_lane_game_nash_matches_brute_force(data):
    n_h, n_l, n_r = 3, 2, 3
    draw = lambda shape: np.array(data.draw(st.lists(small_costs, min_size=int(np.prod(shape)), max_size=int(np.prod(shape))))).reshape(shape)
    left = SideGame(-1, np.array([-1.0, 0.0]), draw((n_h, n_l)), draw((n_h, n_l)), draw((n_l,)), True)
    right = SideGame(1, np.array([-1.0, 0.0, 1.0]), draw((n_h, n_r)), draw((n_h, n_r)), draw((n_r,)), True)
    game = LaneGame(np.array([-1.0, 0.0, 1.0]), draw((n_h,)), {-1: left, 1: right})
    expected = _brute_force_lane_equilibria(game)
    profile, count, fallback = nash_profile(game)
    assert count == len(expected) and fallback is (not expected)
    if expected:
        assert (profile.host_cost, profile.alpha, profile.row, profile.cols[-1], profile.cols[1]) in expected
        assert profile.host_cost == min(e[0] for e in expected)
    else:
        worst = min(
            [game.stay.min()] + [game.sides[s].leader.max(axis=1).min() for s in (-1, 1)]
        )
        assert profile.host_cost == worst


def test_hand_lane_game_shapes_are_checked():
    with pytest.raises(ValueError, match="SideGame shapes"):
        SideGame(-1, np.array([0.0, 1.0]), np.zeros((2, 3)), np.zeros((2, 3)), np.zeros(2), True)
    with pytest.raises(ValueError, match="SideGame.alpha"):
        SideGame(0, np.array([0.0]), np.zeros((2, 1)), np.zeros((2, 1)), np.zeros(1), False)


# ---------------------------------------------------------------------------
# Decisions on planners.stackelberg.Situation
# ---------------------------------------------------------------------------


def _case1_like(style: str, gap: float = 12.0, follower_x: float = 0.0) -> Situation:
    """Host 20 m/s in lane 2 of 2, slower V1 ahead; V2 (12 m/s) in lane 1."""
    follower = Follower(Car(follower_x, 12.0), get_style(style).weights, name="V2")
    return Situation(Car(gap, 20.0), lane=2, n_lanes=2, v_max=22.0, ahead=Car(gap + 40.0, 15.0), left=Side(follower=follower))


def _three_lanes() -> Situation:
    w = get_style("normal").weights
    return Situation(
        Car(0.0, 20.0), 2, 3, 22.0, ahead=Car(30.0, 15.0),
        left=Side(Follower(Car(-2.0, 12.0), w)), right=Side(Follower(Car(3.0, 13.0), w)),
    )


def _assert_valid(d, situation, cfg):
    assert isinstance(d, HostDecision)
    assert set(d.option_costs) == {0} | {a for a in (-1, 1) if situation.side(a) is not None}
    assert d.alpha in d.option_costs
    assert np.any(np.isclose(cfg.host_grid(), d.accel))
    assert np.isfinite(d.leader_cost)
    for side, a in d.responses.items():
        assert side in d.tables and np.any(np.isclose(cfg.follower_grid(), a))
    assert (d.turn_signal, d.intention) == announce(situation, cfg, d.alpha, d.option_costs)


@pytest.mark.parametrize("style", ["aggressive", "normal", "cautious"])
def test_decide_nash_is_an_equilibrium_of_its_tables(style):
    cfg = GameConfig()
    s = _case1_like(style)
    d = decide_nash(s, cfg)
    _assert_valid(d, s, cfg)
    assert d.model == "nash" and d.details["solution"] in ("pure_nash", "security")
    if d.details["solution"] == "pure_nash":
        assert d.details["n_equilibria"] >= 1 and d.leader_cost == pytest.approx(min(d.option_costs.values()))
        row = int(np.flatnonzero(np.isclose(cfg.host_grid(), d.accel))[0])
        col = int(np.flatnonzero(np.isclose(cfg.follower_grid(), d.responses[-1]))[0])
        table = d.tables[-1]
        # the host cannot gain by deviating, the follower neither (engaged if the host goes left)
        assert d.option_costs[-1] == pytest.approx(table.leader[:, col].min())
        if d.alpha == -1:
            assert table.follower[row, col] == pytest.approx(table.follower[row].min())
            assert d.leader_cost == pytest.approx(table.leader[row, col])


def test_decide_nash_falls_back_on_a_real_situation_without_equilibrium():
    # slow host (6 m/s) 20 m behind an aggressive 16 m/s follower in the left lane, 8 m behind its own
    # 8 m/s leader (close enough to bound the gap-aware eq. (10) speed). If the host
    # stays, the follower keeps its speed, and against that the host prefers to go left; if the
    # host goes left, the engaged follower accelerates (eq. 19 at the lane's limit), raising the
    # host's eq. (10) speed of that lane, and the host prefers to stay: a cycle, no pure NE.
    cfg = GameConfig()
    s = Situation(Car(-20.0, 6.0), 2, 2, 22.0, ahead=Car(-12.0, 8.0), left=Side(Follower(Car(0.0, 16.0), get_style("aggressive").weights)))
    game = lane_game(s, cfg)
    side = game.sides[-1]
    n_h, n_f = game.host_accels.size, side.follower_accels.size
    for alpha, row in itertools.product((0, -1), range(n_h)):
        own = side.engaged[row] if alpha == -1 else side.idle
        col = int(np.argmin(own))
        assert np.sum(own <= own.min() + 1e-9 * (1 + abs(own.min()))) == 1  # the best response is unique
        host = game.stay[row] if alpha == 0 else side.leader[row, col]
        assert min(game.stay.min(), side.leader[:, col].min()) < host  # the host would deviate
    d = decide_nash(s, cfg)
    assert (d.details["solution"], d.details["n_equilibria"]) == ("security", 0)
    stay = stay_costs(s, cfg)
    security = min(stay.min(), d.tables[-1].leader.max(axis=1).min())
    assert d.leader_cost == pytest.approx(security)
    assert (d.alpha, d.accel) == (0, float(cfg.host_grid()[np.argmin(stay)]))
    assert d.option_costs[-1] == pytest.approx(d.tables[-1].leader.max(axis=1).min())
    assert n_f == cfg.follower_grid().size


def test_decide_nash_three_lanes_reports_both_followers():
    cfg = GameConfig()
    s = _three_lanes()
    d = decide_nash(s, cfg)
    _assert_valid(d, s, cfg)
    assert set(d.responses) == {-1, 1}


@pytest.mark.parametrize("k", [1, 2, 3])
def test_decide_level_k_valid_and_consistent_with_its_profile(k):
    cfg = GameConfig()
    for s in (_case1_like("normal"), _three_lanes()):
        d = decide_level_k(s, cfg, k=k)
        _assert_valid(d, s, cfg)
        assert d.model == "level-k" and d.details == {"k": k}
        assert d.leader_cost == pytest.approx(min(d.option_costs.values()))
        # the assumed follower actions are the level-(k-1) responses
        for side, a in d.responses.items():
            expected = 0.0 if k == 1 else level_k_response(s, side, cfg, k=k - 1)
            assert a == expected


def test_level_zero_host_keeps_lane_and_speed():
    cfg = GameConfig()
    d = decide_level_k(_case1_like("aggressive"), cfg, k=0)
    assert (d.alpha, d.accel) == (0, 0.0)
    assert d.leader_cost == d.option_costs[0]


def test_level_k_follower_levels():
    cfg = GameConfig()
    s = _case1_like("normal")
    game = lane_game(s, cfg)
    side = game.sides[-1]
    assert level_k_response(s, -1, cfg, k=0) == 0.0
    # level 1 answers a host that keeps its lane: the follower's idle costs, smallest |a| on ties
    idle_best = side.follower_accels[np.isclose(side.idle, side.idle.min(), rtol=0, atol=1e-9 * (1 + abs(side.idle.min())))]
    assert level_k_response(s, -1, cfg, k=1) == idle_best[np.argmin(np.abs(idle_best))]
    # level 2 answers the level-1 host (a best response to followers keeping speed)
    host1, _ = level_k_profile(game, 1)
    cost = side.engaged[host1.row] if host1.alpha == -1 else side.idle
    assert level_k_response(s, -1, cfg, k=2) == side.follower_accels[int(np.argmin(cost))]


def test_level_one_follower_with_a_free_lane_keeps_its_speed():
    # the level-0 host keeps its lane, nobody is ahead of V2: no safety cost, and both comfort
    # (eq. 17) and efficiency (eq. 18, v^max = its own speed when not engaged) are smallest at a = 0
    for style in ("aggressive", "normal", "cautious"):
        assert level_k_response(_case1_like(style), -1, GameConfig(), k=1) == 0.0


def test_without_a_strategic_follower_every_model_is_decide():
    # follower beyond interaction_range: nobody to play against, all models minimize the host's cost alone
    cfg = GameConfig()
    s = _case1_like("normal", follower_x=-200.0)
    ref = decide(s, cfg)
    for d in (decide_nash(s, cfg), decide_level_k(s, cfg, k=1), decide_level_k(s, cfg, k=2)):
        assert (d.alpha, d.accel) == (ref.alpha, ref.accel)
        assert d.leader_cost == pytest.approx(ref.leader_cost)
        assert d.responses == {}
    assert decide_nash(s, cfg).details["solution"] == "pure_nash"


def test_external_responses_fix_the_follower():
    # a response model removes the follower as a player: Nash reduces to decide with the same responses
    cfg = GameConfig()
    s = _case1_like("normal")
    n_h = cfg.host_grid().size
    responses = {-1: np.linspace(-2.0, 1.0, n_h)}
    ref = decide(s, cfg, responses)
    d = decide_nash(s, cfg, responses)
    assert (d.alpha, d.accel) == (ref.alpha, ref.accel) and d.leader_cost == pytest.approx(ref.leader_cost)
    row = int(np.flatnonzero(np.isclose(cfg.host_grid(), d.accel))[0])
    assert d.responses[-1] == pytest.approx(responses[-1][row])
    with pytest.raises(ValueError, match="strategic follower"):
        level_k_response(s, -1, cfg, k=2, responses=responses)


@settings(max_examples=40, deadline=None)
@given(
    gap=st.floats(-20, 60),
    v_host=st.floats(5, 22),
    v_obstacle=st.floats(0, 22),
    v_ahead=st.floats(0, 22),
    style=st.sampled_from(["aggressive", "normal", "cautious"]),
)
def test_announce_reproduces_decides_signal(gap, v_host, v_obstacle, v_ahead, style):
    cfg = GameConfig()
    s = Situation(
        Car(gap, v_host), 2, 2, 22.0, ahead=Car(gap + 30.0, v_ahead), left=Side(Follower(Car(0.0, v_obstacle), get_style(style).weights))
    )
    d = decide(s, cfg)
    assert announce(s, cfg, d.alpha, d.option_costs) == (d.turn_signal, d.intention)
    for model in (decide_nash(s, cfg), decide_level_k(s, cfg)):
        _assert_valid(model, s, cfg)


def test_bad_decision_inputs():
    s = _case1_like("normal")
    with pytest.raises(ValueError, match="k must"):
        decide_level_k(s, k=-1)
    with pytest.raises(ValueError, match="alpha"):
        level_k_response(s, 0)
    with pytest.raises(ValueError, match="strategic follower"):
        level_k_response(s, 1)


def test_models_share_the_host_protocol():
    # same positional call for every model; level-k's k cannot be hit by a positional `responses`
    cfg = GameConfig()
    s = _three_lanes()
    n_h = cfg.host_grid().size
    responses = {1: np.zeros(n_h)}
    models: list[HostDecisionModel] = [decide, decide_nash, functools.partial(decide_level_k, k=3)]
    for model in models:
        d = model(s, cfg, responses)
        _assert_valid(d, s, cfg)
        assert d.responses[1] == 0.0  # the response model fixed the right follower
    with pytest.raises(TypeError):
        decide_level_k(s, cfg, None, 3)
