"""Observation and action spaces of the AEC environment, built from the planner's bounds."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from planners.mpc import MPCConfig
from planners.params import GameConfig

from stackelberg_env.observations.default import OBS_HIGH, OBS_LOW

__all__ = ["observation_box", "host_action_box", "follower_action_space", "FOLLOWER_ACTION_KINDS"]

FOLLOWER_ACTION_KINDS = ("continuous", "discrete")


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
    """Box(1,) of a_x in [follower_accel_min, follower_accel_max], or Discrete over the grid Phi^2."""
    if kind not in FOLLOWER_ACTION_KINDS:
        raise ValueError(f"follower_actions must be 'continuous' or 'discrete', got {kind!r}")
    if kind == "discrete":
        return spaces.Discrete(game.follower_grid().size)
    return spaces.Box(
        low=np.array([game.follower_accel_min], dtype=np.float32),
        high=np.array([game.follower_accel_max], dtype=np.float32),
        dtype=np.float32,
    )
