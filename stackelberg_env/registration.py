"""Gymnasium ids of the package's environments, registered when ``stackelberg_env`` is imported.

``import stackelberg_env`` then ``gymnasium.make("stackelberg_env/Follower-v0", follower="V2",
reward_style="aggressive")`` (keywords: those of :class:`~stackelberg_env.envs.gym_follower.FollowerEnv`)
or ``gymnasium.make_vec("stackelberg_env/Follower-v0", num_envs=4)``. The id's one default that
differs from the class's: ``normalize_actions=True`` (the action in [-1, 1], as RL libraries
prefer; pass ``normalize_actions=False`` for m/s^2); without the import,
Gymnasium's module prefix does it: ``gymnasium.make("stackelberg_env:stackelberg_env/Follower-v0")``.

``import stackelberg_env`` does not load Gymnasium itself (``stackelberg-sim reproduce`` starts its
workers before anything heavy is loaded): if Gymnasium is already imported the ids are registered
at once, otherwise right after Gymnasium's own import completes (a one-shot import hook on
``sys.meta_path`` that removes itself).
"""

from __future__ import annotations

import importlib.util
import sys
from typing import Any

__all__ = ["ENV_IDS", "register_envs", "register_when_gymnasium_loads"]

# id -> (entry point "module:attribute", imported by gymnasium.make only; default keywords)
ENV_IDS = {"stackelberg_env/Follower-v0": ("stackelberg_env.envs.gym_follower:FollowerEnv", {"normalize_actions": True})}


def register_envs() -> None:
    """Register :data:`ENV_IDS` with Gymnasium (ids already there are left as they are)."""
    import gymnasium

    for env_id, (entry_point, kwargs) in ENV_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=entry_point, kwargs=dict(kwargs))


class _AfterGymnasiumImport:
    """A meta path finder that lets Gymnasium be found as usual and registers the ids once its
    package module has executed; it removes itself at its first use."""

    def find_spec(self, name: str, path: Any = None, target: Any = None) -> Any:
        if name != "gymnasium":
            return None
        if self in sys.meta_path:
            sys.meta_path.remove(self)
        spec = importlib.util.find_spec(name)
        loader = getattr(spec, "loader", None)
        if loader is None or not hasattr(loader, "exec_module"):
            return spec
        exec_module = loader.exec_module

        def exec_then_register(module: Any) -> None:
            exec_module(module)
            register_envs()

        loader.exec_module = exec_then_register
        return spec


def register_when_gymnasium_loads() -> None:
    """Register now if Gymnasium is loaded, else as soon as it is (see the module docstring)."""
    if "gymnasium" in sys.modules:
        register_envs()
    elif not any(isinstance(f, _AfterGymnasiumImport) for f in sys.meta_path):
        sys.meta_path.insert(0, _AfterGymnasiumImport())
