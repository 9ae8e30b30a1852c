"""The host's closed loop of Section V.C, Fig. 7: a decision model + the MPC (:class:`DecisionPlanner`).

Decide (eq. 21-25, or another host model's decision on the same tables) -> plan with the MPC (eq. 32-42) toward lane delta + alpha* at a_x* -> feed the
plan's lateral acceleration back into the decision's comfort term eq. (8) -> decide again, until
(alpha, a_x) repeats or ``fig7_iterations`` is reached. The applied a_x is then capped by the
longitudinal safety rule (not in the paper: :mod:`planners.safety`, ``GameConfig.safety``): never
an acceleration after which a collision with a vehicle ahead in the host's path (its lane, and
the target lane once the host's footprint reaches into it) is unavoidable. The game's safety
terms saturate once a predicted gap closes (eq. (2) with the gap clipped at 0), so without the
cap a host 1.6 m behind a braking car chose +2 m/s^2 (``random_scenario(1011, 3, 12)``).
``HostStep.safety_limit`` records the cap. The applied a_y keeps clear of a vehicle alongside on a
side the host is not changing to (:func:`~stackelberg_env.agents.safety.lateral_guard`, not in
the paper): the potential field of a car ahead or behind in its own lane otherwise pushed the host
sideways into it while the game said "keep the lane". Works on a World snapshot, so it can be
used without the PettingZoo layer. ("Planner" in this package's names means this host policy;
the path planner inside it is the MPC, :class:`planners.mpc.MPCPlanner`.) ``StackelbergPlanner``
is its older name: with the default decision model it is the paper's Stackelberg host.
"""

from __future__ import annotations

import inspect
import math
import time
from dataclasses import dataclass, field, replace
from typing import Callable, Mapping

import numpy as np

from planners import costs
from planners.game import HostDecision, PreparedTables, Side, Situation, bounding_lanes, decide, prepare_tables
from planners.mpc import MPCConfig, MPCPlanner, PlanningProblem, PlanResult
from planners.params import GameConfig
from planners.potential_field import VehicleFieldSource
from styles import get_style

from stackelberg_env.agents.responses import ResponseModel, StyleResponseModel
from stackelberg_env.agents.safety import lateral_guard, safe_accel_limit
from stackelberg_env.sim.commands import HostCommand
from stackelberg_env.sim.perception import HostContext, host_context
from stackelberg_env.sim.world import World, lane_end_ahead

__all__ = ["DecisionPlanner", "StackelbergPlanner", "HostStep", "PlannerStats"]


@dataclass
class PlannerStats:
    """Wall-clock timings of the host planner (kept out of ``infos`` so seeded runs stay identical)."""

    step_s: list[float] = field(default_factory=list)
    mpc_s: list[float] = field(default_factory=list)
    clarabel_s: list[float] = field(default_factory=list)

    def median_ms(self) -> float:
        return float(np.median(self.step_s) * 1e3) if self.step_s else 0.0


@dataclass(frozen=True)
class HostStep:
    """One step of the host planner: the command and how it came about."""

    command: HostCommand
    decision: HostDecision
    plan: PlanResult
    fig7_iterations: int
    follower_of_side: dict[int, int]
    safety_limit: float = math.inf  # the safety rule's cap on a_x this step [m/s^2] (inf: none)


def _taking_tables(model: "Callable[..., HostDecision]") -> "Callable[..., HostDecision]":
    """``model`` as a call with the ``tables`` keyword of :class:`planners.game.HostDecisionModel`:
    a model written before it (``(situation, game, responses)``) is wrapped to ignore them."""
    try:
        params = inspect.signature(model).parameters
    except (TypeError, ValueError):
        return model
    if "tables" in params or any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()):
        return model
    return lambda situation, game, responses, tables=None: model(situation, game, responses)


