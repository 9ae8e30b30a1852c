"""Direct tests of stackelberg_env.sim.world: advance (eq. 35), collisions (SAT), off_road, without_vehicle."""

from dataclasses import fields

import numpy as np
import pytest

from stackelberg_env.scenarios import Scenario, VehicleSpec
from stackelberg_env.sim.world import World, advance, collisions, off_road, without_vehicle, world_from_scenario

from tests.sim.worlds import LANE_WIDTH, N_LANES, car, centre, make_world

DT = 0.1


# --- advance: forward Euler of eq. (35) -------------------------------------------------------


def test_advance_host_is_one_forward_euler_step_of_eq_32():
    # x(k+1) = x(k) + dT f(x(k), u(k)), f = [a_x, a_y / v_x, v_x cos phi, v_x sin phi] (eq. 34),
    # every right-hand side evaluated at step k.
    v0, phi0, x0, y0, a_x, a_y = 12.0, 0.08, 50.0, 6.3, 1.5, 0.9
    w = make_world([car(x0, y=y0, v=v0, phi=phi0), car(90.0, 2, v=14.0)])
    nxt = advance(w, np.array([a_x, 0.0]), a_y, DT)
    assert nxt.v[0] == pytest.approx(v0 + DT * a_x, abs=1e-12)
    assert nxt.phi[0] == pytest.approx(phi0 + DT * a_y / v0, abs=1e-12)
    assert nxt.x[0] == pytest.approx(x0 + DT * v0 * np.cos(phi0), abs=1e-12)
    assert nxt.y[0] == pytest.approx(y0 + DT * v0 * np.sin(phi0), abs=1e-12)
    assert nxt.t == pytest.approx(DT)


def test_advance_followers_keep_lane_and_heading_whatever_the_host_a_y():
    w = make_world([car(0.0, 2, v=10.0), car(30.0, 1, v=15.0), car(-20.0, 3, v=8.0)])
    nxt = advance(w, np.array([0.0, -3.0, 2.0]), 2.5, DT)
    np.testing.assert_allclose(nxt.x[1:], [30.0 + DT * 15.0, -20.0 + DT * 8.0], atol=1e-12)
    np.testing.assert_array_equal(nxt.y[1:], [centre(1), centre(3)])
    np.testing.assert_array_equal(nxt.phi[1:], [0.0, 0.0])
    np.testing.assert_allclose(nxt.v[1:], [15.0 - DT * 3.0, 8.0 + DT * 2.0], atol=1e-12)
    # the host does turn: a_y / v_x = 0.25 rad/s
    assert nxt.phi[0] == pytest.approx(DT * 2.5 / 10.0)


def test_advance_clips_speed_to_zero_and_the_speed_limit():
    w = make_world([car(0.0, 2, v=0.2), car(30.0, 1, v=19.8), car(-20.0, 3, v=5.0)], speed_limit=20.0)
    nxt = advance(w, np.array([-8.0, 5.0, 1.0]), 0.0, DT)
    # 0.2 - 0.8 would be -0.6: clipped to 0; 19.8 + 0.5 would be 20.3: clipped to 20
    np.testing.assert_allclose(nxt.v, [0.0, 20.0, 5.1], atol=1e-12)
    # position integrates the speed at the start of the step (explicit Euler), not the clipped one
    np.testing.assert_allclose(nxt.x, [0.0 + DT * 0.2, 30.0 + DT * 19.8, -20.0 + DT * 5.0], atol=1e-12)


def test_advance_heading_rate_uses_v_min_below_it():
    # a_y / max(v_x, v_min): at 0.5 m/s with v_min = 1 m/s the rate is a_y / 1, not a_y / 0.5
    # (without the turning-radius limit, which binds at this speed: tests/sim/test_turning_at_rest.py)
    w = make_world([car(0.0, 2, v=0.5)])
    assert advance(w, np.array([0.0]), 0.6, DT, kappa_max=np.inf).phi[0] == pytest.approx(DT * 0.6 / 1.0)
    assert advance(w, np.array([0.0]), 0.6, DT, v_min=0.25, kappa_max=np.inf).phi[0] == pytest.approx(DT * 0.6 / 0.5)


def test_advance_does_not_touch_the_input_world():
    w = make_world([car(0.0, 2, v=10.0, phi=0.05), car(30.0, 1, v=15.0)])
    before = {k: getattr(w, k).copy() for k in ("x", "y", "v", "phi")}
    advance(w, np.array([1.0, -1.0]), 0.5, DT)
    for k, value in before.items():
        np.testing.assert_array_equal(getattr(w, k), value)
    assert w.t == 0.0


