"""Loading user host and follower models from the command line: ``--host-model module:factory``,
``--follower-model ./file.py:factory``.

The factory is what the model registries take (:mod:`stackelberg_env.agents.host`,
:mod:`stackelberg_env.agents.followers`):

- host: ``factory(game, mpc, response_model=None, **options) -> HostPolicy``, an object with
  ``reset()``, ``act(world) -> HostStep`` and ``after_cycle(world, command, applied)``
  (:class:`stackelberg_env.agents.protocols.HostPolicy`); ``game`` is the run's
  :class:`planners.params.GameConfig`, ``mpc`` its :class:`planners.mpc.MPCConfig`, and
  ``response_model`` the host's model of plugged-in followers (None without ``--follower``).
- follower: ``factory(game) -> FollowerPolicy``, an object with ``act(world, index, command) ->
  float`` (the acceleration [m/s^2] of vehicle ``index``;
  :class:`stackelberg_env.agents.protocols.FollowerPolicy`). A class with these signatures works
  as its own factory.

The factory is registered under the spec itself (``register_host_model("mymod:make", factory)``),
so the run file's ``host_model`` / ``follower_model`` name it. It is called once here, with the
default configurations, and its result is checked, so a factory that fails or returns something
else is a ValueError before any run.

Security: this runs user code with the user's rights: ``module:factory`` imports the module
(sys.path first, then the current folder) and ``./file.py:factory`` executes the file
(:func:`stackelberg_env.integrations.sb3.load_attribute`, the loader of ``--follower``).
"""

from __future__ import annotations

from typing import Any

from stackelberg_env.integrations.sb3 import load_attribute

__all__ = ["is_model_spec", "load_host_model", "load_follower_model"]


def is_model_spec(name: Any) -> bool:
    """True for ``module:factory`` or ``./file.py:factory`` (a built-in model name has no ':')."""
    return isinstance(name, str) and ":" in name


def _call(factory: Any, spec: str, option: str, *args: Any) -> Any:
    if not callable(factory):
        raise ValueError(f"{option} {spec}: {type(factory).__name__} is not callable; give a factory function or class")
    try:
        return factory(*args)
    except Exception as exc:
        text = str(exc).strip().splitlines()
        raise ValueError(f"{option} {spec}: the factory failed: {type(exc).__name__}: {text[0] if text else '(no message)'}") from None


def _load(spec: str, option: str, what: str) -> Any:
    try:
        return load_attribute(spec, what, example="mymodel:make or ./mymodel.py:make")
    except ValueError as exc:
        raise ValueError(f"{option} {spec}: {exc}") from None


def load_host_model(spec: str) -> str:
    """Load the host factory ``spec``, check what it builds, register it under ``spec``; returns ``spec``."""
    from planners.mpc import MPCConfig
    from planners.params import GameConfig

    from stackelberg_env.agents.host import register_host_model
    from stackelberg_env.agents.protocols import HostPolicy

    factory = _load(spec, "--host-model", "host model factory")
    built = _call(factory, spec, "--host-model", GameConfig(), MPCConfig())
    if not isinstance(built, HostPolicy):
        raise ValueError(
            f"--host-model {spec}: factory(game, mpc) returned a {type(built).__name__}, not a host model "
            "(an object with reset(), act(world) and after_cycle(world, command, applied))"
        )
    register_host_model(spec, factory)
    return spec


def load_follower_model(spec: str) -> str:
    """Load the follower factory ``spec``, check what it builds, register it under ``spec``; returns ``spec``."""
    from planners.params import GameConfig

    from stackelberg_env.agents.followers import register_follower_model
    from stackelberg_env.agents.protocols import FollowerPolicy

    factory = _load(spec, "--follower-model", "follower model factory")
    built = _call(factory, spec, "--follower-model", GameConfig())
    if not isinstance(built, FollowerPolicy):
        raise ValueError(
            f"--follower-model {spec}: factory(game) returned a {type(built).__name__}, not a follower model "
            "(an object with act(world, index, command) -> acceleration)"
        )
    register_follower_model(spec, factory)
    return spec
