"""The batched follower cost equals the single-follower eq. (12)-(20) element by element."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from planners import costs
from planners.params import GameConfig
from planners.stackelberg import Car, Follower, FollowerBatch, follower_cost_batch, follower_cost_batch_after, follower_cost_grid, follower_cost_now
from styles import get_style

follower = st.tuples(
    st.floats(-80, 80), st.floats(0, 20), st.sampled_from(["aggressive", "normal", "cautious"]),
    st.one_of(st.none(), st.tuples(st.floats(1, 60), st.floats(0, 20))), st.booleans(), st.floats(1, 20),
)


def _batch(followers) -> FollowerBatch:
    return FollowerBatch(
        x=np.array([f[0] for f in followers]), v=np.array([f[1] for f in followers]),
        safety=np.array([get_style(f[2]).weights.safety for f in followers]),
        comfort=np.array([get_style(f[2]).weights.comfort for f in followers]),
        efficiency=np.array([get_style(f[2]).weights.efficiency for f in followers]),
        ahead_x=np.array([np.inf if f[3] is None else f[0] + f[3][0] for f in followers]),
        ahead_v=np.array([np.inf if f[3] is None else f[3][1] for f in followers]),
        engaged=np.array([f[4] for f in followers]), v_limit=np.array([20.0 if f[4] else f[5] for f in followers]), v_cap=np.full(len(followers), 20.0),
    )


@given(followers=st.lists(follower, min_size=1, max_size=6), host=st.tuples(st.floats(-20, 20), st.floats(0, 20), st.floats(-4, 2)), zero_t=st.booleans())
def test_batch_rows_equal_single_follower_costs(followers, host, zero_t):
    game = GameConfig()
    t = np.zeros(1) if zero_t else game.sample_times()
    grid = game.follower_grid()
    hx, hv = costs.predict_longitudinal(host[0], host[1], host[2], t, 20.0)
    batch = _batch(followers)
    total = follower_cost_batch(batch, hx, hv, t, grid, game)
    for i, (x, v, style, ahead, engaged, cruise) in enumerate(followers):
        me = Follower(Car(x, v), get_style(style).weights, ahead=None if ahead is None else Car(x + ahead[0], ahead[1]))
        single, _ = follower_cost_grid(me, hx, hv, t, grid, 20.0 if engaged else cruise, game, engaged, v_cap=20.0)
        np.testing.assert_array_equal(total[i], single)


@given(followers=st.lists(follower, min_size=1, max_size=6), host=st.tuples(st.floats(-20, 20), st.floats(0, 20)), accels=st.lists(st.floats(-6, 3), min_size=6, max_size=6))
def test_cost_now_equals_the_t0_instant_of_the_batch(followers, host, accels):
    # the reward's path (no prediction) against the prediction path at t = 0, one candidate each
    game = GameConfig()
    batch = _batch(followers)
    a = np.array(accels[: len(followers)])
    reference = follower_cost_batch(batch, np.array([host[0]]), np.array([host[1]]), np.zeros(1), a[:, None], game)[:, 0, 0]
    now = follower_cost_now(batch, host[0], host[1], a, game)
    assert now.shape == (len(followers),)
    np.testing.assert_array_equal(now, reference)


@given(rows=st.lists(st.lists(st.integers(0, 3), min_size=15, max_size=15), min_size=1, max_size=8))
def test_vectorized_tie_rule_equals_the_row_rule(rows):
    from stackelberg_env.agents.followers.style import smallest_best_response, smallest_best_responses

    grid = GameConfig().follower_grid()
    assert grid.size == 15
    cost = np.array(rows, dtype=float) * 0.5
    best = smallest_best_responses(cost, grid, 1e-9)
    for row, a in zip(cost, best):
        minimizers = grid[row == row.min()]
        assert a == minimizers[np.argmin(np.abs(minimizers))] == smallest_best_response(row, grid, 1e-9)


@given(followers=st.lists(follower, min_size=1, max_size=6), host=st.tuples(st.floats(-20, 20), st.floats(0, 25), st.floats(-6, 3), st.floats(5, 25)))
def test_joint_host_prediction_equals_the_host_predicted_alone(followers, host):
    # the responses' path predicts the host's track with the followers' grids in one eq. (23) call
    game = GameConfig()
    t, grid = game.sample_times(), game.follower_grid()
    batch = _batch(followers)
    hx, hv = costs.predict_longitudinal(host[0], host[1], host[2], t, host[3])
    total, jx, jv = follower_cost_batch_after(batch, host, t, grid, game)
    np.testing.assert_array_equal(jx, hx)
    np.testing.assert_array_equal(jv, hv)
    np.testing.assert_array_equal(total, follower_cost_batch(batch, hx, hv, t, grid, game))


def test_batch_from_rows_equals_the_batch_of_its_fields():
    rows = [(10.0, 12.0, 0.5, 0.3, 0.2, 40.0, 11.0, 14.0, 20.0), (-5.0, 15.0, 0.2, 0.3, 0.5, np.inf, np.inf, 20.0, 20.0)]
    made = FollowerBatch.from_rows(rows, [False, True])
    cols = list(zip(*rows))
    plain = FollowerBatch(
        x=np.array(cols[0]), v=np.array(cols[1]), safety=np.array(cols[2]), comfort=np.array(cols[3]), efficiency=np.array(cols[4]),
        ahead_x=np.array(cols[5]), ahead_v=np.array(cols[6]), engaged=np.array([False, True]), v_limit=np.array(cols[7]), v_cap=np.array(cols[8]),
    )
    for field, a in made.parts._asdict().items():
        b = plain.parts._asdict()[field]
        if isinstance(a, tuple):
            for u, w in zip(a, b):
                np.testing.assert_array_equal(u, w)
        else:
            np.testing.assert_array_equal(a, b)
    game = GameConfig()
    hx, hv = costs.predict_longitudinal(0.0, 15.0, 0.5, game.sample_times(), 20.0)
    np.testing.assert_array_equal(follower_cost_batch(made, hx, hv, game.sample_times(), game.follower_grid(), game), follower_cost_batch(plain, hx, hv, game.sample_times(), game.follower_grid(), game))


def test_a_batch_its_owner_edits_in_place_is_evaluated_as_it_now_is():
    # only batches made by from_rows keep what they derive, and their arrays are read-only
    game = GameConfig()
    t, grid = game.sample_times(), game.follower_grid()
    hx, hv = costs.predict_longitudinal(0.0, 15.0, 0.0, t, 20.0)
    rows = [(10.0, 12.0, 0.5, 0.3, 0.2, 40.0, 11.0, 14.0, 20.0), (-5.0, 15.0, 0.2, 0.3, 0.5, np.inf, np.inf, 20.0, 20.0)]
    cols = list(zip(*rows))
    mine = FollowerBatch(
        x=np.array(cols[0]), v=np.array(cols[1]), safety=np.array(cols[2]), comfort=np.array(cols[3]), efficiency=np.array(cols[4]),
        ahead_x=np.array(cols[5]), ahead_v=np.array(cols[6]), engaged=np.array([False, False]), v_limit=np.array(cols[7]), v_cap=np.array(cols[8]),
    )
    before = follower_cost_batch(mine, hx, hv, t, grid, game)
    mine.x[0] = -8.0
    mine.engaged[0] = True
    after = follower_cost_batch(mine, hx, hv, t, grid, game)
    from dataclasses import replace

    np.testing.assert_array_equal(after, follower_cost_batch(replace(mine), hx, hv, t, grid, game))
    assert not np.array_equal(after, before)
    kept = FollowerBatch.from_rows(rows, [False, False])
    with pytest.raises(ValueError):
        kept.x[0] = 1.0
