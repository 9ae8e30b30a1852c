"""The default observation: the 38 floats every agent (host and followers) sees under
``observation="kinematics"`` (the default spec of :mod:`stackelberg_env.observations.kinematics`).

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

import math

from enum import IntEnum

import numpy as np

from planners.params import GameConfig

from stackelberg_env.sim.perception import engaged_followers, follower_engaged, lane_neighbours
from stackelberg_env.sim.world import World

__all__ = ["OBS_SIZE", "Obs", "NEIGHBOUR_SLOTS", "neighbour_slot", "build_observation", "build_observations", "OBS_LOW", "OBS_HIGH"]


class Obs(IntEnum):
    """Named indices of the observation vector (see the table above)."""

    SPEED = 0
    HEADING = 1
    LATERAL_OFFSET = 2
    LANE = 3
    N_LANES = 4
    IS_HOST = 5
    NEIGHBOURS = 6  # six slots of [present, dX, dY, dv], in NEIGHBOUR_SLOTS order
    HOST_LEFT = 30
    HOST_RIGHT = 31
    HOST_A_X = 32
    HOST_A_Y = 33
    ENGAGED = 34
    HOST_DX = 35
    HOST_DY = 36
    HOST_DV = 37


# (lane offset, "ahead" | "behind") of each neighbour slot; offset -1 is the lane to the left
NEIGHBOUR_SLOTS = ((0, "ahead"), (0, "behind"), (-1, "ahead"), (-1, "behind"), (1, "ahead"), (1, "behind"))
_SLOT_HIGH = (1.0, 200.0, 20.0, 60.0)
_SLOT_LOW = (0.0, -200.0, -20.0, -60.0)


def neighbour_slot(k: int) -> slice:
    """The four entries [present, dX, dY, dv] of neighbour slot ``k`` (0..5, NEIGHBOUR_SLOTS order)."""
    start = Obs.NEIGHBOURS + 4 * k
    return slice(start, start + 4)


OBS_HIGH = np.array([60.0, np.pi, 5.0, 5.0, 5.0, 1.0] + list(_SLOT_HIGH) * 6 + [1.0, 1.0, 10.0, 10.0, 1.0, 200.0, 20.0, 60.0], dtype=np.float32)
OBS_LOW = np.array([0.0, -np.pi, -5.0, 1.0, 1.0, 0.0] + list(_SLOT_LOW) * 6 + [0.0, 0.0, -10.0, -10.0, 0.0, -200.0, -20.0, -60.0], dtype=np.float32)
OBS_SIZE = OBS_HIGH.size
# the bounds as float64 (the float32 values exactly): the clip then needs no cast
_LOW64, _HIGH64 = OBS_LOW.astype(np.float64), OBS_HIGH.astype(np.float64)


def build_observation(world: World, index: int, intention: tuple[int, ...], a_x: float, a_y: float, game: GameConfig) -> np.ndarray:
    """The observation of vehicle ``index`` given the host's committed (intention, a_x, a_y).

    Pure function of its inputs: the leader can build the observation a
    follower *would* see under a counterfactual decision.
    """
    xs, vs, lanes = world.as_lists()
    ys, phis, centres = world.lateral_lists()
    n_lanes = world.road.n_lanes
    lane = lanes[index]
    x, y, v = xs[index], ys[index], vs[index]
    # rows in Obs order, as Python floats; clipped and cast once at the end
    obs = [v, phis[index], y - centres[lane - 1], float(lane), float(n_lanes), 1.0 if index == 0 else 0.0]
    for j in _slot_neighbours(xs, lanes, index, n_lanes, world.other_lanes() if world.changing else None):
        obs.extend(_EMPTY_SLOT if j is None else (1.0, xs[j] - x, ys[j] - y, vs[j] - v))
    obs.extend((1.0 if -1 in intention else 0.0, 1.0 if 1 in intention else 0.0, float(a_x), float(a_y)))
    obs.append(1.0 if follower_engaged(world, index, intention, game) else 0.0)
    obs.extend((0.0, 0.0, 0.0) if index == 0 else (xs[0] - x, ys[0] - y, vs[0] - v))
    return np.minimum(np.maximum(np.array(obs), _LOW64), _HIGH64).astype(np.float32)  # np.clip without its wrapper


_EMPTY_SLOT = (0.0, 0.0, 0.0, 0.0)


def _slot_neighbours(xs: list[float], lanes: list[int], index: int, n_lanes: int, others: "list[int] | None" = None) -> list["int | None"]:
    """The vehicle in each of NEIGHBOUR_SLOTS of vehicle ``index`` (None where empty), in one pass:
    slot by slot what :func:`~stackelberg_env.sim.perception.nearest_ahead` / ``nearest_behind`` of lane ``lane + offset`` at its
    X with ``exclude=(index,)`` give (ahead: dX > 0, behind or alongside: dX <= 0, nearest first,
    the lowest index on ties), and None for a lane off the road. ``others``: each vehicle's second
    lane while it straddles two (``World.other_lanes``), where it is a neighbour too."""
    if others is not None:
        return _slot_neighbours_straddling(xs, lanes, index, n_lanes, others)
    lane, x = lanes[index], xs[index]
    inf = math.inf
    best = [None] * 6  # slots in NEIGHBOUR_SLOTS order: (0, ahead), (0, behind), (-1, ...), (+1, ...)
    gap = [inf] * 6
    for j, lj in enumerate(lanes):
        offset = lj - lane
        if j == index or offset < -1 or offset > 1:
            continue
        k = 0 if offset == 0 else (2 if offset == -1 else 4)
        dx = xs[j] - x
        if dx > 0.0:
            if dx < gap[k]:
                best[k], gap[k] = j, dx
        else:
            back = x - xs[j]
            if back >= 0.0 and back < gap[k + 1]:
                best[k + 1], gap[k + 1] = j, back
    for k, offset in ((0, 0), (2, -1), (4, 1)):
        if not 1 <= lane + offset <= n_lanes:
            best[k] = best[k + 1] = None
    return best


def _slot_neighbours_straddling(xs: list[float], lanes: list[int], index: int, n_lanes: int, others: list[int]) -> list["int | None"]:
    """:func:`_slot_neighbours` with every vehicle also in its second lane ``others[j]``."""
    lane, x = lanes[index], xs[index]
    best, gap = [None] * 6, [math.inf] * 6
    for j in range(len(xs)):
        if j == index:
            continue
        for k in {_SLOT_OF_OFFSET.get(lanes[j] - lane), _SLOT_OF_OFFSET.get(others[j] - lane)} - {None}:
            dx = xs[j] - x
            if dx > 0.0:
                if dx < gap[k]:
                    best[k], gap[k] = j, dx
            elif -dx < gap[k + 1]:
                best[k + 1], gap[k + 1] = j, -dx
    for k, offset in ((0, 0), (2, -1), (4, 1)):
        if not 1 <= lane + offset <= n_lanes:
            best[k] = best[k + 1] = None
    return best


_SLOT_OF_OFFSET = {0: 0, -1: 2, 1: 4}


def build_observations(world: World, intention: tuple[int, ...], a_x: float, a_y: float, game: GameConfig) -> np.ndarray:
    """Every vehicle's observation at once, (world.n, OBS_SIZE) float32: row i is bit for bit
    ``build_observation(world, i, intention, a_x, a_y, game)``, from (n, n) arrays instead of n calls."""
    n = world.n
    lanes = world.lanes()
    own = np.zeros((n, Obs.NEIGHBOURS))
    own[:, : Obs.LANE] = np.array((world.v, world.phi, world.y - world.road.lane_center(lanes))).T
    own[:, Obs.LANE] = lanes
    own[:, Obs.N_LANES] = world.road.n_lanes
    own[:1, Obs.IS_HOST] = 1.0
    state = np.array((world.x, world.y, world.v)).T  # (n, 3): X, Y, v
    nearest = lane_neighbours(world, NEIGHBOUR_SLOTS)  # (n, 6), -1: empty slot
    found = nearest[:, :, None] >= 0
    relative = np.where(found, state[nearest] - state[:, None, :], 0.0)  # (n, 6, 3): dX, dY, dv
    slots = np.concatenate((found, relative), axis=2).reshape(n, 4 * len(NEIGHBOUR_SLOTS))  # [present, dX, dY, dv] x 6
    tail = np.zeros((n, OBS_SIZE - Obs.HOST_LEFT))  # rows 30-37
    tail[:, : Obs.ENGAGED - Obs.HOST_LEFT] = (1.0 if -1 in intention else 0.0, 1.0 if 1 in intention else 0.0, a_x, a_y)
    for j in engaged_followers(world, intention, game):  # never the host, as follower_engaged
        tail[j, Obs.ENGAGED - Obs.HOST_LEFT] = 1.0
    tail[1:, Obs.HOST_DX - Obs.HOST_LEFT :] = state[0] - state[1:]
    obs = np.concatenate((own, slots, tail), axis=1)
    return obs.clip(OBS_LOW, OBS_HIGH).astype(np.float32)
