"""Scenes on roads beyond a straight segment (issue 26): an on-ramp merge and a lane drop.

Both use the straight road of :mod:`planners.road` with a lane that ends (``Scenario.road``), the
same vehicle defaults and, in the env, the same planner defaults as Cases 1-3. Lane 1 is the
leftmost; the lane that ends is the rightmost.
"""

from __future__ import annotations

from styles import DrivingStyle

from stackelberg_env.scenarios.spec import Scenario, VehicleSpec

__all__ = ["merge", "lane_drop", "ROAD_SCENES", "MERGE_END", "DROP_END"]

# s [m] where the merge's acceleration lane ends, and where the lane drop's right lane ends
MERGE_END = 200.0
DROP_END = 180.0


def merge(v1: str | DrivingStyle = "normal") -> Scenario:
    """An on-ramp merge: the host HV on the acceleration lane (lane 3, from s = -150 m, joining from
    the right, to its end at s = MERGE_END), V1 beside it in the right mainline lane, whose style
    decides; V2 further back and V3 ahead in that lane, V4 in the left lane.

    Expected with the defaults: HV merges behind an aggressive V1 (which closes the gap) and ahead
    of a cautious one (which yields); it never reaches the end of the ramp; no collision.
    """
    return Scenario(
        "merge",
        n_lanes=3,
        vehicles=(
            VehicleSpec("HV", 3, 0.0, 14.0),
            VehicleSpec("V1", 2, 2.0, 15.0, style=v1, desired_speed=18.0),
            VehicleSpec("V2", 2, -33.0, 15.0, style="normal", desired_speed=18.0),
            VehicleSpec("V3", 2, 80.0, 18.0, reactive=False),
            VehicleSpec("V4", 1, 10.0, 19.0, reactive=False),
        ),
        duration_s=15.0,
        road={"lanes": [{"lane": 3, "begin": -150.0, "end": MERGE_END}]},
    )


def lane_drop(v2: str | DrivingStyle = "normal") -> Scenario:
    """A lane drop on a three-lane road: the right lane (3) ends at s = DROP_END. The host HV in it
    behind V1 (slower, in the same lane: it stops at the end), traffic in lanes 2 and 1 (V2, whose
    style decides, beside the host; V3 ahead in lane 2; V4 in lane 1).
    """
    return Scenario(
        "lane_drop",
        n_lanes=3,
        vehicles=(
            VehicleSpec("HV", 3, 0.0, 18.0),
            VehicleSpec("V1", 3, 40.0, 14.0),
            VehicleSpec("V2", 2, -6.0, 17.0, style=v2),
            VehicleSpec("V3", 2, 35.0, 17.0, reactive=False),
            VehicleSpec("V4", 1, 0.0, 19.0, reactive=False),
        ),
        duration_s=15.0,
        road={"lanes": [{"lane": 3, "end": DROP_END}]},
    )


ROAD_SCENES = {"merge": merge, "lane_drop": lane_drop}
