"""planners.game is the one home of the host's decision game (issue 23, parts 1 and 3)."""

import ast
import dataclasses
import pathlib
import pickle
import re
from functools import partial

import numpy as np
import pytest

import planners
from planners.game import (
    Car,
    Follower,
    FollowerBatch,
    HostDecision,
    PreparedTables,
    Side,
    Situation,
    StackelbergDecision,
    decide,
    decide_level_k,
    decide_nash,
    decide_on,
    decide_with_belief,
    prepare_tables,
)
from planners.params import GameConfig
from styles import get_style

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _situation(a_y=None):
    w = get_style("normal").weights
    left = Side(Follower(Car(-8.0, 21.0), w, Car(40.0, 22.0)), Car(35.0, 24.0), a_y)
    right = Side(Follower(Car(6.0, 18.0), get_style("aggressive").weights), None, a_y)
    return Situation(Car(0.0, 20.0), 2, 3, 25.0, Car(22.0, 15.0), left, right)


def _imports(path: pathlib.Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
            names.update(f"{node.module}.{a.name}" for a in node.names)
    return names


def test_every_model_returns_the_one_decision_type():
    from planners.idm import IDMParams, LaneCar, LaneNeighbours, decide_mobil

    s = _situation()
    beliefs = {-1: {"normal": 0.5, "cautious": 0.5}}
    got = {
        "stackelberg": decide(s),
        "nash": decide_nash(s),
        "level-k": decide_level_k(s, k=2),
        "belief": decide_with_belief(s, beliefs),
        "mobil": decide_mobil(LaneCar(0.0, 20.0, 25.0), LaneNeighbours(None, None), None, None, IDMParams()),
    }
    for model, d in got.items():
        assert type(d) is HostDecision and d.model == model, model
    assert StackelbergDecision is HostDecision
    assert got["nash"].details.keys() == {"solution", "n_equilibria"} and got["level-k"].details == {"k": 2}
    assert got["belief"].details.keys() == {"beliefs", "map_styles", "hypothesis_responses", "mode"}


def test_every_model_decides_on_prepared_tables_as_on_the_situation():
    # the Fig. 7 loop passes one PreparedTables to every round; each model gives its own numbers
    s = _situation()
    tables = prepare_tables(s, GameConfig())
    for model in (decide, decide_nash, partial(decide_level_k, k=1), partial(decide_with_belief, beliefs={1: {"normal": 1.0}})):
        for a_y in (None, 0.7, 1.4):
            again = _situation(a_y)
            on_tables, fresh = model(again, tables=tables), model(again)
            assert (on_tables.alpha, on_tables.accel, on_tables.option_costs, on_tables.responses) == (
                fresh.alpha, fresh.accel, fresh.option_costs, fresh.responses
            )
    assert decide_on(tables, s).option_costs == decide(s).option_costs


def test_the_fig7_loop_passes_one_table_memo_to_any_model():
    import stackelberg_env as se
    from planners.mpc import MPCConfig
    from stackelberg_env.agents.host import DecisionPlanner, StackelbergPlanner

    seen = []

    def model(situation, config=None, responses=None, *, tables=None):
        seen.append(tables)
        return decide_nash(situation, config, responses, tables=tables)

    env = se.raw_env(scenario="case1", styles={"V2": "normal"})
    env.reset(seed=0)
    host = DecisionPlanner(game=GameConfig(), mpc=MPCConfig(), decision_model=model, fig7_iterations=3)
    host.act(env.world)
    assert seen and all(isinstance(t, PreparedTables) for t in seen) and len({id(t) for t in seen}) == 1
    assert StackelbergPlanner is DecisionPlanner


def test_agents_never_import_the_kernels():
    for path in sorted((ROOT / "stackelberg_env" / "agents").rglob("*.py")):
        names = _imports(path)
        assert not any(n == "planners.kernels" or n.startswith("planners._numba") for n in names), path


def test_follower_batch_keeps_no_kernel_layout():
    batch = FollowerBatch.from_rows([(0.0, 10.0, 0.4, 0.3, 0.3, 20.0, 9.0, 20.0, 25.0)], [True])
    game = GameConfig()
    from planners.game import best_responses_after, follower_cost_now

    best_responses_after(batch, (5.0, 12.0, 0.0, 25.0), game.sample_times(), game.follower_grid(), game)
    follower_cost_now(batch, 5.0, 12.0, np.array([0.5]), game)
    assert set(vars(batch)) == {f.name for f in dataclasses.fields(FollowerBatch)}  # nothing written into it
    assert not hasattr(FollowerBatch, "kernel_arrays") and "__getstate__" not in vars(FollowerBatch)
    clone = pickle.loads(pickle.dumps(batch))
    assert set(vars(clone)) == set(vars(batch))


def test_one_validator_module_and_one_tie_rule():
    private = re.compile(r"^def (_finite|_number|_check_tolerance|_nonneg_int|_as_cost_matrix|_matrices)\(", re.M)
    for path in sorted((ROOT / "planners").rglob("*.py")):
        assert not private.search(path.read_text()), path
    rule = "tolerance * (1.0 + np.abs("
    holders = [p.relative_to(ROOT).as_posix() for p in (ROOT / "planners").rglob("*.py") if rule in p.read_text()]
    holders += [p.relative_to(ROOT).as_posix() for p in (ROOT / "stackelberg_env").rglob("*.py") if rule in p.read_text()]
    assert holders == ["planners/game/ties.py"]


def test_docstrings_give_the_defaults_and_live_names():
    # the gap-aware eq. (10)'s default, as planners/params.py has it, and no module that is gone
    default = GameConfig().target_gap_time
    text = "\n".join(p.read_text() for p in (ROOT / "planners").rglob("*.py"))
    stated = {float(v) for v in re.findall(r"target_gap_time``\s*\(default ([0-9.]+) s", text)}
    assert stated == {default}
    assert "stackelberg_env.policies" not in text


def test_bad_inputs_name_their_field():
    from planners.checks import finite

    with pytest.raises(ValueError, match=r"Car\.v must be >= 0.0"):
        Car(0.0, -1.0)
    with pytest.raises(ValueError, match=r"GameConfig\.horizon_s must be a finite number"):
        GameConfig(horizon_s=float("nan"))
    with pytest.raises(ValueError, match=r"IDMParams\.max_accel must be a finite number or \+inf"):
        finite("IDMParams", "max_accel", float("-inf"), allow_inf=True)
    assert finite("x", "y", np.float64(2.0), numpy_ok=True) == 2.0
