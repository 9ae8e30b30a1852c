import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planners.inference import (
    DEFAULT_SIGMA,
    InferenceConfig,
    apply_floor,
    decide_with_belief,
    map_style,
    plausible_styles,
    uniform_prior,
    update,
)
from planners.params import GameConfig
from planners.stackelberg import Car, Follower, Side, Situation, decide, side_cost_tables, stay_costs
from styles import get_style, style_names

STYLES = ("aggressive", "normal", "cautious")


# ---------------------------------------------------------------------------
# update: hand-computed two-hypothesis cases
# ---------------------------------------------------------------------------


def test_two_hypotheses_equal_prior_unit_sigma():
    # N(0; 0, 1) / N(0; 1, 1) = exp(0) / exp(-1/2); posterior A = 1 / (1 + e^-0.5)
    post = update({"a": 0.5, "b": 0.5}, observed=0.0, predicted={"a": 0.0, "b": 1.0}, sigma=1.0, floor=0.0)
    assert post["a"] == pytest.approx(0.6224593312, rel=1e-9)
    assert post["b"] == pytest.approx(0.3775406688, rel=1e-9)
    assert list(post) == ["a", "b"]


def test_two_hypotheses_unequal_prior():
    # z_a = (0.5 - (-1)) / 0.5 = 3, z_b = (0.5 - 1) / 0.5 = -1
    # a: 0.2 * e^-4.5 = 0.0022217993, b: 0.8 * e^-0.5 = 0.4852245278, sum 0.4874463271
    post = update({"a": 0.2, "b": 0.8}, observed=0.5, predicted={"a": -1.0, "b": 1.0}, sigma=0.5, floor=0.0)
    assert post["a"] == pytest.approx(0.0022217993 / 0.4874463271, rel=1e-7)
    assert post["a"] == pytest.approx(0.004558039, rel=1e-6)
    assert post["b"] == pytest.approx(0.995441961, rel=1e-8)


def test_floor_lifts_the_loser_of_the_same_case():
    post = update({"a": 0.2, "b": 0.8}, observed=0.5, predicted={"a": -1.0, "b": 1.0}, sigma=0.5, floor=0.01)
    assert post == pytest.approx({"a": 0.01, "b": 0.99}, abs=1e-12)


def test_floor_keeps_ratios_above_it():
    # a pinned at 0.01; b and c share 0.99 in the ratio 0.095 : 0.9
    out = apply_floor({"a": 0.005, "b": 0.095, "c": 0.9}, 0.01)
    assert out == pytest.approx({"a": 0.01, "b": 0.99 * 0.095 / 0.995, "c": 0.99 * 0.9 / 0.995}, abs=1e-12)
    assert out["b"] == pytest.approx(0.0945226131, rel=1e-8)


def test_floor_needs_a_second_round():
    # round 1 pins a; b becomes 0.01005 * 0.99 / 0.999 = 0.0099595 < 0.01, so round 2 pins b too
    out = apply_floor({"a": 0.001, "b": 0.01005, "c": 0.98895}, 0.01)
    assert out == pytest.approx({"a": 0.01, "b": 0.01, "c": 0.98}, abs=1e-12)


def test_floor_of_one_over_n_forces_uniform():
    assert apply_floor({"a": 1.0, "b": 0.0}, 0.5) == pytest.approx({"a": 0.5, "b": 0.5})


def test_identical_predictions_leave_the_posterior_bitwise_unchanged():
    prior = {"a": 0.1, "b": 0.3, "c": 0.6}
    assert update(prior, 2.5, {"a": -1.0, "b": -1.0, "c": -1.0}, 0.5, floor=0.05) == prior
    # equally far on both sides of the observation: same likelihoods, same posterior
    assert update({"a": 0.25, "b": 0.75}, 1.0, {"a": 0.5, "b": 1.5}, 0.3, floor=0.0) == {"a": 0.25, "b": 0.75}


def test_far_observation_does_not_underflow():
    # log-likelihood ratio (100^2 - 99^2) / (2 * 0.1^2) = 9950 nats: b wins outright, no 0/0
    post = update({"a": 0.5, "b": 0.5}, 100.0, {"a": 0.0, "b": 1.0}, 0.1, floor=0.0)
    assert post == {"a": 0.0, "b": 1.0}
    assert update({"a": 0.5, "b": 0.5}, 100.0, {"a": 0.0, "b": 1.0}, 0.1, floor=0.01) == pytest.approx({"a": 0.01, "b": 0.99})


