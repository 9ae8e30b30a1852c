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

Decision (:func:`decide_with_belief`), a Bayesian Stackelberg game. The paper's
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
:func:`planners.stackelberg.decide`. Each side's belief enters only its own
block, since each adjacent lane has its own follower. A belief that puts
probability 1 on one style gives :func:`~planners.stackelberg.decide` exactly.
Departure: the leader commits to a pure action (its grid row), not to a mixed
strategy as in the general Bayesian Stackelberg game.

A learned (or scripted) follower has no true style: the posterior then
concentrates on the hypothesis whose predictions lie closest to its actions,
and :func:`map_style` reports that closest style.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Iterable, Mapping

import numpy as np
from numpy.typing import NDArray

from styles import get_style, style_names

from . import stackelberg as sb
from .params import GameConfig, _finite
from .stackelberg import CostTable, Situation, StackelbergDecision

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
    "BeliefDecision",
    "decide_with_belief",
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


def _number(owner: str, name: str, value: object) -> float:
    """``value`` as a float after the package's finite-number check (numpy scalars accepted)."""
    if isinstance(value, (np.floating, np.integer)):
        value = float(value)
    _finite(owner, name, value)  # type: ignore[arg-type]
    return float(value)  # type: ignore[arg-type]


def _style_key(name: object, field_name: str) -> str:
    if not isinstance(name, str):
        raise ValueError(f"{field_name} must hold style names (strings), got {name!r}")
    get_style(name)  # ValueError listing the registered styles
    return name.strip().lower()


def _check_floor(floor: object, n: int) -> float:
    value = _number("update", "floor", floor)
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
        p = _number(name, key, value)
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
        sigma = _number("InferenceConfig", "sigma", self.sigma)
        if sigma <= 0.0:
            raise ValueError(f"InferenceConfig.sigma must be > 0 [m/s^2], got {self.sigma!r}")
        floor = _number("InferenceConfig", "floor", self.floor)
        if not 0.0 <= floor < 1.0:
            raise ValueError(f"InferenceConfig.floor must lie in [0, 1), got {self.floor!r}")
        if self.mode not in _MODES:
            raise ValueError(f"InferenceConfig.mode must be one of {list(_MODES)}, got {self.mode!r}")
        threshold = _number("InferenceConfig", "plausibility_threshold", self.plausibility_threshold)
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
            weights = [_number("InferenceConfig.prior", k, w) for k, w in pairs]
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
    a = _number("update", "observed", observed)
    s = _number("update", "sigma", sigma)
    if s <= 0.0:
        raise ValueError(f"sigma must be > 0 [m/s^2], got {sigma!r}")
    floor = _check_floor(floor, len(prior))
    names = list(prior)
    mean = np.array([_number("predicted", k, predicted[k]) for k in names])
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
    t = _number("plausible_styles", "threshold", threshold)
    if not 0.0 < t <= 1.0:
        raise ValueError(f"threshold must lie in (0, 1], got {threshold!r}")
    chosen = tuple(k for k in p if p[k] >= t)
    return chosen or (map_style(p)[0],)


@dataclass(frozen=True)
class BeliefDecision(StackelbergDecision):
    """A :class:`~planners.stackelberg.StackelbergDecision` taken under style beliefs.

    For a side with a belief:

    * ``option_costs`` and ``leader_cost`` are the belief-aggregated costs (expected or worst);
    * ``tables[alpha]`` is the MAP hypothesis' table whose ``worst_case`` holds the aggregated
      row costs (so ``tables[alpha].worst_case.min() == option_costs[alpha]`` as for ``decide``);
    * ``responses[alpha]`` is the MAP hypothesis' predicted response at the chosen row.

    beliefs : ``{alpha: {style: probability}}`` as used (validated copies)
    map_styles : ``{alpha: (style, probability)}``
    hypothesis_responses : ``{alpha: {style: response [m/s^2] at that side's best row}}`` for the
        hypotheses that entered the row cost (the game's pessimistic response; the follower's own
        policy may break ties differently)
    mode : ``"expected"`` or ``"worst"``
    """

    beliefs: Mapping[int, Mapping[str, float]]
    map_styles: Mapping[int, tuple[str, float]]
    hypothesis_responses: Mapping[int, Mapping[str, float]]
    mode: str


