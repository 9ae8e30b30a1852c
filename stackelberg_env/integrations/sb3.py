"""Loading user follower policies: ``module:callable`` or a saved Stable-Baselines3 model (.zip).

A policy maps an observation (or a batch of them, shape (n, d), d the env's observation size) to an action in the
follower's action space. Stable-Baselines3 models become such callables through
``model.predict(obs, deterministic=True)``, which handles batches, so the host's
response model costs one forward pass per lane-change option.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Any, Callable

import numpy as np

__all__ = ["load_policy", "SB3Policy", "parse_follower_specs"]


class SB3Policy:
    """A saved Stable-Baselines3 model as a follower policy (deterministic actions)."""

    def __init__(self, path: str | Path, accel_bounds: tuple[float, float] | None = None) -> None:
        try:
            from stable_baselines3.common.base_class import BaseAlgorithm
        except ImportError as exc:  # pragma: no cover - depends on the rl extra
            raise ValueError(f"loading {path} needs the rl extra: pip install torch==2.13.0 && pip install '.[rl]'") from exc
        import zipfile

        p = Path(path)
        if not p.exists():
            raise ValueError(f"follower model file {p} does not exist")
        with zipfile.ZipFile(p) as zf:
            data = zf.read("data").decode() if "data" in zf.namelist() else ""
        algo = None
        for name in ("PPO", "SAC", "TD3", "A2C", "DDPG", "DQN"):
            if f"stable_baselines3.{name.lower()}" in data or f'"{name}"' in data:
                algo = name
                break
        import stable_baselines3 as sb3

        cls = getattr(sb3, algo or "PPO")
        self.model: BaseAlgorithm = cls.load(str(p), device="cpu")
        self.path = p
        # a model trained on FollowerEnv(normalize_actions=True) acts in [-1, 1]: map back to m/s^2
        space = self.model.action_space
        self._rescale = None
        if hasattr(space, "low") and np.allclose(space.low, -1.0) and np.allclose(space.high, 1.0):
            from planners.params import GameConfig

            g = GameConfig()
            self._rescale = accel_bounds or (g.follower_accel_min, g.follower_accel_max)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        action, _ = self.model.predict(np.asarray(obs, dtype=np.float32), deterministic=True)
        action = np.asarray(action, dtype=np.float64)
        if self._rescale is not None:
            lo, hi = self._rescale
            action = lo + 0.5 * (np.clip(action, -1.0, 1.0) + 1.0) * (hi - lo)
        return action.astype(np.float32)


def load_policy(spec: str) -> Callable[[np.ndarray], Any]:
    """``package.module:callable`` (a function, a class to instantiate without arguments, or an object)
    or a path to a Stable-Baselines3 ``.zip``, or ``rllib:CHECKPOINT_DIR[@STYLE]`` (an RLlib follower
    checkpoint, see :mod:`stackelberg_env.integrations.rllib`; STYLE is the driven vehicle's style,
    default normal)."""
    if spec.startswith("rllib:"):
        from stackelberg_env.integrations.rllib import load_rllib_policy

        return load_rllib_policy(spec[len("rllib:"):])
    if spec.endswith(".zip"):
        return SB3Policy(spec)
    if ":" not in spec:
        raise ValueError(f"follower policy must be 'module:callable', a .zip model file or 'rllib:CHECKPOINT_DIR', got {spec!r}")
    # module:callable, where module is a dotted name (looked up on sys.path, then in the current
    # folder) or a file path ending in .py (./mypol.py:policy)
    import os
    import sys

    module_name, attr = spec.rsplit(":", 1)
    try:
        if module_name.endswith(".py"):
            from importlib import util as import_util

            file = Path(module_name).expanduser()
            if not file.is_file():
                raise ValueError(f"follower policy file {file} does not exist")
            unique = f"_follower_policy_{abs(hash(str(file.resolve())))}"
            mod_spec = import_util.spec_from_file_location(unique, file)
            module = import_util.module_from_spec(mod_spec)
            sys.modules[unique] = module  # dataclasses and pickling look their module up here
            mod_spec.loader.exec_module(module)
        else:
            cwd = os.getcwd()
            added = cwd not in sys.path
            if added:
                sys.path.append(cwd)
            try:
                module = importlib.import_module(module_name)
            finally:
                if added:
                    sys.path.remove(cwd)
    except ValueError:
        raise
    except ImportError as exc:
        raise ValueError(f"cannot import follower policy module {module_name!r} (searched sys.path and the current folder {os.getcwd()}): {exc}") from None
    except Exception as exc:  # the user's module failed while it was being imported
        raise ValueError(f"follower policy module {module_name!r} failed to import: {type(exc).__name__}: {exc}") from None
    if not hasattr(module, attr):
        raise ValueError(f"module {module_name!r} has no attribute {attr!r}")
    obj = getattr(module, attr)
    if isinstance(obj, type):
        obj = obj()
    if not (callable(obj) or callable(getattr(obj, "act", None))):
        raise ValueError(f"{spec} is not callable and has no act(observation) method")
    return obj


def parse_follower_specs(items: list[str] | None) -> dict[str, Any]:
    out = {}
    for item in items or []:
        if "=" not in item:
            raise ValueError(f"--follower expects NAME=module:callable or NAME=model.zip, got {item!r}")
        name, spec = item.split("=", 1)
        out[name.strip()] = load_policy(spec.strip())
    return out
