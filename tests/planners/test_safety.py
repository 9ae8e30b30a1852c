"""The longitudinal safety rule (planners.safety): its bound, and that it keeps a stop possible."""

import math

import numpy as np
import pytest

from planners.params import GameConfig
from planners.safety import SafetyRule, is_admissible, max_safe_accel, stopping_distance

RULE = SafetyRule()
DT = 0.1


def _euler_stop(v: float, brake: float, dt: float) -> float:
    """Distance braking at ``brake`` from ``v`` when each step moves with its starting speed (the world's scheme)."""
    d = 0.0
    while v > 0.0:
        d += dt * v
        v = max(v - brake * dt, 0.0)
    return d


@pytest.mark.parametrize("v", [0.0, 0.4, 3.3, 12.0, 19.97, 30.0])
def test_stopping_distance_is_the_step_scheme_within_the_margin(v):
    exact = _euler_stop(v, 4.0, DT)
    approx = stopping_distance(v, 4.0, DT)
    assert approx <= exact + 1e-12
    assert exact - approx <= 4.0 * DT * DT / 8.0 + 1e-12


def test_bound_is_the_largest_admissible_acceleration():
    rng = np.random.default_rng(3)
    for _ in range(300):
        gap, vr, vf = rng.uniform(0.0, 40.0), rng.uniform(0.0, 25.0), rng.uniform(0.0, 25.0)
        a = max_safe_accel(gap, vr, vf, DT, RULE)
        if a > -RULE.brake:
            assert is_admissible(a - 1e-9, gap, vr, vf, DT, RULE)
            assert not is_admissible(a + 1e-6, gap, vr, vf, DT, RULE) or math.isinf(a)
        else:
            assert not is_admissible(-RULE.brake + 1e-6, gap, vr, vf, DT, RULE) or is_admissible(-RULE.brake, gap, vr, vf, DT, RULE)


def test_closing_fast_at_a_short_gap_must_brake_and_a_slower_rear_may_accelerate():
    # the cautious V9 of random_scenario(1002, 2, 12): 7.54 m behind V10, 16.97 vs 14.76 m/s
    assert max_safe_accel(7.54, 16.97, 14.76, DT, RULE) == -4.0
    assert max_safe_accel(30.0, 10.0, 15.0, DT, RULE) > 3.0
    assert max_safe_accel(30.0, 10.0, 15.0, DT, SafetyRule(enabled=False)) == math.inf


def _closed_loop(gap, vr, vf, front_accels, rear_wish, rule):
    """Front follows ``front_accels`` (within [-brake, 3]); rear applies min(wish, bound). Returns the
    smallest bumper gap after each step, stepping as stackelberg_env.sim.world.advance does."""
    smallest = math.inf
    for af, ar in zip(front_accels, rear_wish):
        a = min(ar, max_safe_accel(gap, vr, vf, DT, rule))
        gap += DT * (vf - vr)
        vf = max(vf + DT * af, 0.0)
        vr = max(vr + DT * a, 0.0)
        smallest = min(smallest, gap)
    return smallest


def test_a_capped_rear_never_hits_a_front_that_brakes_at_the_bound_or_less():
    """Forward invariance: from an admissible start, whatever the front does within the bounds and
    whatever the rear wishes, the capped rear keeps at least the margin."""
    rng = np.random.default_rng(11)
    for _ in range(200):
        vf, vr = rng.uniform(0.0, 25.0), rng.uniform(0.0, 25.0)
        gap = rng.uniform(0.0, 60.0)
        if not is_admissible(-RULE.brake, gap, vr, vf, DT, RULE):
            continue
        front = rng.choice([-4.0, -2.0, 0.0, 3.0], size=200)
        wish = rng.choice([-1.0, 0.0, 2.0, 3.0], size=200)
        assert _closed_loop(gap, vr, vf, front, wish, RULE) >= RULE.margin - 1e-9


def test_without_the_rule_the_same_loop_collides():
    """The invariance test above can fail: uncapped, an accelerating rear runs into a braking front."""
    off = SafetyRule(enabled=False)
    assert _closed_loop(20.0, 15.0, 15.0, [-4.0] * 100, [3.0] * 100, off) < 0.0
    assert _closed_loop(20.0, 15.0, 15.0, [-4.0] * 100, [3.0] * 100, RULE) >= RULE.margin


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"brake": 0.0}, "SafetyRule.brake must be > 0"),
        ({"dt": -0.1}, "SafetyRule.dt must be > 0"),
        ({"margin": -1.0}, "SafetyRule.margin must be >= 0"),
        ({"lateral_margin": float("nan")}, "SafetyRule.lateral_margin must be a finite number"),
        ({"enabled": 1}, "SafetyRule.enabled must be a bool"),
    ],
)
def test_bad_parameters_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        SafetyRule(**kwargs)


def test_game_config_carries_the_rule():
    assert GameConfig().safety == SafetyRule()
    with pytest.raises(ValueError, match="GameConfig.safety must be a planners.safety.SafetyRule"):
        GameConfig(safety=4.0)
