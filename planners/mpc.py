"""Convexified MPC path planner over the potential field, Section IV.B-C, eq. (32)-(42).

Model (eq. 32-35): state x = [v_x, phi, X, Y], control u = a_y, the host's a_x
fixed by the decision game; forward-Euler discretization with sampling time
``dt``. Heading rate a_y / v_x uses ``max(v_x, v_min)`` so it stays defined at
standstill (a departure the paper does not need at its highway speeds).

Horizons (eq. 37-39): N_p prediction steps, N_c < N_p free controls, the last
one held to the end of the prediction horizon.

Cost (eq. 40): q_field * sum_i P^c(X_i, Y_i)^2 + q_lateral * sum_i (Y_i - Y_ref)^2
+ r_control * sum_j u_j^2 + r_rate * sum_j (u_j - u_{j-1})^2, with y = P^c the
integrated field of eq. (31) and u_{-1} the a_y applied in the previous step.
Eq. (40) writes u^T R u but calls R the "control input variation weighting
matrix"; we weight both the input and its variation.

Field output relative to the lane (``MPCConfig.field_relative_to_lane``, default on; our
departure from eq. (40)): y = P^c(X, Y) - P^r(Y_ref), the combined field minus the road field of
eq. (30) at the target lane's centre line. The gradient is eq. (31)'s; only the level moves. At
``q_field = 1`` the obstacle vehicles' field was a median 1 % of the plan cost and moved the path
by millimetres; the default ``q_field = 100`` lets it shape the path near a vehicle (see
``planners.field_clearance``). With y = P^c as written, the road edge's field at an outer lane's
centre (about 0.16 at the default road) is not zero, and that weight would also push the host off
the centre of every outer lane (0.22 m already at q_field = 30). Relative to the lane, the road
field is zero at the centre line and still rises toward the marks and edges; ``False`` gives
eq. (40) exactly.

Convexification (our departure from the paper's evolutionary solver, see
DESIGN.md): sequential convex programming. Around the current control guess
the trajectory is linearized (exact in phi, first order in sin/cos phi) and the
field output is linearized (value + analytic gradient), giving a convex
least-squares problem in the control increment, solved as its condensed QP
(Hessian and gradient of the normal equations). A trust region on the increment,
accepted only when the exact (numpy twin) cost decreases, makes it a descent
method; iterations stop when the increment is below ``tolerance`` or after
``max_iterations``.

The QP (condensed: N_c variables, box constraints) and its two solvers live in
:mod:`planners.qp`:

* ``backend="cvxpy"``: the cvxpy Problem with Parameters, ``problem.solve(solver=cp.CLARABEL)``;
* ``backend="fast"`` (default): a persistent Clarabel solver fed the same data
  cvxpy would hand it, receiving only numeric updates.

Within one plan the speed profile v_x (it does not depend on u) and d phi / d u
are computed once and shared by every rollout and linearization of the SCP;
the planner's cost is :func:`true_cost` to the bit (tests/planners/test_fast_paths.py).

Solver outcomes are values (:class:`PlanResult.source`): ``optimal``,
``inaccurate`` (Clarabel's reduced-accuracy success, accepted only after a numpy
check that the plan is finite and within bounds), ``shifted`` (the previous
plan shifted one step, when no solve succeeded), or ``brake`` (hold the lane and
brake at ``brake_decel``, when nothing else is valid).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .qp import ClarabelQP, CvxpyQP, QPSolution
from .potential_field import RoadField, VehicleFieldSource, combined_potential, combined_potential_and_gradient, road_potential

FloatArray = NDArray[np.float64]

__all__ = [
    "MPCConfig", "PlanningProblem", "PlanResult", "rollout", "true_cost", "MPCPlanner", "SOURCES",
    "steering_seed", "needs_more_starts", "extra_seeds", "obstacle_ahead_in_path", "swerve_lowers_cost",
]

SOURCES = ("optimal", "inaccurate", "shifted", "brake")


@dataclass(frozen=True)
class MPCConfig:
    """MPC parameters.

    dt : sampling time Delta T of eq. (35) [s]
    n_p, n_c : prediction and control horizons, eq. (37)-(39), n_p > n_c >= 1
    q_field, q_lateral, r_control : Q1, Q2, R of eq. (40) (scalar times identity)
    field_relative_to_lane : field output y = P^c - P^r(Y_ref) instead of P^c (module docstring)
    r_rate : weight of the control variation (u_j - u_{j-1})^2, see the module docstring
    a_y_max : |u| bound of eq. (41) [m/s^2]
    trust_radius : initial trust-region half-width on the control increment [m/s^2]
    max_iterations : SCP iteration cap, per start
    extra_starts : run the SCP from more starts when :func:`needs_more_starts` says the field
        shapes the plan (lane keeping, the steering seed toward the target lane, and a swerve to
        each side of an obstacle ahead in the path; the cheapest plan is kept). False: one start
    field_share_for_starts : the field term's share of the first start's cost above which the
        extra starts run (see :func:`needs_more_starts`)
    polish_iterations : when the extra starts ran and the cheapest plan stopped at
        ``max_iterations`` without converging, the SCP goes on from it for at most this many more
        iterations (0: no polish)
    qp_max_iterations : Clarabel's interior-point iteration cap per QP (bounds a plan's work)
    tolerance : stop when the accepted increment's max-norm is below this [m/s^2]
    v_min : speed floor in the heading rate a_y / v_x [m/s]
    brake_decel : deceleration of the ``brake`` fallback [m/s^2] (> 0)
    """

    dt: float = 0.1
    n_p: int = 30
    n_c: int = 20
    q_field: float = 100.0
    q_lateral: float = 2.0
    r_control: float = 1.5
    r_rate: float = 30.0
    a_y_max: float = 2.0
    trust_radius: float = 1.0
    max_iterations: int = 8
    extra_starts: bool = True
    field_share_for_starts: float = 0.05
    polish_iterations: int = 24
    qp_max_iterations: int = 50
    tolerance: float = 2e-3
    v_min: float = 1.0
    brake_decel: float = 3.0
    field_relative_to_lane: bool = True

    def __post_init__(self) -> None:
        for name in ("field_relative_to_lane", "extra_starts"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"MPCConfig.{name} must be True or False, got {getattr(self, name)!r}")
        share = self.field_share_for_starts
        if isinstance(share, bool) or not isinstance(share, (int, float)) or not 0.0 <= share <= 1.0:
            raise ValueError(f"MPCConfig.field_share_for_starts must be a number in [0, 1], got {share!r}")
        if isinstance(self.polish_iterations, bool) or not isinstance(self.polish_iterations, int) or not 0 <= self.polish_iterations <= 1000:
            raise ValueError(f"MPCConfig.polish_iterations must be an integer in [0, 1000], got {self.polish_iterations!r}")
        for name in ("n_p", "n_c", "max_iterations", "qp_max_iterations"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= 1000:
                raise ValueError(f"MPCConfig.{name} must be an integer in [1, 1000], got {v!r}")
        if self.n_c >= self.n_p:
            raise ValueError(f"MPCConfig.n_c must be < n_p (eq. 39), got n_c={self.n_c}, n_p={self.n_p}")
        for name in ("dt", "a_y_max", "trust_radius", "tolerance", "v_min", "brake_decel", "r_control"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise ValueError(f"MPCConfig.{name} must be a finite number > 0, got {v!r}")
        for name in ("q_field", "q_lateral", "r_rate"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise ValueError(f"MPCConfig.{name} must be a finite number >= 0, got {v!r}")


@dataclass(frozen=True)
class PlanningProblem:
    """One planning instance.

    state : [v_x, phi, X, Y] now [m/s, rad, m, m]
    a_x : host longitudinal acceleration from the decision [m/s^2]
    target_y : centre line of the target lane delta + alpha [m]
    road : road geometry and field
    obstacles : obstacle-vehicle field sources with arrays of shape (m, n_p):
        their predicted positions at steps 1..n_p (None: no vehicles)
    v_max : speed cap of the host [m/s]
    u_prev : lateral acceleration applied in the previous step, u_{-1} of the variation term [m/s^2]
    """

    state: FloatArray
    a_x: float
    target_y: float
    road: RoadField
    obstacles: VehicleFieldSource | None = None
    v_max: float = 40.0
    u_prev: float = 0.0

    def __post_init__(self) -> None:
        s = np.asarray(self.state, dtype=float)
        if s.shape != (4,):
            raise ValueError(f"PlanningProblem.state must have shape (4,) = [v_x, phi, X, Y], got {s.shape}")
        if not np.isfinite(s).all():
            raise ValueError(f"PlanningProblem.state must be finite, got {s.tolist()}")
        if s[0] < 0:
            raise ValueError(f"PlanningProblem.state[0] (v_x) must be >= 0, got {s[0]}")
        for name in ("a_x", "target_y", "v_max", "u_prev"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating)) or not math.isfinite(v):
                raise ValueError(f"PlanningProblem.{name} must be a finite number, got {v!r}")
        if not 0.0 <= self.target_y <= self.road.width:
            raise ValueError(f"PlanningProblem.target_y must lie on the road [0, {self.road.width}], got {self.target_y}")
        object.__setattr__(self, "state", s)


@dataclass(frozen=True)
class PlanResult:
    """A plan: never None, never NaN.

    controls : u = a_y over the control horizon, shape (n_c,) [m/s^2]
    states : predicted states, shape (n_p + 1, 4), row 0 the current state
    a_x : longitudinal acceleration the plan assumes (the brake fallback overrides it) [m/s^2]
    source : one of SOURCES
    status : last solver status (``"not_run"`` for fallbacks that ran no solve)
    iterations : SCP iterations (QP solves) used
    cost : exact eq. (40) cost of ``controls`` (numpy twin)
    solver_time_s : wall time of the QP solver calls (``time.perf_counter`` around Clarabel's
        ``solve()``), summed over iterations [s]
    wall_time_s : time of the whole plan [s]
    starts : SCP starts that ran (1, or more when :func:`needs_more_starts` asked for them)
    """

    controls: FloatArray
    states: FloatArray
    a_x: float
    source: str
    status: str
    iterations: int
    cost: float
    solver_time_s: float = 0.0
    wall_time_s: float = 0.0
    starts: int = 1

    @property
    def a_y(self) -> float:
        """The control applied now, u(k|k)."""
        return float(self.controls[0])

    @property
    def rms_lateral_accel(self) -> float:
        """RMS of the planned a_y, fed back to the decision game (Fig. 7)."""
        return float(np.sqrt(np.mean(self.controls**2)))


def _hold_matrix(n_p: int, n_c: int) -> FloatArray:
    """E of eq. (37): full control sequence (n_p) from the free one (n_c)."""
    e = np.zeros((n_p, n_c))
    e[np.arange(n_p), np.minimum(np.arange(n_p), n_c - 1)] = 1.0
    return e


@lru_cache(maxsize=8)
def _horizon_indices(n_p: int, n_c: int) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """(index of the control applied at steps 0..n_p-1 (eq. 37), steps 0..n_p), read-only."""
    hold, steps = np.minimum(np.arange(n_p), n_c - 1), np.arange(n_p + 1)
    hold.flags.writeable = False
    steps.flags.writeable = False
    return hold, steps


def rollout(state: ArrayLike, a_x: float, controls: ArrayLike, config: MPCConfig, v_max: float = 40.0) -> FloatArray:
    """Exact discretized model, eq. (35), over n_p steps with u held after n_c (eq. 37).

    Forward Euler of eq. (32): v_{k+1} = v_k + dT a_x (kept in [0, v_max]),
    phi_{k+1} = phi_k + dT a_y,k / max(v_k, v_min), X_{k+1} = X_k + dT v_k cos phi_k,
    Y_{k+1} = Y_k + dT v_k sin phi_k. Written with cumulative sums (same numbers
    as the step-by-step recursion, since a_x is constant over the horizon).
    """
    s = np.asarray(state, dtype=float)
    u = np.asarray(controls, dtype=float)
    n_p, dt = config.n_p, config.dt
    hold_index, steps = _horizon_indices(n_p, config.n_c)
    full = u[hold_index]
    v = np.minimum(np.maximum(s[0] + dt * a_x * steps, 0.0), max(v_max, s[0]))  # np.clip's numbers
    out = np.empty((n_p + 1, 4))
    out[:, 0] = v
    out[0, 1:] = s[1:]
    out[1:, 1] = s[1] + (dt * full / np.maximum(v[:-1], config.v_min)).cumsum()
    phi = out[:-1, 1]
    step = dt * v[:-1]
    out[1:, 2] = s[2] + (step * np.cos(phi)).cumsum()
    out[1:, 3] = s[3] + (step * np.sin(phi)).cumsum()
    return out


def _variation(controls: FloatArray, u_prev: float) -> FloatArray:
    """u_j - u_{j-1} with u_{-1} = u_prev."""
    out = np.empty_like(controls)
    out[0] = controls[0] - u_prev
    out[1:] = controls[1:] - controls[:-1]
    return out


def _stage_terms(
    problem: PlanningProblem, states: FloatArray, controls: FloatArray, config: MPCConfig, field_values: FloatArray | None = None
) -> float:
    """Eq. (40) on a rolled-out trajectory (``field_values`` at steps 1..n_p if already known)."""
    pos_x, pos_y = states[1:, 2], states[1:, 3]
    if field_values is None:
        field_values = combined_potential(pos_x, pos_y, problem.obstacles, problem.road) - _field_level(problem, config)
    lateral = pos_y - problem.target_y
    rate = _variation(controls, problem.u_prev)
    # (x * x).sum() is np.sum(x**2) without the wrappers (same numbers)
    return float(
        config.q_field * (field_values * field_values).sum()
        + config.q_lateral * (lateral * lateral).sum()
        + config.r_control * (controls * controls).sum()
        + config.r_rate * float((rate * rate).sum())
    )


def _field_level(problem: PlanningProblem, config: MPCConfig) -> float:
    """What the field output subtracts: P^r at the target lane's centre line, or 0 (eq. (40) exactly)."""
    if not config.field_relative_to_lane:
        return 0.0
    return float(road_potential(np.asarray(problem.target_y, dtype=float), problem.road))


