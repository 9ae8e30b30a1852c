"""The "level-k" follower: the host's side followers reason at level k instead of reading the announcement.

Not in the paper (bounded-rationality comparison, see :mod:`planners.game.level_k`). The follower of a
side of the host's game (the vehicle :func:`stackelberg_env.sim.perception.host_context` assigns
to alpha = -1 or +1; lane 1 is the leftmost, alpha = -1 the lane to the host's left) plays
:func:`planners.game.level_k_response`: it best-responds to a level-(k-1) host on the lane
game's costs (eq. 11-20 on predicted states), whatever the host announced. It knows its own
driving style (the game is built with every vehicle's true weights) and assumes the nominal
lateral acceleration of :class:`GameConfig` for the host's change. Every other vehicle, and a side
follower the lane game does not treat as strategic, falls back to the "style" best response
(:class:`~stackelberg_env.agents.followers.style.StyleFollowerPolicy`). Accelerations are on the
follower grid Phi^2 [m/s^2], capped by the longitudinal safety rule of the built-in drivers
(:mod:`planners.safety`, ``GameConfig.safety``); a non-reactive vehicle keeps its speed (0).
"""

from __future__ import annotations

from planners.game import lane_game, level_k_profile
from planners.params import GameConfig

from stackelberg_env.agents.followers.style import StyleFollowerPolicy, capped
from stackelberg_env.sim.commands import HostCommand
from stackelberg_env.sim.perception import HostContext, host_context
from stackelberg_env.sim.world import World

__all__ = ["LevelKFollowerPolicy"]


class LevelKFollowerPolicy:
    """Level-k side followers, style best response for the others (see the module docstring).

    game : the game's parameters (GameConfig)
    k : reasoning level, an integer >= 0 (0 keeps its speed; default 2)
    """

    def __init__(self, game: GameConfig | None = None, k: int = 2) -> None:
        if isinstance(k, bool) or not isinstance(k, int) or k < 0:
            raise ValueError(f"level-k follower: k must be an integer >= 0, got {k!r}")
        self.game = game or GameConfig()
        self.k = k
        self.fallback = StyleFollowerPolicy(self.game)
        self._cache: tuple[World, dict[int, float]] | None = None

    def responses(self, world: World) -> dict[int, float]:
        """{vehicle index: level-k acceleration [m/s^2]} of the strategic side followers of ``world``.

        The same numbers as :func:`planners.game.level_k_response` for each side, from one lane
        game and one level-k profile per snapshot (every follower of a cycle sees the same one).
        """
        if self._cache is None or self._cache[0] is not world:
            ctx: HostContext = host_context(world, self.game, lambda j: world.styles[j].weights)
            out: dict[int, float] = {}
            if ctx.followers:
                game = lane_game(ctx.situation, self.game)
                _, cols = level_k_profile(game, self.k)
                for side, j in ctx.followers.items():
                    if side in game.sides and game.sides[side].strategic:
                        out[j] = float(game.sides[side].follower_accels[cols[side]])
            self._cache = (world, out)
        return self._cache[1]

    def act(self, world: World, index: int, command: HostCommand) -> float:
        """Acceleration [m/s^2] of vehicle ``index``; a side follower ignores ``command``'s announcement."""
        if not world.reactive[index]:
            return 0.0
        responses = self.responses(world)
        if index in responses:
            return capped(responses[index], world, index, self.game)
        return self.fallback.act(world, index, command)

    def lane_command(self, world: World, index: int, command: HostCommand) -> int:
        """The "style" lane choice (an engaged side follower keeps its lane, :mod:`.lanes`)."""
        return self.fallback.lane_command(world, index, command)
