"""The compiled follower kernels give the numpy reference's bits (planners.kernels)."""

import importlib
import os
import pickle
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from planners import kernels
from planners.game.followers import FollowerBatch, _memo, best_responses_after, follower_cost_batch_after, follower_cost_now
from planners.game.ties import smallest_best_responses
from planners.params import GameConfig

numba_kernels = importlib.import_module("planners._numba_kernels")  # the kernels, whatever backend is chosen


def _env(**changes):
    """This process's environment with STACKELBERG_KERNELS changed (None: removed)."""
    env = dict(os.environ)
    for k, v in changes.items():
        env.pop(k, None) if v is None else env.__setitem__(k, v)
    return env


def _backend_in_fresh_process(**changes) -> str:
    code = "from planners import kernels; print(kernels.backend())"
    return subprocess.run([sys.executable, "-c", code], env=_env(**changes), capture_output=True, text=True, check=True).stdout.strip()

speed = st.one_of(st.floats(0, 40), st.sampled_from([0.0, 20.0, 1e-9]))
accel = st.one_of(st.floats(-8, 4), st.sampled_from([0.0, -0.0, 5e-324, -1e-300, 2.0]))
follower = st.tuples(
    st.floats(-120, 120), speed, st.floats(0, 1), st.floats(0, 1), st.floats(0, 1),
    st.one_of(st.none(), st.tuples(st.floats(-10, 80), speed)), st.booleans(), st.floats(1e-6, 30), st.floats(1, 30),
)


def _batch(followers) -> FollowerBatch:
    rows = [(x, v, s, c, e, np.inf if lead is None else x + lead[0], np.inf if lead is None else lead[1], lim, cap) for x, v, s, c, e, lead, _, lim, cap in followers]
    return FollowerBatch.from_rows(rows, [f[6] for f in followers])


def _user_batch(followers) -> FollowerBatch:
    """The same batch built from its fields (its parts derived at each use, not kept)."""
    b = _batch(followers)
    return FollowerBatch(**{name: np.array(getattr(b, name)) for name in FollowerBatch.__dataclass_fields__})


def _same_bits(a, b) -> bool:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and np.array_equal(a.view(np.int64), b.view(np.int64))


@pytest.fixture(params=["numpy", "numba"])
def backend(request):
    """Runs a test once per backend (the choice is restored afterwards)."""
    with kernels.using(request.param) as name:
        yield name


def test_numba_is_the_default_backend():
    # numba is a dependency: with it installed, "auto" (unset or empty variable) runs the kernels
    assert _backend_in_fresh_process(STACKELBERG_KERNELS=None) == "numba"
    assert _backend_in_fresh_process(STACKELBERG_KERNELS="") == "numba"
    assert _backend_in_fresh_process(STACKELBERG_KERNELS=" NumPy ") == "numpy"
    with kernels.using("auto"):
        assert kernels.backend() == "numba"


@settings(max_examples=150, deadline=None)
@given(
    followers=st.lists(follower, min_size=1, max_size=7),
    host=st.tuples(st.floats(-120, 120), speed, accel, st.floats(1, 30)),
    n_samples=st.sampled_from([1, 2, 6, 7, 8, 9, 15, 16, 17, 40, 127, 128]),
    horizon=st.floats(0.1, 8),
    user_built=st.booleans(),
)
def test_mean_costs_and_responses_equal_the_numpy_reference(followers, host, n_samples, horizon, user_built):
    game = GameConfig(n_samples=n_samples, horizon_s=horizon)
    t, grid = game.sample_times(), game.follower_grid()
    batch = (_user_batch if user_built else _batch)(followers)
    total, _, _ = follower_cost_batch_after(batch, host, t, grid, game)
    reference = total.sum(axis=-1) / total.shape[-1]
    rows, flags = kernels.pack(batch)
    got = numba_kernels.mean_costs_after(rows, flags, *host, grid, t, kernels.cost_vector(game.cost))
    assert _same_bits(got, reference)
    with kernels.using("numba"):
        assert _same_bits(kernels.best_responses_after(batch, host, t, grid, game), smallest_best_responses(reference, grid, game.tie_tolerance))


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(followers=st.lists(follower, min_size=1, max_size=7), host=st.tuples(st.floats(-120, 120), speed), accels=st.lists(accel, min_size=7, max_size=7))
def test_costs_now_equal_the_numpy_reference(backend, followers, host, accels):
    game = GameConfig()
    batch = _batch(followers)
    a = np.array(accels[: len(followers)])
    with kernels.using("numpy"):
        reference = follower_cost_now(batch, host[0], host[1], a, game)
    assert _same_bits(follower_cost_now(batch, host[0], host[1], a, game), reference)


