"""Hysteresis of the gap-aware eq. (10) (planners.stackelberg.bounding_lanes, Situation.latched)
and the smooth Case 1 profile it gives."""

import numpy as np
import pytest

from planners.params import GameConfig
from planners.stackelberg import Car, Situation, bounding_lanes, decide
from stackelberg_env import run_episode

# host and leader at 15 m/s: the desired gap is 2 + 1.8 * 15 = 29 m, the latched one 29 + 0.3 * 15 = 33.5 m
HOST = Car(0.0, 15.0)


def _situation(gap: float, latched=frozenset()) -> Situation:
    return Situation(HOST, 1, 1, 25.0, ahead=Car(gap + 5.0, 15.0), latched=latched)  # l_v = 5 m


def test_a_leader_just_beyond_the_desired_gap_bounds_only_when_latched():
    cfg = GameConfig()
    assert bounding_lanes(_situation(31.0), cfg) == frozenset()
    assert bounding_lanes(_situation(31.0, frozenset({0})), cfg) == frozenset({0})
    assert bounding_lanes(_situation(37.0, frozenset({0})), cfg) == frozenset()  # released
    assert bounding_lanes(_situation(20.0), cfg) == frozenset({0})
    # latched, v_bar is the leader's speed: hold it; released, v_bar = v^max: accelerate
    assert decide(_situation(31.0, frozenset({0})), cfg).accel == 0.0
    assert decide(_situation(31.0), cfg).accel > 0.0
    off = GameConfig(target_gap_hysteresis=0.0)
    assert bounding_lanes(_situation(31.0, frozenset({0})), off) == frozenset()


def test_bad_latch_and_hysteresis_are_refused():
    with pytest.raises(ValueError, match="Situation.latched must be a frozenset of lane offsets"):
        Situation(HOST, 1, 1, 25.0, latched=frozenset({2}))
    with pytest.raises(ValueError, match="GameConfig.target_gap_hysteresis must be >= 0"):
        GameConfig(target_gap_hysteresis=-0.1)


def test_case1_aggressive_v2_host_accel_is_smooth_from_7_to_14_s():
    """Without the hysteresis a_x alternated -0.5 / 0 / +0.5 every step with spikes to +2 m/s^2
    (in 7-14 s: a total variation of 54 m/s^2, 51 sign changes of the step-to-step change, max +2)."""
    tr = run_episode("case1", styles={"V2": "aggressive"})
    window = (tr.t >= 7.0) & (tr.t <= 14.0)
    a = tr.a_x[window, 0]
    assert np.abs(np.diff(a)).sum() <= 1.0
    assert a.max() <= 0.0
