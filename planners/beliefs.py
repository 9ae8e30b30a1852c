"""Online inference of follower driving styles and the belief-aware host decision.

Extends Section III.D, eq. (21)-(25), to a host that is not told the
followers' styles (Schwarting et al., PNAS 2019, estimate social value
orientation online; Li et al. 2023 filter intentions in forced merging).

Belief. For every follower the host keeps a posterior ``b(theta)`` over style
hypotheses ``theta`` (by default the registered styles, :func:`styles.style_names`).
A belief is a mapping ``{style name: probability}``; every function here takes
and returns that form (names travel with the numbers, so no hypothesis can be
matched to the wrong index). The prior is uniform unless
:class:`InferenceConfig` says otherwise.

Update (:func:`update`). After each cycle, with the follower's observed
acceleration ``a`` [m/s^2] and the acceleration ``a_theta`` each hypothesis
predicts for the host's commitment of that cycle, Bayes' rule with a Gaussian
observation model,

    b'(theta) ∝ b(theta) * N(a; a_theta, sigma^2),

is evaluated in log space, then a floor keeps every hypothesis at a
probability >= ``floor`` (hypotheses already above it keep their ratios), so a
style that was unlikely for a while can still be recognised later.

Decision (:func:`decide_with_belief`, in :mod:`planners.game.belief` with the other host
models), a Bayesian Stackelberg game. The paper's
leader solves, per lane-change option alpha, eq. (21)-(22),

    a* = argmin_a  max_{a' in gamma_theta(a)} J^hv(a, a'),
    gamma_theta(a) = argmin_{a'} J^ov_theta(a, a')          (Phi^2 of eq. (22)),

for the follower's known type theta (its Table II weights in eq. (20)). The
host's own cost J^hv does not depend on theta; only the follower's
best-response set does. With a belief b over theta the row cost of host
acceleration a in block alpha becomes

* ``mode="expected"`` (default): ``sum_theta b(theta) * max_{a' in gamma_theta(a)} J^hv(a, a')``,
  the leader minimizes its expected pessimistic cost over follower types;
* ``mode="worst"``: ``max_{theta: b(theta) >= threshold} max_{a' in gamma_theta(a)} J^hv(a, a')``,
  the worst plausible type (the MAP type always counts, so the set is never empty).

Everything else is eq. (21)-(25) unchanged: the stay block (eq. (1)-(4), no
follower) and the constraints of eq. (23)-(25), the pessimistic tie rule, and
the choice of alpha, a_x, intention and turn signal of
:func:`planners.game.stackelberg.decide`. Each side's belief enters only its own
block, since each adjacent lane has its own follower. A belief that puts
probability 1 on one style gives :func:`~planners.game.stackelberg.decide` exactly.
Departure: the leader commits to a pure action (its grid row), not to a mixed
strategy as in the general Bayesian Stackelberg game.

A learned (or scripted) follower has no true style: the posterior then
concentrates on the hypothesis whose predictions lie closest to its actions,
and :func:`map_style` reports that closest style.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Mapping

import numpy as np
from numpy.typing import NDArray

from styles import get_style, style_names

from .checks import finite

FloatArray = NDArray[np.float64]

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
]

# One step of the follower grid Phi^2 (GameConfig.follower_accel_step). Neighbouring styles'
# best responses often differ by exactly one step, so a one-step miss multiplies a hypothesis
# by exp(-1/2) ~ 0.61 per cycle: repeated evidence accumulates within a few 0.1 s cycles, while
# one unlucky cycle (the follower saw a slightly different state than the host predicted from)
# cannot rule the true style out. It also exceeds the quantization noise of a continuous
# (learned) follower measured against grid predictions (0.5 / sqrt(12) ~ 0.14 m/s^2).
DEFAULT_SIGMA = 0.5
# Recovery: from the floor a style regains a majority after log(0.99 / 0.01) / 2 ~ 2.3 cycles
# of 1 m/s^2 evidence at the default sigma.
DEFAULT_FLOOR = 0.01
_SUM_TOLERANCE = 1e-6
_MODES = ("expected", "worst")


def _style_key(name: object, field_name: str) -> str:
    if not isinstance(name, str):
        raise ValueError(f"{field_name} must hold style names (strings), got {name!r}")
    get_style(name)  # ValueError listing the registered styles
    return name.strip().lower()


def _check_floor(floor: object, n: int) -> float:
    value = finite("update", "floor", floor, numpy_ok=True)
    if not 0.0 <= value <= 1.0 / n:
        raise ValueError(f"floor must lie in [0, 1/{n}] for {n} hypotheses, got {floor!r}")
    return value


def _as_distribution(name: str, belief: object) -> dict[str, float]:
    """A validated copy of a belief: non-empty, finite, >= 0, summing to 1 (within 1e-6)."""
    if not isinstance(belief, Mapping) or len(belief) == 0:
        raise ValueError(f"{name} must be a non-empty mapping {{style name: probability}}, got {belief!r}")
    out: dict[str, float] = {}
    for key, value in belief.items():
        if not isinstance(key, str):
            raise ValueError(f"{name} keys must be style names (strings), got {key!r}")
        p = finite(name, key, value, numpy_ok=True)
        if p < 0.0:
            raise ValueError(f"{name}.{key} must be >= 0, got {value!r}")
        out[key] = p
    total = sum(out.values())
    if abs(total - 1.0) > _SUM_TOLERANCE:
        raise ValueError(f"{name} must sum to 1 (within {_SUM_TOLERANCE}), got {total!r}")
    return out


@dataclass(frozen=True)
class InferenceConfig:
    """How the host infers follower styles and decides with its beliefs.

    sigma : standard deviation of the observed follower acceleration around a hypothesis'
        prediction [m/s^2] (> 0); default one step of Phi^2 (see ``DEFAULT_SIGMA``)
    floor : lowest probability a hypothesis keeps after an update [-], in [0, 1/n] for n hypotheses
    prior : ``{style name: weight}`` (weights >= 0, normalized here) or None for uniform
    hypotheses : style names to consider; None = the prior's names if a prior is given, else every
        registered style at the time of use (:func:`styles.style_names`)
    mode : ``"expected"`` (expected pessimistic cost over the belief) or ``"worst"`` (worst
        plausible hypothesis), see :func:`decide_with_belief`
    plausibility_threshold : in ``"worst"`` mode a hypothesis counts when its probability is
        >= this [-], in (floor, 1]

    Names are case-insensitive and stored lower-case, as :func:`styles.get_style` keys them.
    """

    sigma: float = DEFAULT_SIGMA
    floor: float = DEFAULT_FLOOR
    prior: Mapping[str, float] | tuple[tuple[str, float], ...] | None = None
    hypotheses: tuple[str, ...] | None = None
    mode: str = "expected"
    plausibility_threshold: float = 0.1

    def __post_init__(self) -> None:
        sigma = finite("InferenceConfig", "sigma", self.sigma, numpy_ok=True)
        if sigma <= 0.0:
            raise ValueError(f"InferenceConfig.sigma must be > 0 [m/s^2], got {self.sigma!r}")
        floor = finite("InferenceConfig", "floor", self.floor, numpy_ok=True)
        if not 0.0 <= floor < 1.0:
            raise ValueError(f"InferenceConfig.floor must lie in [0, 1), got {self.floor!r}")
        if self.mode not in _MODES:
            raise ValueError(f"InferenceConfig.mode must be one of {list(_MODES)}, got {self.mode!r}")
        threshold = finite("InferenceConfig", "plausibility_threshold", self.plausibility_threshold, numpy_ok=True)
        if not floor < threshold <= 1.0:
            raise ValueError(
                f"InferenceConfig.plausibility_threshold must lie in (floor={floor}, 1], got {self.plausibility_threshold!r}"
            )
        if self.hypotheses is not None:
            if isinstance(self.hypotheses, str) or not isinstance(self.hypotheses, Iterable):
                raise ValueError(f"InferenceConfig.hypotheses must be a sequence of style names, got {self.hypotheses!r}")
            names = tuple(_style_key(n, "InferenceConfig.hypotheses") for n in self.hypotheses)
            if not names or len(set(names)) != len(names):
                raise ValueError(f"InferenceConfig.hypotheses must be non-empty and without repeats, got {self.hypotheses!r}")
            object.__setattr__(self, "hypotheses", names)
        if self.prior is not None:
            pairs = tuple(self.prior.items()) if isinstance(self.prior, Mapping) else tuple(self.prior)
            keys = [_style_key(k, "InferenceConfig.prior") for k, _ in pairs]
            weights = [finite("InferenceConfig.prior", k, w, numpy_ok=True) for k, w in pairs]
            if not keys or len(set(keys)) != len(keys):
                raise ValueError(f"InferenceConfig.prior must be non-empty and without repeated names, got {self.prior!r}")
            if min(weights) < 0.0 or sum(weights) <= 0.0:
                raise ValueError(f"InferenceConfig.prior weights must be >= 0 with a positive sum, got {self.prior!r}")
            if self.hypotheses is not None and set(keys) != set(self.hypotheses):
                raise ValueError(
                    f"InferenceConfig.prior must cover exactly the hypotheses {list(self.hypotheses)}, got {keys}"
                )
            total = sum(weights)
            object.__setattr__(self, "prior", tuple((k, w / total) for k, w in zip(keys, weights)))
        n = len(self.hypothesis_names()) if self.hypotheses is not None or self.prior is not None else 1
        if floor > 1.0 / n:
            raise ValueError(f"InferenceConfig.floor must lie in [0, 1/{n}] for {n} hypotheses, got {self.floor!r}")

    def hypothesis_names(self) -> tuple[str, ...]:
        """The style hypotheses, in a fixed order (see ``hypotheses``)."""
        if self.hypotheses is not None:
            return self.hypotheses
        if self.prior is not None:
            return tuple(k for k, _ in self.prior)
        return tuple(style_names())

    def initial_belief(self) -> dict[str, float]:
        """The prior over :meth:`hypothesis_names`, with the floor applied."""
        names = self.hypothesis_names()
        if self.prior is None:
            belief = uniform_prior(names)
        else:
            given = dict(self.prior)
            belief = {n: given[n] for n in names}
        return apply_floor(belief, self.floor)


def uniform_prior(names: Iterable[str]) -> dict[str, float]:
    """Probability 1/n for each of n distinct names, in the order given."""
    if isinstance(names, str):
        raise ValueError(f"names must be a sequence of style names, not one string {names!r}")
    keys = list(names)
    if not keys or len(set(keys)) != len(keys) or not all(isinstance(k, str) for k in keys):
        raise ValueError(f"names must be non-empty, distinct strings, got {keys!r}")
    return {k: 1.0 / len(keys) for k in keys}


def apply_floor(belief: Mapping[str, float], floor: float) -> dict[str, float]:
    """Raise every probability to at least ``floor`` and renormalize the rest.

    Hypotheses below the floor are set to it; the others share the remaining mass in their
    current ratios (repeated until none falls below, at most n rounds). The result sums to 1
    and is >= ``floor`` everywhere; a belief already above the floor is returned unchanged.

    floor : in [0, 1/n] [-]
    """
    p = _as_distribution("belief", belief)
    floor = _check_floor(floor, len(p))
    pinned: set[str] = set()
    for _ in range(len(p)):
        low = [k for k in p if k not in pinned and p[k] < floor]
        if not low:
            break
        pinned.update(low)
        free = [k for k in p if k not in pinned]
        free_mass = sum(p[k] for k in free)
        remaining = 1.0 - floor * len(pinned)
        for k in pinned:
            p[k] = floor
        for k in free:
            # free_mass > 0: a free hypothesis is >= floor and not all can be pinned unless floor = 1/n
            p[k] = p[k] * remaining / free_mass
    return p


def update(
    posterior: Mapping[str, float],
    observed: float,
    predicted: Mapping[str, float],
    sigma: float,
    floor: float = DEFAULT_FLOOR,
) -> dict[str, float]:
    """One Bayes step of the style belief, then the floor (see :func:`apply_floor`).

    posterior : ``{style name: probability}`` before this cycle (sums to 1)
    observed : the follower's acceleration this cycle [m/s^2]
    predicted : ``{style name: acceleration}`` each hypothesis predicts for the host's
        commitment this cycle [m/s^2]; the same names as ``posterior``
    sigma : observation noise [m/s^2] (> 0)
    floor : lowest probability after the update [-], in [0, 1/n]

    The likelihood is N(observed; predicted[theta], sigma^2), evaluated as log-likelihoods
    shifted by their maximum, so observations far from every prediction neither underflow
    nor divide by zero; residuals so large that even the log-likelihoods overflow give the
    limit of Bayes' rule (the nearest predictions among hypotheses with probability > 0 share
    the mass in their prior ratios). When every hypothesis has the same likelihood (all predictions equal,
    or equally far from the observation) the Bayes step leaves the posterior bitwise unchanged.
    Returns a new mapping in the order of ``posterior``.
    """
    prior = _as_distribution("posterior", posterior)
    if not isinstance(predicted, Mapping):
        raise ValueError(f"predicted must be a mapping {{style name: acceleration}}, got {predicted!r}")
    if set(predicted) != set(prior):
        raise ValueError(f"predicted must have the posterior's names {list(prior)}, got {list(predicted)}")
    a = finite("update", "observed", observed, numpy_ok=True)
    s = finite("update", "sigma", sigma, numpy_ok=True)
    if s <= 0.0:
        raise ValueError(f"sigma must be > 0 [m/s^2], got {sigma!r}")
    floor = _check_floor(floor, len(prior))
    names = list(prior)
    mean = np.array([finite("predicted", k, predicted[k], numpy_ok=True) for k in names])
    p = np.array([prior[k] for k in names])
    half_residual = np.abs(0.5 * a - 0.5 * mean)  # halves: finite for any finite inputs
    with np.errstate(over="ignore"):
        log_lik = -2.0 * (half_residual / s) ** 2  # = -0.5 * ((a - mean) / s)^2
    if np.all(np.isfinite(log_lik)):
        if np.all(log_lik == log_lik[0]):
            return apply_floor(prior, floor)
        with np.errstate(divide="ignore"):
            log_post = np.log(p) + log_lik
        # the prior sums to 1, so some p > 0 and the maximum is finite
        weights = np.exp(log_post - np.max(log_post))
    else:
        # Residuals / sigma beyond the float range: Bayes' rule in its limit, where the nearest
        # prediction(s) among the live hypotheses take all the mass (in the prior's ratios).
        live = p > 0.0
        nearest = live & (half_residual == half_residual[live].min())
        weights = np.where(nearest, p, 0.0)
    weights = weights / weights.sum()
    return apply_floor(dict(zip(names, weights.tolist())), floor)


def map_style(posterior: Mapping[str, float]) -> tuple[str, float]:
    """The most probable style and its probability; ties go to the first in the mapping's order."""
    p = _as_distribution("posterior", posterior)
    best = max(p, key=lambda k: p[k])  # max keeps the first of equal keys
    return best, p[best]


