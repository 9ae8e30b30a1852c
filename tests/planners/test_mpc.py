import numpy as np
import pytest

from planners import mpc as mpc_module
from planners.mpc import MPCConfig, MPCPlanner, PlanningProblem, PlanResult, rollout, true_cost
from planners.potential_field import RoadField, VehicleFieldSource, combined_potential, combined_potential_gradient, road_potential
from styles import get_style

ROAD = RoadField(2)


@pytest.fixture(scope="module")
def planner():
    return MPCPlanner()


def lane_change(state_y=None, obstacles=None):
    y0 = ROAD.lane_center(2) if state_y is None else state_y
    return PlanningProblem(np.array([20.0, 0.0, 0.0, float(y0)]), 0.0, float(ROAD.lane_center(1)), ROAD, obstacles)


def closed_loop(planner, problem_fn, steps=60):
    s = np.array([20.0, 0.0, 0.0, float(ROAD.lane_center(2))])
    prev = None
    ys = []
    for k in range(steps):
        prob = problem_fn(s, k, 0.0 if prev is None else prev.a_y)
        res = planner.plan(prob, warm_start=prev)
        prev = res
        v, phi, x, y = s
        u = res.a_y
        s = np.array([v, phi + 0.1 * u / v, x + 0.1 * v * np.cos(phi), y + 0.1 * v * np.sin(phi)])
        ys.append(s[3])
    return np.array(ys)


