"""Observations: what every agent sees. The ``observation=`` keyword of the environments.

One module per observation type, a registry of the types and a factory (the model of
highway-env's ``observation_factory``):

=================  ===========================================================================
``observation=``   layout
=================  ===========================================================================
"kinematics"       default: the 38 floats of :mod:`stackelberg_env.observations.default`
{"type":           own state, N neighbour rows x chosen features (lane slots or the N nearest
"kinematics",      vehicles), relative or absolute, raw or normalized, the host's commitment
...}               and the host's features (:mod:`stackelberg_env.observations.kinematics`)
"occupancy_grid"   own state, the host's commitment and relative state, and a lanes x cells
or {"type":        grid around the agent with channels such as presence, speed and style
"occupancy_grid",  (:mod:`stackelberg_env.observations.occupancy`)
...}
a spec object      :class:`KinematicsObservation` or :class:`OccupancyGridObservation`
an observer        any object with ``build``, ``space_low``, ``space_high`` and ``slices``
                   (with a ``"commitment"`` block): used as it is; ``build_all`` is optional
                   (:func:`observe_all` stacks ``build`` rows without it)
=================  ===========================================================================

Modules: :mod:`~stackelberg_env.observations.base` (the :class:`Observer` base class and the blocks
every layout shares), :mod:`~stackelberg_env.observations.default` (the default 38-float vector),
:mod:`~stackelberg_env.observations.kinematics`, :mod:`~stackelberg_env.observations.occupancy`
(one module per type) and :mod:`~stackelberg_env.observations.checks` (what the env checks of a
custom observer). To add a type: a module with a frozen spec dataclass (validated in
``__post_init__``) and an :class:`Observer` subclass taking the spec, and one entry in
:data:`OBSERVATION_TYPES`.

A custom observer's output is checked by the environment at every observation (and once at
``reset``) with :class:`OutputCheck`: a float32 array of its Box's shape, finite, inside
[space_low, space_high]; anything else is a ValueError naming the observer and what was wrong.

Whatever the type, every observation holds the host's commitment (``observer.slices
["commitment"]``: wants left, wants right, a_x [m/s^2], a_y [m/s^2], engaged), the same cycle's
decision for a follower: that is what makes the game a Stackelberg game.

This package reads the world through :mod:`stackelberg_env.sim`; nothing in ``sim`` imports it.
"""

from __future__ import annotations

from dataclasses import fields
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np

from stackelberg_env.observations.base import Observer
from stackelberg_env.observations.checks import OutputCheck, check_custom_observer, is_observer
from stackelberg_env.observations.default import OBS_HIGH, OBS_LOW, OBS_SIZE, Obs, build_observation, build_observations
from stackelberg_env.observations.kinematics import KinematicsObservation, KinematicsObserver
from stackelberg_env.observations.occupancy import OccupancyGridObservation, OccupancyGridObserver

__all__ = [
    "OBSERVATION_TYPES", "make_observer", "observation_spec", "observe_all", "is_builtin", "OutputCheck",
    "KinematicsObservation", "KinematicsObserver", "OccupancyGridObservation", "OccupancyGridObserver", "Observer",
    "Obs", "OBS_SIZE", "OBS_LOW", "OBS_HIGH", "build_observation", "build_observations",
]

# type name -> (spec class, observer class); the spec class's defaults are the type's defaults
OBSERVATION_TYPES: Mapping[str, tuple[type, type]] = MappingProxyType(
    {"kinematics": (KinematicsObservation, KinematicsObserver), "occupancy_grid": (OccupancyGridObservation, OccupancyGridObserver)}
)
_BUILTIN_OBSERVERS = tuple(observer for _, observer in OBSERVATION_TYPES.values())
_SPEC_CLASSES = tuple(spec for spec, _ in OBSERVATION_TYPES.values())


def observation_spec(spec: Any) -> Any:
    """The validated spec object of ``spec`` (None, a type name, a dict with "type", or a spec object)."""
    if spec is None:
        return KinematicsObservation()
    if isinstance(spec, _SPEC_CLASSES):
        return spec
    if isinstance(spec, str):
        if spec not in OBSERVATION_TYPES:
            raise ValueError(f"observation must be one of {list(OBSERVATION_TYPES)} (or a dict with 'type'), got {spec!r}")
        return OBSERVATION_TYPES[spec][0]()
    if isinstance(spec, Mapping):
        return _spec_from_mapping(spec)
    raise ValueError(
        f"observation must be {list(OBSERVATION_TYPES)}, a dict with 'type', a spec object or an observer, got {type(spec).__name__}"
    )


def _spec_from_mapping(spec: Mapping) -> Any:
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


def is_builtin(observer: Any) -> bool:
    """True for the observers of :data:`OBSERVATION_TYPES` (exactly those classes, not subclasses):
    their output is exact by construction (tested), so the env does not check it at every call."""
    return type(observer) in _BUILTIN_OBSERVERS


def make_observer(spec: Any = "kinematics") -> Any:
    """The observer of ``spec`` (see the module table); an observer object is checked and returned."""
    if is_observer(spec):
        return check_custom_observer(spec)
    resolved = observation_spec(spec)
    observer_cls = next(observer for spec_cls, observer in OBSERVATION_TYPES.values() if isinstance(resolved, spec_cls))
    return observer_cls(resolved)


def observe_all(observer: Any, world: Any, intention: tuple[int, ...], a_x: float, a_y: float, game: Any) -> np.ndarray:
    """Every vehicle's observation, (world.n, size) float32, row i ``observer.build(world, i, ...)``.

    The observer's own ``build_all`` when it has one (every :class:`~stackelberg_env.observations.base.Observer`
    does); else, for an observer object that only has ``build``, the stack of its rows.
    """
    build_all = getattr(observer, "build_all", None)
    if callable(build_all):
        return build_all(world, intention, a_x, a_y, game)
    rows = [np.asarray(observer.build(world, i, intention, a_x, a_y, game)) for i in range(world.n)]
    return np.stack(rows) if rows else np.zeros((0, np.asarray(observer.space_low).size), dtype=np.float32)
