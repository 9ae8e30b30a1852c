import numpy as np
import pytest

from planners import costs
from planners.params import CostParams

P = CostParams(kappa_v_log=3.0, kappa_s_log=50.0, kappa_v_lat=4.0, kappa_s_lat=60.0, kappa_ax=2.0, kappa_ay=5.0, kappa_ax_ov=1.5, upsilon=0.5, l_v=5.0)


def test_longitudinal_safety_eq2_hand_value():
    # ahead 20 m, closing at 4 m/s: dv=-4, ds=20-5=15
    got = costs.host_longitudinal_safety(0.0, 20.0, 20.0, 16.0, P)
    expected = 3.0 * 1 / (16 + 0.5) + 50.0 / (225 + 0.5)
    assert got == pytest.approx(expected)


def test_indicator_switches_at_zero_relative_speed():
    assert costs.closing_indicator(-1e-9) == 1.0
    assert costs.closing_indicator(0.0) == 0.0
    assert costs.closing_indicator(2.0) == 0.0
    just_closing = costs.host_longitudinal_safety(0.0, 10.0 + 1e-6, 20.0, 10.0, P)
    equal_speed = costs.host_longitudinal_safety(0.0, 10.0, 20.0, 10.0, P)
    assert just_closing - equal_speed == pytest.approx(3.0 / 0.5, rel=1e-4)


def test_lateral_safety_eq5_6_host_in_front():
    # host 12 m ahead of the obstacle, obstacle faster by 3 m/s: dv = vh - vo = -3, ds = 12 - 5 = 7
    got = costs.lateral_safety(12.0, 15.0, 0.0, 18.0, P)
    assert got == pytest.approx(4.0 / (9 + 0.5) + 60.0 / (49 + 0.5))


def test_lateral_safety_obstacle_in_front_swaps_roles():
    # obstacle 12 m ahead, host faster by 3: front-minus-rear dv = -3, ds = 7
    assert costs.lateral_safety(0.0, 18.0, 12.0, 15.0, P) == pytest.approx(4.0 / 9.5 + 60.0 / 49.5)


def test_overlap_is_as_costly_as_touching():
    touching = costs.lateral_safety(5.0, 10.0, 0.0, 10.0, P)
    overlapping = costs.lateral_safety(1.0, 10.0, 0.0, 10.0, P)
    assert overlapping == pytest.approx(touching) == pytest.approx(60.0 / 0.5)


def test_eq1_alpha_switching():
    lon, lat = np.array(7.0), np.array(11.0)
    assert costs.host_safety(0, lon, lat) == pytest.approx(7.0)
    assert costs.host_safety(1, lon, lat) == pytest.approx(11.0)
    assert costs.host_safety(-1, lon, lat) == pytest.approx(11.0)


def test_eq8_comfort_drops_lateral_term_when_keeping_lane():
    assert costs.host_comfort(0, 1.5, 2.0, P) == pytest.approx(2.0 * 2.25)
    assert costs.host_comfort(-1, 1.5, 2.0, P) == pytest.approx(2.0 * 2.25 + 5.0 * 4.0)
    assert costs.obstacle_comfort(2.0, P) == pytest.approx(6.0)


def test_eq9_10_efficiency():
    assert costs.target_speed(25.0, 15.0) == 15.0
    assert costs.target_speed(25.0, np.inf) == 25.0
    assert costs.efficiency_cost(20.0, costs.target_speed(25.0, 15.0)) == pytest.approx(25.0)


def test_eq11_and_eq20_weighting():
    from styles import Weights

    w = Weights(0.5, 0.3, 0.2)
    assert costs.host_cost(10.0, 20.0, 30.0, w) == pytest.approx(5 + 6 + 6)
    assert costs.obstacle_cost(10.0, 20.0, 30.0, w) == pytest.approx(17.0)


def test_eq12_obstacle_safety_switching():
    assert costs.obstacle_safety(0, 3.0, 9.0) == 3.0
    assert costs.obstacle_safety(1, 3.0, 9.0) == 9.0


def test_prediction_keeps_speed_in_bounds_eq23():
    x, v = costs.predict_longitudinal(0.0, 2.0, -4.0, np.array([0.25, 0.5, 1.0, 2.0]), 30.0)
    np.testing.assert_allclose(v, [1.0, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(x, [0.375, 0.5, 0.5, 0.5])  # stops at 0.5 m and stays
    x, v = costs.predict_longitudinal(0.0, 28.0, 2.0, np.array([0.5, 2.0]), 30.0)
    np.testing.assert_allclose(v, [29.0, 30.0])
    np.testing.assert_allclose(x, [14.25, 28.0 + 1.0 + 30.0 * 1.0])


def test_costs_vectorize_over_grids():
    a = np.linspace(-3, 3, 7)[:, None]
    t = np.linspace(0.5, 3, 6)[None, :]
    x, v = costs.predict_longitudinal(0.0, 20.0, a, t, 30.0)
    assert x.shape == v.shape == (7, 6)
    c = costs.lateral_safety(x, v, -10.0, 15.0, P)
    assert c.shape == (7, 6) and np.all(np.isfinite(c))
