"""The host's reward uses the decision game's gap-aware eq. (10) bound."""

import pytest

from planners import costs
from planners.params import GameConfig
from stackelberg_env.sim.rewards import host_step_cost

from tests.sim.worlds import car, make_world


def _stay_cost_by_hand(v_host, v_bar, gap_x, v_lead, game):
    p = game.cost
    safety = float(costs.host_longitudinal_safety(0.0, v_host, gap_x, v_lead, p))
    efficiency = (v_host - v_bar) ** 2 + game.lane_speed_weight * (20.0 - v_bar) ** 2
    return game.host_weights.safety * safety + game.host_weights.efficiency * efficiency


@pytest.mark.parametrize("gap_x, bound", [(60.0, False), (20.0, True)])
def test_leader_bounds_the_reward_only_inside_the_desired_gap(gap_x, bound):
    game = GameConfig()
    w = make_world([car(0.0, 2, v=18.0), car(gap_x, 2, v=12.0)])
    desired = game.target_gap_min + game.target_gap_time * 18.0
    assert ((gap_x - game.cost.l_v) < desired) == bound  # the two cases sit on either side of it
    v_bar = 12.0 if bound else 20.0
    assert host_step_cost(w, 0, 0.0, 0.0, game) == pytest.approx(_stay_cost_by_hand(18.0, v_bar, gap_x, 12.0, game), rel=1e-12)


def test_infinite_time_gap_is_eq_10_as_written():
    game = GameConfig(target_gap_time=float("inf"))
    w = make_world([car(0.0, 2, v=18.0), car(60.0, 2, v=12.0)])
    assert host_step_cost(w, 0, 0.0, 0.0, game) == pytest.approx(_stay_cost_by_hand(18.0, 12.0, 60.0, 12.0, game), rel=1e-12)
