"""The inferring host (agents/host/belief.py): beliefs recorded, decisions from beliefs only,
styles recognized, the known-style path unchanged, scripted followers, the wrapper's style_map."""

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import stackelberg_env as se
from planners.inference import InferenceConfig, map_style
from planners.mpc import MPCConfig
from planners.params import GameConfig
from stackelberg_env.agents.followers.scripted import always_brake
from stackelberg_env.agents.followers.style import StyleFollowerPolicy, smallest_best_response
from stackelberg_env.agents.host import belief as belief_module
from stackelberg_env.agents.host import make_host
from stackelberg_env.agents.host.belief import AssumedStylePlanner, BeliefStackelbergPlanner, predicted_accelerations
from stackelberg_env.agents.host.stackelberg import StackelbergPlanner
from stackelberg_env.rollout.episode import run_episode
from stackelberg_env.scenarios import get_scenario
from stackelberg_env.sim.commands import HostCommand
from stackelberg_env.sim.world import world_from_scenario
from styles import DrivingStyle, FieldShape, Weights, get_style, style_names

STYLES = ("aggressive", "normal", "cautious")
# a driver no hypothesis describes: safety only, and a field far wider than any Fig. 6 shape
WEIRD = DrivingStyle("weird", Weights(1.0, 0.0, 0.0), FieldShape(1.0, rho_x=30.0, rho_y=3.0, speed_gain=0.2))


def case1_world(v2: str = "normal"):
    return world_from_scenario(get_scenario("case1", {"V2": v2}))


def hand_update(belief: dict, observed: float, predicted: dict, sigma: float = 0.5, floor: float = 0.01) -> dict:
    """Bayes' rule with a Gaussian likelihood, then every probability raised to the floor with the
    others rescaled in their ratios (written out independently of planners.inference)."""
    post = {k: belief[k] * np.exp(-0.5 * ((observed - predicted[k]) / sigma) ** 2) for k in belief}
    total = sum(post.values())
    post = {k: v / total for k, v in post.items()}
    pinned = set()
    while True:
        low = {k for k in post if k not in pinned and post[k] < floor}
        if not low:
            return post
        pinned |= low
        free_mass = sum(post[k] for k in post if k not in pinned)
        remaining = 1.0 - floor * len(pinned)
        post = {k: floor if k in pinned else post[k] * remaining / free_mass for k in post}


# -- the shared tie rule (refactored out of StyleFollowerPolicy.act) ---------------------------


GRID = GameConfig().follower_grid()


@given(st.lists(st.integers(0, 3), min_size=GRID.size, max_size=GRID.size))
def test_smallest_best_response_is_the_smallest_magnitude_minimizer(values):
    grid = GRID
    cost = np.array(values, dtype=float)
    minimizers = grid[cost == cost.min()]
    expected = minimizers[np.argmin(np.abs(minimizers))]  # first on the grid among equal |a|
    assert smallest_best_response(cost, grid, 1e-9) == expected


# -- predictions and updates -----------------------------------------------------------------


@pytest.mark.parametrize("command", [HostCommand(a_x=1.0, left=True), HostCommand(a_x=-2.0, left=True), HostCommand(a_x=0.0)])
def test_each_hypothesis_predicts_what_a_follower_of_that_style_does(command):
    """The prediction under hypothesis h equals the built-in follower's act() in a world where V2
    really has style h, and it never reads the world's own style of V2."""
    policy = StyleFollowerPolicy()
    world = case1_world()
    wrong = replace(world, styles=(world.styles[0], WEIRD, WEIRD))
    for w in (world, wrong):
        predicted = predicted_accelerations(policy, w, 2, command, STYLES)
        for h in STYLES:
            truly_h = replace(world, styles=(world.styles[0], world.styles[1], get_style(h)))
            assert predicted[h] == policy.act(truly_h, 2, command)


