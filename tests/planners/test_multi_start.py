"""The MPC's extra SCP starts: where the field makes the cost non-convex, the planner finds the better basin.

The reference for "the best" is multi-start SLSQP on the exact eq. (40) cost (``true_cost``),
computed here; differential evolution joins it in ``stackelberg-sim bench``.
"""

from dataclasses import replace

import numpy as np
import pytest
from scipy.optimize import minimize

from planners.benchmark import _slsqp_starts, field_heavy_classes
from planners.mpc import MPCConfig, MPCPlanner, extra_seeds, needs_more_starts, steering_seed, swerve_lowers_cost, true_cost

CFG = MPCConfig()  # the closed loop's N_c = 20
CLASSES = {name: prob for _, name, prob in field_heavy_classes(CFG)}
SINGLE = replace(CFG, extra_starts=False)


def _slsqp_best(cfg, prob, starts):
    bounds = [(-cfg.a_y_max, cfg.a_y_max)] * cfg.n_c
    best = np.inf
    for start in starts:
        r = minimize(lambda u: true_cost(prob, u, cfg), start, method="SLSQP", bounds=bounds)
        best = min(best, true_cost(prob, np.clip(r.x, -cfg.a_y_max, cfg.a_y_max), cfg))
    return best


def test_symmetric_saddle_is_left_deterministically():
    prob = CLASSES["dead_ahead_v20"]
    single = MPCPlanner(SINGLE).plan(prob)
    assert single.iterations == 1 and np.all(single.controls == 0.0)  # the saddle a single start stays at
    plan = MPCPlanner(CFG).plan(prob)
    assert plan.starts > 1 and plan.cost < 0.5 * single.cost
    # left and right are mirror images; the left swerve (larger Y) is tried first and kept on a tie
    assert plan.states[-1, 3] > prob.state[3] + 0.3
    again = MPCPlanner(CFG).plan(prob)
    assert np.array_equal(plan.controls, again.controls)


def test_the_saddle_test_tells_a_saddle_from_a_minimum():
    prob = CLASSES["dead_ahead_v20"]
    planner = MPCPlanner(SINGLE)
    at_saddle = planner._scp(prob, np.zeros(CFG.n_c))
    assert swerve_lowers_cost(prob, CFG, at_saddle)
    converged = MPCPlanner(CFG)._scp(prob, MPCPlanner(CFG).plan(prob).controls)
    assert not swerve_lowers_cost(prob, CFG, converged)


def test_no_extra_starts_without_obstacles_or_on_a_warm_start_in_its_basin():
    free = replace(CLASSES["dead_ahead_v20"], obstacles=None)
    planner = MPCPlanner(CFG)
    assert planner.plan(free).starts == 1
    prob = CLASSES["mid_change_v17"]
    first = planner.plan(prob)
    assert first.starts > 1  # a fresh plan in a field-heavy scene
    out = planner._scp(prob, first.controls)
    assert not needs_more_starts(prob, CFG, out, fresh=False)
    assert needs_more_starts(prob, CFG, out, fresh=True)


def test_swerves_only_with_an_obstacle_ahead_in_the_path():
    prob = CLASSES["dead_ahead_v20"]
    states = MPCPlanner(SINGLE).plan(prob).states
    assert len(extra_seeds(prob, CFG, states)) == 4
    behind = CLASSES["boxed_drifted_v12"]  # neighbours alongside, nobody ahead in the lane
    far = replace(behind, obstacles=replace(behind.obstacles, x=behind.obstacles.x - 200.0))
    assert len(extra_seeds(far, CFG, MPCPlanner(SINGLE).plan(far).states)) == 2


def test_steering_seed_heads_for_its_goal():
    prob = CLASSES["mid_change_v17"]
    seed = steering_seed(prob, CFG)
    assert seed[0] > 0 and np.all(np.abs(seed) <= CFG.a_y_max)  # target (lane 1) is to the left (+Y)
    assert np.all(steering_seed(replace(prob, state=np.array([17.0, 0.0, 0.0, prob.target_y])), CFG) == 0.0)


def test_work_per_plan_is_bounded():
    cap = 5 * CFG.max_iterations + CFG.polish_iterations
    for prob in CLASSES.values():
        plan = MPCPlanner(CFG).plan(prob)
        assert plan.starts <= 5 and plan.iterations <= cap


def test_a_qp_that_hits_its_iteration_cap_falls_back_without_crashing():
    plan = MPCPlanner(replace(CFG, qp_max_iterations=1)).plan(CLASSES["mid_change_v17"])
    assert plan.source == "brake" and plan.status == "user_limit"
    assert np.isfinite(plan.cost)


@pytest.mark.parametrize("field, value, match", [("extra_starts", 1, "True or False"), ("field_share_for_starts", 1.5, r"\[0, 1\]"), ("polish_iterations", -1, r"\[0, 1000\]"), ("qp_max_iterations", 0, r"\[1, 1000\]"), ("max_iterations", 10**6, r"\[1, 1000\]")])
def test_config_checks(field, value, match):
    with pytest.raises(ValueError, match=match):
        MPCConfig(**{field: value})


@pytest.mark.slow
@pytest.mark.parametrize("name", ["dead_ahead_v15", "mid_change_v17", "boxed_drifted_v24"])
def test_within_one_percent_of_multi_start_slsqp(name):
    prob = CLASSES[name]
    best = _slsqp_best(CFG, prob, _slsqp_starts(CFG, prob)[:6])
    assert MPCPlanner(CFG).plan(prob).cost <= 1.01 * best


@pytest.mark.slow
@pytest.mark.parametrize("n_c", [10, 20])
def test_every_field_heavy_class_instance_within_one_percent(n_c):
    cfg = replace(CFG, n_c=n_c)
    worst = 0.0
    for _, name, prob in field_heavy_classes(cfg):
        best = _slsqp_best(cfg, prob, _slsqp_starts(cfg, prob))
        worst = max(worst, MPCPlanner(cfg).plan(prob).cost / best)
    assert worst <= 1.01
