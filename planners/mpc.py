"""Convexified MPC path planner over the potential field, Section IV.B-C, eq. (32)-(42).

Model (eq. 32-35): state x = [v_x, phi, X, Y], control u = a_y, the host's a_x
fixed by the decision game; forward-Euler discretization with sampling time
``dt``. Heading rate a_y / v_x uses ``max(v_x, v_min)`` so it stays defined at
standstill (a departure the paper does not need at its highway speeds).

On a curved road (issue 26, :mod:`planners.road`; the state is [v_x, phi, s, d] in the road's
frame, phi relative to its tangent) the model is rolled out in the plane from the host's pose with
the absolute heading, X and Y advancing along the mid-step heading, and mapped back to (s, d)
(:func:`planners.mpc_model.rollout`): eq. (32) with s' = v cos(phi) / (1 - kappa d),
phi' = a_y / v - kappa s'. The linearization chains the plane's Jacobians with the road map's
(ds = t . dP / (1 - kappa d), dd = n . dP); eq. (40)'s control term weighs a_y minus the a_y the
bend asks for along the target lane (:func:`planners.mpc_model.control_reference`); a warm start is
shifted as its deviation from that a_y. While the whole horizon lies on one piece of the road the
maps use that piece's numbers (:class:`planners.road.Piece`). A straight road runs the paper's
model, the same operations and numbers as before.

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
``stackelberg_env.experiments.field_clearance``). With y = P^c as written, the road edge's field at an outer lane's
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
the planner's cost is :func:`true_cost` to the bit (tests/planners/test_mpc_hot_paths_match_reference.py).

Solver outcomes are values (:class:`PlanResult.source`): ``optimal``,
``inaccurate`` (Clarabel's reduced-accuracy success, accepted only after a numpy
check that the plan is finite and within bounds), ``shifted`` (the previous
plan shifted one step, when no solve succeeded), or ``brake`` (hold the lane and
brake at ``brake_decel``, when nothing else is valid).

Modules: the model, problem and cost (eq. 32-40) are in :mod:`planners.mpc_model`, the extra SCP
starts in :mod:`planners.mpc_starts`; this module holds the planner and re-exports their public
names (``from planners.mpc import MPCConfig, true_cost, steering_seed`` as always).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .mpc_model import (
    SOURCES,
    FloatArray,
    MPCConfig,
    PlanningProblem,
    PlanResult,
    _field_level,
    _hold_matrix,
    _horizon_indices,
    _stage_terms,
    _variation,
    control_reference,
    curved_states,
    horizon_piece,
    projection_hint,
    plane_pose,
    road_accel,
    rollout,
    true_cost,
)
from .mpc_starts import SCPOutcome, best_of_starts, extra_seeds, needs_more_starts, obstacle_ahead_in_path, steering_seed, swerve_lowers_cost
from .potential_field import combined_potential_and_gradient
from .qp import ClarabelQP, CvxpyQP, QPSolution
from .road import Piece

__all__ = [
    "MPCConfig", "PlanningProblem", "PlanResult", "rollout", "true_cost", "MPCPlanner", "SOURCES",
    "steering_seed", "needs_more_starts", "extra_seeds", "obstacle_ahead_in_path", "swerve_lowers_cost",
]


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
    bend: "_Bend | None" = None  # on a curved road: what its rollouts and linearizations add


@dataclass(frozen=True)
class _Bend:
    """Per-plan constants on a curved road: the host's [heading, X, Y] in the plane
    (:func:`~planners.mpc_model.plane_pose`), eq. (40)'s control reference
    (:func:`~planners.mpc_model.control_reference`), the road's piece the whole horizon lies on
    (:func:`~planners.mpc_model.horizon_piece`, or None) and d (mid-step heading) / d u (n_p+1, n_c),
    its last row 0 (never used)."""

    pose: FloatArray
    u_ref: FloatArray
    piece: Any
    dphi_mid: FloatArray
    hint: tuple  # mpc_model.projection_hint


def _brake_plan(problem: PlanningProblem, config: MPCConfig, start: float, status: str, iterations: int, solver_time: float) -> PlanResult:
    """The ``brake`` fallback: hold the lane and brake at ``config.brake_decel`` (``start``: the plan's
    ``time.perf_counter`` at its start)."""
    c = config
    v, phi, _, y = problem.state
    lane_y = float(problem.road.lane_center(problem.road.lane_of(y)))
    # A lane-keeping PD on lateral offset and lateral speed, then clipped: holds the lane.
    u0 = -0.8 * (y - lane_y) - 1.6 * v * math.sin(phi)
    controls = np.full(c.n_c, float(np.clip(u0, -c.a_y_max, c.a_y_max)))
    controls[1:] *= 0.5
    a_x = -c.brake_decel
    if problem.road.curved:  # plus the a_y that follows the road (mpc_model.road_accel)
        controls = np.clip(controls + road_accel(problem.road, np.tile(problem.state, (c.n_c, 1)), c.n_c), -c.a_y_max, c.a_y_max)
    states = rollout(problem.state, a_x, controls, c, problem.v_max, problem.road)
    cost = _stage_terms(problem, states, controls, c)
    return PlanResult(controls, states, a_x, "brake", status, iterations, cost, solver_time, time.perf_counter() - start, road=_bent(problem.road))


def _profile_rollout(c: MPCConfig, problem: PlanningProblem, controls: FloatArray, speed: _SpeedProfile) -> FloatArray:
    """:meth:`MPCPlanner._rollout`: :func:`rollout` on the speed profile ``speed``."""
    s, bend = problem.state, speed.bend
    start = s[1:] if bend is None else bend.pose
    out = np.empty((c.n_p + 1, 4))
    out[:, 0] = speed.v
    out[0, 1:] = start
    out[1:, 1] = start[0] + (c.dt * controls[speed.hold_index] / speed.floor).cumsum()
    phi = out[:-1, 1] if bend is None else 0.5 * (out[:-1, 1] + out[1:, 1])  # a bend: mid-step (mpc_model.rollout)
    out[1:, 2] = start[1] + (speed.step * np.cos(phi)).cumsum()
    out[1:, 3] = start[2] + (speed.step * np.sin(phi)).cumsum()
    if bend is not None:
        out = curved_states(problem.road, out, s, speed.dt_v, bend.piece, bend.hint)
    return out


def _bend_of(problem: PlanningProblem, config: MPCConfig, v: FloatArray, dphi_u: FloatArray) -> _Bend:
    """:class:`_Bend` of a plan on a curved road (``v``, ``dphi_u``: its speed profile's)."""
    s = problem.state
    dphi_mid = np.vstack([0.5 * (dphi_u[:-1] + dphi_u[1:]), np.zeros((1, dphi_u.shape[1]))])
    piece = horizon_piece(problem.road, s, config.dt * v)
    return _Bend(plane_pose(problem.road, s), control_reference(problem, config), piece, dphi_mid, projection_hint(s, config.dt * v, piece))


def _to_road(
    geometry: Any, states: FloatArray, theta: FloatArray, jac_x: FloatArray, jac_y: FloatArray, gx: FloatArray, gy: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """(field Jacobian, d Jacobian) from the plane's (X, Y) Jacobians: (ds, dd) = J(s, d) (dX, dY) with
    ds = t . dP / (1 - kappa d), dd = n . dP (:meth:`planners.road.RoadGeometry.frenet_jacobian`;
    ``theta``: the road's heading at each state), and the field's gradient (gx, gy) in (s, d)
    folded in: dP^c = (gx t / (1 - kappa d) + gy n) . dP."""
    c, sn = np.cos(theta[1:]), np.sin(theta[1:])
    kappa = geometry.kappa if isinstance(geometry, Piece) else geometry.curvature(states[1:, 2])
    along = gx / (1.0 - kappa * states[1:, 3])
    return (along * c - gy * sn)[:, None] * jac_x + (along * sn + gy * c)[:, None] * jac_y, c[:, None] * jac_y - sn[:, None] * jac_x


def _bent(road: Any) -> Any:
    """``road`` when it bends (a plan's :attr:`PlanResult.road`), else None."""
    return road if road.curved else None


def _bend_guess(shifted: FloatArray, last_reference: FloatArray, reference: FloatArray, a_y_max: float) -> FloatArray:
    """The warm start on a bend: the previous plan shifted as its deviation from the bend's a_y, then
    put back on this plan's (the a_y a bend asks for changes with the speed profile)."""
    guess = shifted + reference
    guess[:-1] -= last_reference[1:]
    guess[-1] -= last_reference[-1]
    return np.clip(guess, -a_y_max, a_y_max, out=guess)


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
        self._bend_kept = None  # on a bend: (the last problem, its _SpeedProfile)

    def _solve_qp(self) -> tuple[FloatArray | None, str, float]:
        """Solve the QP last set by ``_set_qp``: (increment or None, status, solver wall seconds)."""
        assert self._qp_data is not None
        sol: QPSolution = self._qp.solve(*self._qp_data)
        return sol.increment, sol.status, sol.solve_s

    def _speed_profile(self, problem: PlanningProblem) -> _SpeedProfile:
        """What the rollout and the linearization share within one plan (v_x does not depend on u);
        on a bend made once per problem (every SCP start of the plan shares it)."""
        if self._bend_kept is not None and self._bend_kept[0] is problem:
            return self._bend_kept[1]
        c, s = self.config, problem.state
        hold_index, steps = _horizon_indices(c.n_p, c.n_c)
        v = np.minimum(np.maximum(s[0] + c.dt * problem.a_x * steps, 0.0), max(problem.v_max, s[0]))
        floor = np.maximum(v[:-1], c.v_min)
        # phi_j = phi_0 + sum_{l<j} dt u_l / v_l  ->  d phi / d u_free  (n_p+1, n_c)
        dphi_u = (self._strict_lower[:, :-1] * (c.dt / floor)[None, :]) @ self._hold
        bend = _bend_of(problem, c, v, dphi_u) if problem.road.curved else None
        profile = _SpeedProfile(hold_index, v, floor, c.dt * v[:-1], c.dt * v, -c.dt * v, dphi_u, _field_level(problem, c), bend)
        if bend is not None:
            self._bend_kept = (problem, profile)
        return profile

    def _rollout(self, problem: PlanningProblem, controls: FloatArray, speed: _SpeedProfile) -> FloatArray:
        """:func:`rollout` with the plan's speed profile precomputed (the same operations, the same numbers)."""
        return _profile_rollout(self.config, problem, controls, speed)

    def _evaluate(self, problem: PlanningProblem, controls: FloatArray, speed: _SpeedProfile | None = None) -> tuple[float, tuple]:
        """Exact cost (same numbers as :func:`true_cost`) plus what the next linearization needs."""
        c = self.config
        speed = speed or self._speed_profile(problem)
        states = self._rollout(problem, controls, speed)
        px, py = states[1:, 2], states[1:, 3]
        values, gx, gy = combined_potential_and_gradient(px, py, problem.obstacles, problem.road)
        values = values - speed.field_level
        return _stage_terms(problem, states, controls, c, values, None if speed.bend is None else speed.bend.u_ref), (states, values, gx, gy)

    def _linearize(self, problem: PlanningProblem, controls: FloatArray, cached: tuple | None = None, speed: _SpeedProfile | None = None) -> _Linearization:
        speed = speed or self._speed_profile(problem)
        states, values, gx, gy = cached if cached is not None else self._evaluate(problem, controls, speed)[1]
        phi, dphi_u, bend = states[:, 1], speed.dphi_u, speed.bend
        if bend is not None:  # the plane heading mid-step of the rollout (phi is relative to the road)
            geometry = problem.road.geometry if bend.piece is None else bend.piece
            theta = geometry.heading(states[:, 2])
            plane = phi + theta
            phi = np.append(0.5 * (plane[:-1] + plane[1:]), 0.0)  # the last entry is never used (strictly lower)
            dphi_u = bend.dphi_mid
        # Y_i = Y_0 + sum_{j<i} dt v_j sin phi_j  ->  dY_i/dphi_j = dt v_j cos phi_j (i = 1..n_p)
        jac_y = (self._strict_lower[1:, :] * (speed.dt_v * np.cos(phi))[None, :]) @ dphi_u
        jac_x = (self._strict_lower[1:, :] * (speed.minus_dt_v * np.sin(phi))[None, :]) @ dphi_u
        if bend is not None:
            return _Linearization(states, values, *_to_road(geometry, states, theta, jac_x, jac_y, gx, gy))
        return _Linearization(states, values, gx[:, None] * jac_x + gy[:, None] * jac_y, jac_y)

    def _set_qp(self, problem: PlanningProblem, lin: _Linearization, controls: FloatArray, radius: float, u_ref: FloatArray | None = None) -> None:
        """Normal equations of the linearized eq. (40) in the increment; the control and variation blocks
        are constant (``u_ref``: the control term's reference on a bend, :func:`planners.mpc_model.control_reference`)."""
        c = self.config
        resid_y = lin.states[1:, 3] - problem.target_y
        rate_resid = _variation(controls, problem.u_prev)
        hessian = c.q_field * (lin.jac_field.T @ lin.jac_field) + c.q_lateral * (lin.jac_y.T @ lin.jac_y) + self._h_const
        grad = -(
            c.q_field * (lin.jac_field.T @ lin.field)
            + c.q_lateral * (lin.jac_y.T @ resid_y)
            + c.r_control * (controls if u_ref is None else controls - u_ref)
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

    def _scp(self, problem: PlanningProblem, controls: FloatArray, cap: int | None = None) -> SCPOutcome:
        """Trust-region SCP from ``controls`` (module docstring): linearize, solve the QP, accept on
        descent; at most ``cap`` iterations (default ``max_iterations``). ``capped`` says it stopped
        at the cap rather than converged."""
        c = self.config
        cap = c.max_iterations if cap is None else cap
        speed = self._speed_profile(problem)
        out = SCPOutcome(controls, *self._evaluate(problem, controls, speed))
        radius = c.trust_radius
        out.capped = True
        while out.iterations < cap:
            self._set_qp(problem, self._linearize(problem, out.controls, out.cache, speed), out.controls, radius, None if speed.bend is None else speed.bend.u_ref)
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
        reference = self._speed_profile(problem).bend.u_ref if problem.road.curved else None
        if reference is not None and not fresh and warm_start.u_ref is not None:
            guess = _bend_guess(self.shifted(warm_start), warm_start.u_ref, reference, c.a_y_max)
        out, starts = self._scp(problem, guess), 1
        if not out.failed or out.accepted_any:
            out, starts = best_of_starts(self._scp, problem, c, guess, out, fresh)
        if out.failed and not out.accepted_any:
            if previous is not None and previous.source != "brake" and self._valid(self.shifted(previous)):
                u = self.shifted(previous)
                states = rollout(problem.state, problem.a_x, u, c, problem.v_max, problem.road)
                cost = _stage_terms(problem, states, u, c)
                if np.isfinite(cost):
                    return PlanResult(
                        u, states, problem.a_x, "shifted", out.status, out.iterations, cost, out.solver_time, time.perf_counter() - start,
                        road=_bent(problem.road), u_ref=reference,
                    )
            return _brake_plan(problem, c, start, out.status, out.iterations, out.solver_time)
        states = out.cache[0]
        if not (self._valid(out.controls) and np.isfinite(states).all() and np.isfinite(out.cost)):
            return _brake_plan(problem, c, start, out.status, out.iterations, out.solver_time)
        source = "inaccurate" if out.inaccurate else "optimal"
        status = f"{out.status} (after {out.iterations - 1} accepted iterations)" if out.failed else out.status
        return PlanResult(
            out.controls, states, problem.a_x, source, status, out.iterations, out.cost, out.solver_time, time.perf_counter() - start, starts,
            _bent(problem.road), reference,
        )
