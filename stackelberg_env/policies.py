"""Built-in policies: style-driven followers and the Stackelberg host (Section V.C, Fig. 7).

Both work on a :class:`~stackelberg_env.world.World` snapshot and the host's
committed command, so they can be used without the PettingZoo layer.

Followers (:class:`StyleFollowerPolicy`). When the host signals a change into
the follower's lane and the follower is that side's obstacle vehicle, it plays
its best response of eq. (22): the acceleration on Phi^2 minimizing its
style-weighted cost eq. (12)-(20) given the committed host acceleration. Any
other time it is a car follower: the same cost with alpha = 0 (eq. 13 against
its own vehicle ahead) and its cruise speed as v^max of eq. (19), so it keeps
its speed unless it must brake. This is how the paper's V1 "moves forward at a
constant speed at first" and reacts "if it finds HV has a lane change
intention" (Section VI.B). Vehicles marked non-reactive keep their speed.

Host (:class:`StackelbergPlanner`). Decide (eq. 21-25) -> plan with the MPC
(eq. 32-42) toward lane delta + alpha* at a_x* -> feed the plan's lateral
acceleration back into the decision's comfort term eq. (8) -> decide again,
until (alpha, a_x) repeats or ``fig7_iterations`` is reached.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Protocol

import numpy as np

from planners import costs
from planners.mpc import MPCConfig, MPCPlanner, PlanningProblem, PlanResult
from planners.params import GameConfig
from planners.potential_field import VehicleFieldSource
from planners.stackelberg import Car, Follower, StackelbergDecision, decide, follower_cost_grid
from styles import Weights

from .perception import follower_engaged, host_context, nearest_ahead
from .world import World

__all__ = ["HostCommand", "ResponseModel", "StyleResponseModel", "PolicyResponseModel", "StyleFollowerPolicy", "StackelbergPlanner", "HostStep", "PlannerStats"]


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


class ResponseModel(Protocol):
    """How the host (leader) anticipates a follower in its game.

    ``weights_of`` gives the Table II weights it attributes to the follower (used by the
    style best response of eq. 22); ``predict_responses`` may instead return the follower's
    acceleration for every candidate host acceleration (None: use the style best response).
    """

    def weights_of(self, world: World, index: int) -> Weights: ...

    def predict_responses(
        self, world: World, index: int, side: int, host_accels: np.ndarray, a_y: float, game: GameConfig
    ) -> np.ndarray | None: ...


class StyleResponseModel:
    """Default response model: each follower best-responds with its own style's weights."""

    def weights_of(self, world: World, index: int) -> Weights:
        return world.styles[index].weights

    def predict_responses(self, world: World, index: int, side: int, host_accels: np.ndarray, a_y: float, game: GameConfig) -> None:
        return None


