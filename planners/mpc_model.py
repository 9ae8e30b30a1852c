"""The MPC's model, problem and cost: eq. (32)-(40) of Section IV.B-C.

:class:`MPCConfig` (parameters), :class:`PlanningProblem` (one instance), :class:`PlanResult`
(a plan), :func:`rollout` (the discretized model, eq. 35 with the control held after N_c, eq. 37)
and :func:`true_cost` (eq. 40 with the exact dynamics and field). The planner that minimizes it,
and the departures from the paper (field output relative to the lane, the speed floor of the
heading rate, the solver), are in :mod:`planners.mpc`, which re-exports every name here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .potential_field import RoadField, VehicleFieldSource, combined_potential, road_potential
from .road import Piece, piece_between

FloatArray = NDArray[np.float64]

__all__ = ["MPCConfig", "PlanningProblem", "PlanResult", "rollout", "true_cost", "SOURCES", "plane_pose", "curved_states", "road_accel", "control_reference", "horizon_piece"]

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
    road : the road of the plan when it bends (else None); :attr:`road_accel` reads it
    u_ref : on a bend, eq. (40)'s control reference of the plan (:func:`control_reference`; the
        next plan's warm start shifts the plan as its deviation from it), else None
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
    road: RoadField | None = None
    u_ref: FloatArray | None = None

    @property
    def road_accel(self) -> FloatArray | None:
        """On a curved road, the a_y [m/s^2] that would hold each planned step's offset d
        (:func:`road_accel`); the lateral acceleration fed back to the game's comfort term eq. (8)
        is the plan's a_y minus it (the part that moves the host across the road; the paper's
        straight road has none). None on a straight road."""
        return None if self.road is None else road_accel(self.road, self.states, self.controls.size)

    @property
    def a_y(self) -> float:
        """The control applied now, u(k|k)."""
        return float(self.controls[0])

    @property
    def rms_lateral_accel(self) -> float:
        """RMS of the planned a_y, fed back to the decision game (Fig. 7); on a curved road of the a_y
        beyond what the road's curvature asks for (``road_accel``)."""
        u = self.controls if self.road_accel is None else self.controls - self.road_accel
        return float(np.sqrt(np.mean(u**2)))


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


def rollout(state: ArrayLike, a_x: float, controls: ArrayLike, config: MPCConfig, v_max: float = 40.0, road: RoadField | None = None) -> FloatArray:
    """Exact discretized model, eq. (35), over n_p steps with u held after n_c (eq. 37).

    Forward Euler of eq. (32): v_{k+1} = v_k + dT a_x (kept in [0, v_max]),
    phi_{k+1} = phi_k + dT a_y,k / max(v_k, v_min), X_{k+1} = X_k + dT v_k cos phi_k,
    Y_{k+1} = Y_k + dT v_k sin phi_k. Written with cumulative sums (same numbers
    as the step-by-step recursion, since a_x is constant over the horizon).

    On a curved ``road`` (:mod:`planners.road`) the state is [v_x, phi, s, d] in the road's frame
    (phi relative to its tangent). The model is then rolled out in the plane from the host's pose,
    the same recursion with the absolute heading except that X and Y advance along the heading
    mid-step, (phi_k + phi_{k+1}) / 2 (forward Euler's chord would drift a vehicle following a bend
    outward by (v dT)^2 / (2 R) a step, 15 cm over the horizon at 20 m/s on R = 400 m, which the
    world's road-frame step does not), and the points are mapped back to (s, d): this is eq. (32)
    with the curvature terms s' = v cos(phi) / (1 - kappa d), phi' = a_y / v - kappa s'
    (:func:`curved_states`). A straight road (or None) is the paper's model exactly.
    """
    s = np.asarray(state, dtype=float)
    u = np.asarray(controls, dtype=float)
    n_p, dt = config.n_p, config.dt
    hold_index, steps = _horizon_indices(n_p, config.n_c)
    full = u[hold_index]
    v = np.minimum(np.maximum(s[0] + dt * a_x * steps, 0.0), max(v_max, s[0]))  # np.clip's numbers
    curved = road is not None and road.curved
    start = plane_pose(road, s) if curved else s[1:]
    out = np.empty((n_p + 1, 4))
    out[:, 0] = v
    out[0, 1:] = start
    out[1:, 1] = start[0] + (dt * full / np.maximum(v[:-1], config.v_min)).cumsum()
    phi = out[:-1, 1] if not curved else 0.5 * (out[:-1, 1] + out[1:, 1])  # a bend: the heading mid-step
    step = dt * v[:-1]
    out[1:, 2] = start[1] + (step * np.cos(phi)).cumsum()
    out[1:, 3] = start[2] + (step * np.sin(phi)).cumsum()
    if curved:
        out = curved_states(road, out, s, dt * v, horizon_piece(road, s, dt * v))
    return out


def horizon_piece(road: RoadField, state: FloatArray, dt_v: FloatArray) -> "Piece | None":
    """The piece of the road a plan from ``state`` stays on (:func:`planners.road.piece_between`
    over s_0 .. s_0 + the distance driven), or None when its horizon crosses from one to the next."""
    s0 = float(state[2])
    return piece_between(road.geometry, s0, s0 + float(dt_v.sum()))


