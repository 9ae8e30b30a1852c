"""Validation of one agent's action against its space (the env's action contract).

An action is refused, with a ValueError naming the agent, when it has the wrong shape, is not a
real number (bools, complex numbers, strings and objects are refused rather than silently
converted), is not finite, or lies outside the space (unless clipping is asked for).
"""

from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np
from gymnasium import spaces

__all__ = ["check_action", "box_bounds", "encode_follower_action", "decode_follower_action", "encode_host_action"]

_TOLERANCE = 1e-6


def _check_discrete(space: spaces.Discrete, action: Any, label: str) -> int:
    arr = np.asarray(action) if isinstance(action, (np.ndarray, list, tuple)) else None
    ok_scalar = isinstance(action, (int, np.integer)) and not isinstance(action, (bool, np.bool_))
    ok_array = arr is not None and arr.shape in ((), (1,)) and arr.dtype.kind in "iu"
    if not (ok_scalar or ok_array):
        raise ValueError(f"action of {label} must be an integer in [0, {space.n - 1}], got {action!r}")
    a = int(np.asarray(action).reshape(()))
    if not 0 <= a < space.n:
        raise ValueError(f"action of {label} must be an integer in [0, {space.n - 1}], got {a}")
    return a


def check_action(space: spaces.Space, action: Any, label: "str | Callable[[], str]", clip: bool, bounds: "tuple[np.ndarray, np.ndarray] | None" = None) -> tuple[Any, bool]:
    """(validated action, whether it was clipped). Discrete spaces give an int, boxes a float64 array.

    label : the agent's name for error messages, or a callable giving it (only called on an error)
    bounds : the box's (low, high) in float64, if the caller keeps them (saves two conversions per call)
    """
    if isinstance(space, spaces.Discrete):
        return _check_discrete(space, action, _name(label)), False
    try:
        raw = np.asarray(action)
    except (TypeError, ValueError):
        raise ValueError(f"action of {_name(label)} must be an array of shape {space.shape}, got {action!r}") from None
    if raw.dtype.kind not in "iuf":
        raise ValueError(f"action of {_name(label)} must be real numbers (int or float) of shape {space.shape}, got dtype {raw.dtype} in {action!r}")
    arr = raw.astype(np.float64)
    if arr.shape != space.shape:
        raise ValueError(f"action of {_name(label)} must have shape {space.shape}, got {arr.shape}")
    lo, hi = bounds if bounds is not None else box_bounds(space)
    if arr.ndim == 1 and arr.size <= 8:
        # the common case, in plain floats: every entry finite and strictly inside (low, high) (NaN
        # fails the comparison; an entry on a bound takes the clip below, which returns the bound as
        # numpy's max/min do); the clipped action is then the action itself
        for a, l, h in zip(arr.tolist(), lo.tolist(), hi.tolist()):
            if not (l < a < h and -math.inf < a < math.inf):
                break
        else:
            return arr, False
    if not np.isfinite(arr).all():
        raise ValueError(f"action of {_name(label)} must be finite, got {arr.tolist()}")
    clipped = np.minimum(np.maximum(arr, lo), hi)  # np.clip without its wrapper
    if (arr < lo - _TOLERANCE).any() or (arr > hi + _TOLERANCE).any():
        if not clip:
            raise ValueError(f"action of {_name(label)} must lie in [{lo.tolist()}, {hi.tolist()}], got {arr.tolist()} (pass clip_actions=True to clip)")
        return clipped, True
    return clipped, False


def _name(label: "str | Callable[[], str]") -> str:
    return label if isinstance(label, str) else label()


def box_bounds(space: spaces.Box) -> tuple[np.ndarray, np.ndarray]:
    """The box's (low, high) in float64."""
    return space.low.astype(np.float64), space.high.astype(np.float64)


def encode_follower_action(space: spaces.Space, grid: np.ndarray, a_x: float, lane: int = 0) -> Any:
    """The action of a follower's ``space`` that applies ``a_x`` [m/s^2] and, in a layout with one
    (:func:`~stackelberg_env.envs.spaces.follower_action_space`), the lane command ``lane`` (-1 / 0 / +1):
    the nearest index of ``grid`` for a Discrete space, else ``[a_x]`` (``[a_x, lane]``) clipped to the box."""
    if isinstance(space, spaces.Discrete):
        k = int(np.argmin(np.abs(grid - a_x)))
        return k * 3 + int(lane) + 1 if space.n == 3 * grid.size else k
    lo, hi = float(space.low[0]), float(space.high[0])
    if space.shape == (2,):
        return np.array([min(max(a_x, lo), hi), float(lane)], dtype=np.float32)
    return np.array([min(max(a_x, lo), hi)], dtype=np.float32)


def decode_follower_action(value: Any, grid: np.ndarray, kind: str) -> tuple[float, int | None]:
    """(a_x [m/s^2], lane command -1 / 0 / +1, or None in a layout without one) of a checked action."""
    if kind == "discrete":
        return float(grid[value]), None
    if kind == "discrete_lane":
        return float(grid[value // 3]), value % 3 - 1
    if kind == "continuous_lane":
        lane = float(value[1])
        return float(value[0]), (-1 if lane < -0.5 else (1 if lane > 0.5 else 0))
    return float(value[0]), None


def encode_host_action(space: spaces.Box, command: Any) -> np.ndarray:
    """[a_x, a_y, left, right] of a HostCommand, clipped to the host's box."""
    a = np.array([command.a_x, command.a_y, float(command.left), float(command.right)], dtype=np.float32)
    return np.clip(a, space.low, space.high)
