"""Lane choice of the built-in followers (not in the paper: its obstacle vehicles keep their lanes).

A follower model may have ``lane_command(world, index, command) -> int``: -1 (change to the left,
lane 1 is the leftmost), 0 (keep the lane) or +1 (right). The environment asks for it when
``follower_lane_changes=True`` and starts the change (:func:`~stackelberg_env.sim.world.begin_lane_changes`:
turn signal first, then the lateral profile). Rules every built-in lane choice keeps:

* a new change is considered only at decision instants, every ``DECISION_INTERVAL`` seconds
  (highway-env's LANE_CHANGE_DELAY; staggered by vehicle index so the traffic does not decide all
  at once), at :data:`~stackelberg_env.sim.world.MIN_CHANGE_SPEED` or faster, by a reactive
  vehicle that the host's announcement does not engage (an engaged follower plays eq. 22);
* only into a gap the safety rule calls safe for it and for its new followers
  (:func:`~stackelberg_env.agents.safety.change_is_safe`), checked again every cycle of the
  signal phase: the signal goes off (the change is cancelled) once it is not;
* once the vehicle moves sideways the change is completed.

The "style" followers' choice (:func:`style_lane_costs`) is the paper's cost read from the
follower's side for each lane it could be in, alpha' in {-1, 0, +1}:

    J(alpha') = w_s S(alpha') + w_c C(alpha') + w_e E(alpha')        (eq. 20's weights, Table II)

* S: eq. (13)-(15), the proximity cost against the vehicle ahead in lane delta + alpha', plus for
  alpha' != 0 eq. (16), the lateral cost against that lane's vehicle behind (the new follower);
  both on constant-speed predictions (eq. 23 with a = 0) averaged over the game's sample times.
  Departure: eq. (12) drops the longitudinal term when |alpha| = 1; a lane changer meets both.
* C: |alpha'| kappa_ay a_y^2 with a_y = LATERAL_ACCEL_COMFORT, the lateral term of eq. (8)
  (eq. 17 has none, the paper's followers never steer): the price of a change.
* E: the lane-speed deficit (v^cruise - v_bar)^2 of lane delta + alpha' (our addition to eq. 9,
  :func:`planners.costs.lane_speed_deficit`) with v_bar of eq. (19): min(cruise speed, speed of
  the lane's vehicle ahead) where that vehicle is within ``target_gap_min + LOOKAHEAD_TIME v``.

On a road with lanes that end (issue 26), the end of a lane ahead of the follower counts in S and
E as a vehicle standing with its rear at the end (:func:`lane_end_car`), so staying in a lane that
ends costs more the nearer its end; and a lane that is not there for the whole change (it begins
ahead, or ends before the change would be complete:
:func:`~stackelberg_env.sim.world.lane_open_for_change`) is not a candidate.

It changes to the lane of the lowest J when that J is below J(0). The weights make the styles
differ: aggressive (w_e = 0.8) changes for small speed gains and into gaps a cautious driver
(w_s = 0.7) refuses.
"""

from __future__ import annotations

import math

from planners import costs
from planners.params import GameConfig
from styles import Weights

from stackelberg_env.agents.safety import change_is_safe
from stackelberg_env.sim.commands import HostCommand
from stackelberg_env.sim.perception import follower_engaged, nearest_ahead, nearest_behind
from stackelberg_env.sim.world import LATERAL_ACCEL_COMFORT, MIN_CHANGE_SPEED, World, lane_end_ahead, lane_open_for_change

__all__ = ["DECISION_INTERVAL", "LOOKAHEAD_TIME", "decision_instant", "ongoing_command", "may_consider", "lane_end_car", "style_lane_costs", "style_lane_command"]

DECISION_INTERVAL = 1.0  # [s]
LOOKAHEAD_TIME = 4.0  # [s] a lane's vehicle ahead bounds v_bar within target_gap_min + LOOKAHEAD_TIME v


def decision_instant(world: World, index: int, interval: float, dt: float) -> bool:
    """True at vehicle ``index``'s decision instants: every ``interval`` [s] of the step ``dt`` [s],
    staggered by the index."""
    every = max(1, int(round(interval / dt)))
    return (int(round(world.t / dt)) + index) % every == 0


def ongoing_command(world: World, index: int, game: GameConfig) -> int | None:
    """The command for a change under way (None: there is none): its direction while the gap stays
    safe or the vehicle already moves sideways, else 0 (the signal goes off)."""
    m = world.maneuver(index)
    if m is None:
        return None
    if not m.signalling(world.t) or change_is_safe(world, index, m.direction, game.safety):
        return m.direction
    return 0