class DecisionPlanner:
    """The host's integrated decision + MPC policy (Fig. 7).

    game : decision-game parameters (GameConfig)
    mpc : MPC parameters (MPCConfig)
    response_model : how followers are anticipated (default: their styles)
    fig7_iterations : cap on decide -> plan -> decide rounds per step
    field_range : vehicles farther than this along X are left out of the potential field [m]
    decision_model : a :class:`planners.game.HostDecisionModel`, ``(situation, game, responses, *,
        tables) -> HostDecision`` (default: the paper's :func:`planners.game.decide`; the Nash and
        level-k hosts plug theirs in here). Every round of a step's Fig. 7 loop passes it the same
        :class:`~planners.game.PreparedTables`; a model without the ``tables`` keyword is called
        without them.
    """

    def __init__(
        self,
        game: GameConfig | None = None,
        mpc: MPCConfig | None = None,
        response_model: ResponseModel | None = None,
        fig7_iterations: int = 3,
        field_range: float = 80.0,
        decision_model: "Callable[..., HostDecision] | None" = None,
    ) -> None:
        if isinstance(fig7_iterations, bool) or not isinstance(fig7_iterations, int) or fig7_iterations < 1:
            raise ValueError(f"fig7_iterations must be an integer >= 1, got {fig7_iterations!r}")
        self.game = game or GameConfig()
        self.mpc = MPCPlanner(mpc or MPCConfig())
        self.response_model = response_model or StyleResponseModel()
        self.fig7_iterations = fig7_iterations
        self.field_range = field_range
        self.decision_model = decision_model or decide
        self._decide_with_tables = _taking_tables(self.decision_model)
        self._host_grid = self.game.host_grid()
        self._prepared: PreparedTables | None = None
        self.stats = PlannerStats()
        self.reset()

    def reset(self) -> None:
        self._last_plan: PlanResult | None = None
        self._lateral: dict[int, float] = {}
        self._latched: tuple[int, frozenset] = (0, frozenset())  # (host lane, lanes whose leader bounded v_bar)

    def after_cycle(self, world: World, command: HostCommand, applied: Mapping[str, float]) -> None:
        """Nothing to learn: this host is told the followers' styles (see the belief host for inference)."""

    def _tables(self, situation: Situation, predicted: dict) -> PreparedTables:
        """The step's prepared tables (everything but the MPC's a_y feedback,
        :func:`planners.game.prepare_tables`), made at the step's first decision."""
        if self._prepared is None:
            self._prepared = prepare_tables(situation, self.game, predicted)
        return self._prepared

    def _decide(self, world: World, ctx, situation, predicted: dict) -> HostDecision:
        """One decision of the Fig. 7 loop (a hook for hosts that decide differently, e.g. with beliefs):
        the model on the step's prepared tables, the same numbers as without them."""
        return self._decide_with_tables(situation, self.game, predicted, tables=self._tables(situation, predicted))

    def _with_latch(self, ctx: HostContext) -> HostContext:
        """The context with the lanes whose leader bounded v_bar at the previous step (the gap-aware
        eq. (10)'s hysteresis, :func:`planners.game.bounding_lanes`); none after a lane change."""
        lane, latched = self._latched
        if not latched or lane != ctx.situation.lane:
            return ctx
        return HostContext(replace(ctx.situation, latched=latched), ctx.followers)

    def _obstacles(self, world: World, decision: HostDecision, followers: dict[int, int]) -> VehicleFieldSource | None:
        found = self._vehicle_sources(world, decision, followers)
        ends = []
        for lane in _lanes_under(world, 0):
            end = lane_end_ahead(world, 0, lane)
            if end is not None and end - float(world.x[0]) <= self.field_range:
                ends.append((lane, end))
        if not ends:
            return found
        # the end of each lane under the host (its centre's lane, and a lane its side is still over
        # while it leaves one that ends): a standing vehicle's field (normal style), rear at the end
        n_p = self.mpc.config.n_p
        xs = np.array([[end + 0.5 * float(world.length[0])] * n_p for _, end in ends])
        ys = np.array([[float(world.road.lane_center(lane))] * n_p for lane, _ in ends])
        vs, shape = np.zeros_like(xs), (get_style("normal").field,) * len(ends)
        if found is None:
            return VehicleFieldSource(xs, ys, vs, shape)
        return VehicleFieldSource(np.vstack([found.x, xs]), np.vstack([found.y, ys]), np.vstack([found.v, vs]), found.shapes + shape)

    def _vehicle_sources(self, world: World, decision: HostDecision, followers: dict[int, int]) -> VehicleFieldSource | None:
        cfg = self.mpc.config
        idx = (np.flatnonzero(np.abs(world.x[1:] - world.x[0]) <= self.field_range) + 1).tolist()
        if not idx:
            return None
        t = cfg.dt * np.arange(1, cfg.n_p + 1)
        accel = np.zeros(len(idx))
        sides = (decision.alpha,) if decision.alpha != 0 else decision.intention
        for side in sides:
            if side in followers and side in decision.responses and followers[side] in idx:
                accel[idx.index(followers[side])] = decision.responses[side]
        x0, v0 = world.x[idx], world.v[idx]
        xs = costs.predict_rows(x0, v0, accel, t, float(world.speed_limit))[0]
        ys = np.repeat(world.y[idx][:, None], cfg.n_p, axis=1)
        vs = np.repeat(world.v[idx][:, None], cfg.n_p, axis=1)
        return VehicleFieldSource(xs, ys, vs, tuple(world.styles[j].field for j in idx))

    def _plan(self, world: World, decision: HostDecision, followers: dict[int, int]) -> PlanResult:
        lane = int(world.lanes()[0]) + decision.alpha
        problem = PlanningProblem(
            state=np.array([world.v[0], world.phi[0], world.x[0], world.y[0]]),
            a_x=decision.accel,
            target_y=float(world.road.lane_center(lane)),
            road=world.road,
            obstacles=self._obstacles(world, decision, followers),
            v_max=float(world.speed_limit),
            u_prev=float(self._last_plan.a_y) if self._last_plan is not None else _steady_a_y(world),
        )
        plan = self.mpc.plan(problem, warm_start=self._last_plan)
        self.stats.mpc_s.append(plan.wall_time_s)
        self.stats.clarabel_s.append(plan.solver_time_s)
        return plan

    def decision_inputs(self, world: World) -> tuple[HostContext, dict]:
        """What the host decides on in ``world`` at the start of :meth:`act`: its context (the
        Situation with the hysteresis latch, and which vehicle follows on each side) and the
        followers' predicted responses per side over the host's a_x grid. Reads the host's state
        (its MPC a_y feedback and latch), changes nothing."""
        weights_of = lambda j: self.response_model.weights_of(world, j)  # noqa: E731
        ctx = self._with_latch(host_context(world, self.game, weights_of, self._lateral))
        predicted = {}
        for side, j in ctx.followers.items():
            # counterfactual lateral acceleration of a change toward `side` (Y grows to the left)
            a_y = -side * self._lateral.get(side, self.game.nominal_lateral_accel)
            r = self.response_model.predict_responses(world, j, side, self._host_grid, a_y, self.game)
            if r is not None:
                predicted[side] = r
        return ctx, predicted

    def act(self, world: World) -> HostStep:
        start = time.perf_counter()
        ctx, predicted = self.decision_inputs(world)
        self._prepared = None
        decision = self._decide(world, ctx, ctx.situation, predicted)
        plan = self._plan(world, decision, ctx.followers)
        iterations = 1
        while iterations < self.fig7_iterations:
            if decision.alpha != 0:
                self._lateral[decision.alpha] = max(plan.rms_lateral_accel, 0.1)
            # only the MPC's lateral-acceleration feedback changed: update the sides, keep the perception
            s = ctx.situation
            situation = Situation(
                s.host, s.lane, s.n_lanes, s.v_max, s.ahead,
                s.left and Side(s.left.follower, s.left.ahead, self._lateral.get(-1)),
                s.right and Side(s.right.follower, s.right.ahead, self._lateral.get(1)),
                s.latched, s.lane_ends,
            )
            ctx = HostContext(situation, ctx.followers)
            new = self._decide(world, ctx, situation, predicted)
            iterations += 1
            if (new.alpha, new.accel) == (decision.alpha, decision.accel):
                decision = new
                break
            decision = new
            plan = self._plan(world, decision, ctx.followers)
        self._last_plan = plan
        self._latched = (ctx.situation.lane, bounding_lanes(ctx.situation, self.game))
        a_x = plan.a_x if plan.source == "brake" else decision.accel
        limit = safe_accel_limit(world, 0, self.game.safety, self.mpc.config.dt)
        a_x = min(a_x, limit)
        a_y = lateral_guard(world, decision.alpha, float(plan.a_y), self.mpc.config.a_y_max)
        command = HostCommand(a_x=float(a_x), a_y=float(a_y), left=-1 in decision.intention, right=1 in decision.intention)
        self.stats.step_s.append(time.perf_counter() - start)
        return HostStep(command, decision, plan, iterations, dict(ctx.followers), limit)


def _steady_a_y(world: World) -> float:
    """The a_y before the first plan: 0 on a straight road; on a bend the a_y that holds the host's
    offset, v^2 kappa / (1 - kappa d) (an episode starts mid-bend, already following it)."""
    if not world.road.curved:
        return 0.0
    v, s, d = float(world.v[0]), float(world.x[0]), float(world.y[0])
    kappa = float(world.road.geometry.curvature(s))
    return v * v * kappa / (1.0 - kappa * d)


# The name of the Fig. 7 loop when the Stackelberg decision was the only model.
StackelbergPlanner = DecisionPlanner


def _lanes_under(world: World, i: int) -> list[int]:
    """The lanes under vehicle ``i``: the lane of its centre first, then the lane of either side of
    its footprint (its centre's Y +- half its width) where that is another lane."""
    centre = int(world.lanes()[i])
    half = 0.5 * float(world.width[i])
    sides = world.road.lane_of(np.array([float(world.y[i]) - half, float(world.y[i]) + half])).tolist()
    return [centre] + sorted({int(s) for s in sides} - {centre})