def test_advance_two_steps_compose():
    # the second step uses the first step's (v, phi): v1 = v0 + dT a, phi1 = phi0 + dT a_y / v0
    w = make_world([car(0.0, 2, v=10.0, phi=0.0)])
    two = advance(advance(w, np.array([2.0]), 1.0, DT), np.array([2.0]), 1.0, DT)
    v1, phi1 = 10.0 + DT * 2.0, DT * 1.0 / 10.0
    assert two.phi[0] == pytest.approx(phi1 + DT * 1.0 / v1, abs=1e-12)
    assert two.x[0] == pytest.approx(DT * 10.0 + DT * v1 * np.cos(phi1), abs=1e-12)
    assert two.y[0] == pytest.approx(centre(2) + DT * v1 * np.sin(phi1), abs=1e-12)
    assert two.v[0] == pytest.approx(10.0 + 2 * DT * 2.0, abs=1e-12)
    assert two.t == pytest.approx(2 * DT)


# --- collisions: separating-axis test of rectangular footprints --------------------------------
# cars are 4 m x 2 m unless said otherwise: two aligned ones touch at |dX| = 4 or |dY| = 2


@pytest.mark.parametrize(
    "dx, dy, hit",
    [
        (3.9, 0.0, True),  # overlapping bumpers
        (4.0, 0.0, True),  # touching bumpers count as a collision (closed footprints)
        (4.01, 0.0, False),
        (-4.0, 0.0, True),
        (0.0, 1.99, True),  # side by side, overlapping
        (0.0, 2.0, True),  # side by side, touching
        (0.0, 2.01, False),
        (3.99, 1.99, True),  # corner into corner
        (4.01, 1.99, False),
        (3.99, 2.01, False),
    ],
)
def test_collisions_of_aligned_footprints(dx, dy, hit):
    w = make_world([car(0.0, y=5.0), car(dx, y=5.0 + dy)])
    assert collisions(w) == ([(0, 1)] if hit else [])


def test_collisions_rotated_footprint_separated_although_bounding_boxes_overlap():
    # Host rotated 45 deg: in its frame X' = (X + Y) / sqrt 2, so its front edge is the line
    # X + Y = 2 sqrt 2 ~ 2.828 (relative to its centre) and the whole footprint has X + Y <= 2.828.
    # Its axis-aligned bounding box is |X|, |Y| <= (2 + 1) / sqrt 2 ~ 2.121.
    # An aligned car whose rear-right corner sits at (1.6, 1.6) (sum 3.2): boxes overlap, bodies don't.
    base = 5.0
    w = make_world([car(0.0, y=base, phi=np.pi / 4), car(1.6 + 2.0, y=base + 1.6 + 1.0)])
    assert collisions(w) == []
    # Corner at (1.3, 1.3): X' = 2.6 / sqrt 2 = 1.84 < 2 and Y' = 0 -> inside the host.
    w = make_world([car(0.0, y=base, phi=np.pi / 4), car(1.3 + 2.0, y=base + 1.3 + 1.0)])
    assert collisions(w) == [(0, 1)]


def test_collisions_rotated_head_on_corner():
    # Host rotated 90 deg occupies |X| <= 1, |Y| <= 2; an aligned car centred at (dX, 0) spans X in [dX - 2, dX + 2].
    w = make_world([car(0.0, y=5.0, phi=np.pi / 2), car(2.95, y=5.0)])
    assert collisions(w) == [(0, 1)]  # 5 cm into the rotated host's side at X = 1
    w = make_world([car(0.0, y=5.0, phi=np.pi / 2), car(3.05, y=5.0)])
    assert collisions(w) == []


def test_collisions_lists_every_pair_once_in_index_order():
    # 0 and 2 overlap, 1 and 3 overlap, nothing else
    w = make_world([car(0.0, y=5.0), car(50.0, y=9.0), car(3.0, y=5.5), car(52.0, y=9.0)])
    assert collisions(w) == [(0, 2), (1, 3)]


# --- off_road: any corner outside [0, road width] ---------------------------------------------
# 3 lanes of 4 m: road Y in [0, 12]; a 2 m wide car's side is 1 m from its centre


