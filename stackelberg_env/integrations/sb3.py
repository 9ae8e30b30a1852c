"""Loading user follower policies: ``module:callable``, ``./file.py:callable``, a saved
Stable-Baselines3 model (.zip) or an RLlib checkpoint (``rllib:DIR``).

A policy maps an observation (or a batch of them, shape (n, d), d the env's observation size) to an action in the
follower's action space. Stable-Baselines3 models become such callables through
``model.predict(obs, deterministic=True)``, which handles batches, so the host's
response model costs one forward pass per lane-change option.

Security: loading a policy runs the user's content with the user's rights. ``module:callable``
imports (executes) a module found on ``sys.path`` or in the current folder; ``./file.py:callable``
executes that file; a ``.zip`` is unpickled by Stable-Baselines3 and ``rllib:DIR`` by RLlib
(``class_and_ctor_args.pkl`` and the module state); unpickling can run arbitrary code. Load only
files you would run as a program.
"""

from __future__ import annotations

import importlib
import inspect
import json
import os
import sys
import zipfile
from pathlib import Path
from typing import Any, Callable

import numpy as np

__all__ = ["load_policy", "load_attribute", "SB3Policy", "parse_follower_specs", "check_policy_callable", "ppo_batch_size", "sb3_log_formats"]

SB3_ALGORITHMS = ("PPO", "SAC", "TD3", "A2C", "DDPG", "DQN")


def _sb3_data(p: Path) -> str:
    """The ``data`` entry (JSON text) of a Stable-Baselines3 model file, checked; ValueErrors name the file."""
    if not p.exists():
        raise ValueError(f"follower model file {p} does not exist")
    if not p.is_file():
        raise ValueError(f"follower model file {p} is a folder, not a Stable-Baselines3 .zip")
    if not zipfile.is_zipfile(p):
        raise ValueError(f"follower model file {p} is not a zip file (a Stable-Baselines3 model is the .zip written by model.save)")
    try:
        with zipfile.ZipFile(p) as zf:
            if "data" not in zf.namelist():
                raise ValueError(f"follower model file {p} has no 'data' entry: not a Stable-Baselines3 model")
            text = zf.read("data").decode("utf-8")
    except (zipfile.BadZipFile, UnicodeDecodeError, OSError) as exc:
        raise ValueError(f"follower model file {p} cannot be read: {type(exc).__name__}: {exc}") from None
    try:
        json.loads(text)
    except ValueError as exc:
        raise ValueError(f"follower model file {p}: its 'data' entry is not valid JSON ({exc})") from None
    return text


class SB3Policy:
    """A saved Stable-Baselines3 model as a follower policy (deterministic actions).

    Security: Stable-Baselines3 unpickles parts of the file (which can run arbitrary code); load
    only model files you trust as you would a program.
    """

    def __init__(self, path: str | Path, accel_bounds: tuple[float, float] | None = None) -> None:
        try:
            from stable_baselines3.common.base_class import BaseAlgorithm
        except ImportError as exc:  # pragma: no cover - depends on the rl extra
            raise ValueError(f"loading {path} needs the rl extra: pip install torch==2.13.0 && pip install '.[rl]'") from exc
        p = Path(path)
        data = _sb3_data(p)
        algo = next((n for n in SB3_ALGORITHMS if f"stable_baselines3.{n.lower()}" in data or f'"{n}"' in data), "PPO")
        import stable_baselines3 as sb3

        try:
            self.model: BaseAlgorithm = getattr(sb3, algo).load(str(p), device="cpu")
        except Exception as exc:  # a damaged or foreign file fails in many ways inside SB3
            raise ValueError(f"follower model file {p} cannot be loaded as a Stable-Baselines3 {algo} model: {type(exc).__name__}: {exc}") from None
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