def test_hypothesis_at_zero_stays_at_zero_without_floor_and_recovers_with_it():
    post = update({"a": 0.0, "b": 1.0}, 0.0, {"a": 0.0, "b": 2.0}, 0.5, floor=0.0)
    assert post == {"a": 0.0, "b": 1.0}
    belief = {"a": 0.0, "b": 1.0}
    for _ in range(3):
        belief = update(belief, 0.0, {"a": 0.0, "b": 2.0}, 0.5, floor=0.01)
    # each cycle multiplies a/b by exp(8); from 0.01/0.99 one cycle is enough
    assert map_style(belief)[0] == "a"


def test_repeated_observations_pick_the_closest_style():
    # a learned follower playing 0.3 m/s^2: distances 0.7, 0.2, 0.3 -> normal is closest
    belief = uniform_prior(STYLES)
    predicted = {"aggressive": 1.0, "normal": 0.5, "cautious": 0.0}
    for _ in range(40):
        belief = update(belief, 0.3, predicted, DEFAULT_SIGMA)
    # per cycle, log(normal / cautious) grows by (0.3^2 - 0.2^2) / (2 * 0.5^2) = 0.1 and
    # log(normal / aggressive) by (0.7^2 - 0.2^2) / 0.5 = 0.9: after 40 cycles aggressive sits at
    # the floor 0.01 and normal : cautious = e^4 : 1 share the remaining 0.99
    name, p = map_style(belief)
    assert name == "normal"
    assert p == pytest.approx(0.99 * math.exp(4) / (1 + math.exp(4)), rel=1e-9)
    assert belief["aggressive"] == pytest.approx(0.01, rel=1e-12)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(observed=float("nan")), "update.observed must be a finite"),
        (dict(observed=float("inf")), "observed"),
        (dict(observed=None), "observed"),
        (dict(predicted={"a": 0.0, "b": float("nan")}), r"predicted\.b must be a finite"),
        (dict(predicted={"a": 0.0, "b": -float("inf")}), r"predicted\.b must be a finite"),
        (dict(predicted={"a": 0.0}), "predicted must have"),
        (dict(predicted={"a": 0.0, "c": 1.0}), "predicted must have"),
        (dict(predicted=[0.0, 1.0]), "predicted must be a mapping"),
        (dict(sigma=0.0), "sigma"),
        (dict(sigma=float("nan")), "update.sigma must be a finite"),
        (dict(floor=0.6), r"floor must lie in \[0, 1/2\]"),
        (dict(floor=-0.1), "floor"),
        (dict(posterior={"a": 0.5, "b": float("nan")}), r"posterior\.b must be a finite"),
        (dict(posterior={"a": 1.5, "b": -0.5}), r"posterior\.b must be >= 0"),
        (dict(posterior={"a": 0.5, "b": 0.6}), "sum to 1"),
        (dict(posterior={}), "non-empty"),
    ],
)
def test_update_rejects_bad_inputs(kwargs, match):
    args = dict(posterior={"a": 0.5, "b": 0.5}, observed=0.0, predicted={"a": 0.0, "b": 1.0}, sigma=0.5, floor=0.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        update(**args)


names = st.lists(st.sampled_from("abcdef"), min_size=1, max_size=6, unique=True)


@settings(max_examples=200, deadline=None)
@given(
    data=st.data(),
    keys=names,
    observed=st.floats(-50, 50),
    sigma=st.floats(0.01, 5.0),
    floor_fraction=st.floats(0.0, 1.0),
)
def test_posterior_stays_a_distribution_above_the_floor(data, keys, observed, sigma, floor_fraction):
    raw = data.draw(st.lists(st.floats(0.0, 1.0), min_size=len(keys), max_size=len(keys)).filter(lambda w: sum(w) > 1e-3))
    prior = {k: w / sum(raw) for k, w in zip(keys, raw)}
    predicted = {k: data.draw(st.floats(-10, 10)) for k in keys}
    floor = floor_fraction / len(keys)
    post = update(prior, observed, predicted, sigma, floor=floor)
    assert list(post) == keys
    assert math.fsum(post.values()) == pytest.approx(1.0, abs=1e-12)
    assert min(post.values()) >= floor - 1e-12
    assert all(math.isfinite(v) for v in post.values())


@settings(max_examples=100, deadline=None)
@given(
    pa=st.floats(0.05, 0.95),
    da=st.floats(0.0, 5.0),
    db=st.floats(0.0, 5.0),
)
def test_the_closer_hypothesis_gains(pa, da, db):
    # Bayes' rule: the hypothesis whose prediction is nearer the observation gains probability
    post = update({"a": pa, "b": 1 - pa}, 0.0, {"a": da, "b": -db}, 1.0, floor=0.0)
    if da < db:
        assert post["a"] >= pa - 1e-12  # rounding of the renormalization when da ~ db
    elif da > db:
        assert post["a"] <= pa + 1e-12


# ---------------------------------------------------------------------------
# map_style, priors, config
# ---------------------------------------------------------------------------


def test_map_style_and_ties():
    assert map_style({"a": 0.2, "b": 0.7, "c": 0.1}) == ("b", 0.7)
    assert map_style({"b": 0.5, "a": 0.5}) == ("b", 0.5)


def test_plausible_styles():
    assert plausible_styles({"a": 0.05, "b": 0.45, "c": 0.5}, 0.1) == ("b", "c")
    assert plausible_styles({"a": 0.3, "b": 0.3, "c": 0.4}, 0.9) == ("c",)
    with pytest.raises(ValueError, match="threshold"):
        plausible_styles({"a": 1.0}, 0.0)


def test_uniform_prior():
    assert uniform_prior(["x", "y", "z", "w"]) == {"x": 0.25, "y": 0.25, "z": 0.25, "w": 0.25}
    for bad in ([], ["x", "x"], "xy", [1, 2]):
        with pytest.raises(ValueError, match="names"):
            uniform_prior(bad)


def test_default_config_uses_the_registered_styles_uniformly():
    cfg = InferenceConfig()
    assert cfg.hypothesis_names() == tuple(style_names())
    n = len(style_names())
    assert cfg.initial_belief() == pytest.approx({k: 1.0 / n for k in style_names()})
    # one grid step of Phi^2: a one-step miss costs a factor exp(-1/2) per cycle
    assert cfg.sigma == GameConfig().follower_accel_step


def test_configured_prior_is_normalized_and_floored():
    cfg = InferenceConfig(prior={"Aggressive": 3.0, "normal": 1.0, "cautious": 0.0}, floor=0.05)
    assert cfg.hypothesis_names() == ("aggressive", "normal", "cautious")
    # 0.75 / 0.25 / 0 -> cautious pinned at 0.05, the others share 0.95 as 3 : 1
    assert cfg.initial_belief() == pytest.approx({"aggressive": 0.7125, "normal": 0.2375, "cautious": 0.05})
    assert hash(cfg) == hash(replace(cfg))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(sigma=0.0), "InferenceConfig.sigma"),
        (dict(sigma=float("inf")), "InferenceConfig.sigma"),
        (dict(floor=-0.01), "InferenceConfig.floor"),
        (dict(floor=1.0), "InferenceConfig.floor"),
        (dict(hypotheses=("normal", "cautious"), floor=0.6, plausibility_threshold=0.7), r"InferenceConfig.floor must lie in \[0, 1/2\]"),
        (dict(mode="optimistic"), "InferenceConfig.mode"),
        (dict(plausibility_threshold=0.0), "InferenceConfig.plausibility_threshold"),
        (dict(plausibility_threshold=1.5), "InferenceConfig.plausibility_threshold"),
        (dict(floor=0.2, plausibility_threshold=0.1), "InferenceConfig.plausibility_threshold"),
        (dict(prior={"normal": -1.0, "cautious": 2.0}), "InferenceConfig.prior"),
        (dict(prior={"normal": 0.0}), "InferenceConfig.prior"),
        (dict(prior={"normal": float("nan")}), "InferenceConfig.prior"),
        (dict(prior={"nobody": 1.0}), "style must be one of"),
        (dict(hypotheses=("normal", "Normal")), "InferenceConfig.hypotheses"),
        (dict(hypotheses="normal"), "InferenceConfig.hypotheses"),
        (dict(hypotheses=("normal",), prior={"cautious": 1.0}), "cover exactly"),
    ],
)
def test_bad_inference_config(kwargs, match):
    with pytest.raises(ValueError, match=match):
        InferenceConfig(**kwargs)


