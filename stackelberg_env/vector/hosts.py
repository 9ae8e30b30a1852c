"""Who plays the host of each scene of a vector env, and how its command is committed.

* ``host_model="scripted"``: a fixed command in every scene and cycle, ``host_options`` =
  {"a_x", "a_y", "left", "right"} (default: hold speed and lane, a_x = a_y = 0, no announcement);
  the benchmark's scripted host. :class:`ScriptedHost` is the same command as a host policy, for
  the single-scene env (``run_episode(..., host_model=ScriptedHost())``).
* any registered host model ("stackelberg", "mobil", "nash", "level-k", ...; see
  :mod:`stackelberg_env.agents.host`): one policy object per scene, made by the
  :class:`~stackelberg_env.envs.host_spec.HostSpec` of the keywords, asked ``act(world)`` on that
  scene's World (its decision game and its MPC, one Clarabel solve per plan, one scene after the
  other) and shown every cycle (``after_cycle``) as the single-scene wrapper does.

Either way the command goes through the host's action box as the AEC env's host action does
(:func:`~stackelberg_env.envs.actions.encode_host_action`: float32, clipped; an announcement
toward a lane that does not exist is dropped), so scene k's host commits what the single-scene
env's host commits.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from stackelberg_env.envs.actions import encode_host_action
from stackelberg_env.envs.host_spec import HostSpec
from stackelberg_env.sim.commands import HostCommand

__all__ = ["ScriptedHost", "HostPlayers", "commit", "scripted_command"]

_SCRIPTED_OPTIONS = ("a_x", "a_y", "left", "right")


def scripted_command(options: "Mapping[str, Any] | None") -> HostCommand:
    """The HostCommand of the scripted host's ``host_options`` (ValueError naming a bad one)."""
    options = dict(options or {})
    unknown = sorted(set(options) - set(_SCRIPTED_OPTIONS))
    if unknown:
        raise ValueError(f"scripted host: unknown host_options {unknown}; allowed: {list(_SCRIPTED_OPTIONS)}")
    for name in ("a_x", "a_y"):
        value = options.get(name, 0.0)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ValueError(f"scripted host: host_options[{name!r}] must be a finite number, got {value!r}")
    for name in ("left", "right"):
        if not isinstance(options.get(name, False), bool):
            raise ValueError(f"scripted host: host_options[{name!r}] must be a bool, got {options[name]!r}")
    return HostCommand(float(options.get("a_x", 0.0)), float(options.get("a_y", 0.0)), options.get("left", False), options.get("right", False))


class _Step:
    """What a host policy's ``act`` returns, as far as the env reads it: the command."""

    def __init__(self, command: HostCommand) -> None:
        self.command = command


class ScriptedHost:
    """The scripted host as a host policy (``reset`` / ``act`` / ``after_cycle``): the same command
    every cycle."""

    def __init__(self, command: HostCommand = HostCommand()) -> None:
        self.command = command

    def reset(self) -> None:
        pass

    def act(self, world: Any) -> _Step:
        return _Step(self.command)

    def after_cycle(self, world: Any, command: HostCommand, applied: Mapping[str, float]) -> None:
        pass


def commit(command: HostCommand, box: Any, lane: int, n_lanes: int) -> HostCommand:
    """The command the AEC env commits when the host steps ``encode_host_action(command)``: the
    float32 action read back as float64, announcements above 0.5 toward an existing lane."""
    value = encode_host_action(box, command).astype(np.float64)
    left = bool(value[2] > 0.5) and lane > 1
    right = bool(value[3] > 0.5) and lane < n_lanes
    return HostCommand(float(value[0]), float(value[1]), left, right)


class HostPlayers:
    """The host of every scene: one scripted command for all, or one policy per scene (module docstring)."""

    def __init__(self, k: int, spec: HostSpec, game: Any, mpc: Any) -> None:
        self.scripted = isinstance(spec.model, str) and spec.model == "scripted"
        if self.scripted:
            if spec.infer_styles:
                raise ValueError("infer_styles=True needs a host model that infers styles, not host_model='scripted'")
            self.command = scripted_command(spec.options)
            self.policies: list = []
        else:
            if not isinstance(spec.model, str):
                raise ValueError("vector_env: host_model must be a registered model name or 'scripted' (one policy object cannot play K scenes)")
            self.policies = [spec.make(game, mpc) for _ in range(k)]

    def reset(self, k: int) -> None:
        if not self.scripted:
            self.policies[k].reset()

    def decide(self, k: int, world: Any) -> HostCommand:
        """Scene k's host decision on ``world`` (before :func:`commit`)."""
        return self.command if self.scripted else self.policies[k].act(world).command

    def after_cycle(self, k: int, world: Any, command: HostCommand, applied: Mapping[str, float]) -> None:
        if not self.scripted:
            self.policies[k].after_cycle(world, command, applied)