def _import_file(module_name: str, what: str = "follower policy") -> Any:
    """Execute the file ``module_name`` (a path ending in .py) as a module (security: it runs the file)."""
    from importlib import util as import_util

    file = Path(module_name).expanduser()
    if not file.is_file():
        raise ValueError(f"{what} file {file} does not exist" + (" (it is a folder)" if file.is_dir() else ""))
    unique = f"_{what.replace(' ', '_')}_{abs(hash(str(file.resolve())))}"
    mod_spec = import_util.spec_from_file_location(unique, file)
    module = import_util.module_from_spec(mod_spec)
    sys.modules[unique] = module  # dataclasses and pickling look their module up here
    try:
        mod_spec.loader.exec_module(module)
    except BaseException as exc:
        sys.modules.pop(unique, None)
        if not isinstance(exc, Exception):
            raise
        raise ValueError(f"{what} file {file} failed to import: {type(exc).__name__}: {_first_line(exc)}") from None
    return module


def _import_dotted(module_name: str, what: str = "follower policy") -> Any:
    """Import ``module_name`` from sys.path, then from the current folder (security: it runs the module)."""
    cwd = os.getcwd()
    added = cwd not in sys.path
    if added:
        sys.path.append(cwd)
    try:
        return importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        if exc.name and (module_name == exc.name or module_name.startswith(exc.name + ".")):
            raise ValueError(f"cannot import {what} module {module_name!r}: no such module on sys.path or in the current folder {cwd}") from None
        raise ValueError(f"{what} module {module_name!r} failed to import: {type(exc).__name__}: {_first_line(exc)}") from None
    except Exception as exc:  # the user's module failed while it was being imported
        raise ValueError(f"{what} module {module_name!r} failed to import: {type(exc).__name__}: {_first_line(exc)}") from None
    finally:
        if added:
            sys.path.remove(cwd)


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else "(no message)"


def check_policy_callable(obj: Any, spec: str) -> Callable[[np.ndarray], Any]:
    """``obj`` as the callable ``policy(observation)`` (itself or its ``act``), or a ValueError naming
    ``spec`` when it is not callable or its signature cannot take one observation."""
    fn = obj.act if callable(getattr(obj, "act", None)) else obj
    if not callable(fn):
        raise ValueError(f"{spec} is a {type(obj).__name__}: not callable and no act(observation) method")
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):  # some builtins have no signature: their first call tells
        return fn
    try:
        sig.bind(np.zeros(1))
    except TypeError:
        label = getattr(fn, "__qualname__", type(fn).__name__)
        raise ValueError(f"{spec}: {label}{sig} cannot be called as policy(observation) (one positional argument, the observation)") from None
    return fn


def _instantiate(cls: type, spec: str) -> Any:
    """``cls()``; a class that needs constructor arguments, or whose constructor fails, is a ValueError."""
    try:
        inspect.signature(cls).bind()
    except TypeError:
        raise ValueError(f"{spec}: class {cls.__qualname__}{inspect.signature(cls)} needs constructor arguments; give a function, an instance, or a class that takes none") from None
    except ValueError:
        pass  # no signature to inspect
    try:
        return cls()
    except Exception as exc:
        raise ValueError(f"{spec}: {cls.__qualname__}() failed: {type(exc).__name__}: {_first_line(exc)}") from None


def load_attribute(spec: str, what: str, example: str = "mypol:policy or ./mypol.py:policy") -> Any:
    """The object ``ATTR`` of ``MODULE:ATTR`` (a dotted module on sys.path or in the current folder)
    or ``./file.py:ATTR``; every problem is a ValueError naming ``what`` and the spec.

    Security: this imports the module or executes the file, with the user's rights.
    """
    module_name, _, attr = (s.strip() for s in spec.rpartition(":"))
    if not module_name or not attr:
        part = "module" if not module_name else "callable"
        raise ValueError(f"{what} {spec!r} needs MODULE:CALLABLE (e.g. {example}): the {part} part is empty")
    if not module_name.endswith(".py") and (module_name.startswith(".") or "/" in module_name or "\\" in module_name):
        raise ValueError(f"{what} {spec!r}: {module_name!r} is neither a file ending in .py (./file.py:name) nor a dotted module name (module:name)")
    module = _import_file(module_name, what) if module_name.endswith(".py") else _import_dotted(module_name, what)
    if not hasattr(module, attr):
        raise ValueError(f"module {module_name!r} has no attribute {attr!r}")
    return getattr(module, attr)