def test_after_cycle_is_bayes_rule_with_the_floor_and_skips_what_it_cannot_use():
    world = case1_world()
    host = BeliefStackelbergPlanner()
    step = host.act(world)
    prior = dict(host.beliefs["V2"])
    assert prior == pytest.approx({s: 1 / 3 for s in style_names()})
    predicted = predicted_accelerations(StyleFollowerPolicy(), world, 2, step.command, tuple(prior))
    host.after_cycle(world, step.command, {"HV": step.command.a_x, "V1": 0.0, "V2": -3.0})
    assert host.beliefs["V2"] == pytest.approx(hand_update(prior, -3.0, predicted), rel=1e-12)
    assert host.beliefs["V1"] == prior  # non-reactive: never updated
    assert host.engagement == [("V2",)]  # the host announced a change to the left, into V2's lane
    before = dict(host.beliefs["V2"])
    host.act(world)
    host.after_cycle(world, step.command, {"HV": 0.0, "V1": 0.0, "V2": float("nan")})
    assert host.beliefs["V2"] == before and host.skipped_updates == 1


# -- closed loop ---------------------------------------------------------------------------------


def test_posterior_recorded_every_cycle_and_sums_to_one():
    tr = run_episode("case1", {"V2": "aggressive"}, infer_styles=True)
    assert len(tr.style_posterior) == len(tr.t) == tr.scenario.n_steps
    for belief in tr.style_posterior:
        assert set(belief) == {"V1", "V2"}
        for b in belief.values():
            assert list(b) == style_names()
            assert sum(b.values()) == pytest.approx(1.0, abs=1e-12) and min(b.values()) >= 0.01 - 1e-15


@pytest.mark.parametrize("style", STYLES)
def test_case1_v2_style_is_recognized_after_engagement(style):
    host = BeliefStackelbergPlanner()
    tr = run_episode("case1", {"V2": style}, host_model=host)
    engaged = [k for k, names in enumerate(host.engagement) if "V2" in names]
    assert len(engaged) >= 20, "V2 is engaged for at least 2 s in Case 1"
    after_two_seconds = engaged[19]
    for k in range(after_two_seconds, len(tr.style_posterior)):
        assert map_style(tr.style_posterior[k]["V2"])[0] == style


def test_decisions_depend_on_beliefs_not_on_world_styles():
    world = case1_world("normal")
    wrong = replace(world, styles=(world.styles[0], WEIRD, WEIRD))
    # the known-style host does read them: its plan (field shape) and predicted response change
    known = [StackelbergPlanner().act(w) for w in (world, wrong)]
    assert known[0].command != known[1].command and known[0].decision.responses != known[1].decision.responses
    beliefs = {"V1": {"aggressive": 0.2, "cautious": 0.3, "normal": 0.5}, "V2": {"aggressive": 0.7, "cautious": 0.1, "normal": 0.2}}
    steps = []
    for w in (world, wrong):
        host = BeliefStackelbergPlanner()
        host.beliefs = {k: dict(v) for k, v in beliefs.items()}
        steps.append(host.act(w))
    a, b = steps
    assert a.command == b.command and a.plan.a_y == b.plan.a_y
    assert (a.decision.alpha, a.decision.accel, a.decision.intention) == (b.decision.alpha, b.decision.accel, b.decision.intention)
    assert a.decision.option_costs == b.decision.option_costs and a.decision.responses == b.decision.responses
    assert a.style_map == b.style_map == {"V1": ("normal", 0.5), "V2": ("aggressive", 0.7)}
    # and the beliefs do matter: a confident cautious belief about V2 gives another decision
    host = BeliefStackelbergPlanner()
    host.beliefs = {"V1": beliefs["V1"], "V2": {"aggressive": 0.01, "cautious": 0.98, "normal": 0.01}}
    other = host.act(world)
    assert other.decision.responses != a.decision.responses