def may_consider(world: World, index: int, command: HostCommand, game: GameConfig, interval: float) -> bool:
    """A new change may be considered now (the module docstring's first rule)."""
    return (
        bool(world.reactive[index])
        and float(world.v[index]) >= MIN_CHANGE_SPEED
        and decision_instant(world, index, interval, game.safety.dt)
        and not follower_engaged(world, index, command.intention, game)
    )


def _proximity(dv: float, gap: float, kappa_v: float, kappa_s: float, upsilon: float) -> float:
    """:func:`planners.costs.proximity_cost` (the form of eq. 2, 5, 13) on plain floats: the gap
    clipped at 0, the relative-speed term only while closing (dv < 0)."""
    g = gap if gap > 0.0 else 0.0
    return (kappa_v / (dv * dv + upsilon) if dv < 0.0 else 0.0) + kappa_s / (g * g + upsilon)


def _lane_safety(x: float, v: float, ahead: "tuple[float, float] | None", behind: "tuple[float, float] | None", t: "tuple[float, ...]", p) -> float:
    """S of the module docstring averaged over the instants ``t``: eq. (13) against ``ahead`` and
    eq. (16) against ``behind`` ((X, v) each, None: nobody), all at constant speed."""
    total = 0.0
    for tk in t:
        own = x + v * tk
        if ahead is not None:
            total += _proximity(ahead[1] - v, ahead[0] + ahead[1] * tk - own - p.l_v, p.kappa_v_log, p.kappa_s_log, p.upsilon)
        if behind is not None:
            xo = behind[0] + behind[1] * tk
            dv = v - behind[1] if own >= xo else behind[1] - v  # eq. (6) with the front and rear as they are
            total += _proximity(dv, abs(own - xo) - p.l_v, p.kappa_v_lat, p.kappa_s_lat, p.upsilon)
    return total / len(t)


def lane_end_car(world: World, index: int, lane: int) -> "tuple[float, float] | None":
    """(X [m], v [m/s]) of the end of ``lane`` ahead of vehicle ``index`` seen as a standing vehicle
    of its own length with its rear at the end (as the host's game sees a lane end,
    :mod:`stackelberg_env.sim.perception`); None where the lane goes on."""
    end = lane_end_ahead(world, index, lane)
    return None if end is None else (end + 0.5 * float(world.length[index]), 0.0)


def _nearer(ahead: "tuple[float, float] | None", other: "tuple[float, float] | None") -> "tuple[float, float] | None":
    """The nearer (smaller X) of two (X, v) ahead, either may be None."""
    if other is None or (ahead is not None and ahead[0] <= other[0]):
        return ahead
    return other


def style_lane_costs(world: World, index: int, game: GameConfig, weights: Weights) -> dict[int, float]:
    """J(alpha') of the module docstring for the own lane and every adjacent lane open for a change."""
    xs, vs, lanes = world.as_lists()
    p, t = game.cost, tuple(game.sample_times().tolist())
    x, v, cruise = xs[index], vs[index], float(world.cruise_speed[index])
    out = {}
    for alpha in (-1, 0, 1):
        lane = lanes[index] + alpha
        if not 1 <= lane <= world.road.n_lanes or (alpha and not lane_open_for_change(world, index, lane)):
            continue
        j = nearest_ahead(world, lane, x, exclude=(index,))
        ahead = _nearer(None if j is None else (xs[j], vs[j]), lane_end_car(world, index, lane))
        k = nearest_behind(world, lane, x, exclude=(index,)) if alpha else None
        behind = None if k is None else (xs[k], vs[k])
        v_bar = cruise
        if ahead is not None and ahead[0] - x - p.l_v < game.target_gap_min + LOOKAHEAD_TIME * v:
            v_bar = min(cruise, ahead[1])  # eq. (19) with the lane's vehicle ahead where it bounds the speed
        comfort = abs(alpha) * p.kappa_ay * LATERAL_ACCEL_COMFORT**2
        efficiency = float(costs.lane_speed_deficit(cruise, v_bar))
        out[alpha] = weights.safety * _lane_safety(x, v, ahead, behind, t, p) + weights.comfort * comfort + weights.efficiency * efficiency
    return out


def style_lane_command(world: World, index: int, command: HostCommand, game: GameConfig, weights: Weights | None = None) -> int:
    """The "style" follower's lane command (module docstring), with its style's weights by default."""
    ongoing = ongoing_command(world, index, game)
    if ongoing is not None:
        return ongoing
    if not may_consider(world, index, command, game, DECISION_INTERVAL):
        return 0
    found = style_lane_costs(world, index, game, weights or world.styles[index].weights)
    best = min(found, key=lambda a: (found[a], abs(a), a))
    if best == 0 or not found[best] < found[0] or not math.isfinite(found[best]):
        return 0
    return best if change_is_safe(world, index, best, game.safety) else 0
