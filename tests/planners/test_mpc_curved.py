"""The MPC on a curved road (issue 26): the model in the road's frame, its linearization, the plan's
cost, the a_y fed back to the game, and the straight road left exactly as it was."""

from __future__ import annotations

import numpy as np
import pytest

from planners.mpc import MPCConfig, MPCPlanner, PlanningProblem, rollout, true_cost
from planners.mpc_model import road_accel
from planners.potential_field import RoadField, VehicleFieldSource
from planners.road import RoadGeometry, Segment
from styles import get_style

KAPPA = 1.0 / 400.0
CURVED = RoadField(2, geometry=RoadGeometry(2, 3.5, (Segment(2000.0, KAPPA),), -100.0))
STRAIGHT_GEOMETRY = RoadField(2, geometry=RoadGeometry(2, 3.5))


def _obstacle(cfg: MPCConfig) -> VehicleFieldSource:
    t = cfg.dt * np.arange(1, cfg.n_p + 1)
    return VehicleFieldSource(np.array([25.0 + 15.0 * t]), np.full((1, cfg.n_p), 5.25), np.full((1, cfg.n_p), 15.0), (get_style("normal").field,))


def test_a_straight_geometry_rolls_out_the_same_bits_as_no_geometry():
    cfg = MPCConfig()
    state, u = np.array([20.0, 0.01, 5.0, 1.75]), np.linspace(-0.5, 0.8, cfg.n_c)
    assert rollout(state, 0.5, u, cfg, 30.0, STRAIGHT_GEOMETRY).tobytes() == rollout(state, 0.5, u, cfg, 30.0).tobytes()
    prob = PlanningProblem(state, 0.5, 5.25, RoadField(2), _obstacle(cfg))
    same = PlanningProblem(state, 0.5, 5.25, STRAIGHT_GEOMETRY, _obstacle(cfg))
    a, b = MPCPlanner(cfg).plan(prob), MPCPlanner(cfg).plan(same)
    assert a.controls.tobytes() == b.controls.tobytes() and a.cost == b.cost


def test_holding_the_road_accel_keeps_the_lane_on_a_bend():
    """u = v^2 kappa / (1 - kappa d) follows the arc: d stays put, s advances at v / (1 - kappa d)."""
    cfg = MPCConfig()
    d0, v = 1.75, 20.0
    state = np.array([v, 0.0, 0.0, d0])
    hold = np.full(cfg.n_c, v * v * KAPPA / (1.0 - KAPPA * d0))
    states = rollout(state, 0.0, hold, cfg, 30.0, CURVED)
    assert np.max(np.abs(states[:, 3] - d0)) < 0.02  # forward Euler's chord error only
    assert states[-1, 2] == pytest.approx(v * cfg.n_p * cfg.dt / (1.0 - KAPPA * d0), rel=2e-3)
    straight_on = rollout(state, 0.0, np.zeros(cfg.n_c), cfg, 30.0, CURVED)
    assert straight_on[-1, 3] < d0 - 4.0  # without steering the host leaves the bend outward (to the right)


def test_the_plane_rollout_is_the_frenet_model_with_the_curvature_terms():
    """s' = v cos(phi) / (1 - kappa d), d' = v sin(phi), phi' = a_y / v - kappa s', integrated finely,
    ends where the MPC's rollout ends (to forward Euler's first order in dt)."""
    cfg = MPCConfig()
    state, u = np.array([18.0, 0.02, 0.0, 2.0]), np.linspace(0.2, 1.2, cfg.n_c)
    states = rollout(state, 0.0, u, cfg, 30.0, CURVED)
    s, d, phi, v, h = 0.0, 2.0, 0.02, 18.0, cfg.dt / 200
    for k in range(cfg.n_p):
        a_y = u[min(k, cfg.n_c - 1)]
        for _ in range(200):
            s_rate = v * np.cos(phi) / (1.0 - KAPPA * d)
            s, d, phi = s + h * s_rate, d + h * v * np.sin(phi), phi + h * (a_y / v - KAPPA * s_rate)
    assert states[-1, 2] == pytest.approx(s, abs=0.05)
    assert states[-1, 3] == pytest.approx(d, abs=0.05)
    assert states[-1, 1] == pytest.approx(phi, abs=0.01)