def true_cost(problem: PlanningProblem, controls: ArrayLike, config: MPCConfig) -> float:
    """Numpy twin of eq. (40) with the exact dynamics and field (what the QP approximates)."""
    u = np.asarray(controls, dtype=float)
    states = rollout(problem.state, problem.a_x, u, config, problem.v_max)
    return _stage_terms(problem, states, u, config)


def steering_seed(problem: PlanningProblem, config: MPCConfig, target_y: float | None = None) -> FloatArray:
    """A start for the SCP that steers toward ``target_y`` (default: the target lane's centre line):
    the control horizon of the lateral PD law a_y = 0.8 (Y_ref - Y) - 1.6 v_x sin(phi) (the brake
    fallback's gains: toward the centre line, damped by the heading), clipped to a_y_max, on the
    model of eq. (35) [m/s^2]. Zero when the host is on ``target_y``, heading straight."""
    v, phi, _, y = (float(q) for q in problem.state)
    goal = problem.target_y if target_y is None else float(target_y)
    seed = np.zeros(config.n_c)
    for k in range(config.n_c):
        seed[k] = min(max(0.8 * (goal - y) - 1.6 * v * math.sin(phi), -config.a_y_max), config.a_y_max)
        y += config.dt * v * math.sin(phi)
        phi += config.dt * seed[k] / max(v, config.v_min)
        v = min(max(v + config.dt * problem.a_x, 0.0), max(problem.v_max, float(problem.state[0])))
    return seed


