"""The benchmark's field-heavy instances: the field dominates their cost, and the SCP reaches the best of multi-start SLSQP."""

import numpy as np
import pytest
from scipy.optimize import minimize

from planners.benchmark import field_heavy_instances, field_share, lane_change_seed
from planners.mpc import MPCConfig, MPCPlanner, rollout, true_cost

CFG = MPCConfig(n_p=30, n_c=10, dt=0.1)
INSTANCES = dict(field_heavy_instances(CFG))


@pytest.mark.parametrize("name", ["four_lane_boxed_keep", "drifting_neighbour"])
def test_field_term_dominates_the_lane_keeping_instances(name):
    plan = MPCPlanner(CFG).plan(INSTANCES[name])
    assert field_share(CFG, INSTANCES[name], plan.controls) > 0.5


@pytest.mark.parametrize("name", sorted(INSTANCES))
def test_scp_within_two_percent_of_multi_start_slsqp(name):
    prob = INSTANCES[name]
    plan = MPCPlanner(CFG).plan(prob)
    bounds = [(-CFG.a_y_max, CFG.a_y_max)] * CFG.n_c
    best = np.inf
    for start in [np.zeros(CFG.n_c), lane_change_seed(CFG, prob), np.full(CFG.n_c, 0.5), np.full(CFG.n_c, -0.5)]:
        r = minimize(lambda u: true_cost(prob, u, CFG), start, method="SLSQP", bounds=bounds)
        best = min(best, true_cost(prob, np.clip(r.x, -CFG.a_y_max, CFG.a_y_max), CFG))
    assert plan.cost <= 1.02 * best, (plan.cost, best)


def test_lane_change_seed_moves_toward_the_target_and_is_zero_on_it():
    change = INSTANCES["four_lane_boxed_change"]
    seed = lane_change_seed(CFG, change)
    y = rollout(change.state, change.a_x, seed, CFG)[:, 3]
    assert abs(change.target_y - y[CFG.n_c]) < abs(change.target_y - y[0])
    assert np.all(np.abs(seed) <= CFG.a_y_max)
    keep = INSTANCES["four_lane_boxed_keep"]
    assert np.all(lane_change_seed(CFG, keep) == 0.0)