# ---------------------------------------------------------------------------
# decide_with_belief
# ---------------------------------------------------------------------------


def _case1_like(style: str, gap: float = 12.0, v_follower: float = 12.0) -> Situation:
    """Host 20 m/s in lane 2 of 2, slower V1 40 m ahead; V2 behind in lane 1 (as test_stackelberg)."""
    follower = Follower(Car(0.0, v_follower), get_style(style).weights, name="V2")
    return Situation(Car(gap, 20.0), lane=2, n_lanes=2, v_max=22.0, ahead=Car(gap + 40.0, 15.0), left=Side(follower=follower))


def _three_lane(left_style: str, right_style: str) -> Situation:
    return Situation(
        Car(0.0, 20.0), 2, 3, 22.0, ahead=Car(30.0, 15.0),
        left=Side(Follower(Car(-2.0, 12.0), get_style(left_style).weights)),
        right=Side(Follower(Car(3.0, 13.0), get_style(right_style).weights)),
    )


def _assert_same_decision(got, want):
    assert (got.alpha, got.accel, got.turn_signal, got.intention) == (want.alpha, want.accel, want.turn_signal, want.intention)
    assert got.leader_cost == want.leader_cost
    assert got.option_costs == want.option_costs and list(got.option_costs) == list(want.option_costs)
    assert got.responses == want.responses
    assert set(got.tables) == set(want.tables)
    for alpha, table in want.tables.items():
        mine = got.tables[alpha]
        for name in ("host_accels", "follower_accels", "leader", "follower", "worst_case", "response_index"):
            np.testing.assert_array_equal(getattr(mine, name), getattr(table, name))