def needs_more_starts(problem: PlanningProblem, config: MPCConfig, first: "_SCPOutcome", fresh: bool) -> bool:
    """The cheap test for extra SCP starts.

    Extra starts can pay only where the cost has several basins, i.e. where obstacle vehicles'
    fields are a large part of it: at least ``config.field_share_for_starts`` of the first
    start's exact eq. (40) cost. Then they run when

    * the plan is ``fresh``: no usable previous plan, or a new target lane since the last plan
      (a warm start continues the previous plan's basin, which was itself chosen among starts), or
    * the first start stopped where it began (at most one SCP iteration) with an obstacle close
      ahead in its path (:func:`obstacle_ahead_in_path`) and a small swerve to one side lowers the
      exact cost (:func:`swerve_lowers_cost`): the plan is a stationary point that is not a
      minimum, such as the symmetric saddle behind a slow leader, which the SCP (its Gauss-Newton
      model is convex) cannot leave.
    """
    if problem.obstacles is None or not np.isfinite(first.cost) or first.cost <= 0.0:
        return False
    values = first.cache[1]
    if config.q_field * float((values * values).sum()) < config.field_share_for_starts * first.cost:
        return False
    if fresh:
        return True
    return first.iterations <= 1 and obstacle_ahead_in_path(problem, config, first.cache[0]) and swerve_lowers_cost(problem, config, first)