@pytest.mark.parametrize("n", list(range(0, 129)))
def test_horizon_sum_is_numpys_pairwise_sum(n):
    rng = np.random.default_rng(n)
    buf = rng.random(max(n, 1)) * rng.choice([1.0, 1e8, 1e-8], max(n, 1))
    buf[rng.random(buf.size) < 0.2] = -0.0
    assert _same_bits(numba_kernels._pairwise_sum(buf, n), buf[None, :n].sum(axis=-1)[0])
    zeros = np.full(max(n, 1), -0.0)  # numpy's sum of negative zeros is +0.0
    assert _same_bits(numba_kernels._pairwise_sum(zeros, n), zeros[None, :n].sum(axis=-1)[0])


@given(rows=st.lists(st.lists(st.sampled_from([0.0, 0.5, 1.0, 1.0 + 1e-12, np.inf, np.nan]), min_size=15, max_size=15), min_size=1, max_size=6))
def test_tie_rule_equals_the_numpy_rule_row_by_row(rows):
    grid = GameConfig().follower_grid()
    cost = np.array(rows)
    got = numba_kernels.best_responses(cost, grid, 1e-9)
    for row, a in zip(cost, got):
        try:
            expected = smallest_best_responses(row, grid, 1e-9)[0]
        except ValueError:  # no finite minimum: the kernel marks the row, the caller raises
            assert np.isnan(a)
        else:
            assert a == expected



@pytest.mark.parametrize("row", ["at_the_bound", "all_inf", "nan_first"])
def test_tie_rule_edges(row):
    grid = GameConfig().follower_grid()
    cost = np.full(15, 5.0)
    if row == "at_the_bound":  # a = 0 lies exactly on the near-tie bound of the minimum at a = -4
        cost[0], cost[8] = 1.0, 1.0 + 1e-9 * (1.0 + 1.0)
    elif row == "all_inf":
        cost[:] = np.inf
    else:
        cost[0] = np.nan
    got = numba_kernels.best_responses(cost[None, :], grid, 1e-9)[0]
    if row == "nan_first":
        assert np.isnan(got)
        with pytest.raises(ValueError, match="no finite minimum"):
            smallest_best_responses(cost, grid, 1e-9)
    else:
        assert got == smallest_best_responses(cost, grid, 1e-9)[0] == 0.0


def _cycles(scenario, n_cycles):
    """Actions, rewards and observations of a scripted host with built-in followers."""
    import stackelberg_env as se

    env = se.raw_env(scenario=scenario, max_steps=n_cycles)
    env.reset(seed=3)
    policy = se.StyleFollowerPolicy(env.game)
    out = []
    for k, agent in enumerate(env.agent_iter()):
        obs, reward, term, trunc, info = env.last()
        out.append((agent, np.array(obs, dtype=float), reward))
        if term or trunc:
            env.step(None)
        elif agent == se.HOST:
            env.step(np.array([0.6, 0.0, 0.0, 0.0]) if k % 9 else np.array([-1.0, 1.0, 1.0, 0.0]))
        else:
            a = policy.act(env.world, env.index_of(agent), env.committed)
            out.append(("act", np.array([a]), 0.0))
            env.step(env.encode_follower_action(a))
    return out


@pytest.mark.parametrize("scene", ["case1", "case3", "random12"])
def test_episodes_are_identical_on_both_backends(scene):
    import stackelberg_env as se

    scenario = se.random_scenario(5, 3, 12) if scene == "random12" else scene
    with kernels.using("numba"):
        compiled = _cycles(scenario, 60)
    with kernels.using("numpy"):
        reference = _cycles(scenario, 60)
    assert len(compiled) == len(reference) > 100
    for (a1, o1, r1), (a2, o2, r2) in zip(compiled, reference):
        assert a1 == a2 and _same_bits(o1, o2) and _same_bits(r1, r2)


