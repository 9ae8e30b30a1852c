"""A longitudinal safety rule for the built-in drivers: never choose an acceleration after which a
collision with the vehicle ahead becomes unavoidable. Not in the paper (a departure, see below).

Why. The paper's costs cannot guarantee it. Their safety terms, eq. (2), (5), (13), are bounded:
with the gap clipped at 0 (see :mod:`planners.costs`) a predicted overlap costs
``kappa_s / upsilon`` whatever its depth, so once every prediction instant shows an overlap,
braking buys no safety and comfort and efficiency pick a positive a_x (dense random scene
``random_scenario(1011, 3, 12)``: the host, 1.6 m behind a braking cautious V4, switched from
-4 to +2 m/s^2 at 0.6 s). The game also predicts the vehicle ahead at constant speed, eq. (23)
with a = 0, and while it changes lanes the host counts its current leader only before
``GameConfig.lane_exit_time``. A follower engaged by the host's announcement (|alpha| = 1 in
eq. (12)) weighs only the lateral term against the host and none against its own vehicle ahead
(``random_scenario(1002, 2, 12)``: the cautious V9, with the host just behind it, accelerated at
+3 into V10).

The rule (in the spirit of responsibility-sensitive safety, Shalev-Shwartz et al. 2017, with
equal braking bounds): an acceleration ``a`` applied for one step ``dt`` is admissible when,
after the step, the rear vehicle braking at ``brake`` can still stop behind a front vehicle that
brakes at ``brake`` from now on (the worst it can do), keeping ``margin`` metres. With equal
bounds the worst case of the gap is its final value, so the test is one inequality:

    gap' + D(v_front') - D(v_rear') >= margin      (when v_rear' > v_front', else gap' >= margin)

where gap' = gap + dt (v_front - v_rear) (the position steps with the old speed, as
:func:`stackelberg_env.sim.world.advance`), v_front' = max(v_front - brake dt, 0),
v_rear' = v_rear + a dt, and D(v) = v^2 / (2 brake) + v dt / 2 is the stopping distance of that
step scheme (exact at multiples of ``brake * dt``, short by at most ``brake dt^2 / 8`` in between,
5 mm at dt = 0.1 s and 4 m/s^2). The rear's D is taken with that 5 mm added, so the test never
overrates the room. D also satisfies D(v) = v dt + D(v - brake dt), so once a vehicle is in the
safe set it can stay there (braking at ``brake`` keeps the inequality) whatever the front does
within the bound: a driver that only applies admissible accelerations never causes a rear-end
collision. :func:`max_safe_accel` returns the largest
admissible acceleration, ``-brake`` when none is (the best response then: brake as hard as
allowed). A driver applies ``min(its choice, max_safe_accel(...))``: where the rule does not bind
its choice is the paper's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .checks import finite

__all__ = ["SafetyRule", "stopping_distance", "is_admissible", "max_safe_accel"]


@dataclass(frozen=True)
class SafetyRule:
    """Parameters of the rule.

    brake : braking bound of both vehicles [m/s^2] (> 0); the acceleration grids' lower bound, 4
    dt : the step an acceleration is held for [s] (> 0); the scenarios' sampling time, 0.1 (the
        host uses its MPC's dt, which the environment checks against the scenario's)
    margin : bumper gap kept when both have stopped [m] (>= 0)
    lateral_margin : a vehicle counts as ahead in the path when the lateral extents overlap with
        this much to spare [m] (>= 0)
    enabled : False turns the rule off (the paper's costs alone)
    """

    brake: float = 4.0
    dt: float = 0.1
    margin: float = 0.5
    lateral_margin: float = 0.2
    enabled: bool = True

    def __post_init__(self) -> None:
        finite("SafetyRule", "brake", self.brake, 0.0, True)
        finite("SafetyRule", "dt", self.dt, 0.0, True)
        finite("SafetyRule", "margin", self.margin, 0.0, False)
        finite("SafetyRule", "lateral_margin", self.lateral_margin, 0.0, False)
        if not isinstance(self.enabled, bool):
            raise ValueError(f"SafetyRule.enabled must be a bool, got {self.enabled!r}")


def stopping_distance(v: float, brake: float, dt: float) -> float:
    """D(v) of the module docstring [m]: distance covered braking at ``brake`` from speed ``v`` when
    each step of ``dt`` moves with the speed at its start."""
    v = max(v, 0.0)
    return v * v / (2.0 * brake) + 0.5 * v * dt


def _room(gap: float, v_rear: float, v_front: float, dt: float, rule: SafetyRule) -> tuple[float, float]:
    """(gap after the step, front speed after the step at full braking)."""
    return gap + dt * (v_front - v_rear), max(v_front - rule.brake * dt, 0.0)


def is_admissible(a: float, gap: float, v_rear: float, v_front: float, dt: float, rule: SafetyRule = SafetyRule()) -> bool:
    """True when applying ``a`` [m/s^2] for ``dt`` [s] keeps a stop behind the front vehicle possible
    (the inequality of the module docstring); gap : bumper gap now [m], speeds [m/s]."""
    gap1, vf1 = _room(gap, v_rear, v_front, dt, rule)
    vr1 = max(v_rear + a * dt, 0.0)
    if vr1 <= vf1:
        return gap1 >= rule.margin
    rear = stopping_distance(vr1, rule.brake, dt) + _slack(rule.brake, dt)
    return gap1 + stopping_distance(vf1, rule.brake, dt) - rear >= rule.margin


def _slack(brake: float, dt: float) -> float:
    """The most D(v) falls short of the step scheme's stopping distance [m]."""
    return brake * dt * dt / 8.0


def max_safe_accel(gap: float, v_rear: float, v_front: float, dt: float, rule: SafetyRule = SafetyRule()) -> float:
    """The largest admissible acceleration [m/s^2] (``inf`` when the front vehicle cannot bound it,
    ``-rule.brake`` when no acceleration is admissible); see :func:`is_admissible`.

    Solves D(v_rear') = gap' + D(v_front') - margin for v_rear' (D is increasing), so
    a = (v_rear' - v_rear) / dt.
    """
    if not rule.enabled:
        return math.inf
    gap1, vf1 = _room(gap, v_rear, v_front, dt, rule)
    budget = gap1 + stopping_distance(vf1, rule.brake, dt) - rule.margin - _slack(rule.brake, dt)
    if gap1 < rule.margin or budget < 0.0:
        return -rule.brake
    b, h = rule.brake, 0.5 * dt
    # v^2 / (2 b) + h v = budget  ->  v = b (-h + sqrt(h^2 + 2 budget / b))
    v_ok = b * (-h + math.sqrt(h * h + 2.0 * budget / b))
    v_ok = max(v_ok, vf1)  # any speed up to the front's is admissible while gap1 >= margin
    return max((v_ok - v_rear) / dt, -rule.brake)