@dataclass(frozen=True)
class _Selection:
    alpha: int
    accel: float
    turn_signal: int
    intention: tuple[int, ...]
    option_costs: dict[int, float]
    best_row: dict[int, int]


def _select_option(situation: Situation, config: GameConfig, stay: FloatArray, row_costs: Mapping[int, FloatArray]) -> _Selection:
    """Choice of alpha, a_x, intention and turn signal from per-row leader costs.

    The selection of :func:`planners.stackelberg.decide` on these row costs: the lowest row per
    block, then :func:`planners.stackelberg.choose_alpha` and :func:`planners.stackelberg.announce`.
    """
    grid = config.host_grid()
    best_row = {0: int(np.argmin(stay))}
    option_costs = {0: float(stay[best_row[0]])}
    for alpha in (-1, 1):
        if alpha in row_costs:
            best_row[alpha] = int(np.argmin(row_costs[alpha]))
            option_costs[alpha] = float(row_costs[alpha][best_row[alpha]])
    alpha_star = sb.choose_alpha(option_costs)
    signal, intention = sb.announce(situation, config, alpha_star, option_costs)
    return _Selection(alpha_star, float(grid[best_row[alpha_star]]), signal, intention, option_costs, best_row)


def _with_follower_weights(situation: Situation, alpha: int, style: str) -> Situation:
    side = situation.side(alpha)
    assert side is not None and side.follower is not None
    follower = replace(side.follower, weights=get_style(style).weights)
    new_side = replace(side, follower=follower)
    return replace(situation, left=new_side) if alpha == -1 else replace(situation, right=new_side)


def _response_at(table: CostTable, row: int) -> float | None:
    if table.follower_accels.size > 1:
        return float(table.follower_accels[table.response_index[row]])
    return None


def _checked_beliefs(situation: Situation, beliefs: object) -> dict[int, dict[str, float]]:
    """``beliefs`` validated: sides that exist, distributions over style names."""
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


class _Tables:
    """The side tables of one decision: :func:`planners.stackelberg.side_cost_tables` of the situation
    (or of it with a hypothesis' weights for a side's follower), and its stay costs.

    With a ``memo`` kept by the caller for one host step, the predictions eq. (23), the stay costs
    and each (side, hypothesis)'s a_y-independent parts are computed once; a Fig. 7 re-decision,
    whose situation differs only in the sides' ``lateral_accel``, then only redoes eq. (8) (the
    same numbers as without the memo: the predictions do not depend on the followers' weights).
    """

    def __init__(self, situation: Situation, config: GameConfig, memo: "dict | None") -> None:
        self.situation, self.config, self.memo = situation, config, memo

    def stay(self) -> FloatArray:
        if self.memo is None:
            return sb.stay_costs(self.situation, self.config)
        if "stay" not in self.memo:
            self.memo["stay"] = sb._stay_from(self.situation, self.config, self._pred())
        return self.memo["stay"]

    def side(self, alpha: int, style: "str | None" = None) -> CostTable:
        """Side ``alpha``'s table, its follower weighted by ``style``'s Table II weights (None: as given)."""
        situation = self.situation if style is None else _with_follower_weights(self.situation, alpha, style)
        if self.memo is None:
            return sb.side_cost_tables(situation, alpha, self.config)
        key = ("side", alpha, style)
        parts = self.memo.get(key)
        if parts is None:
            parts = self.memo[key] = sb._side_parts(situation, alpha, self.config, self._pred(), None)
        pred = self._pred()
        return sb._side_table(parts, self.situation.side(alpha).lateral_accel, self.config, pred.host_grid)

    def _pred(self):
        if "pred" not in self.memo:
            self.memo["pred"] = sb._predict(self.situation, self.config)
        return self.memo["pred"]


