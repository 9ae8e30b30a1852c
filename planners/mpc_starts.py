"""The MPC's extra SCP starts: when they run, from where, and which plan is kept.

The SCP of :class:`planners.mpc.MPCPlanner` is a local method (its Gauss-Newton model is convex);
where the obstacle vehicles' fields give the cost several basins it runs again from a few seeds
(:func:`extra_seeds`) when :func:`needs_more_starts` asks for it, and :func:`best_of_starts` keeps
the cheapest plan (``MPCConfig.extra_starts``, ``field_share_for_starts``, ``polish_iterations``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from .mpc_model import FloatArray, MPCConfig, PlanningProblem, true_cost

__all__ = ["steering_seed", "needs_more_starts", "extra_seeds", "obstacle_ahead_in_path", "swerve_lowers_cost", "SCPOutcome", "best_of_starts"]


@dataclass
class SCPOutcome:
    """Where one SCP run of :class:`~planners.mpc.MPCPlanner` ended (mutable while it runs)."""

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


def steering_seed(problem: PlanningProblem, config: MPCConfig, target_y: float | None = None) -> FloatArray:
    """A start for the SCP that steers toward ``target_y`` (default: the target lane's centre line):
    the control horizon of the lateral PD law a_y = 0.8 (Y_ref - Y) - 1.6 v_x sin(phi) (the brake
    fallback's gains: toward the centre line, damped by the heading), clipped to a_y_max, on the
    model of eq. (35) [m/s^2]. Zero when the host is on ``target_y``, heading straight. On a
    curved road the law adds the a_y that follows the road at the host's offset now,
    v^2 kappa / (1 - kappa d) (:func:`_road_feedforward`)."""
    v, phi, s, y = (float(q) for q in problem.state)
    goal = problem.target_y if target_y is None else float(target_y)
    seed = np.zeros(config.n_c)
    ff = _road_feedforward(problem)
    for k in range(config.n_c):
        law = 0.8 * (goal - y) - 1.6 * v * math.sin(phi)
        seed[k] = min(max(law if ff is None else law + ff, -config.a_y_max), config.a_y_max)
        y += config.dt * v * math.sin(phi)
        phi += config.dt * seed[k] / max(v, config.v_min)
        v = min(max(v + config.dt * problem.a_x, 0.0), max(problem.v_max, float(problem.state[0])))
    return seed


def _road_feedforward(problem: PlanningProblem) -> float | None:
    """v^2 kappa / (1 - kappa d) at the host's state on a curved road (the a_y of following it); None
    on a straight road."""
    road = problem.road
    if not road.curved:
        return None
    v, _, s, d = (float(q) for q in problem.state)
    kappa = float(road.geometry.curvature(s))
    return v * v * kappa / (1.0 - kappa * d)


def needs_more_starts(problem: PlanningProblem, config: MPCConfig, first: SCPOutcome, fresh: bool) -> bool:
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


def swerve_lowers_cost(problem: PlanningProblem, config: MPCConfig, first: SCPOutcome, size: float = 0.05) -> bool:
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
    """The further starts, in a fixed order: lane keeping (u = 0; on a curve the road's a_y), the steering seed toward the
    target lane's centre (:func:`steering_seed`), and, when an obstacle is ahead in the path
    (:func:`obstacle_ahead_in_path`), a swerve to each side (the steering seed toward half a lane
    left, then right, of the target centre, where that stays on the road). The swerves break a
    symmetric problem's saddle at u = 0 deterministically."""
    ff = _road_feedforward(problem)
    keep = np.zeros(config.n_c) if ff is None else np.full(config.n_c, min(max(ff, -config.a_y_max), config.a_y_max))
    seeds = [keep, steering_seed(problem, config)]
    if obstacle_ahead_in_path(problem, config, first_states):
        half = 0.5 * problem.road.lane_width
        for goal in (problem.target_y + half, problem.target_y - half):  # Y grows to the left
            if 0.0 < goal < problem.road.width:
                seeds.append(steering_seed(problem, config, goal))
    return seeds


def _cheaper(out: SCPOutcome, than: SCPOutcome) -> bool:
    """``out`` is a usable plan whose cost is below ``than``'s by more than the tie tolerance."""
    return out.accepted_any and not out.failed and bool(np.isfinite(out.cost)) and out.cost < than.cost - 1e-9 * (1.0 + abs(than.cost))


def best_of_starts(
    scp: "Callable[..., SCPOutcome]", problem: PlanningProblem, config: MPCConfig, guess: FloatArray, first: SCPOutcome, fresh: bool
) -> tuple[SCPOutcome, int]:
    """The cheapest SCP outcome over ``first`` (the SCP from ``guess``) and, when
    :func:`needs_more_starts` asks for them, the :func:`extra_seeds` that differ from the
    starts before them (ties keep the earlier start); and how many starts ran.

    scp : ``scp(problem, controls, cap=None)``, the planner's SCP from ``controls``
    ``iterations`` and ``solver_time`` of the result count every start (and the polish).
    """
    if not (config.extra_starts and needs_more_starts(problem, config, first, fresh)):
        return first, 1
    best, runs, tried = first, 1, [guess]
    for seed in extra_seeds(problem, config, first.cache[0]):
        if any(np.array_equal(seed, other) for other in tried):  # the same start gives the same plan
            continue
        tried.append(seed)
        out = scp(problem, seed)
        runs += 1
        if _cheaper(out, best):
            iterations, solver_time = best.iterations, best.solver_time
            best = out
            best.iterations, best.solver_time = best.iterations + iterations, best.solver_time + solver_time
        else:
            best.iterations += out.iterations
            best.solver_time += out.solver_time
    return _polish(scp, problem, config, best), runs


def _polish(scp: "Callable[..., SCPOutcome]", problem: PlanningProblem, config: MPCConfig, best: SCPOutcome) -> SCPOutcome:
    """When the kept plan stopped at the iteration cap without converging, the SCP goes on from it
    for at most ``polish_iterations`` and keeps the result if it is no more costly."""
    if not (best.capped and config.polish_iterations > 0):
        return best
    more = scp(problem, best.controls, config.polish_iterations)
    iterations, solver_time = best.iterations + more.iterations, best.solver_time + more.solver_time
    if more.accepted_any and not more.failed and np.isfinite(more.cost) and more.cost <= best.cost:
        more.inaccurate = more.inaccurate or best.inaccurate
        best = more
    best.iterations, best.solver_time = iterations, solver_time
    return best
