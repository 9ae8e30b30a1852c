"""Fast paths of the MPC's hot loop give exactly the numbers of the plain reference functions."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planners.mpc import MPCConfig, rollout
from planners.potential_field import (
    RoadField,
    VehicleFieldSource,
    combined_potential_and_gradient,
    road_potential,
    road_potential_gradient,
    vehicle_potential,
    vehicle_potential_gradient,
)
from styles import FieldShape, get_style

STYLES = ("aggressive", "normal", "cautious")
PEAKED = FieldShape(1.0, rho_x=6.0, rho_y=1.3, shape_b=1.5, speed_gain=0.02)  # b != 1: the general branch


@settings(max_examples=80, deadline=None)
@given(st.integers(1, 5), st.integers(0, 10_000), st.booleans(), st.booleans())
def test_vehicle_source_field_equals_per_vehicle_reference(m, seed, on_centre, peaked):
    rng = np.random.default_rng(seed)
    n_t = 30
    xs, ys = rng.uniform(-40, 40, (m, n_t)), rng.uniform(0, 7, (m, n_t))
    vs = rng.uniform(0, 30, (m, n_t))
    shapes = tuple(PEAKED if peaked and i == m - 1 else get_style(STYLES[i % 3]).field for i in range(m))
    px, py = rng.uniform(-40, 40, n_t), rng.uniform(0, 7, n_t)
    if on_centre:  # the singular point xi -> 0 takes the masked reference path
        px[3], py[3] = xs[0, 3], ys[0, 3]
    source = VehicleFieldSource(xs, ys, vs, shapes)
    road = RoadField(2)
    value, g_x, g_y = combined_potential_and_gradient(px, py, source, road)
    per_p = np.stack([vehicle_potential(px, py, xs[i], ys[i], vs[i], shapes[i]) for i in range(m)])
    per_g = [vehicle_potential_gradient(px, py, xs[i], ys[i], vs[i], shapes[i]) for i in range(m)]
    # exact for b = 1; with b = 1.5 the per-vehicle reference raises to a Python-float exponent, which
    # numpy may evaluate by a fast path (s**0.5 -> sqrt) one ulp away from the array pow. That ulp is
    # one of a term's, so the sum is compared within 1e-13 of the terms' own magnitude (a sum of terms of
    # both signs can be far smaller than its terms: seed 7706 with m = 3 differs by 1.1e-13 relative)
    def check(got, terms, base):
        want = base + terms.sum(axis=0)
        if not peaked:
            np.testing.assert_array_equal(got, want)
        else:
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-13 * (np.abs(terms).sum(axis=0) + np.abs(base)).max())
    check(value, per_p, road_potential(py, road))
    check(g_x, np.stack([g[0] for g in per_g]), np.zeros(n_t))
    check(g_y, np.stack([g[1] for g in per_g]), road_potential_gradient(py, road))


@settings(max_examples=60, deadline=None)
@given(st.floats(0, 35), st.floats(-0.2, 0.2), st.floats(-4, 2), st.lists(st.floats(-2, 2), min_size=20, max_size=20), st.floats(5, 40))
def test_rollout_equals_step_by_step_recursion(v0, phi0, a_x, controls, v_max):
    """Eq. (35) as the plain forward-Euler loop the rollout's cumulative sums replace."""
    cfg = MPCConfig()
    state = np.array([v0, phi0, 3.0, 5.25])
    got = rollout(state, a_x, np.array(controls), cfg, v_max)
    x = state.copy()
    rows = [x.copy()]
    for k in range(cfg.n_p):
        u = controls[min(k, cfg.n_c - 1)]
        v, phi = x[0], x[1]
        x = np.array([
            min(max(v0 + cfg.dt * a_x * (k + 1), 0.0), max(v_max, v0)),
            phi + cfg.dt * u / max(v, cfg.v_min),
            x[2] + cfg.dt * v * np.cos(phi),
            x[3] + cfg.dt * v * np.sin(phi),
        ])
        rows.append(x)
    np.testing.assert_allclose(got, np.array(rows), rtol=1e-12, atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(st.floats(0, 35), st.floats(-0.1, 0.1), st.floats(0.5, 6.5), st.floats(-4, 2), st.lists(st.floats(-2, 2), min_size=20, max_size=20), st.integers(0, 1000))
def test_planner_evaluation_equals_true_cost_exactly(v0, phi0, y0, a_x, controls, seed):
    """The SCP's cost (per-plan speed profile, fused field) is the numpy twin of eq. (40), to the bit."""
    from planners.mpc import MPCPlanner, PlanningProblem, true_cost

    rng = np.random.default_rng(seed)
    cfg = MPCConfig()
    t = cfg.dt * np.arange(1, cfg.n_p + 1)
    xs = rng.uniform(-30, 40, (3, 1)) + rng.uniform(5, 25, (3, 1)) * t
    source = VehicleFieldSource(xs, np.repeat(rng.uniform(0, 7, (3, 1)), cfg.n_p, axis=1), np.full((3, cfg.n_p), 15.0), tuple(get_style(s).field for s in STYLES))
    problem = PlanningProblem(np.array([v0, phi0, 0.0, y0]), a_x, 1.75, RoadField(2), source, u_prev=0.3)
    u = np.array(controls)
    planner = MPCPlanner(cfg)
    cost, (states, *_rest) = planner._evaluate(problem, u)
    assert cost == true_cost(problem, u, cfg)
    np.testing.assert_array_equal(states, rollout(problem.state, a_x, u, cfg, problem.v_max))