@pytest.mark.slow
def test_closed_loop_episode_is_identical_on_both_backends():
    from stackelberg_env import run_episode

    with kernels.using("numba"):
        compiled = run_episode("case2", styles={"V1": "aggressive"})
    with kernels.using("numpy"):
        reference = run_episode("case2", styles={"V1": "aggressive"})
    for name in ("x", "y", "v", "a_x", "rewards", "alpha"):
        assert _same_bits(getattr(compiled, name), getattr(reference, name)), name


def test_long_horizons_fall_back_to_numpy():
    # the kernels sum at most 128 instants; a longer horizon takes the reference path
    game = GameConfig(n_samples=129)
    batch = _batch([(0.0, 10.0, 0.4, 0.3, 0.3, None, True, 20.0, 20.0)])
    with kernels.using("numba"):
        assert kernels.best_responses_after(batch, (5.0, 12.0, 0.0, 20.0), game.sample_times(), game.follower_grid(), game) is None


def test_backend_choice_is_checked_and_restored():
    before = kernels.backend()
    with pytest.raises(ValueError, match="backend must be one of auto, numba, numpy; got 'cuda'"):
        kernels.set_backend("cuda")
    with kernels.using("numpy") as name:
        assert name == "numpy" == kernels.backend()
        assert kernels.compiled() is None
    assert kernels.backend() == before


def test_bad_environment_variable_names_it():
    code = "import planners.kernels"
    run = subprocess.run([sys.executable, "-c", code], env=_env(STACKELBERG_KERNELS="fast"), capture_output=True, text=True)
    assert run.returncode != 0
    assert "STACKELBERG_KERNELS must be one of auto, numba, numpy; got 'fast'" in run.stderr


def test_missing_numba_falls_back_under_auto_and_raises_when_asked(monkeypatch):
    before = kernels.backend()
    monkeypatch.setitem(sys.modules, "planners._numba_kernels", None)  # what an absent numba looks like to the import
    with kernels.using("auto"):
        assert kernels.backend() == "numpy"
    with pytest.raises(ImportError, match="STACKELBERG_KERNELS=numba"):
        with kernels.using("numba"):
            pass
    monkeypatch.undo()
    assert kernels.backend() == before


def test_preferring_yields_to_a_users_choice(monkeypatch):
    monkeypatch.setattr(kernels, "_chosen", False)
    monkeypatch.setattr(kernels, "_requested", "auto")
    monkeypatch.setattr(kernels, "_active", kernels._UNRESOLVED)
    with kernels.preferring("numpy") as name:
        assert name == "numpy" == kernels.backend()
        kernels.set_backend("numba")  # ends with the block, as in using()
    assert kernels.backend() == "numba" and not kernels._chosen
    with kernels.preferring("numpy") as name:
        assert name == "numpy"
    with kernels.using("numba"):  # a choice made in code stands
        with kernels.preferring("numpy") as name:
            assert name == "numba"
        with pytest.raises(ValueError, match="got 'cuda'"):  # and the preference is still checked
            with kernels.preferring("cuda"):
                pass
    code = "from planners import kernels\nwith kernels.preferring('numpy') as name: print(name)"
    run = subprocess.run([sys.executable, "-c", code], env=_env(STACKELBERG_KERNELS="numba"), capture_output=True, text=True, check=True)
    assert run.stdout.strip() == "numba"


def test_reproduce_runs_on_numpy_unless_told(monkeypatch, tmp_path):
    from stackelberg_env.experiments import reproduce as rep

    seen = []
    monkeypatch.setattr(kernels, "_chosen", False)
    monkeypatch.setattr(kernels, "_requested", "auto")
    monkeypatch.setattr(kernels, "_active", kernels._UNRESOLVED)
    monkeypatch.setattr(rep, "REPRODUCTION_RUNS", rep.REPRODUCTION_RUNS[:1])
    monkeypatch.setattr(rep, "_render", lambda task: seen.append(kernels.backend()) or (task[0], task[1], []))
    rep.reproduce(tmp_path, quiet=True)
    assert seen and set(seen) == {"numpy"}
    assert kernels.backend() == "numba"