def test_lane_change_without_obstacles(planner):
    prob = lane_change()
    res = planner.plan(prob)
    assert res.source == "optimal"
    assert np.all(np.abs(res.controls) <= planner.config.a_y_max + 1e-9)
    assert np.all((res.states[:, 3] > 0) & (res.states[:, 3] < ROAD.width))
    # no worse than a hand-made lane-change sequence (push, then brake)
    c = planner.config
    hand = np.concatenate([np.full(c.n_c // 2, 1.0), np.full(c.n_c - c.n_c // 2, -1.0)])
    assert res.cost <= true_cost(prob, hand, c) + 1e-9
    assert res.cost <= true_cost(prob, np.zeros(c.n_c), c) + 1e-9
    assert res.cost == pytest.approx(true_cost(prob, res.controls, c))
    # receding horizon: reaches lane 1's centre line and stays on the road
    ys = closed_loop(planner, lambda s, k, u_prev: PlanningProblem(s, 0.0, float(ROAD.lane_center(1)), ROAD, u_prev=u_prev))
    assert abs(ys[-1] - ROAD.lane_center(1)) < 0.2
    assert ys.max() < ROAD.width and ys.min() > 0


def test_obstacle_in_target_lane_pushes_plan_away(planner):
    field = get_style("normal").field
    c = planner.config
    t = c.dt * np.arange(1, c.n_p + 1)
    ox = 9.0 + 20.0 * t  # same speed as the host, just ahead in the target lane
    obst = VehicleFieldSource(ox[None, :], np.full((1, c.n_p), ROAD.lane_center(1)), np.full((1, c.n_p), 20.0), (field,))
    free = planner.plan(lane_change())
    blocked = planner.plan(lane_change(obstacles=obst))

    def exposure(plan):  # the obstacle's own field summed along the planned path
        return combined_potential(plan.states[1:, 2], plan.states[1:, 3], obst, ROAD).sum() - combined_potential(
            plan.states[1:, 2], plan.states[1:, 3], None, ROAD
        ).sum()

    assert exposure(blocked) < exposure(free)
    assert blocked.states[-1, 3] < free.states[-1, 3]  # it also moves less far into the target lane


def test_linearized_field_matches_value_and_gradient(planner):
    field = get_style("aggressive").field
    c = planner.config
    obst = VehicleFieldSource(np.full((1, c.n_p), 25.0), np.full((1, c.n_p), 3.0), np.full((1, c.n_p), 12.0), (field,))
    prob = lane_change(obstacles=obst)
    u0 = np.linspace(0.5, -0.3, c.n_c)
    lin = planner._linearize(prob, u0)
    states = rollout(prob.state, prob.a_x, u0, c)
    # the field output is P^c less the road field at the target lane's centre (MPCConfig.field_relative_to_lane)
    level = float(road_potential(prob.target_y, ROAD)) if c.field_relative_to_lane else 0.0
    assert level > 0.0
    np.testing.assert_allclose(lin.field, combined_potential(states[1:, 2], states[1:, 3], obst, ROAD) - level)
    # directional derivative of the exact composite map equals the linearization's Jacobian
    h = 1e-6
    direction = np.random.default_rng(3).normal(size=c.n_c)
    plus = rollout(prob.state, prob.a_x, u0 + h * direction, c)
    minus = rollout(prob.state, prob.a_x, u0 - h * direction, c)
    fd_field = (combined_potential(plus[1:, 2], plus[1:, 3], obst, ROAD) - combined_potential(minus[1:, 2], minus[1:, 3], obst, ROAD)) / (2 * h)
    np.testing.assert_allclose(lin.jac_field @ direction, fd_field, rtol=1e-4, atol=1e-8)
    np.testing.assert_allclose(lin.jac_y @ direction, (plus[1:, 3] - minus[1:, 3]) / (2 * h), rtol=1e-4, atol=1e-9)


def test_fast_backend_matches_cvxpy_backend():
    prob = lane_change()
    fast = MPCPlanner(backend="fast").plan(prob)
    slow = MPCPlanner(backend="cvxpy").plan(prob)
    np.testing.assert_allclose(fast.controls, slow.controls, atol=1e-5)


@pytest.mark.parametrize("failure", ["infeasible", "raise", "nan"])
def test_fault_injection_gives_finite_plan_with_source(monkeypatch, failure):
    planner = MPCPlanner()
    prob = lane_change()
    good = planner.plan(prob)
    assert good.source == "optimal"

    def broken(self):
        if failure == "raise":
            raise RuntimeError("solver exploded")
        if failure == "infeasible":
            return None, "infeasible", 0.0
        return np.full(self.config.n_c, np.nan), "optimal", 0.0

    monkeypatch.setattr(MPCPlanner, "_solve_qp", broken)
    shifted = planner.plan(prob, warm_start=good)
    assert shifted.source == "shifted"
    np.testing.assert_allclose(shifted.controls, np.append(good.controls[1:], good.controls[-1]))
    cold = planner.plan(prob)
    assert cold.source == "brake" and cold.a_x < 0
    for res in (shifted, cold):
        assert np.all(np.isfinite(res.controls)) and np.all(np.isfinite(res.states))
        assert np.all(np.abs(res.controls) <= planner.config.a_y_max + 1e-9)
        assert "solver" in res.status or res.status == "infeasible" or res.status == "optimal"
    monkeypatch.undo()
    again = planner.plan(prob, warm_start=cold)
    assert again.source == "optimal"


def test_inaccurate_solution_is_accepted_after_check(monkeypatch):
    planner = MPCPlanner()
    real = MPCPlanner._solve_qp

    def almost(self):
        d, _, t = real(self)
        return d, "optimal_inaccurate", t

    monkeypatch.setattr(MPCPlanner, "_solve_qp", almost)
    res = planner.plan(lane_change())
    assert res.source == "inaccurate"
    assert np.all(np.abs(res.controls) <= planner.config.a_y_max + 1e-9)


@pytest.mark.parametrize(
    "kwargs, field",
    [(dict(n_c=30, n_p=30), "n_c"), (dict(dt=0.0), "dt"), (dict(dt=-0.1), "dt"), (dict(a_y_max=float("nan")), "a_y_max")],
)
def test_bad_config(kwargs, field):
    with pytest.raises(ValueError, match=f"MPCConfig.{field}"):
        MPCConfig(**kwargs)


def test_bad_problem_inputs():
    with pytest.raises(ValueError, match="state"):
        PlanningProblem(np.array([20.0, np.nan, 0.0, 1.0]), 0.0, 1.75, ROAD)
    with pytest.raises(ValueError, match="state"):
        PlanningProblem(np.array([20.0, 0.0, 0.0]), 0.0, 1.75, ROAD)
    with pytest.raises(ValueError, match="target_y"):
        PlanningProblem(np.array([20.0, 0.0, 0.0, 1.75]), 0.0, 99.0, ROAD)
    with pytest.raises(ValueError, match="n_lanes"):
        RoadField(0)


def _sizes(path):
    import ast

    tree = ast.parse(path.read_text(encoding="utf-8"))
    return {(type(n).__name__, n.name): n.end_lineno - n.lineno + 1 for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.ClassDef))}


def test_the_mpc_modules_keep_classes_under_200_and_functions_under_60_lines():
    from pathlib import Path

    files = sorted((Path(mpc_module.__file__).parent).glob("mpc*.py"))
    assert files
    too_big = {
        f"{f.name}:{name}": lines
        for f in files
        for (kind, name), lines in _sizes(f).items()
        if lines > (200 if kind == "ClassDef" else 60)
    }
    assert not too_big, too_big


def test_the_model_and_the_starts_do_not_import_the_planner():
    """planners.mpc imports mpc_model and mpc_starts, never the other way round (no module cycle)."""
    import ast
    from pathlib import Path

    folder = Path(mpc_module.__file__).parent
    for name in ("mpc_model.py", "mpc_starts.py"):
        tree = ast.parse((folder / name).read_text(encoding="utf-8"))
        imported = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)} | {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
        assert not imported & {"mpc", "planners.mpc"}, (name, imported)
    assert mpc_module.MPCConfig.__module__ == "planners.mpc_model" and mpc_module.steering_seed.__module__ == "planners.mpc_starts"
