"""The small protocols every agent model implements.

A host model decides and plans the host's command each cycle; a follower model gives one
follower's acceleration. Both work on :class:`~stackelberg_env.sim.world.World` snapshots and the
host's committed :class:`~stackelberg_env.sim.commands.HostCommand`, without the PettingZoo layer.
"""

from __future__ import annotations

from typing import Mapping, Protocol, runtime_checkable

from stackelberg_env.sim.commands import HostCommand
from stackelberg_env.sim.world import World

__all__ = ["HostPolicy", "FollowerPolicy"]


@runtime_checkable
class HostPolicy(Protocol):
    """A host (leader) model: ``act`` returns a HostStep (command, decision, plan) for the world.

    ``after_cycle`` is called once per cycle, right after the physics step, with the world after
    the step, the command that was applied and every vehicle's applied acceleration
    ({vehicle name: a_x [m/s^2]}); models that learn from what the followers did (style
    inference) use it, the others ignore it. ``stats`` holds wall-clock timings (PlannerStats).
    """

    def reset(self) -> None: ...

    def act(self, world: World): ...

    def after_cycle(self, world: World, command: HostCommand, applied: Mapping[str, float]) -> None: ...


@runtime_checkable
class FollowerPolicy(Protocol):
    """A follower model: the acceleration [m/s^2] of vehicle ``index`` given the host's committed command."""

    def act(self, world: World, index: int, command: HostCommand) -> float: ...