def plane_pose(road: RoadField, state: FloatArray) -> FloatArray:
    """[heading, X, Y] in the plane of the road state [v_x, phi, s, d] (phi relative to the road)."""
    piece = piece_between(road.geometry, float(state[2]), float(state[2]))
    if piece is not None:
        x, y, theta = piece.pose(float(state[2]), float(state[3]))
        return np.array([float(state[1]) + theta, x, y])
    g = road.geometry
    x, y = g.to_xy(state[2], state[3])
    return np.array([float(state[1] + g.heading(state[2])), float(x), float(y)])


def curved_states(
    road: RoadField, plane: FloatArray, state: FloatArray, dt_v: FloatArray, piece: "Piece | None" = None, hint: "tuple | None" = None
) -> FloatArray:
    """The plane rollout ``plane`` ([v, heading, X, Y] rows, overwritten) as road states [v, phi, s, d]: each point
    projected on the road near s_0 + the distance driven to it (``dt_v``: dt v_k per step), row 0
    the given ``state`` itself (so the plan starts where the host is, to the bit); on ``piece``
    when the horizon stays on one (:func:`horizon_piece`, the same map, fewer lookups). ``hint``:
    :func:`projection_hint` when already known."""
    hint = projection_hint(state, dt_v, piece) if hint is None else hint
    if piece is None:
        g = road.geometry
        s, d = g.to_frenet(plane[1:, 2], plane[1:, 3], hint[0])
    else:
        g = piece
        s, d = piece.to_frenet(plane[1:, 2], plane[1:, 3], hint[0], hint[1])
    out = plane  # rewritten in place: the rollout's own array
    out[0, 1:] = state[1:]
    out[1:, 1] -= g.heading(s)
    out[1:, 2] = s
    out[1:, 3] = d
    return out


def projection_hint(state: FloatArray, dt_v: FloatArray, piece: "Piece | None" = None) -> tuple:
    """(s_0 + the distance driven to steps 1..n_p, and on a ``piece`` the line's direction there,
    :meth:`planners.road.Piece.hint_direction`): where :func:`curved_states` projects each point.
    It depends on the speed profile only: a plan computes it once."""
    hint = state[2] + dt_v[:-1].cumsum()
    return hint, (None if piece is None else piece.hint_direction(hint))


def road_accel(road: RoadField | None, states: FloatArray, n_c: int) -> FloatArray | None:
    """The lateral acceleration [m/s^2] that holds the offset d on a curved road at the first n_c
    predicted states, v^2 kappa / (1 - kappa d) (None on a straight road: 0)."""
    if road is None or not road.curved:
        return None
    v, s, d = states[:n_c, 0], states[:n_c, 2], states[:n_c, 3]
    kappa = road.geometry.curvature(s)
    return v * v * kappa / (1.0 - kappa * d)


def _variation(controls: FloatArray, u_prev: float) -> FloatArray:
    """u_j - u_{j-1} with u_{-1} = u_prev."""
    out = np.empty_like(controls)
    out[0] = controls[0] - u_prev
    out[1:] = controls[1:] - controls[:-1]
    return out


def control_reference(problem: PlanningProblem, config: MPCConfig) -> FloatArray | None:
    """On a curved road, the a_y [m/s^2] that follows the target lane's centre at each control step,
    v_j^2 kappa(s_j) / (1 - kappa(s_j) Y_ref), on the plan's speed profile and s_j = s_0 + the
    distance driven (it does not depend on the controls); None on a straight road.

    Eq. (40)'s control term weighs u - this reference on a bend (a departure: the paper's road is
    straight, where it is 0): weighing u itself would price the turning a bend asks for and make
    the plan cut outward."""
    road = problem.road
    if not road.curved:
        return None
    n_c, dt = config.n_c, config.dt
    s0 = problem.state
    steps = np.arange(n_c)
    v = np.minimum(np.maximum(s0[0] + dt * problem.a_x * steps, 0.0), max(problem.v_max, s0[0]))
    s = s0[2] + dt * np.concatenate([[0.0], v[:-1].cumsum()])
    piece = piece_between(road.geometry, float(s[0]), float(s[-1]))
    kappa = road.geometry.curvature(s) if piece is None else piece.kappa
    return v * v * kappa / (1.0 - kappa * problem.target_y)


def _stage_terms(
    problem: PlanningProblem, states: FloatArray, controls: FloatArray, config: MPCConfig, field_values: FloatArray | None = None,
    u_ref: FloatArray | None = None,
) -> float:
    """Eq. (40) on a rolled-out trajectory (``field_values`` at steps 1..n_p if already known;
    ``u_ref``: :func:`control_reference` if already known)."""
    pos_x, pos_y = states[1:, 2], states[1:, 3]
    if field_values is None:
        field_values = combined_potential(pos_x, pos_y, problem.obstacles, problem.road) - _field_level(problem, config)
    lateral = pos_y - problem.target_y
    rate = _variation(controls, problem.u_prev)
    if problem.road.curved:
        ref = control_reference(problem, config) if u_ref is None else u_ref
        turn = controls - ref
        control_term = (turn * turn).sum()
    else:
        control_term = (controls * controls).sum()
    # (x * x).sum() is np.sum(x**2) without the wrappers (same numbers)
    return float(
        config.q_field * (field_values * field_values).sum()
        + config.q_lateral * (lateral * lateral).sum()
        + config.r_control * control_term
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
    states = rollout(problem.state, problem.a_x, u, config, problem.v_max, problem.road)
    return _stage_terms(problem, states, u, config)
