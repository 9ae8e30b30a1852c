"""The batched follower cost equals the single-follower eq. (12)-(20) element by element."""

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from planners import costs
from planners.params import GameConfig
from planners.stackelberg import Car, Follower, FollowerBatch, follower_cost_batch, follower_cost_grid
from styles import get_style

follower = st.tuples(
    st.floats(-80, 80), st.floats(0, 20), st.sampled_from(["aggressive", "normal", "cautious"]),
    st.one_of(st.none(), st.tuples(st.floats(1, 60), st.floats(0, 20))), st.booleans(), st.floats(1, 20),
)


@given(followers=st.lists(follower, min_size=1, max_size=6), host=st.tuples(st.floats(-20, 20), st.floats(0, 20), st.floats(-4, 2)), zero_t=st.booleans())
def test_batch_rows_equal_single_follower_costs(followers, host, zero_t):
    game = GameConfig()
    t = np.zeros(1) if zero_t else game.sample_times()
    grid = game.follower_grid()
    hx, hv = costs.predict_longitudinal(host[0], host[1], host[2], t, 20.0)
    batch = FollowerBatch(
        x=np.array([f[0] for f in followers]), v=np.array([f[1] for f in followers]),
        safety=np.array([get_style(f[2]).weights.safety for f in followers]),
        comfort=np.array([get_style(f[2]).weights.comfort for f in followers]),
        efficiency=np.array([get_style(f[2]).weights.efficiency for f in followers]),
        ahead_x=np.array([np.inf if f[3] is None else f[0] + f[3][0] for f in followers]),
        ahead_v=np.array([np.inf if f[3] is None else f[3][1] for f in followers]),
        engaged=np.array([f[4] for f in followers]), v_limit=np.array([20.0 if f[4] else f[5] for f in followers]), v_cap=np.full(len(followers), 20.0),
    )
    total = follower_cost_batch(batch, hx, hv, t, grid, game)
    for i, (x, v, style, ahead, engaged, cruise) in enumerate(followers):
        me = Follower(Car(x, v), get_style(style).weights, ahead=None if ahead is None else Car(x + ahead[0], ahead[1]))
        single, _ = follower_cost_grid(me, hx, hv, t, grid, 20.0 if engaged else cruise, game, engaged, v_cap=20.0)
        np.testing.assert_array_equal(total[i], single)