@pytest.mark.parametrize("mode", ["expected", "worst"])
@pytest.mark.parametrize("style", STYLES)
@pytest.mark.parametrize("gap, v_follower", [(12.0, 12.0), (14.0, 20.0), (-5.0, 18.0), (25.0, 8.0)])
def test_certain_belief_is_decide(style, gap, v_follower, mode):
    truth = _case1_like(style, gap, v_follower)
    # the Follower's own weights must be ignored for a side with a belief
    wrong = _case1_like("aggressive" if style != "aggressive" else "cautious", gap, v_follower)
    inference = InferenceConfig(mode=mode, floor=0.0)
    for belief in ({style: 1.0}, {**{s: 0.0 for s in STYLES}, style: 1.0}):
        got = decide_with_belief(wrong, {-1: belief}, inference=inference)
        _assert_same_decision(got, decide(truth))
        assert got.model == "belief" and got.details["map_styles"] == {-1: (style, 1.0)}


def test_certain_beliefs_on_both_sides_and_on_one_side():
    truth = _three_lane("cautious", "aggressive")
    wrong = _three_lane("normal", "normal")
    _assert_same_decision(decide_with_belief(wrong, {-1: {"cautious": 1.0}, 1: {"aggressive": 1.0}}), decide(truth))
    # no belief for the right side: its Follower.weights are used as decide() does
    half = _three_lane("normal", "aggressive")
    _assert_same_decision(decide_with_belief(half, {-1: {"cautious": 1.0}}), decide(truth))
    _assert_same_decision(decide_with_belief(truth, {}), decide(truth))


def _hypothesis_tables(situation: Situation, styles, alpha: int = -1):
    side = situation.side(alpha)
    out = {}
    for s in styles:
        follower = replace(side.follower, weights=get_style(s).weights)
        out[s] = side_cost_tables(replace(situation, left=replace(side, follower=follower)), alpha, GameConfig())
    return out


def test_expected_and_worst_modes_differ_where_the_types_disagree():
    # Case-1-like gap where an aggressive V2 (fast, 20 m/s) makes the change too costly for the
    # host but a cautious one lets it in: the decisions under each known style disagree.
    situation = _case1_like("normal", gap=15.0, v_follower=20.0)
    belief = {"aggressive": 0.5, "cautious": 0.5}
    tables = _hypothesis_tables(situation, belief)
    stay = stay_costs(situation, GameConfig()).min()
    expected_rows = 0.5 * tables["aggressive"].worst_case + 0.5 * tables["cautious"].worst_case
    worst_rows = np.maximum(tables["aggressive"].worst_case, tables["cautious"].worst_case)
    grid = GameConfig().host_grid()

    e = decide_with_belief(situation, {-1: belief}, inference=InferenceConfig(mode="expected"))
    w = decide_with_belief(situation, {-1: belief}, inference=InferenceConfig(mode="worst", plausibility_threshold=0.2))
    # each mode's choice is the argmin of its own aggregation, computed here from the per-style tables
    for d, rows in ((e, expected_rows), (w, worst_rows)):
        assert d.option_costs[-1] == pytest.approx(rows.min(), rel=1e-12)
        assert d.option_costs[0] == pytest.approx(stay, rel=1e-12)
        if rows.min() < stay:
            assert (d.alpha, d.accel) == (-1, grid[np.argmin(rows)])
        else:
            assert d.alpha == 0
    # and on this situation the two aggregations lead to different manoeuvres
    assert expected_rows.min() < stay < worst_rows.min()
    assert (e.alpha, w.alpha) == (-1, 0)
    assert w.turn_signal == -1 and w.intention == (-1,)  # still announces the faster lane
    assert e.details["hypothesis_responses"][-1] == {
        s: float(t.follower_accels[t.response_index[np.argmin(expected_rows)]]) for s, t in tables.items()
    }