def swerve_lowers_cost(problem: PlanningProblem, config: MPCConfig, first: "_SCPOutcome", size: float = 0.05) -> bool:
    """True when adding a constant lateral acceleration of ``size`` m/s^2 to one side or the
    other (within the bounds) to the plan lowers its exact eq. (40) cost: a direction of descent,
    or of negative curvature at a stationary point, that the plan missed. Two cost evaluations."""
    for sign in (1.0, -1.0):
        probe = np.minimum(np.maximum(first.controls + sign * size, -config.a_y_max), config.a_y_max)
        if true_cost(problem, probe, config) < first.cost - 1e-9 * (1.0 + abs(first.cost)):
            return True
    return False


def obstacle_ahead_in_path(problem: PlanningProblem, config: MPCConfig, states: FloatArray, reach: float = 2.5) -> bool:
    """True when some obstacle vehicle, at some step of the horizon, is ahead of the planned
    position by less than ``reach`` times its field's rho_x (eq. 27: its field has decayed to
    about exp(-reach^2 / 2) beyond) and less than a lane width from it laterally: it blocks the path."""
    obs = problem.obstacles
    if obs is None or obs.x.ndim != 2 or obs.x.shape[1] != config.n_p:
        return False
    dx = obs.x - states[None, 1:, 2]
    dy = np.abs(obs.y - states[None, 1:, 3])
    limit = reach * np.array([shape.rho_x for shape in obs.shapes])[:, None]
    return bool(((dx > 0.0) & (dx < limit) & (dy < problem.road.lane_width)).any())