def _belief_rows(
    tables: _Tables, alpha: int, p: Mapping[str, float], top: str, inference: InferenceConfig
) -> tuple[dict[str, CostTable], FloatArray]:
    """Per-hypothesis tables of side ``alpha`` and the row costs under the belief ``p``:
    the expectation of eq. (21)'s worst case over the hypotheses, or its max over the plausible ones."""
    side = tables.situation.side(alpha)
    if inference.mode == "expected":
        used = [k for k in p if p[k] > 0.0]
    else:
        used = list(plausible_styles(p, inference.plausibility_threshold))
    if side.follower is None:  # no follower: every hypothesis gives the same table
        hyp = {top: tables.side(alpha)}
        return hyp, hyp[top].worst_case
    hyp = {k: tables.side(alpha, k) for k in dict.fromkeys([*used, top])}
    if inference.mode == "expected":
        cost = p[used[0]] * hyp[used[0]].worst_case
        for k in used[1:]:
            cost = cost + p[k] * hyp[k].worst_case
    else:
        cost = np.max(np.stack([hyp[k].worst_case for k in used]), axis=0)
    return hyp, cost


def _responses_at(tables: Mapping[int, CostTable], per_hypothesis: Mapping[int, Mapping[str, CostTable]], best_row: Mapping[int, int]):
    """(the MAP hypothesis' predicted response per side, every hypothesis' response per side) at the chosen rows."""
    predicted: dict[int, float] = {}
    hypothesis_responses: dict[int, dict[str, float]] = {}
    for alpha, table in tables.items():
        row = best_row[alpha]
        response = _response_at(table, row)
        if response is not None:
            predicted[alpha] = response
        if alpha in per_hypothesis:
            hypothesis_responses[alpha] = {k: r for k, t in per_hypothesis[alpha].items() if (r := _response_at(t, row)) is not None}
    return predicted, hypothesis_responses


def decide_with_belief(
    situation: Situation,
    beliefs: Mapping[int, Mapping[str, float]],
    config: GameConfig | None = None,
    inference: InferenceConfig | None = None,
    memo: "dict | None" = None,
) -> BeliefDecision:
    """The host's decision (alpha*, a_x*) under style beliefs: eq. (21)-(25) as a Bayesian
    Stackelberg game (see the module docstring for the row cost of each mode).

    beliefs : ``{alpha: {style name: probability}}`` for alpha in {-1 (left), +1 (right)}; the
        follower of a side with a belief is evaluated under each hypothesis' Table II weights
        and its ``Follower.weights`` are ignored. Sides without a belief use their weights as
        :func:`~planners.stackelberg.decide` does.
    config : the game (default ``GameConfig()``)
    inference : mode and plausibility threshold (default ``InferenceConfig()``); sigma, floor
        and prior play no part here

    memo : an empty dict the caller keeps for one host step and passes to every decision of its
        Fig. 7 loop (situations that differ only in the sides' ``lateral_accel``): what does not
        depend on that feedback is then computed once (the same numbers as without it)

    Hypotheses with probability 0 are skipped in ``"expected"`` mode (they contribute nothing).
    A belief with probability 1 on the follower's true style gives ``decide(situation, config)``.
    """
    config = config or GameConfig()
    inference = inference or InferenceConfig()
    checked = _checked_beliefs(situation, beliefs)
    side_tables = _Tables(situation, config, memo)

    stay = side_tables.stay()
    tables: dict[int, CostTable] = {}
    row_costs: dict[int, FloatArray] = {}
    per_hypothesis: dict[int, dict[str, CostTable]] = {}
    map_styles: dict[int, tuple[str, float]] = {}
    for alpha in (-1, 1):
        side = situation.side(alpha)
        if side is None:
            continue
        if alpha not in checked:
            tables[alpha] = side_tables.side(alpha)
            row_costs[alpha] = tables[alpha].worst_case
            continue
        top, top_p = map_style(checked[alpha])
        map_styles[alpha] = (top, top_p)
        hyp, cost = _belief_rows(side_tables, alpha, checked[alpha], top, inference)
        per_hypothesis[alpha] = hyp
        row_costs[alpha] = cost
        tables[alpha] = replace(hyp[top], worst_case=cost)

    sel = _select_option(situation, config, stay, row_costs)
    predicted, hypothesis_responses = _responses_at(tables, per_hypothesis, sel.best_row)
    return BeliefDecision(
        alpha=sel.alpha,
        accel=sel.accel,
        turn_signal=sel.turn_signal,
        intention=sel.intention,
        leader_cost=sel.option_costs[sel.alpha],
        option_costs=sel.option_costs,
        responses=predicted,
        tables=tables,
        beliefs=checked,
        map_styles=map_styles,
        hypothesis_responses=hypothesis_responses,
        mode=inference.mode,
    )