def test_worst_mode_ignores_implausible_hypotheses():
    situation = _case1_like("normal", gap=14.0, v_follower=20.0)
    # aggressive below the threshold: worst mode is the cautious-only decision
    belief = {"aggressive": 0.05, "normal": 0.0, "cautious": 0.95}
    got = decide_with_belief(situation, {-1: belief}, inference=InferenceConfig(mode="worst", plausibility_threshold=0.1))
    _assert_same_decision(got, decide(_case1_like("cautious", gap=14.0, v_follower=20.0)))


def test_responses_follow_the_map_hypothesis():
    situation = _case1_like("normal")
    belief = {"aggressive": 0.2, "normal": 0.1, "cautious": 0.7}
    d = decide_with_belief(situation, {-1: belief})
    assert d.details["map_styles"] == {-1: ("cautious", 0.7)}
    row = int(np.argmin(d.tables[-1].worst_case))
    assert d.responses[-1] == d.details["hypothesis_responses"][-1]["cautious"]
    cautious = _hypothesis_tables(situation, ["cautious"])["cautious"]
    assert d.responses[-1] == float(cautious.follower_accels[cautious.response_index[row]])
    assert d.tables[-1].worst_case.min() == d.option_costs[-1]


@settings(max_examples=25, deadline=None)
@given(
    gap=st.floats(-20, 40),
    v_host=st.floats(8, 22),
    v_follower=st.floats(0, 22),
    p_aggressive=st.floats(0.01, 0.99),
)
def test_expected_cost_lies_between_the_types_and_below_the_worst(gap, v_host, v_follower, p_aggressive):
    s = Situation(
        Car(gap, v_host), 2, 2, 22.0, ahead=Car(gap + 30.0, 15.0), left=Side(Follower(Car(0.0, v_follower), get_style("normal").weights))
    )
    belief = {"aggressive": p_aggressive, "cautious": 1.0 - p_aggressive}
    e = decide_with_belief(s, {-1: belief}).option_costs[-1]
    w = decide_with_belief(s, {-1: belief}, inference=InferenceConfig(mode="worst", floor=0.0, plausibility_threshold=1e-12))
    per_type = [t.worst_case.min() for t in _hypothesis_tables(s, belief).values()]
    tol = 1e-9 * (1 + abs(e))
    assert min(per_type) - tol <= e <= w.option_costs[-1] + tol
    assert w.option_costs[-1] >= max(per_type) - tol  # min over rows of a max >= the max of the mins


@pytest.mark.parametrize(
    "beliefs, match",
    [
        ({1: {"normal": 1.0}}, "off the road"),
        ({0: {"normal": 1.0}}, "beliefs keys"),
        ({-1: {"normal": 0.5}}, r"beliefs\[-1\] must sum to 1"),
        ({-1: {"nobody": 1.0}}, "style must be one of"),
        ({-1: {"normal": float("nan")}}, r"beliefs\[-1\]\.normal must be a finite"),
        ([0.5, 0.5], "beliefs must be a mapping"),
    ],
)
def test_decide_with_belief_rejects_bad_beliefs(beliefs, match):
    with pytest.raises(ValueError, match=match):
        decide_with_belief(_case1_like("normal"), beliefs)


