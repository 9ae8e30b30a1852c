"""Observations researchers can choose: the ``observation=`` keyword of the environments.

=================  ===========================================================================
``observation=``   layout
=================  ===========================================================================
"kinematics"       default: the 38 floats of :mod:`stackelberg_env.sim.observation`
{"type":           own state, N neighbour rows x chosen features (lane slots or the N nearest
"kinematics",      vehicles), relative or absolute, raw or normalized, the host's commitment
...}               and the host's features (:mod:`stackelberg_env.sim.kinematics`)
"occupancy_grid"   own state, the host's commitment and relative state, and a lanes x cells
or {"type":        grid around the agent with channels such as presence, speed and style
"occupancy_grid",  (:mod:`stackelberg_env.sim.occupancy`)
...}
a spec object      :class:`KinematicsObservation` or :class:`OccupancyGridObservation`
an observer        any object with ``build``, ``space_low``, ``space_high`` and ``slices``
                   (with a ``"commitment"`` block): used as it is; ``build_all`` is optional
                   (:func:`observe_all` stacks ``build`` rows without it)
=================  ===========================================================================

A custom observer's output is checked by the environment at every observation (and once at
``reset``) with :class:`OutputCheck`: a float32 array of its Box's shape, finite, inside
[space_low, space_high]; anything else is a ValueError naming the observer and what was wrong.

Whatever the type, every observation holds the host's commitment (``observer.slices
["commitment"]``: wants left, wants right, a_x [m/s^2], a_y [m/s^2], engaged), the same cycle's
decision for a follower: that is what makes the game a Stackelberg game.
"""

from __future__ import annotations

from dataclasses import fields
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np

from stackelberg_env.sim.kinematics import KinematicsObservation, KinematicsObserver
from stackelberg_env.sim.occupancy import OccupancyGridObservation, OccupancyGridObserver

__all__ = [
    "OBSERVATION_TYPES", "make_observer", "observation_spec", "observe_all", "is_builtin", "OutputCheck",
    "KinematicsObservation", "OccupancyGridObservation",
]

# type name -> (spec class, observer class)
OBSERVATION_TYPES: Mapping[str, tuple[type, type]] = MappingProxyType(
    {"kinematics": (KinematicsObservation, KinematicsObserver), "occupancy_grid": (OccupancyGridObservation, OccupancyGridObserver)}
)
_FLOAT32 = np.dtype(np.float32)
_BUILTIN_OBSERVERS = tuple(observer for _, observer in OBSERVATION_TYPES.values())


def observation_spec(spec: Any) -> "KinematicsObservation | OccupancyGridObservation":
    """The validated spec object of ``spec`` (a type name, a dict with "type", or a spec object)."""
    if spec is None:
        return KinematicsObservation()
    if isinstance(spec, (KinematicsObservation, OccupancyGridObservation)):
        return spec
    if isinstance(spec, str):
        if spec not in OBSERVATION_TYPES:
            raise ValueError(f"observation must be one of {list(OBSERVATION_TYPES)} (or a dict with 'type'), got {spec!r}")
        return OBSERVATION_TYPES[spec][0]()
    if isinstance(spec, Mapping):
        options = dict(spec)
        kind = options.pop("type", None)
        if kind not in OBSERVATION_TYPES:
            raise ValueError(f"observation['type'] must be one of {list(OBSERVATION_TYPES)}, got {kind!r}")
        cls = OBSERVATION_TYPES[kind][0]
        allowed = [f.name for f in fields(cls)]
        unknown = sorted(k for k in options if k not in allowed)
        if unknown:
            raise ValueError(f"observation ({kind}) does not take {unknown}; its options are {allowed}")
        return cls(**options)
    raise ValueError(
        f"observation must be {list(OBSERVATION_TYPES)}, a dict with 'type', a spec object or an observer, got {type(spec).__name__}"
    )


def is_builtin(observer: Any) -> bool:
    """True for the observers of :data:`OBSERVATION_TYPES` (exactly those classes, not subclasses):
    their output is exact by construction (tested), so the env does not check it at every call."""
    return type(observer) in _BUILTIN_OBSERVERS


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


def _is_observer(obj: Any) -> bool:
    return all(hasattr(obj, name) for name in ("build", "space_low", "space_high", "slices")) and callable(obj.build)


def make_observer(spec: Any = "kinematics") -> Any:
    """The observer of ``spec`` (see the module table); an observer object is checked and returned."""
    if _is_observer(spec):
        low, high = np.asarray(spec.space_low), np.asarray(spec.space_high)
        if low.shape != high.shape or low.ndim != 1 or not np.all(low <= high):
            raise ValueError("observation: a custom observer's space_low and space_high must be 1-D arrays of one shape with low <= high")
        if "commitment" not in spec.slices:
            raise ValueError("observation: a custom observer must expose the host's commitment as slices['commitment']")
        return spec
    resolved = observation_spec(spec)
    observer_cls = OBSERVATION_TYPES["kinematics" if isinstance(resolved, KinematicsObservation) else "occupancy_grid"][1]
    return observer_cls(resolved)


def observe_all(observer: Any, world: Any, intention: tuple[int, ...], a_x: float, a_y: float, game: Any) -> np.ndarray:
    """Every vehicle's observation, (world.n, size) float32, row i ``observer.build(world, i, ...)``.

    The observer's own ``build_all`` when it has one (every :class:`~stackelberg_env.sim.observers.Observer`
    does); else, for an observer object that only has ``build``, the stack of its rows.
    """
    build_all = getattr(observer, "build_all", None)
    if callable(build_all):
        return build_all(world, intention, a_x, a_y, game)
    rows = [np.asarray(observer.build(world, i, intention, a_x, a_y, game)) for i in range(world.n)]
    return np.stack(rows) if rows else np.zeros((0, np.asarray(observer.space_low).size), dtype=np.float32)
