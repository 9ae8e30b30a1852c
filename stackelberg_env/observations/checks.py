"""What the environment checks of a custom observer: its shape and bounds when it is plugged in
(:func:`check_custom_observer`), and every observation it returns (:class:`OutputCheck`).

The built-in layouts (:func:`is_builtin`) are exact by construction (tested), so the env does not
check their output at every call.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["OutputCheck", "is_observer", "check_custom_observer"]

_FLOAT32 = np.dtype(np.float32)


class OutputCheck:
    """Checks what a custom observer returns: a float32 numpy array of its Box's shape, finite,
    inside [space_low, space_high]; else a ValueError naming the observer and what was wrong.

    Made once per observer (its bounds as float32, the Box's dtype); a call costs a few
    microseconds, so the env applies it to custom observers only (see :func:`is_builtin`).
    """

    def __init__(self, observer: Any) -> None:
        self.observer = observer
        self.low = np.asarray(observer.space_low, dtype=np.float32)
        self.high = np.asarray(observer.space_high, dtype=np.float32)
        self.name = type(observer).__name__
        self._finite_box = bool(np.isfinite(self.low).all() and np.isfinite(self.high).all())

    def __call__(self, obs: Any, what: str, rows: int | None = None) -> Any:
        """``obs`` unchanged if it is valid: one observation, or ``rows`` of them (an (n, size)
        batch of ``observe_all``); ``what`` says whose observation it is, for the message."""
        problem = self._problem(obs, rows)
        if problem:
            raise ValueError(f"observation: the custom observer {self.name} returned {problem} for {what}")
        return obs

    def _problem(self, obs: Any, rows: int | None) -> str:
        if not isinstance(obs, np.ndarray):
            return f"a {type(obs).__name__}, not a numpy array"
        shape = self.low.shape if rows is None else (rows,) + self.low.shape
        if obs.shape != shape:
            return f"shape {obs.shape}, not {shape} (its space_low/space_high)"
        if obs.dtype is not _FLOAT32 and obs.dtype != _FLOAT32:
            return f"dtype {obs.dtype}, not float32 (the Box's dtype)"
        inside = bool(np.logical_and(obs >= self.low, obs <= self.high).all())
        if inside and (self._finite_box or np.isfinite(obs).all()):
            return ""  # NaN fails both comparisons, so inside a finite Box is finite too
        bad = ~np.isfinite(obs)
        if bad.any():
            return f"non-finite values at {np.argwhere(bad)[:5].tolist()}"
        at = tuple(np.argwhere((obs < self.low) | (obs > self.high))[0])
        k = at[-1]
        return f"{float(obs[at])!r} at {list(map(int, at))}, outside its Box [{float(self.low[k])!r}, {float(self.high[k])!r}]"


def is_observer(obj: Any) -> bool:
    """True for an object with ``build`` (callable), ``space_low``, ``space_high`` and ``slices``."""
    return all(hasattr(obj, name) for name in ("build", "space_low", "space_high", "slices")) and callable(obj.build)


def check_custom_observer(observer: Any) -> Any:
    """``observer`` unchanged when its bounds are 1-D arrays of one shape with low <= high and it
    exposes the host's commitment as ``slices["commitment"]``; else a ValueError saying which."""
    low, high = np.asarray(observer.space_low), np.asarray(observer.space_high)
    if low.shape != high.shape or low.ndim != 1 or not np.all(low <= high):
        raise ValueError("observation: a custom observer's space_low and space_high must be 1-D arrays of one shape with low <= high")
    if "commitment" not in observer.slices:
        raise ValueError("observation: a custom observer must expose the host's commitment as slices['commitment']")
    return observer