@pytest.mark.parametrize(
    "y, phi, out",
    [
        (11.0, 0.0, False),  # left side exactly on the edge
        (11.01, 0.0, True),
        (1.0, 0.0, False),  # right side exactly on the edge
        (0.99, 0.0, True),
        # rotated: the front-left corner is at Y + 2 sin(phi) + 1 cos(phi)
        (10.5, 0.2, False),  # 10.5 + 0.397 + 0.980 = 11.877
        (10.5, 0.3, True),  # 10.5 + 0.591 + 0.955 = 12.046
        # heading right: the front-right corner is at Y - 2 sin|phi| - 1 cos(phi)
        (1.5, -0.2, False),  # 1.5 - 0.397 - 0.980 = 0.123
        (1.5, -0.3, True),  # 1.5 - 0.591 - 0.955 = -0.046
    ],
)
def test_off_road_checks_the_corners(y, phi, out):
    w = make_world([car(0.0, y=y, phi=phi)])
    assert w.road.width == N_LANES * LANE_WIDTH == 12.0
    assert off_road(w, 0) is out


def test_off_road_is_per_vehicle():
    w = make_world([car(0.0, 2), car(30.0, y=-0.5)])
    assert (off_road(w, 0), off_road(w, 1)) == (False, True)


# --- without_vehicle ---------------------------------------------------------------------------

PER_VEHICLE = ("x", "y", "v", "phi", "length", "width", "names", "styles", "reactive", "cruise_speed", "maneuvers")
SHARED = ("t", "road", "speed_limit")


def _distinct_world() -> World:
    rows = [
        car(0.0, 2, v=10.0, phi=0.01, length=4.5, width=1.8, cruise=11.0),
        car(30.0, 1, v=15.0, length=5.0, width=2.1, style="aggressive", cruise=16.0, reactive=False),
        car(-20.0, 3, v=8.0, length=4.2, width=1.9, style="cautious", cruise=9.0),
        car(60.0, 2, v=12.0, length=6.0, width=2.4, cruise=13.0),
    ]
    return make_world(rows, t=3.2)


def test_world_fields_are_the_ones_this_test_knows():
    # a new World field must be added to PER_VEHICLE or SHARED (and so to without_vehicle's test)
    assert {f.name for f in fields(World)} == set(PER_VEHICLE) | set(SHARED)


@pytest.mark.parametrize("drop", [0, 1, 3])
def test_without_vehicle_drops_exactly_one_row_of_every_per_vehicle_field(drop):
    w = _distinct_world()
    keep = [j for j in range(4) if j != drop]
    out = without_vehicle(w, drop)
    assert out.n == 3
    for name in PER_VEHICLE:
        before, after = getattr(w, name), getattr(out, name)
        expected = [before[j] for j in keep]
        if isinstance(before, np.ndarray):
            np.testing.assert_array_equal(after, np.array(expected), err_msg=name)
        else:
            assert isinstance(after, tuple) and after == tuple(expected), name
    for name in SHARED:
        assert getattr(out, name) == getattr(w, name), name
    np.testing.assert_array_equal(out.lanes(), [w.lanes()[j] for j in keep])
    assert w.n == 4  # the input is unchanged


def test_world_from_scenario_places_vehicles_on_lane_centres():
    sc = Scenario(
        "t",
        3,
        (VehicleSpec("HV", 2, 0.0, 15.0), VehicleSpec("V1", 1, 20.0, 12.0, style="cautious", desired_speed=14.0, length=5.0)),
        lane_width=3.5,
    )
    w = world_from_scenario(sc)
    np.testing.assert_allclose(w.y, [centre(2, 3, 3.5), centre(1, 3, 3.5)])  # 5.25, 8.75
    np.testing.assert_array_equal(w.lanes(), [2, 1])
    np.testing.assert_array_equal(w.phi, [0.0, 0.0])
    np.testing.assert_array_equal(w.cruise_speed, [15.0, 14.0])
    np.testing.assert_array_equal(w.length, [4.8, 5.0])
    assert w.names == ("HV", "V1") and w.styles[1].name == "cautious" and w.t == 0.0 and w.speed_limit == 20.0


# --- the broad phases only skip work: same answers as the exact test on every pair -----------


def _all_pairs_sat(w: World) -> list[tuple[int, int]]:
    from stackelberg_env.sim.world import _corners, _overlap

    return [(i, j) for i in range(w.n) for j in range(i + 1, w.n) if _overlap(_corners(w, i), _corners(w, j))]


