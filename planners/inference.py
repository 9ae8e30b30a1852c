"""Style inference, the public path: the host's beliefs over the followers' driving styles and the
decision it takes with them.

The belief math (the prior, the Bayesian update from observed accelerations, the floor, the MAP
and plausible styles, :class:`InferenceConfig`) lives in :mod:`planners.beliefs`; the decision
with a belief (a Bayesian Stackelberg game, :func:`decide_with_belief`) lives with the other host
models in :mod:`planners.game.belief`. This module re-exports both so that one import serves a
user; neither of them imports it.
"""

from __future__ import annotations

from .beliefs import (
    DEFAULT_FLOOR,
    DEFAULT_SIGMA,
    InferenceConfig,
    apply_floor,
    checked_beliefs,
    map_style,
    plausible_styles,
    uniform_prior,
    update,
)
from .game.belief import decide_with_belief
from .game.types import HostDecision

# The inferring host's own result type before every model returned HostDecision (beliefs,
# map_styles, hypothesis_responses and mode are in .details).
BeliefDecision = HostDecision

__all__ = [
    "DEFAULT_SIGMA",
    "DEFAULT_FLOOR",
    "InferenceConfig",
    "uniform_prior",
    "apply_floor",
    "update",
    "map_style",
    "plausible_styles",
    "checked_beliefs",
    "decide_with_belief",
    "BeliefDecision",
]