def extra_seeds(problem: PlanningProblem, config: MPCConfig, first_states: FloatArray) -> list[FloatArray]:
    """The further starts, in a fixed order: lane keeping (u = 0), the steering seed toward the
    target lane's centre (:func:`steering_seed`), and, when an obstacle is ahead in the path
    (:func:`obstacle_ahead_in_path`), a swerve to each side (the steering seed toward half a lane
    left, then right, of the target centre, where that stays on the road). The swerves break a
    symmetric problem's saddle at u = 0 deterministically."""
    seeds = [np.zeros(config.n_c), steering_seed(problem, config)]
    if obstacle_ahead_in_path(problem, config, first_states):
        half = 0.5 * problem.road.lane_width
        for goal in (problem.target_y + half, problem.target_y - half):  # Y grows to the left
            if 0.0 < goal < problem.road.width:
                seeds.append(steering_seed(problem, config, goal))
    return seeds


@dataclass
class _Linearization:
    states: FloatArray
    field: FloatArray
    jac_field: FloatArray
    jac_y: FloatArray


@dataclass(frozen=True)
class _SpeedProfile:
    """Per-plan constants: control index per step (eq. 37), v_x (n_p+1,), max(v_x, v_min) and dt v_x
    at steps 0..n_p-1, dt v_x and -dt v_x at 0..n_p, d phi / d u (n_p+1, n_c), and the field level
    the output subtracts (:func:`_field_level`, which depends on the problem only)."""

    hold_index: NDArray[np.int64]
    v: FloatArray
    floor: FloatArray
    step: FloatArray
    dt_v: FloatArray
    minus_dt_v: FloatArray
    dphi_u: FloatArray
    field_level: float


@dataclass
class _SCPOutcome:
    """Where the SCP loop of :meth:`MPCPlanner.plan` ended (mutable while it runs)."""

    controls: FloatArray
    cost: float
    cache: tuple
    iterations: int = 0
    solver_time: float = 0.0
    status: str = "not_run"
    accepted_any: bool = False
    inaccurate: bool = False
    failed: bool = False
    capped: bool = False