def test_infer_styles_false_is_bitwise_the_default():
    a = run_episode("case3", {"V2": "aggressive", "V4": "normal"})
    b = run_episode("case3", {"V2": "aggressive", "V4": "normal"}, infer_styles=False, inference=None)
    for key in ("t", "x", "y", "v", "phi", "a_x", "host_a_y", "alpha", "turn_signal", "host_lane", "rewards"):
        assert np.array_equal(getattr(a, key), getattr(b, key), equal_nan=True), key
    assert a.intention == b.intention and a.plan_source == b.plan_source and a.predicted_responses == b.predicted_responses
    assert a.style_posterior == b.style_posterior == []
    assert type(make_host("stackelberg", GameConfig(), MPCConfig())) is StackelbergPlanner


def test_a_scripted_follower_is_recognized_as_the_closest_style(monkeypatch):
    """V2 always brakes at -2 m/s^2 (no true style). The recorded posterior equals Bayes' rule done by
    hand on the logged predictions, so its MAP is the style whose predictions lay closest."""
    log = []

    def spy(policy, world, index, command, hypotheses):
        out = predicted_accelerations(policy, world, index, command, hypotheses)
        log.append((world.names[index], out))
        return out

    monkeypatch.setattr(belief_module, "predicted_accelerations", spy)
    host = BeliefStackelbergPlanner()
    tr = run_episode("case1", follower_policies={"V2": always_brake}, host_model=host)
    v2 = [p for name, p in log if name == "V2"]
    assert len(v2) == len(tr.style_posterior)
    assert np.all(tr.a_x[:, 2] == -2.0)
    belief = {s: 1 / 3 for s in style_names()}
    for k, predicted in enumerate(v2):
        belief = hand_update(belief, -2.0, predicted)
        assert tr.style_posterior[k]["V2"] == pytest.approx(belief, rel=1e-9, abs=1e-12)
    closest = max(belief, key=belief.get)
    assert map_style(tr.style_posterior[-1]["V2"])[0] == closest
    assert belief[closest] > 0.5  # the evidence was decisive, not a tie of the prior


def test_worst_mode_runs_and_records():
    tr = run_episode("case1", {"V2": "cautious"}, infer_styles=True, inference=InferenceConfig(mode="worst"))
    assert map_style(tr.style_posterior[-1]["V2"])[0] == "cautious" and not tr.collision


def test_make_host_builds_the_inferring_host_and_checks_the_config():
    host = make_host("stackelberg", GameConfig(), MPCConfig(), infer_styles=True, inference=InferenceConfig(sigma=0.8))
    assert isinstance(host, BeliefStackelbergPlanner) and host.inference.sigma == 0.8
    with pytest.raises(ValueError, match="inference must be a planners.inference.InferenceConfig"):
        make_host("stackelberg", GameConfig(), MPCConfig(), infer_styles=True, inference={"sigma": 0.8})


def test_assumed_style_host_is_the_known_host_on_a_world_of_that_style():
    world = case1_world("cautious")
    for style in ("normal", "aggressive"):
        as_if = replace(world, styles=(world.styles[0],) + (get_style(style),) * (world.n - 1))
        a = AssumedStylePlanner(style).act(world)
        b = StackelbergPlanner().act(as_if)
        assert a.command == b.command and a.decision.responses == b.decision.responses


# -- the wrapper ---------------------------------------------------------------------------------


def test_wrapper_host_info_carries_the_map_style():
    w = se.StackelbergWrapper(se.env(scenario="case1", styles={"V2": "aggressive"}, infer_styles=True))
    w.reset(seed=0)
    for _ in range(12):
        agent = w.agent_selection
        w.step(np.array([2.0 if agent == "vehicle_2" else 0.0], dtype=np.float32))
    info = w.infos["vehicle_2"]["host"]
    assert info["style_map"] == {name: [s, p] for name, (s, p) in w.planner.style_map().items()}
    assert info["style_map"]["V2"][0] == "aggressive" and info["style_map"]["V1"] == ["aggressive", pytest.approx(1 / 3)]
    plain = se.StackelbergWrapper(se.env(scenario="case1"))
    plain.reset(seed=0)
    assert "style_map" not in plain.infos["vehicle_2"]["host"]
