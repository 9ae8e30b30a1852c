"""The host's committed decision: the action type of the environment (what followers observe)."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["HostCommand"]


@dataclass(frozen=True)
class HostCommand:
    """The host's committed decision for one cycle (what followers observe).

    a_x [m/s^2], a_y [m/s^2]; left / right: the host announces it wants to move
    to that lane (its lane-change intention).
    """

    a_x: float = 0.0
    a_y: float = 0.0
    left: bool = False
    right: bool = False

    @property
    def intention(self) -> tuple[int, ...]:
        return tuple(side for side, on in ((-1, self.left), (1, self.right)) if on)

    @property
    def signal(self) -> int:
        """-1 / +1 when exactly one side is announced, else 0."""
        return -1 if self.left and not self.right else (1 if self.right and not self.left else 0)