def test_staying_host_signals_the_cheaper_of_two_faster_lanes():
    # middle lane behind a 12 m/s car, both neighbours faster; both followers 6 m/s behind at 18 m/s,
    # an aggressive one on the left makes that side dearer than the normal one on the right
    aggressive, normal = get_style("aggressive").weights, get_style("normal").weights
    situation = Situation(
        Car(0.0, 20.0), 2, 3, 22.0, ahead=Car(25.0, 12.0),
        left=Side(Follower(Car(-6.0, 18.0), normal)), right=Side(Follower(Car(-6.0, 18.0), aggressive)),
    )
    truth = replace(situation, left=Side(Follower(Car(-6.0, 18.0), aggressive)), right=Side(Follower(Car(-6.0, 18.0), normal)))
    d = decide_with_belief(situation, {-1: {"aggressive": 1.0}, 1: {"normal": 1.0}})
    assert d.alpha == 0 and set(d.intention) == {-1, 1}
    assert d.option_costs[1] < d.option_costs[-1] and d.turn_signal == 1
    _assert_same_decision(d, decide(truth))


def test_exact_tie_between_sides_goes_left():
    # mirror-image sides (same follower, same gap): equal option costs; decide() keeps left over right
    follower = Follower(Car(-20.0, 15.0), get_style("normal").weights)
    situation = Situation(Car(0.0, 20.0), 2, 3, 22.0, ahead=Car(20.0, 10.0), left=Side(follower), right=Side(follower))
    d = decide_with_belief(situation, {-1: {"normal": 1.0}, 1: {"normal": 1.0}})
    assert d.option_costs[-1] == d.option_costs[1] < d.option_costs[0]
    assert d.alpha == -1
    _assert_same_decision(d, decide(situation))


def test_side_without_follower_ignores_the_belief():
    situation = Situation(Car(0.0, 20.0), 2, 2, 22.0, ahead=Car(20.0, 10.0), left=Side())
    d = decide_with_belief(situation, {-1: {"aggressive": 0.5, "cautious": 0.5}})
    _assert_same_decision(d, decide(situation))
    assert d.details["hypothesis_responses"] == {-1: {}}


def test_residuals_beyond_the_float_range_give_the_limit_of_bayes_rule():
    # (a - mean) / sigma overflows: the nearest prediction takes the mass (sigma -> 0 limit)
    post = update({"a": 0.5, "b": 0.5}, 1e300, {"a": -1e300, "b": 0.0}, 1e-300, floor=0.0)
    assert post == {"a": 0.0, "b": 1.0}
    # equally near: the prior's ratio is kept; a dead hypothesis stays dead even if nearest
    post = update({"a": 0.2, "b": 0.8, "c": 0.0}, 1e300, {"a": -1e300, "b": 3e300, "c": 1e300}, 1e-300, floor=0.0)
    assert post == pytest.approx({"a": 0.2, "b": 0.8, "c": 0.0})


def test_numpy_scalars_are_accepted():
    # a learned policy's action arrives as np.float32; the same numbers as the first hand case
    post = update({"a": np.float64(0.5), "b": 0.5}, np.float32(0.0), {"a": np.int64(0), "b": np.float32(1.0)}, 1.0, floor=0.0)
    assert post["a"] == pytest.approx(0.6224593312, rel=1e-9)
    assert all(type(v) is float for v in post.values())


def test_every_config_field_is_documented_and_unknown_keywords_are_rejected():
    from dataclasses import fields

    doc = InferenceConfig.__doc__ or ""
    for f in fields(InferenceConfig):
        assert f"{f.name} :" in doc, f.name
    with pytest.raises(TypeError):
        InferenceConfig(sigmaa=0.5)  # type: ignore[call-arg]


@pytest.mark.parametrize("mode", ["expected", "worst"])
def test_memo_across_a_fig7_loop_gives_the_decisions_without_it(mode):
    # the belief host passes one memo per host step; its Fig. 7 re-decisions change only the sides'
    # lateral_accel, and each must equal a decision made from scratch
    from dataclasses import replace

    inference = InferenceConfig(mode=mode)
    beliefs = {-1: {"aggressive": 0.5, "normal": 0.3, "cautious": 0.2}, 1: {"normal": 0.6, "cautious": 0.4}}
    for base in (_three_lane("normal", "normal"), _three_lane("cautious", "aggressive")):
        memo: dict = {}
        for a_y in (None, 0.8, 1.6, 0.8, None):
            situation = replace(base, left=replace(base.left, lateral_accel=a_y), right=replace(base.right, lateral_accel=None if a_y is None else 2 * a_y))
            fresh = decide_with_belief(situation, beliefs, inference=inference)
            kept = decide_with_belief(situation, beliefs, inference=inference, memo=memo)
            _assert_same_decision(kept, fresh)
            assert kept.details["hypothesis_responses"] == fresh.details["hypothesis_responses"]
        assert ("parts", -1, "aggressive") in memo["tables"]._memo  # the memo was used
