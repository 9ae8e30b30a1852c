"""Level-k reasoning, of bimatrix games (Table I) and of the lane game: the names they always had.

Bimatrix games: :func:`planners.game.matrix.level_k_actions`; the lane game's recursion and the
level-k host's decision: :mod:`planners.game.level_k`.
"""

from __future__ import annotations

from .game.level_k import decide_level_k, level_k_profile, level_k_response
from .game.matrix import level_k_actions
from .game.types import HostDecision

# The level-k host's own result type before every model returned HostDecision (k is in .details).
LevelKDecision = HostDecision

__all__ = ["LevelKDecision", "level_k_actions", "level_k_profile", "decide_level_k", "level_k_response"]