def test_a_user_batch_edited_in_place_is_read_as_it_now_is():
    # only from_rows batches keep their kernel arrays; a batch built from its fields is re-read
    game = GameConfig()
    followers = [(10.0, 12.0, 0.5, 0.3, 0.2, (30.0, 11.0), False, 14.0, 20.0), (-5.0, 15.0, 0.2, 0.3, 0.5, None, False, 20.0, 20.0)]
    mine = _user_batch(followers)
    a = np.array([0.5, -1.0])
    with kernels.using("numba"):
        before = follower_cost_now(mine, 0.0, 14.0, a, game)
        mine.x[0] = -3.0
        mine.engaged[0] = True
        after = follower_cost_now(mine, 0.0, 14.0, a, game)
    with kernels.using("numpy"):
        assert _same_bits(after, follower_cost_now(mine, 0.0, 14.0, a, game))
    assert not np.array_equal(after, before)
    assert kernels.pack(mine) is not None and _memo(mine) is None  # it ran on the kernels, packed at each use
    kept = _batch(followers)
    rows, flags = kernels.pack(kept, _memo(kept))
    assert rows is kernels.pack(kept, _memo(kept))[0] and not rows.flags.writeable and not flags.flags.writeable



def _both(fn):
    """fn() on numba and on numpy: (value or exception type, ...) of each."""
    out = []
    for name in ("numba", "numpy"):
        with kernels.using(name):
            try:
                out.append(fn())
            except Exception as exc:  # the reference's error must be the kernel path's too
                out.append(type(exc))
    return out


def _plain(**fields):
    base = dict(x=np.array([0.0, 30.0, -20.0]), v=np.array([10.0, 12.0, 15.0]), safety=np.full(3, 0.4), comfort=np.full(3, 0.3), efficiency=np.full(3, 0.3),
                ahead_x=np.array([25.0, np.inf, 10.0]), ahead_v=np.array([9.0, np.inf, 14.0]), engaged=np.array([False, True, False]), v_limit=np.full(3, 20.0), v_cap=np.full(3, 25.0))
    base.update(fields)
    return FollowerBatch(**base)


@pytest.mark.parametrize("fields", [
    dict(engaged=False), dict(engaged=np.array(True)), dict(engaged=np.array([False])),  # broadcast flags
    dict(safety=np.array([0.4])), dict(v_limit=20.0),  # broadcast values
    dict(x=[0.0, 30.0, -20.0]),  # a list where an array is documented
    dict(engaged=np.array([False, True, False, True])),  # longer than the batch
])
def test_batches_the_kernels_do_not_take_run_on_numpy(fields):
    # the kernels read (m,) arrays only; anything else gives the reference's answer or its error
    game = GameConfig()
    batch = _plain(**fields)
    assert kernels.pack(batch) is None
    t, grid = game.sample_times(), game.follower_grid()
    responses = _both(lambda: kernels.best_responses_after(batch, (5.0, 14.0, 0.5, 25.0), t, grid, game))
    assert responses[0] is None  # no kernel answer: the caller runs the reference
    costs = _both(lambda: follower_cost_now(batch, 5.0, 14.0, np.array([0.5, -1.0, 0.0]), game))
    assert costs[0] is costs[1] if isinstance(costs[1], type) else _same_bits(costs[0], costs[1])


def test_accelerations_of_the_wrong_length_get_the_reference_error():
    game = GameConfig()
    batch = _plain()
    got = _both(lambda: follower_cost_now(batch, 5.0, 14.0, np.array([0.5, -1.0]), game))
    assert got == [ValueError, ValueError]


def test_a_pickled_or_copied_batch_forgets_what_it_kept():
    import copy

    game = GameConfig()
    made = _batch([(10.0, 12.0, 0.5, 0.3, 0.2, (20.0, 11.0), False, 14.0, 20.0), (-5.0, 15.0, 0.2, 0.3, 0.5, None, False, 20.0, 20.0)])
    t, grid = game.sample_times(), game.follower_grid()
    for clone in (pickle.loads(pickle.dumps(made)), copy.deepcopy(made)):
        clone.x[0] = -3.0  # writable again: it must be read as it now is, on both backends
        costs = _both(lambda: follower_cost_now(clone, 0.0, 14.0, np.array([0.5, -1.0]), game))
        assert _same_bits(costs[0], costs[1])
        with kernels.using("numba"):
            fast = kernels.best_responses_after(clone, (0.0, 14.0, 0.0, 20.0), t, grid, game)
        total, _, _ = follower_cost_batch_after(clone, (0.0, 14.0, 0.0, 20.0), t, grid, game)
        assert _same_bits(fast, smallest_best_responses(total.sum(axis=-1) / t.size, grid, game.tie_tolerance))
        assert _memo(clone) is None and not kernels.pack(clone)[0].flags.writeable