def test_the_linearization_matches_finite_differences_on_a_bend():
    cfg = MPCConfig()
    prob = PlanningProblem(np.array([18.0, 0.0, 0.0, 1.75]), 0.0, 5.25, CURVED, _obstacle(cfg))
    planner = MPCPlanner(cfg)
    u = np.linspace(0.3, 0.9, cfg.n_c)
    speed = planner._speed_profile(prob)
    lin = planner._linearize(prob, u, None, speed)
    h = 1e-6
    for j in (0, 4, cfg.n_c - 1):
        up, dn = u.copy(), u.copy()
        up[j] += h
        dn[j] -= h
        (_, (s_up, f_up, _, _)), (_, (s_dn, f_dn, _, _)) = planner._evaluate(prob, up, speed), planner._evaluate(prob, dn, speed)
        np.testing.assert_allclose((s_up[1:, 3] - s_dn[1:, 3]) / (2 * h), lin.jac_y[:, j], rtol=1e-4, atol=1e-7)
        np.testing.assert_allclose((f_up - f_dn) / (2 * h), lin.jac_field[:, j], rtol=1e-4, atol=1e-7)


def test_a_plan_on_a_bend_costs_what_true_cost_says_and_feeds_back_the_change_only():
    cfg = MPCConfig()
    prob = PlanningProblem(np.array([20.0, 0.0, 0.0, 1.75]), 0.0, 5.25, CURVED, _obstacle(cfg))
    plan = MPCPlanner(cfg).plan(prob)
    assert plan.source == "optimal"
    assert plan.cost == true_cost(prob, plan.controls, cfg)
    demand = road_accel(CURVED, plan.states, cfg.n_c)
    np.testing.assert_array_equal(plan.road_accel, demand)
    assert demand.mean() == pytest.approx(20.0**2 * KAPPA, rel=0.05)
    assert plan.rms_lateral_accel == pytest.approx(float(np.sqrt(np.mean((plan.controls - demand) ** 2))))
    steady = 20.0**2 * KAPPA / (1.0 - KAPPA * 1.75)  # the a_y applied before, in the closed loop
    keep = MPCPlanner(cfg).plan(PlanningProblem(np.array([20.0, 0.0, 0.0, 1.75]), 0.0, 1.75, CURVED, u_prev=steady))
    assert keep.rms_lateral_accel < 0.1 < float(np.sqrt(np.mean(keep.controls**2)))  # keeping the lane on a bend is no manoeuvre
    assert np.max(np.abs(keep.states[:, 3] - 1.75)) < 0.1


def test_a_horizon_on_one_piece_maps_as_the_whole_road_does():
    from planners.road import piece_between

    g = RoadGeometry(2, 3.5, (Segment(100.0), Segment(300.0, 1.0 / 250.0), Segment(200.0, -1.0 / 300.0)), -50.0)
    for s0 in (-80.0, 20.0, 120.0, 300.0, 500.0):
        piece = piece_between(g, s0, s0 + 60.0)
        s = s0 + np.linspace(0.0, 60.0, 31)
        d = np.linspace(1.0, 5.0, 31)
        if piece is None:
            continue
        x, y = g.to_xy(s, d)
        for a, b in zip(piece.to_frenet(x, y, s + 0.3), g.to_frenet(x, y, s + 0.3)):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-9)
        assert piece.heading(s).tobytes() == g.heading(s).tobytes()
        assert [a.tobytes() for a in piece.frenet_jacobian(s, d)] == [a.tobytes() for a in g.frenet_jacobian(s, d)]
        px, py, h = piece.pose(float(s[3]), float(d[3]))
        assert (px, py, h) == pytest.approx((float(x[3]), float(y[3]), float(g.heading(s[3]))), abs=1e-9)
    assert piece_between(g, 40.0, 100.0) is None  # s = 50 joins the straight lead-in and the first arc