def load_policy(spec: str) -> Callable[[np.ndarray], Any]:
    """``package.module:callable`` (a function, a class to instantiate without arguments, or an object),
    ``./file.py:callable``, a path to a Stable-Baselines3 ``.zip``, ``rllib:CHECKPOINT_DIR[@STYLE]``
    (an RLlib follower checkpoint, see :mod:`stackelberg_env.integrations.rllib`; STYLE is the driven
    vehicle's style, default normal) or ``pretrained:STYLE`` (a shipped policy,
    :mod:`stackelberg_env.integrations.pretrained`, weights read with ``torch.load(weights_only=True)``).
    Every problem is a ValueError naming the spec or the file.

    Security: this runs user content. ``module:callable`` imports the module (first from
    ``sys.path``, then from the current folder, which is on ``sys.path`` only during the import),
    ``./file.py:callable`` executes the file, a ``.zip`` is unpickled by Stable-Baselines3 and
    ``rllib:DIR`` by RLlib; any of them can run arbitrary code. Load only what you trust.
    """
    if spec.startswith("pretrained:"):
        from stackelberg_env.integrations.pretrained import follower

        return follower(spec[len("pretrained:"):])
    if spec.startswith("rllib:"):
        from stackelberg_env.integrations.rllib import load_rllib_policy

        return load_rllib_policy(spec[len("rllib:"):])
    if spec.endswith(".zip"):
        return SB3Policy(spec)
    if ":" not in spec:
        raise ValueError(f"follower policy must be 'module:callable', a .zip model file, 'rllib:CHECKPOINT_DIR' or 'pretrained:STYLE', got {spec!r}")
    obj = load_attribute(spec, "follower policy")
    if isinstance(obj, type):
        obj = _instantiate(obj, spec)
    check_policy_callable(obj, spec)
    return obj


def parse_follower_specs(items: list[str] | None) -> dict[str, Any]:
    """{vehicle name: policy} from ``--follower NAME=SPEC`` items; a vehicle given twice is refused,
    and every error names the item (``--follower NAME=SPEC: ...``)."""
    out: dict[str, Any] = {}
    for item in items or []:
        if "=" not in item:
            raise ValueError(f"--follower expects NAME=module:callable or NAME=model.zip, got {item!r}")
        name, spec = (s.strip() for s in item.split("=", 1))
        if not name:
            raise ValueError(f"--follower {item!r}: the vehicle name before '=' is empty")
        if name in out:
            raise ValueError(f"--follower {name} is given twice; give each vehicle one policy")
        try:
            out[name] = load_policy(spec)
        except ValueError as exc:
            text = str(exc)
            text = text[len(spec) + 2:] if text.startswith(f"{spec}: ") else text
            raise ValueError(f"--follower {name}={spec}: {text}") from None
    return out


def ppo_batch_size(n_steps: int, batch_size: int | None = None) -> int:
    """SB3 PPO's minibatch for rollouts of ``n_steps`` (one env): ``batch_size`` if given, else the
    largest divisor of n_steps that is at most 128 (SB3 warns when the rollout is not a whole number
    of minibatches). An n_steps < 2, or a batch_size outside [2, n_steps], is a ValueError naming it
    (SB3 normalizes advantages per minibatch, which needs two samples)."""
    if isinstance(n_steps, bool) or not isinstance(n_steps, int) or n_steps < 2:
        raise ValueError(f"n_steps must be an integer >= 2 (env steps per PPO rollout), got {n_steps!r}")
    if batch_size is None:
        return max(d for d in range(2, min(128, n_steps) + 1) if n_steps % d == 0) if n_steps > 2 else 2
    if isinstance(batch_size, bool) or not isinstance(batch_size, int) or not 2 <= batch_size <= n_steps:
        raise ValueError(f"batch_size must be an integer in [2, n_steps = {n_steps}], got {batch_size!r}")
    return batch_size


def sb3_log_formats() -> list[str]:
    """SB3 logger formats: always "csv"; "tensorboard" too when the ``tensorboard`` package is
    installed (SB3 writes its events through torch.utils.tensorboard, which needs it)."""
    import importlib.util

    return ["csv"] + (["tensorboard"] if importlib.util.find_spec("tensorboard") is not None else [])
