"""Observation and action spaces of the AEC environment, built from the planner's bounds."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from planners.mpc import MPCConfig
from planners.params import GameConfig

from stackelberg_env.observations.default import OBS_HIGH, OBS_LOW

__all__ = ["observation_box", "host_action_box", "follower_action_space", "FOLLOWER_ACTION_KINDS", "LANE_ACTION_KINDS", "LANE_CHOICES"]

FOLLOWER_ACTION_KINDS = ("continuous", "discrete", "discrete_lane", "continuous_lane")
# layouts with a lane command (-1 left, 0 keep, +1 right) next to the acceleration
LANE_ACTION_KINDS = ("discrete_lane", "continuous_lane")
LANE_CHOICES = (-1, 0, 1)  # the lane commands of "discrete_lane", in index order


def observation_box(observer: Any = None) -> spaces.Box:
    """The Box of an observer's vector (:mod:`stackelberg_env.observations`): its exact
    ``space_low`` / ``space_high``; without one, the default 38 floats of
    :mod:`stackelberg_env.observations.default`."""
    if observer is None:
        return spaces.Box(OBS_LOW, OBS_HIGH, dtype=np.float32)
    return spaces.Box(np.asarray(observer.space_low, dtype=np.float32), np.asarray(observer.space_high, dtype=np.float32), dtype=np.float32)


def host_action_box(game: GameConfig, mpc: MPCConfig) -> spaces.Box:
    """[a_x, a_y, left, right]: a_x within the game's host grid, |a_y| <= a_y_max, announcements in [0, 1]."""
    return spaces.Box(
        low=np.array([game.host_accel_min, -mpc.a_y_max, 0.0, 0.0], dtype=np.float32),
        high=np.array([game.host_accel_max, mpc.a_y_max, 1.0, 1.0], dtype=np.float32),
        dtype=np.float32,
    )


def follower_action_space(game: GameConfig, kind: str) -> spaces.Space:
    """A follower's action space of layout ``kind``:

    ===============  =====================  ==============================================
    kind             space                  meaning
    ===============  =====================  ==============================================
    continuous       Box(1,)                [a_x], a_x in [follower_accel_min, follower_accel_max]
    discrete         Discrete(n)            index k into the follower grid Phi^2 (n points)
    discrete_lane    Discrete(3 n)          k * 3 + c: grid point k, lane command c (0 left,
                                            1 keep, 2 right; LANE_CHOICES)
    continuous_lane  Box(2,)                [a_x, lane]: lane in [-1, 1], below -0.5 left,
                                            above 0.5 right, else keep
    ===============  =====================  ==============================================
    """
    if kind not in FOLLOWER_ACTION_KINDS:
        raise ValueError(f"follower_actions must be one of {list(FOLLOWER_ACTION_KINDS)}, got {kind!r}")
    n = game.follower_grid().size
    if kind == "discrete":
        return spaces.Discrete(n)
    if kind == "discrete_lane":
        return spaces.Discrete(n * len(LANE_CHOICES))
    lo, hi = [game.follower_accel_min], [game.follower_accel_max]
    if kind == "continuous_lane":
        lo, hi = lo + [-1.0], hi + [1.0]
    return spaces.Box(low=np.array(lo, dtype=np.float32), high=np.array(hi, dtype=np.float32), dtype=np.float32)
