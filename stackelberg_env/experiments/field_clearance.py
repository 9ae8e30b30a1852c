"""How far the planned path keeps from an obstacle vehicle: the potential field's effect on the MPC, Section IV.

One planning instance (used by the tests and ``examples/field_clearance.py``; the planner benchmark
has its own copy, ``drifting_neighbour`` of :func:`planners.benchmark.field_heavy_instances`): the
host keeps the middle lane of three at 20 m/s while an obstacle vehicle in the left lane, drifted
``drift`` m toward the host's lane, travels at the host's speed ``behind`` m behind it. Its field
(eq. 26-29, the style's Fig. 6 shape) reaches into the host's lane; the MPC of eq. (40) trades
that field against the lateral tracking term. :func:`planned_clearance` is the mean lateral
distance [m] between the planned path and the obstacle's centre line over the prediction horizon
(the path starts where the host is, so the smallest distance would be the start's).

An experiment on the planner, not a planner: it lives here (it was ``planners.field_clearance``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from styles import get_style

from planners.mpc import MPCConfig, MPCPlanner, PlanningProblem, PlanResult
from planners.potential_field import RoadField, VehicleFieldSource

__all__ = ["ClearanceInstance", "clearance_problem", "planned_clearance"]


@dataclass(frozen=True)
class ClearanceInstance:
    """Geometry of the instance: host speed [m/s], obstacle ``behind`` the host [m] (negative: ahead), ``drift`` toward the host [m]."""

    speed: float = 20.0
    behind: float = 8.0
    drift: float = 0.7


def clearance_problem(style: str | None, config: MPCConfig, instance: ClearanceInstance = ClearanceInstance()) -> tuple[PlanningProblem, float]:
    """(problem, obstacle's Y [m]); ``style=None`` leaves the obstacle out (the reference plan)."""
    road = RoadField(3)
    y_obstacle = float(road.lane_center(1)) - instance.drift
    obstacles = None
    if style is not None:
        t = config.dt * np.arange(1, config.n_p + 1)
        obstacles = VehicleFieldSource(
            np.array([-instance.behind + instance.speed * t]),
            np.full((1, config.n_p), y_obstacle),
            np.full((1, config.n_p), instance.speed),
            (get_style(style).field,),
        )
    lane = float(road.lane_center(2))
    return PlanningProblem(np.array([instance.speed, 0.0, 0.0, lane]), 0.0, lane, road, obstacles), y_obstacle


def planned_clearance(style: str | None, config: MPCConfig | None = None, instance: ClearanceInstance = ClearanceInstance()) -> tuple[float, PlanResult]:
    """(mean |Y_obstacle - Y_i| over the plan's steps 1..N_p [m], the plan)."""
    config = config or MPCConfig()
    problem, y_obstacle = clearance_problem(style, config, instance)
    plan = MPCPlanner(config).plan(problem)
    return float(np.mean(np.abs(y_obstacle - plan.states[1:, 3]))), plan
