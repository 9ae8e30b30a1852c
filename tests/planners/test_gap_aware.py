"""Gap-aware eq. (10) (GameConfig.target_gap_min / target_gap_time): a leader bounds v_bar only when close."""

import math
from dataclasses import replace

import numpy as np
import pytest

from planners import costs
from planners.params import GameConfig
from planners.stackelberg import Car, Situation, decide, stay_costs

CFG = GameConfig(target_gap_min=2.0, target_gap_time=1.5, lane_speed_weight=0.5)  # the values the numbers below are written for


def test_leader_bounds_only_below_the_desired_gap():
    # desired gap 2 + 1.5 * 20 = 32 m
    got = costs.gap_bounded_leader_speed(np.array([10.0, 31.9, 32.0, 50.0]), 15.0, 20.0, 2.0, 1.5)
    assert got.tolist() == [15.0, 15.0, math.inf, math.inf]


def test_infinite_time_gap_is_eq10_exactly():
    got = costs.gap_bounded_leader_speed(np.array([1e6, 3.0]), np.array([15.0, 12.0]), 20.0, 2.0, math.inf)
    assert got.tolist() == [15.0, 12.0]


def _alone_behind(dx: float) -> Situation:
    return Situation(Car(0.0, 19.5), lane=1, n_lanes=1, v_max=19.5, ahead=Car(dx, 15.0))


def test_stay_cost_counts_the_bound_only_at_close_instants():
    # Leader 48 m ahead (gap 43 m), closing at 4.5 m/s. Host holding speed: gaps at t = 0.5..3 s are
    # 40.75, 38.5, 36.25, 34, 31.75, 29.5 m against a desired 2 + 1.5 * 19.5 = 31.25 m, so only the
    # last instant is bounded. Hold-speed row: eq. (9) + lane deficit (19.5 - 15)^2 (1 + 0.5) at one of
    # six instants, plus eq. (2) against the leader: closing (dv = -4.5 m/s), so both of its terms count.
    cfg = CFG
    s = _alone_behind(48.0)
    row = int(np.flatnonzero(cfg.host_grid() == 0.0)[0])
    t = cfg.sample_times()
    gaps = 43.0 - 4.5 * t
    p = cfg.cost
    safety = p.kappa_v_log / (4.5**2 + p.upsilon) + p.kappa_s_log / (gaps**2 + p.upsilon)
    efficiency = np.where(gaps < 31.25, 4.5**2 * (1 + cfg.lane_speed_weight), 0.0)
    w = cfg.host_weights
    want = float(np.mean(w.safety * safety + w.efficiency * efficiency))
    assert stay_costs(s, cfg)[row] == pytest.approx(want, rel=1e-12)


def test_a_far_slow_leader_no_longer_makes_the_host_brake():
    s = _alone_behind(48.0)
    literal = decide(s, replace(CFG, target_gap_time=math.inf))
    aware = decide(s, CFG)
    assert literal.accel < 0.0  # eq. (10) as written: brake toward 15 m/s at once
    assert aware.accel > literal.accel
    close = decide(_alone_behind(25.0), CFG)  # inside the desired gap: the bound holds
    assert close.accel < 0.0


@pytest.mark.parametrize("kw", [{"target_gap_time": -1.0}, {"target_gap_time": float("nan")}, {"target_gap_min": -2.0}, {"target_gap_time": True}])
def test_bad_gap_parameters_are_rejected(kw):
    with pytest.raises(ValueError, match="GameConfig.target_gap"):
        GameConfig(**kw)
