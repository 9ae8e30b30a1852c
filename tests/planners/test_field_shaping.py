"""The potential field shapes the planned path (eq. 26-31 in the cost eq. 40) where an obstacle vehicle is close."""

from dataclasses import replace

import numpy as np
import pytest

from stackelberg_env.experiments.field_clearance import ClearanceInstance, clearance_problem, planned_clearance
from planners.mpc import MPCConfig, MPCPlanner, PlanningProblem, true_cost
from planners.potential_field import RoadField, vehicle_potential
from styles import get_style

STYLES = ("aggressive", "normal", "cautious")


def test_the_fields_reaching_the_host_are_ordered_by_style():
    # the premise, from eq. (26)-(29) alone: at the host's reference point 8 m ahead of the obstacle
    # (dX > 0: the speed term c v xi stretches the field forward; rho_x 9 > 7 > 5.5 m) the fields rank
    cfg = MPCConfig()
    values = []
    for style in STYLES:
        problem, y_obstacle = clearance_problem(style, cfg)
        values.append(float(vehicle_potential(0.0, problem.target_y, -8.0, y_obstacle, 20.0, get_style(style).field)))
    assert values[0] > values[1] > values[2] > 0.0


def test_planned_clearance_grows_with_the_obstacles_field():
    free, _ = planned_clearance(None)
    got = {s: planned_clearance(s)[0] for s in STYLES}
    assert got["aggressive"] > got["normal"] > got["cautious"] > free, (got, free)
    # and it is a visible shaping, not a rounding error: the aggressive field moves the path by >= 5 cm
    # on average over the horizon (at the old weight, q_field = 1 on P^c, it was 0.2 cm)
    assert got["aggressive"] - free >= 0.05
    assert got["aggressive"] - got["cautious"] >= 0.03


def test_at_the_old_field_weight_the_field_barely_moved_the_path():
    old = replace(MPCConfig(), q_field=1.0, field_relative_to_lane=False)
    free, _ = planned_clearance(None, old)
    assert planned_clearance("aggressive", old)[0] - free < 0.01


def test_the_field_yields_where_the_obstacle_is_far():
    # 40 m behind, the obstacle's field has decayed: the plan is the free one to within 1 mm
    far = ClearanceInstance(behind=40.0)
    free, _ = planned_clearance(None, instance=far)
    assert abs(planned_clearance("aggressive", instance=far)[0] - free) < 1e-3


@pytest.mark.parametrize("lane", [1, 2])
def test_lane_relative_field_keeps_an_empty_outer_lane_centred(lane):
    road = RoadField(2)
    y = float(road.lane_center(lane))
    problem = PlanningProblem(np.array([20.0, 0.0, 0.0, y]), 0.0, y, road)
    centred = MPCPlanner(MPCConfig()).plan(problem)
    assert np.max(np.abs(centred.states[1:, 3] - y)) < 1e-3
    # eq. (40) as written (field P^c, not P^c - P^r(Y_ref)) at the same weight pushes it off the edge
    literal = MPCPlanner(replace(MPCConfig(), field_relative_to_lane=False)).plan(problem)
    assert np.max(np.abs(literal.states[1:, 3] - y)) > 0.2


def test_reported_cost_is_the_numpy_twin_with_the_lane_level():
    cfg = MPCConfig()
    problem, _ = clearance_problem("normal", cfg)
    plan = MPCPlanner(cfg).plan(problem)
    assert plan.cost == pytest.approx(true_cost(problem, plan.controls, cfg), rel=1e-12)


def test_field_relative_to_lane_must_be_a_bool():
    with pytest.raises(ValueError, match="MPCConfig.field_relative_to_lane"):
        MPCConfig(field_relative_to_lane=1)