class PolicyResponseModel:
    """Anticipate plugged-in followers by asking their own policies (issue: learned followers).

    For every candidate host acceleration of a lane-change option, the model builds the
    observation the follower *would* see if the host committed that decision (the
    counterfactual observation, including the announced lane change) and queries the
    follower's policy. Policies that accept a batch (an (n, obs_dim) array giving n actions)
    are called once per option; others once per candidate (detected on first use).

    policies : vehicle name ("V2") -> callable ``observation -> action`` or object with ``act``
    discrete : the policies output indices into Phi^2 instead of accelerations
    fallback : response model for the other followers (default: their styles)
    """

    def __init__(self, policies: "dict[str, object]", discrete: bool = False, fallback: "ResponseModel | None" = None) -> None:
        self.policies = {name: (p.act if hasattr(p, "act") and callable(p.act) else p) for name, p in policies.items()}
        for name, p in self.policies.items():
            if not callable(p):
                raise ValueError(f"policy for {name!r} must be callable or have an act(observation) method")
        self.discrete = discrete
        self.fallback = fallback or StyleResponseModel()
        self._batched: dict[str, bool] = {}
        self.calls = 0

    def weights_of(self, world: World, index: int) -> Weights:
        return self.fallback.weights_of(world, index)

    def _decode(self, actions, n: int, game: GameConfig, name: str = "") -> np.ndarray:
        a = np.asarray(actions)
        if a.dtype.kind not in "iuf" or not np.all(np.isfinite(a)):
            raise ValueError(f"the policy of {name} returned {a.tolist()!r} on counterfactual observations; it must return finite actions")
        if self.discrete:
            grid = game.follower_grid()
            return grid[np.clip(a.reshape(n).astype(int), 0, grid.size - 1)]
        return np.clip(a.astype(float).reshape(n, -1)[:, 0], game.follower_accel_min, game.follower_accel_max)

    def predict_responses(self, world: World, index: int, side: int, host_accels: np.ndarray, a_y: float, game: GameConfig) -> np.ndarray | None:
        from .observation import build_observation

        name = world.names[index]
        policy = self.policies.get(name)
        if policy is None:
            return self.fallback.predict_responses(world, index, side, host_accels, a_y, game)
        obs = np.stack([build_observation(world, index, (side,), float(a), a_y, game) for a in host_accels])
        n = len(host_accels)
        if self._batched.get(name, True):
            try:
                out = np.asarray(policy(obs))
                self.calls += 1
                if out.shape[0] == n and out.size in (n, n * (out.size // n)):
                    self._batched[name] = True
                    return self._decode(out, n, game, name)
            except Exception:  # a policy that only takes single observations
                pass
            self._batched[name] = False
        self.calls += n
        return self._decode(np.array([np.asarray(policy(o)).reshape(-1)[0] for o in obs]), n, game, name)


def cruise_limit(world: World, index: int, engaged: bool) -> float:
    """v^max of eq. (19) for a follower: the lane's speed limit while engaged; otherwise the speed it
    cruises at, max(current speed, its desired speed), capped by the limit (it keeps its speed)."""
    if engaged:
        return float(world.speed_limit)
    return float(max(min(max(world.v[index], world.cruise_speed[index]), world.speed_limit), 1e-6))


class StyleFollowerPolicy:
    """Acceleration of an obstacle vehicle from its style-weighted cost, eq. (12)-(20)."""

    def __init__(self, game: GameConfig | None = None) -> None:
        self.game = game or GameConfig()
        self._grid = self.game.follower_grid()
        self._t = self.game.sample_times()

    def cost_grid(self, world: World, index: int, command: HostCommand, weights: Weights | None = None) -> tuple[np.ndarray, bool]:
        """Horizon-averaged cost of every candidate acceleration, and whether the follower is engaged."""
        weights = world.styles[index].weights if weights is None else weights
        engaged = follower_engaged(world, index, command.intention, self.game)
        lane = int(world.lanes()[index])
        exclude = (index, 0) if engaged else (index,)
        ahead = nearest_ahead(world, lane, float(world.x[index]), exclude=exclude)
        ahead_car = None if ahead is None else Car(float(world.x[ahead]), float(world.v[ahead]))
        me = Follower(Car(float(world.x[index]), float(world.v[index])), weights, ahead=ahead_car)
        v_limit = cruise_limit(world, index, engaged)
        hx, hv = costs.predict_longitudinal(world.x[0], world.v[0], command.a_x, self._t, world.speed_limit)
        total, _ = follower_cost_grid(me, hx, hv, self._t, self._grid, v_limit, self.game, engaged, v_cap=float(world.speed_limit))
        return total.mean(axis=-1), engaged

    def act(self, world: World, index: int, command: HostCommand) -> float:
        """Best response [m/s^2]; ties go to the smallest |a|."""
        if not world.reactive[index]:
            return 0.0
        cost, _ = self.cost_grid(world, index, command)
        best = cost.min()
        ties = np.flatnonzero(cost <= best + self.game.tie_tolerance * (1.0 + abs(best)))
        return float(self._grid[ties[np.argmin(np.abs(self._grid[ties]))]])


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
    decision: StackelbergDecision
    plan: PlanResult
    fig7_iterations: int
    follower_of_side: dict[int, int]


class StackelbergPlanner:
    """The host's integrated decision + MPC policy (Fig. 7).

    game : decision-game parameters (GameConfig)
    mpc : MPC parameters (MPCConfig)
    response_model : how followers are anticipated (default: their styles)
    fig7_iterations : cap on decide -> plan -> decide rounds per step
    field_range : vehicles farther than this along X are left out of the potential field [m]
    """

    def __init__(
        self,
        game: GameConfig | None = None,
        mpc: MPCConfig | None = None,
        response_model: ResponseModel | None = None,
        fig7_iterations: int = 3,
        field_range: float = 80.0,
    ) -> None:
        if isinstance(fig7_iterations, bool) or not isinstance(fig7_iterations, int) or fig7_iterations < 1:
            raise ValueError(f"fig7_iterations must be an integer >= 1, got {fig7_iterations!r}")
        self.game = game or GameConfig()
        self.mpc = MPCPlanner(mpc or MPCConfig())
        self.response_model = response_model or StyleResponseModel()
        self.fig7_iterations = fig7_iterations
        self.field_range = field_range
        self.stats = PlannerStats()
        self.reset()

    def reset(self) -> None:
        self._last_plan: PlanResult | None = None
        self._lateral: dict[int, float] = {}

    def _obstacles(self, world: World, decision: StackelbergDecision, followers: dict[int, int]) -> VehicleFieldSource | None:
        cfg = self.mpc.config
        idx = [j for j in range(1, world.n) if abs(world.x[j] - world.x[0]) <= self.field_range]
        if not idx:
            return None
        t = cfg.dt * np.arange(1, cfg.n_p + 1)
        accel = np.zeros(len(idx))
        sides = (decision.alpha,) if decision.alpha != 0 else decision.intention
        for side in sides:
            if side in followers and side in decision.responses and followers[side] in idx:
                accel[idx.index(followers[side])] = decision.responses[side]
        xs, _ = costs.predict_longitudinal(world.x[idx][:, None], world.v[idx][:, None], accel[:, None], t[None, :], world.speed_limit)
        ys = np.repeat(world.y[idx][:, None], cfg.n_p, axis=1)
        vs = np.repeat(world.v[idx][:, None], cfg.n_p, axis=1)
        return VehicleFieldSource(xs, ys, vs, tuple(world.styles[j].field for j in idx))

    def _plan(self, world: World, decision: StackelbergDecision, followers: dict[int, int]) -> PlanResult:
        lane = int(world.lanes()[0]) + decision.alpha
        problem = PlanningProblem(
            state=np.array([world.v[0], world.phi[0], world.x[0], world.y[0]]),
            a_x=decision.accel,
            target_y=float(world.road.lane_center(lane)),
            road=world.road,
            obstacles=self._obstacles(world, decision, followers),
            v_max=float(world.speed_limit),
            u_prev=float(self._last_plan.a_y) if self._last_plan is not None else 0.0,
        )
        plan = self.mpc.plan(problem, warm_start=self._last_plan)
        self.stats.mpc_s.append(plan.wall_time_s)
        self.stats.clarabel_s.append(plan.solver_time_s)
        return plan

    def act(self, world: World) -> HostStep:
        start = time.perf_counter()
        weights_of = lambda j: self.response_model.weights_of(world, j)  # noqa: E731
        ctx = host_context(world, self.game, weights_of, self._lateral)
        predicted = {}
        grid = self.game.host_grid()
        for side, j in ctx.followers.items():
            # counterfactual lateral acceleration of a change toward `side` (Y grows to the left)
            a_y = -side * self._lateral.get(side, self.game.nominal_lateral_accel)
            r = self.response_model.predict_responses(world, j, side, grid, a_y, self.game)
            if r is not None:
                predicted[side] = r
        decision = decide(ctx.situation, self.game, predicted)
        plan = self._plan(world, decision, ctx.followers)
        iterations = 1
        while iterations < self.fig7_iterations:
            if decision.alpha != 0:
                self._lateral[decision.alpha] = max(plan.rms_lateral_accel, 0.1)
            # only the MPC's lateral-acceleration feedback changed: update the sides, keep the perception
            situation = replace(
                ctx.situation,
                left=ctx.situation.left and replace(ctx.situation.left, lateral_accel=self._lateral.get(-1)),
                right=ctx.situation.right and replace(ctx.situation.right, lateral_accel=self._lateral.get(1)),
            )
            ctx = replace(ctx, situation=situation)
            new = decide(situation, self.game, predicted)
            iterations += 1
            if (new.alpha, new.accel) == (decision.alpha, decision.accel):
                decision = new
                break
            decision = new
            plan = self._plan(world, decision, ctx.followers)
        self._last_plan = plan
        a_x = plan.a_x if plan.source == "brake" else decision.accel
        command = HostCommand(a_x=float(a_x), a_y=float(plan.a_y), left=-1 in decision.intention, right=1 in decision.intention)
        self.stats.step_s.append(time.perf_counter() - start)
        return HostStep(command, decision, plan, iterations, dict(ctx.followers))