class MPCPlanner:
    """The MPC of eq. (41), convexified and solved by SCP with Clarabel.

    One planner holds one QP solver and re-solves it; it is not thread-safe.
    ``plan`` never raises for numerical trouble.

    config : MPCConfig
    backend : "fast" (persistent Clarabel solver, data updates) or "cvxpy"
        (``problem.solve(solver=cp.CLARABEL)`` each iteration); same model, same answers
    """

    def __init__(self, config: MPCConfig | None = None, backend: str = "fast") -> None:
        if backend not in ("fast", "cvxpy"):
            raise ValueError(f"backend must be 'fast' or 'cvxpy', got {backend!r}")
        self.config = config or MPCConfig()
        self.backend = backend
        c = self.config
        self._hold = _hold_matrix(c.n_p, c.n_c)
        j = np.arange(c.n_p + 1)
        self._strict_lower = (j[:, None] > j[None, :]).astype(float)  # [i, j] = 1 for j < i
        self._diff = np.eye(c.n_c) - np.eye(c.n_c, k=-1)  # (u_j - u_{j-1}) as a matrix on u
        self._h_const = c.r_control * np.eye(c.n_c) + c.r_rate * (self._diff.T @ self._diff)
        self._qp: ClarabelQP | CvxpyQP = (ClarabelQP if backend == "fast" else CvxpyQP)(c.n_c, max_iter=c.qp_max_iterations)
        self._qp_data: tuple[FloatArray, FloatArray, FloatArray, FloatArray] | None = None
        self._last_target_y: float | None = None  # the previous plan's target (a new one makes a plan fresh)

    def _solve_qp(self) -> tuple[FloatArray | None, str, float]:
        """Solve the QP last set by ``_set_qp``: (increment or None, status, solver wall seconds)."""
        assert self._qp_data is not None
        sol: QPSolution = self._qp.solve(*self._qp_data)
        return sol.increment, sol.status, sol.solve_s

    def _speed_profile(self, problem: PlanningProblem) -> _SpeedProfile:
        """What the rollout and the linearization share within one plan (v_x does not depend on u)."""
        c, s = self.config, problem.state
        hold_index, steps = _horizon_indices(c.n_p, c.n_c)
        v = np.minimum(np.maximum(s[0] + c.dt * problem.a_x * steps, 0.0), max(problem.v_max, s[0]))
        floor = np.maximum(v[:-1], c.v_min)
        # phi_j = phi_0 + sum_{l<j} dt u_l / v_l  ->  d phi / d u_free  (n_p+1, n_c)
        dphi_u = (self._strict_lower[:, :-1] * (c.dt / floor)[None, :]) @ self._hold
        return _SpeedProfile(hold_index, v, floor, c.dt * v[:-1], c.dt * v, -c.dt * v, dphi_u, _field_level(problem, c))

    def _rollout(self, problem: PlanningProblem, controls: FloatArray, speed: _SpeedProfile) -> FloatArray:
        """:func:`rollout` with the plan's speed profile precomputed (the same operations, the same numbers)."""
        c, s = self.config, problem.state
        out = np.empty((c.n_p + 1, 4))
        out[:, 0] = speed.v
        out[0, 1:] = s[1:]
        out[1:, 1] = s[1] + (c.dt * controls[speed.hold_index] / speed.floor).cumsum()
        phi = out[:-1, 1]
        out[1:, 2] = s[2] + (speed.step * np.cos(phi)).cumsum()
        out[1:, 3] = s[3] + (speed.step * np.sin(phi)).cumsum()
        return out

    def _evaluate(self, problem: PlanningProblem, controls: FloatArray, speed: _SpeedProfile | None = None) -> tuple[float, tuple]:
        """Exact cost (same numbers as :func:`true_cost`) plus what the next linearization needs."""
        c = self.config
        speed = speed or self._speed_profile(problem)
        states = self._rollout(problem, controls, speed)
        px, py = states[1:, 2], states[1:, 3]
        values, gx, gy = combined_potential_and_gradient(px, py, problem.obstacles, problem.road)
        values = values - speed.field_level
        return _stage_terms(problem, states, controls, c, values), (states, values, gx, gy)

    def _linearize(self, problem: PlanningProblem, controls: FloatArray, cached: tuple | None = None, speed: _SpeedProfile | None = None) -> _Linearization:
        speed = speed or self._speed_profile(problem)
        states, values, gx, gy = cached if cached is not None else self._evaluate(problem, controls, speed)[1]
        phi = states[:, 1]
        # Y_i = Y_0 + sum_{j<i} dt v_j sin phi_j  ->  dY_i/dphi_j = dt v_j cos phi_j (i = 1..n_p)
        jac_y = (self._strict_lower[1:, :] * (speed.dt_v * np.cos(phi))[None, :]) @ speed.dphi_u
        jac_x = (self._strict_lower[1:, :] * (speed.minus_dt_v * np.sin(phi))[None, :]) @ speed.dphi_u
        jac_field = gx[:, None] * jac_x + gy[:, None] * jac_y
        return _Linearization(states, values, jac_field, jac_y)

    def _set_qp(self, problem: PlanningProblem, lin: _Linearization, controls: FloatArray, radius: float) -> None:
        """Normal equations of the linearized eq. (40) in the increment; the control and variation blocks are constant."""
        c = self.config
        resid_y = lin.states[1:, 3] - problem.target_y
        rate_resid = _variation(controls, problem.u_prev)
        hessian = c.q_field * (lin.jac_field.T @ lin.jac_field) + c.q_lateral * (lin.jac_y.T @ lin.jac_y) + self._h_const
        grad = -(
            c.q_field * (lin.jac_field.T @ lin.field)
            + c.q_lateral * (lin.jac_y.T @ resid_y)
            + c.r_control * controls
            + c.r_rate * (self._diff.T @ rate_resid)
        )
        lower = np.maximum(-c.a_y_max - controls, -radius)
        upper = np.minimum(c.a_y_max - controls, radius)
        self._qp_data = (hessian, grad, lower, upper)

    def _valid(self, controls: FloatArray | None) -> bool:
        return controls is not None and bool(np.isfinite(controls).all()) and bool((np.abs(controls) <= self.config.a_y_max + 1e-6).all())

    def shifted(self, previous: PlanResult) -> FloatArray:
        """Previous control sequence shifted one step, last value repeated."""
        u = np.asarray(previous.controls, dtype=float)
        return np.append(u[1:], u[-1])

    def _brake_plan(self, problem: PlanningProblem, start: float, status: str, iterations: int, solver_time: float) -> PlanResult:
        c = self.config
        v, phi, _, y = problem.state
        lane_y = float(problem.road.lane_center(problem.road.lane_of(y)))
        # A lane-keeping PD on lateral offset and lateral speed, then clipped: holds the lane.
        u0 = -0.8 * (y - lane_y) - 1.6 * v * math.sin(phi)
        controls = np.full(c.n_c, float(np.clip(u0, -c.a_y_max, c.a_y_max)))
        controls[1:] *= 0.5
        a_x = -c.brake_decel
        states = rollout(problem.state, a_x, controls, c, problem.v_max)
        cost = _stage_terms(problem, states, controls, c)
        return PlanResult(controls, states, a_x, "brake", status, iterations, cost, solver_time, time.perf_counter() - start)

    def _initial_guess(self, warm_start: PlanResult | ArrayLike | None) -> FloatArray:
        c = self.config
        if isinstance(warm_start, PlanResult) and warm_start.source in ("optimal", "inaccurate", "shifted"):
            guess = self.shifted(warm_start)
        elif warm_start is not None and not isinstance(warm_start, PlanResult):
            guess = np.asarray(warm_start, dtype=float).reshape(c.n_c)
        else:
            guess = np.zeros(c.n_c)
        # NaN -> 0, then into the bounds (np.clip(np.nan_to_num(...)) without the wrappers)
        return np.minimum(np.maximum(np.where(np.isnan(guess), 0.0, guess), -c.a_y_max), c.a_y_max)

    def _scp(self, problem: PlanningProblem, controls: FloatArray, cap: int | None = None) -> _SCPOutcome:
        """Trust-region SCP from ``controls`` (module docstring): linearize, solve the QP, accept on
        descent; at most ``cap`` iterations (default ``max_iterations``). ``capped`` says it stopped
        at the cap rather than converged."""
        c = self.config
        cap = c.max_iterations if cap is None else cap
        speed = self._speed_profile(problem)
        out = _SCPOutcome(controls, *self._evaluate(problem, controls, speed))
        radius = c.trust_radius
        out.capped = True
        while out.iterations < cap:
            self._set_qp(problem, self._linearize(problem, out.controls, out.cache, speed), out.controls, radius)
            out.iterations += 1
            try:
                delta, out.status, t_solve = self._solve_qp()
            except Exception as exc:  # the solver itself failed: a value, not a crash
                delta, out.status, t_solve = None, f"solver_error: {type(exc).__name__}", 0.0
            out.solver_time += t_solve
            if out.status not in ("optimal", "optimal_inaccurate") or delta is None or not np.isfinite(delta).all():
                out.failed = True
                break
            candidate = np.clip(out.controls + delta, -c.a_y_max, c.a_y_max)
            cand_cost, cand_cache = self._evaluate(problem, candidate, speed)
            step = float(np.max(np.abs(candidate - out.controls)))
            if np.isfinite(cand_cost) and cand_cost <= out.cost + 1e-9 * (1.0 + abs(out.cost)):
                improvement = out.cost - cand_cost
                out.controls, out.cost, out.cache = candidate, cand_cost, cand_cache
                out.accepted_any = True
                out.inaccurate = out.inaccurate or out.status == "optimal_inaccurate"
                radius = min(2.0 * radius, 2.0 * c.a_y_max) if step > 0.5 * radius else radius
                if step < c.tolerance or improvement <= 1e-6 * (1.0 + abs(out.cost)):
                    out.capped = False
                    break
            else:
                radius *= 0.4
                if radius < c.tolerance:
                    out.capped = False
                    break
        out.capped = out.capped and not out.failed
        return out

    def _best_of_starts(self, problem: PlanningProblem, guess: FloatArray, first: _SCPOutcome, fresh: bool) -> tuple[_SCPOutcome, int]:
        """The cheapest SCP outcome over ``first`` (the SCP from ``guess``) and, when
        :func:`needs_more_starts` asks for them, the :func:`extra_seeds` that differ from the
        starts before them (ties keep the earlier start); and how many starts ran."""
        if not (self.config.extra_starts and needs_more_starts(problem, self.config, first, fresh)):
            return first, 1
        best, runs, tried = first, 1, [guess]
        for seed in extra_seeds(problem, self.config, first.cache[0]):
            if any(np.array_equal(seed, other) for other in tried):  # the same start gives the same plan
                continue
            tried.append(seed)
            out = self._scp(problem, seed)
            runs += 1
            if out.accepted_any and not out.failed and np.isfinite(out.cost) and out.cost < best.cost - 1e-9 * (1.0 + abs(best.cost)):
                iterations, solver_time = best.iterations, best.solver_time
                best = out
                best.iterations, best.solver_time = best.iterations + iterations, best.solver_time + solver_time
            else:
                best.iterations += out.iterations
                best.solver_time += out.solver_time
        if best.capped and self.config.polish_iterations > 0:  # the kept plan had not converged: go on from it
            more = self._scp(problem, best.controls, self.config.polish_iterations)
            iterations, solver_time = best.iterations + more.iterations, best.solver_time + more.solver_time
            if more.accepted_any and not more.failed and np.isfinite(more.cost) and more.cost <= best.cost:
                more.inaccurate = more.inaccurate or best.inaccurate
                best = more
            best.iterations, best.solver_time = iterations, solver_time
        return best, runs

    def plan(self, problem: PlanningProblem, warm_start: PlanResult | ArrayLike | None = None) -> PlanResult:
        """Plan the path for ``problem``; ``warm_start`` is the previous plan (shifted here) or a control guess.

        The SCP runs from the warm start first; when the field shapes that plan
        (:func:`needs_more_starts`) it runs again from :func:`extra_seeds` and keeps the cheapest.
        ``iterations`` and ``solver_time_s`` count every start; ``starts`` says how many ran.
        """
        start = time.perf_counter()
        c = self.config
        previous = warm_start if isinstance(warm_start, PlanResult) else None
        fresh = not (isinstance(warm_start, PlanResult) and warm_start.source in ("optimal", "inaccurate", "shifted"))
        fresh = fresh or self._last_target_y != problem.target_y
        self._last_target_y = problem.target_y
        guess = self._initial_guess(warm_start)
        out, starts = self._scp(problem, guess), 1
        if not out.failed or out.accepted_any:
            out, starts = self._best_of_starts(problem, guess, out, fresh)
        if out.failed and not out.accepted_any:
            if previous is not None and previous.source != "brake" and self._valid(self.shifted(previous)):
                u = self.shifted(previous)
                states = rollout(problem.state, problem.a_x, u, c, problem.v_max)
                cost = _stage_terms(problem, states, u, c)
                if np.isfinite(cost):
                    return PlanResult(u, states, problem.a_x, "shifted", out.status, out.iterations, cost, out.solver_time, time.perf_counter() - start)
            return self._brake_plan(problem, start, out.status, out.iterations, out.solver_time)
        states = out.cache[0]
        if not (self._valid(out.controls) and np.isfinite(states).all() and np.isfinite(out.cost)):
            return self._brake_plan(problem, start, out.status, out.iterations, out.solver_time)
        source = "inaccurate" if out.inaccurate else "optimal"
        status = f"{out.status} (after {out.iterations - 1} accepted iterations)" if out.failed else out.status
        return PlanResult(out.controls, states, problem.a_x, source, status, out.iterations, out.cost, out.solver_time, time.perf_counter() - start, starts)
