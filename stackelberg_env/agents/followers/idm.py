"""The "idm" follower: Intelligent Driver Model car following in its own lane.

Not in the paper: the traffic model of highway-env and most interaction benchmarks, here as a
follower that does not play the game. It ignores the host's announcements (``HostCommand`` left /
right); it reacts to the host only through the gap, once the host's centre is in its lane and the
host is the nearest vehicle ahead of it. Leader: the nearest vehicle of its lane (by the lane of
each centre; lane 1 is the leftmost) with X greater than its own, however far; none gives the
free-road IDM. Desired speed: the vehicle's cruise speed [m/s]. The acceleration
(:func:`planners.idm.follow_leader`, bumper-to-bumper gaps from the vehicles' lengths) is clipped
to the follower grid's bounds [follower_accel_min, follower_accel_max] of :class:`GameConfig`
[m/s^2], the follower's action space, and capped by the longitudinal safety rule of the
built-in drivers (:mod:`planners.safety`, ``GameConfig.safety``). A non-reactive vehicle keeps its
speed (0).
"""

from __future__ import annotations

import numpy as np

from planners.idm import IDMParams, LaneCar, follow_leader
from planners.params import GameConfig

from stackelberg_env.sim.commands import HostCommand
from stackelberg_env.agents.followers.style import capped
from stackelberg_env.sim.perception import own_leaders
from stackelberg_env.sim.world import World

__all__ = ["IDMFollowerPolicy", "leader_in_lane", "lane_car"]


def lane_car(world: World, j: int | None, desired_speed: float | None = None) -> LaneCar | None:
    """Vehicle ``j`` as IDM/MOBIL see it (None stays None): centre X [m], speed [m/s], desired speed
    (default its cruise speed, floored at 0.1 m/s since IDM divides by it) [m/s], length [m]."""
    if j is None:
        return None
    v0 = float(world.cruise_speed[j]) if desired_speed is None else float(desired_speed)
    return LaneCar(float(world.x[j]), max(float(world.v[j]), 0.0), max(v0, 0.1), float(world.length[j]))


def leader_in_lane(world: World, index: int) -> int | None:
    """Index of the nearest vehicle ahead of ``index`` (larger X) in the same lane, lowest index on
    ties; a vehicle straddling two lanes is in both (:func:`~stackelberg_env.sim.perception.own_leaders`)."""
    found = int(own_leaders(world, np.array([index]), np.array([False]))[0])
    return None if found < 0 else found


class IDMFollowerPolicy:
    """IDM car follower (see the module docstring).

    game : bounds of the follower's accelerations (GameConfig)
    params : IDM parameters (default: Treiber et al. 2000 highway values)
    """

    def __init__(self, game: GameConfig | None = None, params: IDMParams | None = None) -> None:
        if params is not None and not isinstance(params, IDMParams):
            raise ValueError(f"idm follower: params must be a planners.idm.IDMParams, got {params!r}")
        self.game = game or GameConfig()
        self.params = params or IDMParams()

    def act(self, world: World, index: int, command: HostCommand) -> float:
        """IDM acceleration [m/s^2] of vehicle ``index``; ``command`` is not used (no announcements)."""
        if not world.reactive[index]:
            return 0.0
        a = follow_leader(lane_car(world, index), lane_car(world, leader_in_lane(world, index)), self.params)
        return capped(float(min(max(a, self.game.follower_accel_min), self.game.follower_accel_max)), world, index, self.game)
