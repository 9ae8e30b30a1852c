"""Hand-built worlds for the direct tests of the simulation core.

Road convention of ``stackelberg_env.sim.world`` (restated here, not imported): Y is lateral
from the right road edge, positive to the left; lane delta (1 = leftmost) of an n-lane road of
lane width w has its centre at Y = (n - delta + 0.5) * w. With the defaults below (3 lanes of
4 m) the centres are lane 1: 10 m, lane 2: 6 m, lane 3: 2 m, and the road spans Y in [0, 12] m.
"""

from __future__ import annotations

import numpy as np

from planners.potential_field import RoadField
from styles import PRESETS

from stackelberg_env.sim.world import World

N_LANES = 3
LANE_WIDTH = 4.0
SPEED_LIMIT = 20.0


def centre(lane: int, n_lanes: int = N_LANES, lane_width: float = LANE_WIDTH) -> float:
    """Centre line Y of ``lane`` [m], from the convention above."""
    return (n_lanes - lane + 0.5) * lane_width


def car(x: float, lane: int | None = None, v: float = 10.0, *, y: float | None = None, phi: float = 0.0,
        length: float = 4.0, width: float = 2.0, style: str = "normal", cruise: float | None = None,
        reactive: bool = True, maneuver=None) -> dict:
    """One vehicle row: give ``lane`` (placed on its centre line) or ``y`` [m]; ``maneuver``: its
    lane change under way (a ``LaneManeuver``) or None."""
    if (lane is None) == (y is None):
        raise ValueError("give exactly one of lane and y")
    return {"x": x, "lane": lane, "y": y, "v": v, "phi": phi, "length": length, "width": width,
            "style": style, "cruise": v if cruise is None else cruise, "reactive": reactive,
            "maneuver": maneuver}


def make_world(rows: list[dict], n_lanes: int = N_LANES, lane_width: float = LANE_WIDTH,
               speed_limit: float = SPEED_LIMIT, t: float = 0.0) -> World:
    """A World from ``car`` rows; row 0 is the host ("HV"), the others "V1", "V2", ..."""
    ys = [r["y"] if r["y"] is not None else centre(r["lane"], n_lanes, lane_width) for r in rows]
    return World(
        t=t,
        x=np.array([r["x"] for r in rows], dtype=float),
        y=np.array(ys, dtype=float),
        v=np.array([r["v"] for r in rows], dtype=float),
        phi=np.array([r["phi"] for r in rows], dtype=float),
        length=np.array([r["length"] for r in rows], dtype=float),
        width=np.array([r["width"] for r in rows], dtype=float),
        names=("HV",) + tuple(f"V{i}" for i in range(1, len(rows))),
        styles=tuple(PRESETS[r["style"]] for r in rows),
        reactive=tuple(r["reactive"] for r in rows),
        cruise_speed=np.array([r["cruise"] for r in rows], dtype=float),
        road=RoadField(n_lanes, lane_width=lane_width, vehicle_width=2.0),
        speed_limit=speed_limit,
        maneuvers=tuple(r.get("maneuver") for r in rows),
    )
