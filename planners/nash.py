"""Pure Nash equilibria, of bimatrix games (Table I) and of the lane game: the names they always had.

Bimatrix games: :mod:`planners.game.matrix`; the lane game's equilibrium and the Nash host's
decision: :mod:`planners.game.nash` (selection rule and fallback described there).
"""

from __future__ import annotations

from .game.matrix import NashGameResult, pure_nash_equilibria, security_strategy, solve_nash_game
from .game.nash import decide_nash, nash_profile
from .game.types import HostDecision

# The Nash host's own result type before every model returned HostDecision (its extras,
# solution and n_equilibria, are in .details and readable as attributes).
NashDecision = HostDecision

__all__ = ["NashDecision", "NashGameResult", "pure_nash_equilibria", "security_strategy", "solve_nash_game", "nash_profile", "decide_nash"]
