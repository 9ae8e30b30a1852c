"""Where a result came from: the ``"provenance"`` object of every JSON file the project writes.

:func:`provenance` returns a plain dict (strict-JSON ready through :mod:`stackelberg_env.strict_json`):

``package``
    ``{"name", "version", "git_commit", "git_dirty"}``: the installed stackelberg-highway version
    and, when the package's folder is inside a git checkout and ``git`` runs, the commit
    (``git rev-parse HEAD``) and whether tracked files differ from it; ``null`` otherwise (never
    an error: a wheel install has no git).
``python``, ``platform``
    the interpreter version and ``platform.platform()``.
``libraries``
    versions of numpy, scipy, cvxpy, clarabel, numba, pettingzoo, gymnasium from the installed
    distributions' metadata (``importlib.metadata``: nothing is imported for it); ``null`` when not
    installed.
``kernel_backend``
    :func:`planners.kernels.backend` at the time of the call (``"numba"`` or ``"numpy"``).
``config``
    ``{"game": GameConfig, "mpc": MPCConfig}`` as dicts (``dataclasses.asdict``); the defaults
    when none is given, so a file always says which parameters its numbers came from.
``scenario``
    the scenario (a :class:`~stackelberg_env.scenarios.spec.Scenario` as a dict, a name, or any
    JSON-able description such as a sweep spec) or ``null``.
``seeds``
    what the caller passes (an int, a list, or a dict naming what each seed seeds) or ``null``.
"""

from __future__ import annotations

import dataclasses
import platform
import subprocess
import sys
from pathlib import Path
from typing import Any

__all__ = ["provenance", "library_versions", "git_commit", "LIBRARIES"]

LIBRARIES = ("numpy", "scipy", "cvxpy", "clarabel", "numba", "pettingzoo", "gymnasium")


def library_versions(names: tuple[str, ...] = LIBRARIES) -> dict[str, str | None]:
    """{distribution name: installed version or None}, read from package metadata (no import)."""
    from importlib.metadata import PackageNotFoundError, version

    out: dict[str, str | None] = {}
    for name in names:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = None
    return out


def _git(folder: Path, *args: str) -> str | None:
    try:
        done = subprocess.run(["git", "-C", str(folder), *args], capture_output=True, text=True, timeout=5, check=False)
    except (OSError, subprocess.SubprocessError):  # no git, or it hung
        return None
    return done.stdout if done.returncode == 0 else None


def git_commit(folder: "str | Path | None" = None) -> tuple[str | None, bool | None]:
    """(commit, dirty) of the git checkout holding ``folder`` (default: this package's folder);
    (None, None) when it is not in a checkout or git is unavailable."""
    folder = Path(folder) if folder is not None else Path(__file__).resolve().parent
    head = _git(folder, "rev-parse", "HEAD")
    if not head or not head.strip():
        return None, None
    status = _git(folder, "status", "--porcelain", "--untracked-files=no")
    return head.strip(), (bool(status.strip()) if status is not None else None)


def _as_dict(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return dataclasses.asdict(value)
    return value


def _backend() -> str:
    try:
        from planners import kernels

        return kernels.backend()
    except Exception as exc:  # never let provenance break a run: say what happened instead
        return f"unknown ({type(exc).__name__})"


def provenance(game: Any = None, mpc: Any = None, scenario: Any = None, seeds: Any = None, config: Any = None) -> dict[str, Any]:
    """The provenance object (see the module docstring), as plain JSON data (non-finite floats as None).

    game, mpc : GameConfig / MPCConfig (default: the package defaults)
    config : alternatively ``{"game": ..., "mpc": ...}`` (or a GameConfig alone)
    scenario : a Scenario (written as a dict), a name, or a JSON-able spec
    seeds : the seeds of the run(s)
    """
    from planners.mpc import MPCConfig
    from planners.params import GameConfig

    from stackelberg_env.strict_json import package_version

    if isinstance(config, dict):
        game, mpc = config.get("game", game), config.get("mpc", mpc)
    elif isinstance(config, GameConfig):
        game = config
    from stackelberg_env.strict_json import sanitize

    commit, dirty = git_commit()
    return sanitize({
        "package": {"name": "stackelberg-highway", "version": package_version(), "git_commit": commit, "git_dirty": dirty},
        "python": platform.python_version(),
        "platform": platform.platform(),
        "executable": sys.executable,
        "libraries": library_versions(),
        "kernel_backend": _backend(),
        "config": {"game": _as_dict(game if game is not None else GameConfig()), "mpc": _as_dict(mpc if mpc is not None else MPCConfig())},
        "scenario": _as_dict(scenario),
        "seeds": seeds,
    })