def plausible_styles(posterior: Mapping[str, float], threshold: float) -> tuple[str, ...]:
    """Styles with probability >= ``threshold`` (in the mapping's order), never empty: the MAP
    style counts even when the threshold exceeds every probability."""
    p = _as_distribution("posterior", posterior)
    t = finite("plausible_styles", "threshold", threshold, numpy_ok=True)
    if not 0.0 < t <= 1.0:
        raise ValueError(f"threshold must lie in (0, 1], got {threshold!r}")
    chosen = tuple(k for k in p if p[k] >= t)
    return chosen or (map_style(p)[0],)


def checked_beliefs(situation, beliefs: object) -> dict[int, dict[str, float]]:
    """``beliefs`` ``{alpha: {style: probability}}`` validated against a
    :class:`~planners.game.types.Situation`: sides that exist, distributions over style names."""
    if not isinstance(beliefs, Mapping):
        raise ValueError(f"beliefs must be a mapping {{alpha: {{style: probability}}}}, got {beliefs!r}")
    checked: dict[int, dict[str, float]] = {}
    for alpha, belief in beliefs.items():
        if alpha not in (-1, 1) or isinstance(alpha, bool):
            raise ValueError(f"beliefs keys must be sides -1 (left) or +1 (right), got {alpha!r}")
        if situation.side(alpha) is None:
            raise ValueError(f"beliefs[{alpha}]: alpha={alpha} leads off the road from lane {situation.lane} of {situation.n_lanes}")
        p = _as_distribution(f"beliefs[{alpha}]", belief)
        for name in p:
            _style_key(name, f"beliefs[{alpha}]")
        checked[alpha] = p
    return checked
