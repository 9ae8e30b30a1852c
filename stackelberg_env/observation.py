"""Observation vector of every agent (one layout for host and followers).

=====  ==========================================  =============  ===========
index  quantity                                    unit           bounds
=====  ==========================================  =============  ===========
0      own longitudinal speed v_x                  m/s            [0, 60]
1      own heading phi                             rad            [-pi, pi]
2      own lateral offset from own lane's centre   m              [-5, 5]
3      own lane delta (1 = leftmost)               -              [1, 5]
4      number of lanes                             -              [1, 5]
5      is the host (1) or a follower (0)           -              [0, 1]
6-29   six neighbour slots x [present, dX, dY, dv]: own lane ahead, own lane
       behind, left lane ahead, left lane behind, right lane ahead, right lane
       behind. dX, dY, dv are the neighbour's minus own [m, m, m/s]; an empty
       slot is all zeros. present in [0, 1], dX in [-200, 200], dY in [-20, 20],
       dv in [-60, 60]
30     host announces it wants the lane to its left (1) or not (0)  [0, 1]
31     host announces it wants the lane to its right (1) or not (0) [0, 1]
32     host's committed longitudinal acceleration  m/s^2          [-10, 10]
33     host's committed lateral acceleration       m/s^2          [-10, 10]
34     1 if the host announces a change into this agent's lane and this
       agent is the host's follower there (the game's obstacle vehicle)  [0, 1]
35-37  host relative to this agent: dX, dY, dv (zeros for the host)  as slots
=====  ==========================================  =============  ===========

Values are clipped to the bounds, so observations always lie in the space.
For followers, 30-34 are the decision the host committed in the *same*
cycle; for the host they are its own previous command.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from planners.params import GameConfig

from .perception import follower_engaged, nearest_ahead, nearest_behind
from .world import World

__all__ = ["OBS_SIZE", "observation_space", "build_observation", "OBS_LOW", "OBS_HIGH"]

_SLOT = [(1.0, 200.0, 20.0, 60.0)]
OBS_HIGH = np.array(
    [60.0, np.pi, 5.0, 5.0, 5.0, 1.0] + [v for _ in range(6) for v in _SLOT[0]] + [1.0, 1.0, 10.0, 10.0, 1.0, 200.0, 20.0, 60.0],
    dtype=np.float32,
)
OBS_LOW = np.array(
    [0.0, -np.pi, -5.0, 1.0, 1.0, 0.0] + [v for _ in range(6) for v in (0.0, -200.0, -20.0, -60.0)] + [0.0, 0.0, -10.0, -10.0, 0.0, -200.0, -20.0, -60.0],
    dtype=np.float32,
)
OBS_SIZE = OBS_HIGH.size


def observation_space() -> spaces.Box:
    return spaces.Box(OBS_LOW, OBS_HIGH, dtype=np.float32)


def build_observation(world: World, index: int, intention: tuple[int, ...], a_x: float, a_y: float, game: GameConfig) -> np.ndarray:
    """The observation of vehicle ``index`` given the host's committed (intention, a_x, a_y).

    Pure function of its inputs: the leader can build the observation a
    follower *would* see under a counterfactual decision.
    """
    lanes = world.lanes()
    lane = int(lanes[index])
    obs = np.zeros(OBS_SIZE, dtype=np.float64)
    obs[0] = world.v[index]
    obs[1] = world.phi[index]
    obs[2] = world.y[index] - float(world.road.lane_center(lane))
    obs[3] = lane
    obs[4] = world.road.n_lanes
    obs[5] = 1.0 if index == 0 else 0.0
    x = float(world.x[index])
    k = 6
    for offset in (0, -1, 1):
        target = lane + offset
        for finder in (nearest_ahead, nearest_behind):
            j = finder(world, target, x, exclude=(index,)) if 1 <= target <= world.road.n_lanes else None
            if j is not None:
                obs[k : k + 4] = (1.0, world.x[j] - x, world.y[j] - world.y[index], world.v[j] - world.v[index])
            k += 4
    obs[30] = 1.0 if -1 in intention else 0.0
    obs[31] = 1.0 if 1 in intention else 0.0
    obs[32] = a_x
    obs[33] = a_y
    obs[34] = 1.0 if follower_engaged(world, index, intention, game) else 0.0
    if index != 0:
        obs[35:38] = (world.x[0] - x, world.y[0] - world.y[index], world.v[0] - world.v[index])
    return np.clip(obs, OBS_LOW, OBS_HIGH).astype(np.float32)