@settings(max_examples=200, deadline=None)
@given(
    cars=st.lists(st.tuples(st.floats(-500, 500), speed, accel), min_size=1, max_size=40),
    v_max=st.one_of(st.floats(0.5, 40), st.sampled_from([20.0, 1e-6])),
    n_samples=st.integers(1, 12),
)
def test_stacked_predictions_equal_predict_longitudinal(cars, v_max, n_samples):
    from planners.costs import predict_longitudinal

    t = GameConfig(n_samples=n_samples).sample_times()
    x0, v0, a = (np.array(col, dtype=float) for col in zip(*cars))
    rx, rv = predict_longitudinal(x0[:, None], v0[:, None], a[:, None], t[None, :], v_max)
    with kernels.using("numba"):
        fx, fv = kernels.predict_rows(x0, v0, a, t, v_max)
    assert _same_bits(fx, rx) and _same_bits(fv, rv)


def test_decisions_are_identical_on_both_backends():
    # the decision game's predictions come from the kernel: every table it builds is the same
    import dataclasses

    import stackelberg_env as se
    from planners.game import prepare_tables as prepare_decision
    from stackelberg_env.sim.perception import host_context

    game = GameConfig()
    compared = 0
    for seed in range(16):
        env = se.raw_env(scenario=se.random_scenario(seed, 3, 2 + seed), max_steps=5)
        env.reset(seed=seed)
        situation = host_context(env.world, game, lambda j: env.world.styles[j].weights).situation
        fast, reference = _both(lambda: prepare_decision(situation, game))
        assert _same_bits(fast.stay, reference.stay) and fast.sides.keys() == reference.sides.keys()
        for alpha, part in fast.sides.items():
            for f in dataclasses.fields(part):
                mine, theirs = getattr(part, f.name), getattr(reference.sides[alpha], f.name)
                assert (mine == theirs) if isinstance(mine, int) else _same_bits(mine, theirs), f.name
                compared += 1
    assert compared > 20


def test_warm_up_loads_what_the_environment_calls():
    # warm_up must use the argument types of the real calls, or the first real call would compile
    # (or load) another specialization inside whatever is being timed: checked in a fresh process
    with kernels.using("numpy"):
        assert kernels.warm_up() == 0.0
    code = """
import numpy as np
import stackelberg_env as se
from planners import kernels, _numba_kernels as k
kernels.warm_up()
used = (k.costs_now, k.best_responses_after, k.predict_rows, k.road_exponents, k.vehicle_exponents, k.field_sums)
before = [len(f.signatures) for f in used]
se.run_episode("case1", styles={"V2": "aggressive"})
env = se.raw_env(scenario=se.random_scenario(2, 3, 8), max_steps=10)
env.reset(seed=0)
policy = se.StyleFollowerPolicy(env.game)
for agent in env.agent_iter():
    obs, reward, term, trunc, info = env.last()
    if term or trunc:
        env.step(None)
    elif agent == se.HOST:
        env.step(np.array([0.5, 0.3, 1.0, 0.0]))
    else:
        env.step(env.encode_follower_action(policy.act(env.world, env.index_of(agent), env.committed)))
print(before, [len(f.signatures) for f in used])
"""
    run = subprocess.run([sys.executable, "-c", code], env=_env(STACKELBERG_KERNELS="numba"), capture_output=True, text=True, check=True)
    before, after = run.stdout.strip().split("] [")
    assert before + "]" == "[" + after and before == "[1, 1, 1, 1, 1, 1"



