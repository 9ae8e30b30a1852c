"""Scenarios: the paper's Cases 1-3 (Section VI), seeded random scenes, TOML files.

``spec`` (VehicleSpec, Scenario: validated data), ``cases``, ``random``, ``loading``.
"""

from stackelberg_env.scenarios.cases import CASES, case1, case2, case3
from stackelberg_env.scenarios.loading import get_scenario, load_scenario
from stackelberg_env.scenarios.random import random_scenario
from stackelberg_env.scenarios.roads import ROAD_SCENES, lane_drop, merge
from stackelberg_env.scenarios.spec import BRAKING_BOUND, Scenario, VehicleSpec, check_seed, with_road, with_styles

__all__ = [
    "VehicleSpec",
    "Scenario",
    "case1",
    "case2",
    "case3",
    "CASES",
    "random_scenario",
    "load_scenario",
    "get_scenario",
    "with_styles",
    "with_road",
    "merge",
    "lane_drop",
    "ROAD_SCENES",
    "check_seed",
    "BRAKING_BOUND",
]