def test_collisions_broad_phase_never_drops_a_pair_the_exact_test_finds():
    rng = np.random.default_rng(3)
    found = 0
    for k in range(300):
        n = int(rng.integers(2, 9)) if k % 3 else int(rng.integers(9, 41))
        # a crowded patch with random headings, so that many pairs touch or nearly touch
        cars = [car(float(rng.uniform(0, 1.5 * n)), y=float(rng.uniform(1, 11)), phi=float(rng.uniform(-np.pi, np.pi))) for _ in range(n)]
        w = make_world(cars)
        expected = _all_pairs_sat(w)
        found += len(expected)
        assert collisions(w) == expected
    assert found > 100  # the sample does exercise the exact test


def test_collisions_broad_phase_keeps_exact_touches_at_any_heading():
    # two aligned cars touching bumper to bumper, rotated together about a common point: the pair
    # stays touching (up to rounding, which the broad margin covers) and the exact test decides
    for phi in np.linspace(-np.pi, np.pi, 37):
        d = np.array([np.cos(phi), np.sin(phi)]) * 4.0
        w = make_world([car(10.0, y=6.0, phi=float(phi)), car(10.0 + float(d[0]), y=6.0 + float(d[1]), phi=float(phi))])
        assert collisions(w) == _all_pairs_sat(w)


def test_off_road_shortcut_agrees_with_the_corners():
    from stackelberg_env.sim.world import _corners

    rng = np.random.default_rng(4)
    for _ in range(500):
        w = make_world([car(0.0, y=float(rng.uniform(-1.0, 13.0)), phi=float(rng.uniform(-0.6, 0.6)))])
        ys = _corners(w, 0)[:, 1]
        assert off_road(w, 0) is bool(ys.min() < 0.0 or ys.max() > w.road.width)


def test_advance_carries_every_other_field_over_unchanged():
    # advance builds the next World field by field (cheaper than dataclasses.replace): a field added
    # to World later must be carried over too, not silently reset to its default
    w = make_world([car(0.0, 2, v=10.0), car(30.0, 1, v=15.0)])
    nxt = advance(w, np.zeros(2), 0.0, DT)
    moved = {"t", "x", "y", "v", "phi"}
    for f in fields(World):
        if f.name not in moved:
            assert getattr(nxt, f.name) is getattr(w, f.name), f.name


# --- found by review: non-finite states and snapshots that cannot change --------------------


def test_collisions_with_a_nan_position_keep_the_other_pairs():
    rng = np.random.default_rng(9)
    for _ in range(200):
        xs = rng.uniform(0.0, 30.0, 5)
        xs[int(rng.integers(0, 5))] = np.nan  # one broken vehicle must not hide the others' collisions
        w = make_world([car(float(x), 2) for x in xs])
        assert collisions(w) == [p for p in _all_pairs_sat(w) if not (np.isnan(w.x[p[0]]) or np.isnan(w.x[p[1]]))]


def test_an_infinite_heading_goes_to_the_exact_tests_instead_of_raising():
    from stackelberg_env.sim.world import _corners

    w = make_world([car(0.0, y=5.0), car(1.0, y=5.0, phi=np.inf)])
    with np.errstate(invalid="ignore"):  # numpy's cos(inf) warns, as it always did here
        assert collisions(w) == _all_pairs_sat(w) == [(0, 1)]  # NaN corners: never separated
        ys = _corners(w, 1)[:, 1]
        assert off_road(w, 1) is bool(ys.min() < 0.0 or ys.max() > w.road.width)


def test_stepped_and_scenario_worlds_are_read_only_and_pickle_without_their_derived_cache():
    import copy
    import pickle

    w = world_from_scenario(Scenario("s", 2, (VehicleSpec("HV", 1, 0.0, 10.0), VehicleSpec("V1", 2, 20.0, 12.0))))
    nxt = advance(w, np.zeros(2), 0.0, DT)
    for world in (w, nxt, without_vehicle(nxt, 1)):
        with pytest.raises(ValueError):
            world.x[0] = 1.0
    nxt.as_lists()
    assert nxt.derived
    assert "derived" not in pickle.loads(pickle.dumps(nxt)).__dict__ and pickle.loads(pickle.dumps(nxt)).derived == {}
    assert copy.copy(nxt).derived is not nxt.derived
    np.testing.assert_array_equal(pickle.loads(pickle.dumps(nxt)).x, nxt.x)


def test_advance_turns_a_negative_zero_follower_heading_into_zero_as_before():
    w = make_world([car(0.0, 2, v=10.0), car(30.0, 1, v=15.0, phi=-0.0)])
    assert np.signbit(advance(w, np.zeros(2), 0.0, DT).phi[1]) == False  # noqa: E712