@settings(max_examples=300, deadline=None)
@given(
    n_lanes=st.integers(1, 8),
    n_points=st.integers(1, 35),
    styles=st.lists(st.sampled_from(["aggressive", "normal", "cautious"]), max_size=5),
    seed=st.integers(0, 2**31),
    on_marks=st.booleans(),
    singular=st.booleans(),
)
def test_field_and_gradient_equal_the_numpy_reference(n_lanes, n_points, styles, seed, on_marks, singular):
    from planners.potential_field import RoadField, VehicleFieldSource, combined_potential_and_gradient
    from planners.potential_field import _compiled_field_and_gradient as _compiled
    from styles import get_style

    rng = np.random.default_rng(seed)
    road = RoadField(n_lanes=n_lanes)
    x = rng.uniform(-60, 60, n_points)
    y = rng.uniform(-2, road.width + 2, n_points)
    if on_marks:  # exactly on lane marks and edges (np.sign(0) in the gradient)
        y[::2] = road.lane_width * rng.integers(0, n_lanes + 1, y[::2].size)
    vehicles = None
    if styles:
        m = len(styles)
        vx, vy = rng.uniform(-60, 60, (m, n_points)), rng.uniform(0, road.width, (m, n_points))
        if singular:  # a point on a vehicle's centre: the reference masks it, the kernels step aside
            vx[0, 0], vy[0, 0] = x[0], y[0]
        vehicles = VehicleFieldSource(vx, vy, rng.uniform(0, 30, (m, n_points)), tuple(get_style(s).field for s in styles))
    with kernels.using("numpy"):
        reference = combined_potential_and_gradient(x, y, vehicles, road)
    with kernels.using("numba"):
        fast = combined_potential_and_gradient(x, y, vehicles, road)
        taken = _compiled(x, y, vehicles, road) is not None
    assert taken == (n_points >= 2 and not (styles and singular))
    for a, b in zip(fast, reference):
        assert _same_bits(a, b)


def test_field_cases_the_kernels_do_not_take_run_on_numpy():
    from dataclasses import replace

    from planners.potential_field import RoadField, VehicleFieldSource
    from planners.potential_field import _compiled_field_and_gradient as _compiled
    from styles import get_style

    road = RoadField(n_lanes=3)
    x, y = np.array([1.0, 2.0]), np.array([1.5, 5.0])
    shape = get_style("normal").field
    with kernels.using("numba"):
        assert _compiled(x, y, None, road) is not None
        per_instant = VehicleFieldSource(np.array([[5.0, 6.0]]), np.array([[1.0, 1.0]]), np.array([[10.0, 10.0]]), (shape,))
        assert _compiled(x, y, per_instant, road) is not None
        fixed = VehicleFieldSource(np.array([5.0]), np.array([1.0]), np.array([10.0]), (shape,))  # (m,) against any points
        assert _compiled(x, y, fixed, road) is None
        curved = VehicleFieldSource(np.array([[5.0, 6.0]]), np.array([[1.0, 1.0]]), np.array([[10.0, 10.0]]), (replace(shape, shape_b=1.5),))
        assert _compiled(x, y, curved, road) is None  # b != 1 takes s**b: numpy's
        assert _compiled(x[:, None], y[:, None], None, road) is None
        # shapes numpy broadcasts (or refuses), layouts it sums in another order, one instant, a
        # road of more than 128 lines: all the reference's
        rows = np.array([[5.0, 6.0], [-3.0, -2.0]])
        column = VehicleFieldSource(rows, np.array([[1.0], [5.0]]), np.array([[10.0], [12.0]]), (shape, shape))
        assert _compiled(x, y, column, road) is None
        wide = VehicleFieldSource(rows, np.ones((2, 5)), np.ones((2, 5)), (shape, shape))
        assert _compiled(x, y, wide, road) is None
        fortran = VehicleFieldSource(np.asfortranarray(np.tile(rows, (5, 1))), np.ones((10, 2)), np.ones((10, 2)), (shape,) * 10)
        assert not fortran.x.flags.c_contiguous and _compiled(x, y, fortran, road) is None
        single = VehicleFieldSource(rows[:, :1], np.ones((2, 1)), np.ones((2, 1)), (shape, shape))
        assert _compiled(x[:1], y[:1], single, road) is None
        assert _compiled(x, y, None, RoadField(n_lanes=128)) is None
        assert _compiled(x, y, None, RoadField(n_lanes=126)) is not None


