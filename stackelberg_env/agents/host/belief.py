"""A host told nothing about the followers' styles: online style inference in the Fig. 7 loop.

Extends Section III.D, eq. (21)-(25) (the solver is :mod:`planners.inference`; this module adapts
the world to it).

Belief. For every follower (vehicle name) the host keeps a posterior ``b(theta)`` over the style
hypotheses ``theta`` of its :class:`~planners.inference.InferenceConfig` (by default the
registered styles, uniform prior). It is created from ``inference.initial_belief()`` the first
time the host sees the vehicle.

Update (:meth:`BeliefStackelbergPlanner.after_cycle`). After each physics step, for every
reactive follower, the host compares the acceleration the follower applied in that cycle, ``a``
[m/s^2], with the acceleration each hypothesis predicts, ``a_theta``: the style best response of
eq. (12)-(20), (22) (the built-in follower's cost and tie rule,
:func:`~planners.game.ties.smallest_best_response`) with that style's
Table II weights, evaluated on the world at the START of the cycle and the command the host
committed in it. Bayes' rule ``b'(theta) ∝ b(theta) N(a; a_theta, sigma^2)`` with a floor
(:func:`planners.inference.update`). Before the host announces a change into its lane a
follower is a car follower; all styles then usually predict the same acceleration and the belief
stays exactly as it was. Non-reactive vehicles always play 0 whatever their style: their belief is
never updated (they keep the prior). A non-finite applied acceleration is skipped (no update) and
counted in ``skipped_updates``.

Decision (:meth:`BeliefStackelbergPlanner._decide`), a Bayesian Stackelberg game. In eq. (21) the
leader minimizes, per option alpha and host acceleration a, its worst cost over the follower's
best responses gamma_theta(a) of eq. (22); only gamma depends on the follower's type theta. Under
the belief of that side's follower the row cost becomes
``sum_theta b(theta) max_{a' in gamma_theta(a)} J^hv(a, a')`` (``mode="expected"``, default) or
the max over the plausible theta (``b(theta) >= plausibility_threshold``, ``mode="worst"``); the
stay block, the constraints eq. (23)-(25) and the choice of alpha, a_x and intention are
unchanged (:func:`planners.inference.decide_with_belief`). The MPC (eq. 32-42) is unchanged.

What the host reads. Not ``world.styles`` of any follower: the host decides and plans on a copy of
the world whose follower styles are the MAP styles of its beliefs. So the game's weights come
from the belief, and the potential field of eq. (26)-(29) (whose shape, Fig. 6, is also a style
attribute) uses the MAP style's field shape; on a tie (e.g. the uniform prior of a vehicle never
observed) the first hypothesis in the config's order wins, as in :func:`planners.inference.map_style`
(with the default hypotheses, sorted names: ``aggressive``, the widest field). It does read the
vehicles' positions, speeds, cruise speeds (``World.cruise_speed``, the speed a car follower keeps)
and ``World.reactive`` (which vehicles drive at constant speed).

Response models. This host does not query plugged-in follower policies (that would tell it how they
respond): every follower is modelled through its belief, and a learned or scripted follower, which
has no true style, is recognized as the style whose predictions lie closest to what it does. A
``response_model`` passed in (``run_episode`` builds one for plugged-in followers) is kept as
``anticipation`` and not consulted.

Also here, for comparisons with a host that is wrong about everyone (the "price of not knowing"):
:class:`FixedStyleResponseModel` and :class:`AssumedStylePlanner`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Any, Mapping

import numpy as np

from planners.game import HostDecision, smallest_best_response
from planners.game.belief import decide_with_belief
from planners.inference import InferenceConfig, map_style, update
from planners.mpc import MPCConfig
from planners.params import GameConfig
from styles import DrivingStyle, Weights, get_style, resolve_style

from stackelberg_env.agents.followers.style import StyleFollowerPolicy
from stackelberg_env.agents.host.stackelberg import DecisionPlanner, HostStep
from stackelberg_env.agents.responses import StyleResponseModel
from stackelberg_env.sim.commands import HostCommand
from stackelberg_env.sim.perception import follower_engaged
from stackelberg_env.sim.world import World

__all__ = ["BeliefStackelbergPlanner", "BeliefHostStep", "FixedStyleResponseModel", "AssumedStylePlanner", "predicted_accelerations"]


@dataclass(frozen=True)
class BeliefHostStep(HostStep):
    """A :class:`HostStep` of the inferring host, plus the belief it decided with.

    style_map : {vehicle name: (MAP style, its probability)} for every follower, as held when the
        host decided this cycle (before this cycle's update)
    """

    style_map: Mapping[str, tuple[str, float]] = field(default_factory=dict)


def predicted_accelerations(
    policy: StyleFollowerPolicy, world: World, index: int, command: HostCommand, hypotheses: tuple[str, ...]
) -> dict[str, float]:
    """{style: acceleration [m/s^2]} that the built-in style follower ``index`` would apply in
    ``world`` after the host committed ``command``, under each hypothesis' Table II weights
    (eq. (12)-(20), (22) and the follower's tie rule; ``world.styles[index]`` is not read)."""
    grid = policy.game.follower_grid()
    out = {}
    for h in hypotheses:
        cost, _ = policy.cost_grid(world, index, command, weights=get_style(h).weights)
        out[h] = smallest_best_response(cost, grid, policy.game.tie_tolerance)
    return out


class BeliefStackelbergPlanner(DecisionPlanner):
    """The paper's Stackelberg host (Fig. 7 loop, MPC) with style beliefs instead of known styles.

    game, mpc, fig7_iterations, field_range : as :class:`DecisionPlanner`
    inference : :class:`planners.inference.InferenceConfig` (None: the defaults, sigma 0.5 m/s^2,
        floor 0.01, uniform prior over the registered styles, mode "expected")
    response_model : kept as ``anticipation``, not consulted (see the module docstring)

    State (reset by :meth:`reset`):
    beliefs : {vehicle name: {style: probability}}, after the latest update
    engagement : per completed cycle, the names of the followers engaged by the host's commitment
        (:func:`~stackelberg_env.sim.perception.follower_engaged` on the cycle's start world)
    skipped_updates : number of (cycle, follower) updates skipped for a non-finite acceleration
    """

    def __init__(
        self,
        game: GameConfig | None = None,
        mpc: MPCConfig | None = None,
        response_model: Any = None,
        inference: InferenceConfig | None = None,
        fig7_iterations: int = 3,
        field_range: float = 80.0,
    ) -> None:
        if inference is None:
            inference = InferenceConfig()
        if not isinstance(inference, InferenceConfig):
            raise ValueError(f"inference must be a planners.inference.InferenceConfig or None, got {type(inference).__name__}")
        self.inference = inference
        self.anticipation = response_model
        super().__init__(game=game, mpc=mpc, response_model=StyleResponseModel(), fig7_iterations=fig7_iterations, field_range=field_range)
        self._follower_model = StyleFollowerPolicy(self.game)

    def reset(self) -> None:
        super().reset()
        self.beliefs: dict[str, dict[str, float]] = {}
        self.engagement: list[tuple[str, ...]] = []
        self.skipped_updates = 0
        self._cycle_world: World | None = None

    # -- what the host believes ---------------------------------------------------

    def _meet(self, world: World) -> None:
        for name in world.names[1:]:
            if name not in self.beliefs:
                self.beliefs[name] = self.inference.initial_belief()

    def style_map(self) -> dict[str, tuple[str, float]]:
        """{vehicle name: (MAP style, probability)} of the current beliefs."""
        return {name: map_style(b) for name, b in self.beliefs.items()}

    def believed_world(self, world: World) -> World:
        """``world`` with every follower's style replaced by its MAP style (the host keeps its own)."""
        self._meet(world)
        styles = (world.styles[0],) + tuple(get_style(map_style(self.beliefs[name])[0]) for name in world.names[1:])
        return replace(world, styles=styles)

    # -- the Fig. 7 loop on the believed world ------------------------------------

    def act(self, world: World) -> BeliefHostStep:
        self._cycle_world = world
        believed = self.believed_world(world)
        style_map = self.style_map()
        step = super().act(believed)
        return BeliefHostStep(**{f.name: getattr(step, f.name) for f in fields(HostStep)}, style_map=style_map)

    def _decide(self, world: World, ctx, situation, predicted: dict) -> HostDecision:
        """Eq. (21)-(25) under the beliefs of the sides' followers (:func:`decide_with_belief`), on
        the step's prepared tables (as every model of the Fig. 7 loop)."""
        beliefs = {alpha: self.beliefs[world.names[j]] for alpha, j in ctx.followers.items()}
        return decide_with_belief(situation, beliefs, self.game, self.inference, tables=self._tables(situation, predicted))

    # -- learning from what the followers did -------------------------------------

    def after_cycle(self, world: World, command: HostCommand, applied: Mapping[str, float]) -> None:
        """Bayes update of every reactive follower's belief from its applied acceleration
        (``applied``: {vehicle name: a_x [m/s^2]}), predicted on the world this cycle started from."""
        start = self._cycle_world
        if start is None:
            return
        self._cycle_world = None
        self._meet(start)
        engaged = []
        for j in range(1, start.n):
            name = start.names[j]
            if name not in applied:
                continue
            if follower_engaged(start, j, command.intention, self.game):
                engaged.append(name)
            if not start.reactive[j]:
                continue
            observed = float(applied[name])
            if not math.isfinite(observed):
                self.skipped_updates += 1
                continue
            belief = self.beliefs[name]
            predicted = predicted_accelerations(self._follower_model, start, j, command, tuple(belief))
            self.beliefs[name] = update(belief, observed, predicted, self.inference.sigma, self.inference.floor)
        self.engagement.append(tuple(engaged))


class FixedStyleResponseModel:
    """Response model that attributes one style to every follower, whatever its real style.

    style : a style name or DrivingStyle (its Table II weights enter eq. (20) of every follower)
    """

    def __init__(self, style: "str | DrivingStyle") -> None:
        self.style = resolve_style(style)

    def weights_of(self, world: World, index: int) -> Weights:
        return self.style.weights

    def predict_responses(self, world: World, index: int, side: int, host_accels: np.ndarray, a_y: float, game: GameConfig) -> None:
        return None


class AssumedStylePlanner(DecisionPlanner):
    """The known-style Stackelberg host, but wrong about everyone: it assumes ``style`` for every
    follower, both in the game (:class:`FixedStyleResponseModel`) and in the MPC's potential field
    (the style's Fig. 6 field shape for every obstacle vehicle). The followers keep their real styles.

    style : a style name or DrivingStyle; the other arguments as :class:`DecisionPlanner`
    """

    def __init__(self, style: "str | DrivingStyle", game: GameConfig | None = None, mpc: MPCConfig | None = None, fig7_iterations: int = 3, field_range: float = 80.0) -> None:
        model = FixedStyleResponseModel(style)
        self.assumed = model.style
        super().__init__(game=game, mpc=mpc, response_model=model, fig7_iterations=fig7_iterations, field_range=field_range)

    def act(self, world: World) -> HostStep:
        return super().act(replace(world, styles=(world.styles[0],) + (self.assumed,) * (world.n - 1)))
