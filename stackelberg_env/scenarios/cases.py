"""The paper's Cases 1-3, Section VI, Fig. 8."""

from __future__ import annotations

from styles import DrivingStyle

from stackelberg_env.scenarios.platoon import platoon_merge
from stackelberg_env.scenarios.spec import Scenario, VehicleSpec

__all__ = ["case1", "case2", "case3", "CASES"]


def case1(v2: str | DrivingStyle = "normal") -> Scenario:
    """Case 1, Section VI.A: single lane change on two lanes.

    HV (lane 2, 20 m/s) 50 m behind V1 (15 m/s, constant speed); V2 in lane 1 at
    12 m/s, 2 m behind HV.
    """
    return Scenario(
        "case1",
        n_lanes=2,
        vehicles=(
            VehicleSpec("HV", 2, 0.0, 20.0),
            VehicleSpec("V1", 2, 50.0, 15.0, reactive=False),
            VehicleSpec("V2", 1, -2.0, 12.0, style=v2),
        ),
        duration_s=15.0,
    )


def case2(v1: str | DrivingStyle = "normal") -> Scenario:
    """Case 2, Section VI.B: double lane change on two lanes.

    Case 1's start (V2 normal) plus V3 in lane 1 at 15 m/s (constant speed),
    105 m ahead of V2. V1 reacts to the host's second lane change.
    """
    return Scenario(
        "case2",
        n_lanes=2,
        vehicles=(
            VehicleSpec("HV", 2, 0.0, 20.0),
            VehicleSpec("V1", 2, 50.0, 15.0, style=v1),
            VehicleSpec("V2", 1, -2.0, 12.0, style="normal"),
            VehicleSpec("V3", 1, 103.0, 15.0, reactive=False),
        ),
        duration_s=30.0,
    )


def case3(v2: str | DrivingStyle = "normal", v4: str | DrivingStyle = "normal") -> Scenario:
    """Case 3, Section VI.C: three lanes, host in the middle.

    HV (lane 2, 20 m/s), V1 30 m ahead (15 m/s, constant speed); V2 in lane 1 at
    12 m/s, 2 m behind HV; V4 in lane 3 at 13 m/s, 3 m ahead of HV.
    """
    return Scenario(
        "case3",
        n_lanes=3,
        vehicles=(
            VehicleSpec("HV", 2, 0.0, 20.0),
            VehicleSpec("V1", 2, 30.0, 15.0, reactive=False),
            VehicleSpec("V2", 1, -2.0, 12.0, style=v2),
            VehicleSpec("V4", 3, 3.0, 13.0, style=v4),
        ),
        duration_s=10.0,
    )


# the paper's cases, and the built-in scenes beyond it (platoon_merge: two hosts, issue 25)
CASES = {"case1": case1, "case2": case2, "case3": case3, "platoon_merge": platoon_merge}