def test_field_layouts_and_sizes_numpy_sums_differently_give_the_reference_bits():
    from planners.potential_field import RoadField, VehicleFieldSource, combined_potential_and_gradient
    from styles import get_style

    rng = np.random.default_rng(12)
    shape = get_style("normal").field
    road = RoadField(n_lanes=3)
    cases = []
    m, t = 9, 10
    vx, vy, vv = rng.uniform(-20, 20, (m, t)), rng.uniform(0, road.width, (m, t)), rng.uniform(5, 25, (m, t))
    cases.append((rng.uniform(-10, 10, t), rng.uniform(0, road.width, t), VehicleFieldSource(np.asfortranarray(vx), np.asfortranarray(vy), vv, (shape,) * m), road))
    cases.append((np.array([0.0]), np.array([5.25]), VehicleFieldSource(vx[:, :1].copy(), np.full((m, 1), 5.25), np.full((m, 1), 20.0), (shape,) * m), road))
    cases.append((np.array([0.0, 1.0]), np.array([220.36, 3.0]), None, RoadField(n_lanes=130)))
    for x, y, vehicles, r in cases:
        with kernels.using("numpy"):
            reference = combined_potential_and_gradient(x, y, vehicles, r)
        with kernels.using("numba"):
            fast = combined_potential_and_gradient(x, y, vehicles, r)
        for a, b in zip(fast, reference):
            assert _same_bits(a, b)


# -- the public entries, on each backend ----------------------------------------------------------


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    followers=st.lists(follower, min_size=1, max_size=7),
    host=st.tuples(st.floats(-120, 120), speed, accel, st.floats(1, 30)),
    user_built=st.booleans(),
    some=st.booleans(),
)
def test_best_responses_after_is_the_tie_rule_on_the_horizon_mean(backend, followers, host, user_built, some):
    # one entry picks the backend; the answer is the reference's bits on either
    game = GameConfig()
    t, grid = game.sample_times(), game.follower_grid()
    batch = (_user_batch if user_built else _batch)(followers)
    rows = list(range(0, len(followers), 2)) if some else None
    total, _, _ = follower_cost_batch_after(batch, host, t, grid, game)
    chosen = total if rows is None else total[rows]
    expected = smallest_best_responses(chosen.sum(axis=-1) / t.size, grid, game.tie_tolerance)
    assert _same_bits(best_responses_after(batch, host, t, grid, game, rows), expected)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(cars=st.lists(st.tuples(st.floats(-500, 500), speed, accel), min_size=1, max_size=20), v_max=st.floats(0.5, 40))
def test_predict_rows_is_predict_longitudinal_row_by_row(backend, cars, v_max):
    from planners.costs import predict_longitudinal, predict_rows

    x0, v0, a = (np.array(c, dtype=float) for c in zip(*cars))
    t = GameConfig().sample_times()
    rx, rv = predict_longitudinal(x0[:, None], v0[:, None], a[:, None], t[None, :], v_max)
    x, v = predict_rows(x0, v0, a, t, v_max)
    assert _same_bits(x, rx) and _same_bits(v, rv)


def test_best_responses_after_raises_the_reference_error_on_both_backends(backend):
    # a row with no finite minimum: the kernel marks it, the one entry then runs the reference
    game = GameConfig()
    batch = _plain(v_limit=np.array([20.0, np.nan, 20.0]))  # v^max of eq. (19) NaN: every cost of row 1 is NaN
    with pytest.raises(ValueError, match="no finite minimum"):
        best_responses_after(batch, (5.0, 10.0, 0.0, 20.0), game.sample_times(), game.follower_grid(), game)
    ok = best_responses_after(batch, (5.0, 10.0, 0.0, 20.0), game.sample_times(), game.follower_grid(), game, [0, 2])
    assert ok.shape == (2,) and np.isfinite(ok).all()  # the rows asked for are minimized alone


def test_the_compiled_tie_rule_is_the_one_rule_of_the_game(backend):
    # the kernel's copy, the lane game's ranking and the follower's pick agree on every row
    from planners.game.ties import ranked_best_responses

    rng = np.random.default_rng(7)
    grid = GameConfig().follower_grid()
    cost = np.round(rng.random((200, grid.size)) * 4) / 4  # many exact ties
    picked = smallest_best_responses(cost, grid, 1e-9)
    assert _same_bits(numba_kernels.best_responses(cost, grid, 1e-9), picked)
    assert [grid[ranked_best_responses(row, grid, 1e-9)[0]] for row in cost] == picked.tolist()
