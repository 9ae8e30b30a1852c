"""``observer.build_all`` (every vehicle's observation in one pass) against ``observer.build``.

The law: row i of ``build_all(world, intention, a_x, a_y, game)`` is, bit for bit (bytes, so a
-0.0 for a 0.0 fails too), ``build(world, i, intention, a_x, a_y, game)``, and the array is
(world.n, size) float32, for every observer type and option set. Checked on the paper's cases,
random scenes of 2..100 vehicles, worlds taken mid-episode (the host changing lanes, with a
heading), hand-built edge cases and hypothesis worlds with ties and vehicles off the road.

3 lanes of 4 m in the hand-built worlds (tests.sim.worlds): lane centres Y = 10, 6, 2 m.
"""

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from planners.params import GameConfig
from styles import PRESETS

from stackelberg_env import run_episode
from stackelberg_env.scenarios import random_scenario
from stackelberg_env.scenarios.cases import case1, case2, case3
from stackelberg_env.observations.default import NEIGHBOUR_SLOTS, build_observation, build_observations
from stackelberg_env.observations import make_observer, observe_all
from stackelberg_env.observations.base import Observer
from stackelberg_env.sim.perception import lane_neighbours, nearest_ahead, nearest_behind
from stackelberg_env.sim.world import World, world_from_scenario, without_vehicle

from tests.sim.worlds import car, make_world
from tests.strategies import random_scenes

GAME = GameConfig()
ALL_FEATURES = ["presence", "x", "y", "vx", "vy", "heading", "lane", "length", "width", "style"]
ALL_CHANNELS = ["presence", "speed", "style", "lateral", "host", "road"]
SPECS = {
    "default": "kinematics",
    "kin_normalize": {"type": "kinematics", "normalize": True},
    "kin_slots_all_features": {"type": "kinematics", "features": ALL_FEATURES},
    "kin_slots_absolute_normalize": {"type": "kinematics", "features": ALL_FEATURES, "absolute": True, "normalize": True},
    "kin_nearest_1": {"type": "kinematics", "vehicles_count": 1, "features": ["presence", "heading", "vy"]},
    "kin_nearest_4_all": {"type": "kinematics", "vehicles_count": 4, "features": ALL_FEATURES},
    "kin_nearest_7_absolute": {"type": "kinematics", "vehicles_count": 7, "features": ["x", "y", "lane", "style"], "absolute": True},
    "kin_nearest_100_normalize": {"type": "kinematics", "vehicles_count": 100, "features": ALL_FEATURES, "normalize": True},
    "grid": "occupancy_grid",
    "grid_all_channels": {"type": "occupancy_grid", "cells": 7, "cell_length": 4.0, "cells_behind": 2, "lanes_around": 2, "channels": ALL_CHANNELS},
    "grid_absolute_normalize": {"type": "occupancy_grid", "channels": ALL_CHANNELS, "absolute": True, "normalize": True},
    "grid_wide": {"type": "occupancy_grid", "cells": 40, "cell_length": 2.5, "cells_behind": 0, "lanes_around": 4, "channels": ["host", "lateral", "speed"]},
    "grid_all_behind": {"type": "occupancy_grid", "cells": 6, "cells_behind": 6, "channels": ["presence", "speed", "host"]},
    "grid_one_cell": {"type": "occupancy_grid", "cells": 1, "cell_length": 30.0, "lanes_around": 0, "channels": ["presence", "road", "style"]},
}
OBSERVERS = {name: make_observer(spec) for name, spec in SPECS.items()}
# (intention, a_x [m/s^2], a_y [m/s^2]) of the host's commitment; the last one is clipped
COMMITMENTS = [((0,), 0.0, 0.0), ((-1,), 1.5, -0.7), ((1,), -2.0, 0.3), ((-1, 1), -12.5, 11.0)]


def assert_rows_are_build(observer, world: World, intention, a_x: float, a_y: float) -> None:
    out = observer.build_all(world, intention, a_x, a_y, GAME)
    assert isinstance(out, np.ndarray) and out.dtype == np.float32 and out.shape == (world.n, observer.size)
    for i in range(world.n):
        row = observer.build(world, i, intention, a_x, a_y, GAME)
        assert row.dtype == np.float32 and np.array_equal(out[i], row), (i, np.flatnonzero(out[i] != row))
        assert out[i].tobytes() == row.tobytes(), i


def assert_all_observers(world: World, commitments=COMMITMENTS) -> None:
    for name, observer in OBSERVERS.items():
        for intention, a_x, a_y in commitments:
            try:
                assert_rows_are_build(observer, world, intention, a_x, a_y)
            except AssertionError as e:
                raise AssertionError(f"observer {name}, commitment {(intention, a_x, a_y)}: {e}") from e


# -- worlds -------------------------------------------------------------------------------------


def _world_at(tr, k: int) -> World:
    """The world of row k of a trajectory (vehicles that had left dropped)."""
    w = world_from_scenario(tr.scenario)
    w = replace(w, t=float(tr.t[k]), x=tr.x[k], y=tr.y[k], v=tr.v[k], phi=tr.phi[k])
    for i in reversed(np.flatnonzero(~np.isfinite(tr.x[k]))):
        w = without_vehicle(w, int(i))
    return w


def _edge_worlds() -> dict[str, World]:
    return {
        # 0's lane 2: 1 and 2 at the same X ahead (tie: lower index), 3 alongside (behind, dX = 0),
        # 4 at the same X behind as 5; lane 1: 6 and 7 both alongside 0; lane 3 empty. Tied vehicles
        # differ in Y, speed and style, so picking the wrong one shows
        "ties": make_world([car(50.0, 2), car(60.0, 2, v=12.0), car(60.0, y=5.5, v=9.0, style="aggressive"), car(50.0, y=6.4, v=11.0),
                            car(40.0, 2, v=8.0, style="cautious"), car(40.0, y=7.0, v=13.0), car(50.0, 1, v=14.0), car(50.0, y=9.0, v=7.0, style="cautious")]),
        # every vehicle at one X, in all lanes (also equal Euclidean distances left and right)
        "one_x": make_world([car(0.0, 2), car(0.0, 1), car(0.0, 3), car(0.0, 1), car(0.0, 3), car(0.0, 2)]),
        # off the road on both sides (lanes clipped to 1 and 3), lateral offsets beyond +-5 m
        "off_road": make_world([car(0.0, y=13.5, phi=0.3), car(5.0, y=-2.0), car(-5.0, y=30.0), car(8.0, y=12.0), car(-3.0, y=0.0), car(2.0, y=-11.0)]),
        # beyond the bounds: 500 m gaps, speeds above 60 m/s, headings beyond pi, lengths above 25 m
        "clipped": make_world([car(0.0, 2, v=75.0, phi=4.0), car(500.0, 2, v=0.0, phi=-4.0, length=30.0, width=6.0), car(-700.0, 1, v=61.0),
                               car(12000.0, 3, v=3.0, phi=np.pi), car(-1500.0, 3, phi=-np.pi, style="aggressive")]),
        # the host's followers on both sides (engaged with (-1, 1)), one alongside and one behind
        "followers": make_world([car(100.0, 2), car(103.0, 1, style="cautious"), car(80.0, 3, style="aggressive"), car(70.0, 1), car(110.0, 3)]),
        # symmetric placements: equal Euclidean distances (nearest-N ties) and dX = +-L cell edges
        "symmetric": make_world([car(0.0, 2), car(5.0, 1), car(-5.0, 1), car(5.0, 3), car(-5.0, 3), car(10.0, 2), car(-10.0, 2), car(2.5, y=6.0)]),
        # headings whose differences land on +-pi, a host mid-lane-change on a lane mark
        "headings": make_world([car(0.0, y=8.0, phi=np.pi / 2), car(3.0, 1, phi=-np.pi / 2), car(-4.0, 2, phi=np.pi), car(6.0, 3, phi=-np.pi),
                                car(9.0, y=4.0, phi=3 * np.pi), car(-8.0, y=7.99, phi=-0.1)]),
        # squared distances that ``**`` (libm pow, the reference) and x * x order differently: from
        # the host, 49.041038933431246^2 < 49.000239791967545^2 + 2^2 by pow and equal by x * x; and
        # 49.04103893343125^2 equal by pow but larger by x * x
        "pow_tie_a": make_world([car(0.0, y=6.0), car(49.000239791967545, y=8.0), car(49.041038933431246, y=6.0)]),
        "pow_tie_b": make_world([car(0.0, y=6.0), car(49.04103893343125, y=6.0), car(49.000239791967545, y=8.0)]),
        "alone": make_world([car(0.0, 2, v=12.0, phi=0.05)]),
        "alone_off_road": make_world([car(0.0, y=-1.0)], n_lanes=2),
        "two": make_world([car(0.0, 1), car(0.0, 1)], n_lanes=1),
        "five_lanes": make_world([car(0.0, 3), car(1.0, 1), car(-1.0, 5), car(30.0, 4), car(-30.0, 2), car(0.0, 5), car(0.0, 1)], n_lanes=5, lane_width=3.5),
    }


EDGE_WORLDS = _edge_worlds()


# -- the law on every kind of world ---------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(EDGE_WORLDS))
def test_edge_worlds(name):
    assert_all_observers(EDGE_WORLDS[name])


@pytest.mark.parametrize("scenario", [case1(), case1("aggressive"), case2(), case3(), case3("cautious", "aggressive")], ids=["case1", "case1_aggr", "case2", "case3", "case3_mixed"])
def test_paper_cases(scenario):
    assert_all_observers(world_from_scenario(scenario))


@pytest.mark.parametrize("seed, lanes, n", [(0, 2, 2), (1, 3, 3), (2, 4, 5), (3, 5, 6), (4, 3, 12), (5, 2, 20), (6, 5, 33), (7, 4, 50)])
def test_random_scenes(seed, lanes, n):
    assert_all_observers(world_from_scenario(random_scenario(seed, lanes, n)))


@pytest.mark.parametrize("seed, lanes", [(8, 3), (9, 5)])
def test_random_scenes_of_100_vehicles(seed, lanes):
    # one commitment with both sides announced: the reference costs ~n^2 Python steps per call
    assert_all_observers(world_from_scenario(random_scenario(seed, lanes, 100)), commitments=COMMITMENTS[-1:])


def test_one_vehicle_left_of_a_random_scene():
    w = world_from_scenario(random_scenario(10, 3, 4))
    for i in (3, 2, 1):
        w = without_vehicle(w, i)
    assert w.n == 1
    assert_all_observers(w)


@pytest.mark.parametrize("scenario, steps", [(case1(), 70), (case3(), 60), (random_scenario(11, 4, 12), 50)], ids=["case1", "case3", "random12"])
def test_worlds_mid_episode(scenario, steps):
    """Rows of a built-in episode: the host changes lanes (heading != 0, Y between lane centres)."""
    tr = run_episode(scenario, max_steps=steps)
    rows = range(1, len(tr.t), 6)
    assert np.abs(tr.phi[list(rows), 0]).max() > 0.01  # some rows have the host turning
    for k in rows:
        intention = tuple(tr.intention[k])
        assert_all_observers(_world_at(tr, k), commitments=[(intention, float(tr.a_x[k, 0]), float(tr.host_a_y[k]))] + COMMITMENTS[1:2])
    assert_all_observers(tr.final_world, commitments=COMMITMENTS[:1])


# -- hypothesis worlds: ties, vehicles off the road, any heading ------------------------------------

# X on a coarse grid so that equal X (same cell edge, same distance ahead/behind) are common
_xs = st.one_of(st.sampled_from([-10.0, -5.0, -2.5, 0.0, 2.5, 5.0, 10.0, 250.0]), st.floats(-300.0, 300.0, allow_nan=False))
_vehicle = st.tuples(
    _xs,
    st.one_of(st.sampled_from([2.0, 6.0, 10.0, 4.0, 8.0]), st.floats(-6.0, 18.0, allow_nan=False)),  # Y [m]: centres, marks, off road
    st.floats(0.0, 70.0, allow_nan=False),  # v [m/s]
    st.one_of(st.just(0.0), st.sampled_from([np.pi, -np.pi, np.pi / 2]), st.floats(-4.0, 4.0, allow_nan=False)),  # phi [rad]
    st.sampled_from(sorted(PRESETS)),
)


@given(
    vehicles=st.lists(_vehicle, min_size=1, max_size=14),
    intention=st.sampled_from([(0,), (-1,), (1,), (-1, 1), (1, -1)]),
    a_x=st.floats(-15.0, 15.0, allow_nan=False),
    a_y=st.floats(-15.0, 15.0, allow_nan=False),
)
def test_hypothesis_worlds(vehicles, intention, a_x, a_y):
    w = make_world([car(x, y=y, v=v, phi=phi, style=style) for x, y, v, phi, style in vehicles])
    assert_all_observers(w, commitments=[(intention, a_x, a_y)])


@given(scene=random_scenes(40), intention=st.sampled_from([(0,), (-1,), (1,), (-1, 1)]))
def test_hypothesis_random_scenes(scene, intention):
    """The random scenes of tests/envs/test_properties.py (seed, lanes, vehicles), more vehicles."""
    seed, lanes, n = scene
    assert_all_observers(world_from_scenario(random_scenario(seed, lanes, n)), commitments=[(intention, 0.8, -0.2)])


# -- the vectorized neighbour search, the default layout's own function and the base class ---------


@given(vehicles=st.lists(st.tuples(_xs, st.floats(-6.0, 18.0, allow_nan=False)), min_size=1, max_size=12))
def test_lane_neighbours_is_nearest_ahead_and_behind(vehicles):
    w = make_world([car(x, y=y) for x, y in vehicles])
    slots = NEIGHBOUR_SLOTS + ((2, "ahead"), (-2, "behind"), (-5, "ahead"))  # farther lanes too, some off the road
    table = lane_neighbours(w, slots)
    assert table.shape == (w.n, len(slots))
    lanes = w.lanes()
    for i in range(w.n):
        for k, (offset, where) in enumerate(slots):
            target = int(lanes[i]) + offset
            finder = nearest_ahead if where == "ahead" else nearest_behind
            expected = finder(w, target, float(w.x[i]), exclude=(i,)) if 1 <= target <= w.road.n_lanes else None
            assert table[i, k] == (-1 if expected is None else expected), (i, offset, where)


def test_lane_neighbours_rejects_an_unknown_side():
    with pytest.raises(ValueError, match="ahead"):
        lane_neighbours(EDGE_WORLDS["two"], ((0, "alongside"),))



def test_build_observations_is_build_observation_row_by_row():
    w = world_from_scenario(random_scenario(12, 3, 9))
    out = build_observations(w, (-1,), 0.5, 0.1, GAME)
    ref = np.stack([build_observation(w, i, (-1,), 0.5, 0.1, GAME) for i in range(w.n)])
    assert out.dtype == np.float32 and out.tobytes() == ref.tobytes()


class _Gaps(Observer):
    """A user-written layout: own speed and the X gap to every vehicle (no build_all of its own)."""

    def __init__(self, n_max: int) -> None:
        super().__init__(normalize=True)
        self._add_block("own", [0.0], [60.0])
        self._add_block("commitment", [0.0, 0.0, -10.0, -10.0, 0.0], [1.0, 1.0, 10.0, 10.0, 1.0])
        self._add_block("gaps", [-100.0] * n_max, [100.0] * n_max)
        self._finish()
        self.n_max = n_max

    def _raw(self, world, index, intention, a_x, a_y, game):
        gaps = np.zeros(self.n_max)
        gaps[: world.n] = world.x - world.x[index]
        return np.concatenate([[world.v[index]], [-1 in intention, 1 in intention, a_x, a_y, 0.0], gaps])


class _Constant(Observer):
    """A user-written layout that overrides build itself."""

    def __init__(self) -> None:
        super().__init__(normalize=False)
        self._add_block("commitment", [0.0] * 5, [1.0] * 5)
        self._finish()

    def _raw(self, world, index, intention, a_x, a_y, game):  # pragma: no cover - build is overridden
        raise AssertionError("not used")

    def build(self, world, index, intention, a_x, a_y, game):
        return np.full(5, index / max(world.n, 1), dtype=np.float32)


@pytest.mark.parametrize("world", [EDGE_WORLDS["ties"], EDGE_WORLDS["alone"], world_from_scenario(case3())], ids=["ties", "alone", "case3"])
def test_default_build_all_of_a_user_observer_stacks_its_rows(world):
    for observer in (_Gaps(12), _Constant()):
        assert "build_all" not in type(observer).__dict__
        assert_rows_are_build(observer, world, (-1,), 2.0, 0.0)
        assert make_observer(observer) is observer


class _Duck:
    """An observer object that is no Observer and has no build_all (allowed by make_observer)."""

    def __init__(self) -> None:
        inner = make_observer({"type": "kinematics", "vehicles_count": 2})
        self.inner, self.space_low, self.space_high, self.slices = inner, inner.space_low, inner.space_high, inner.slices

    def build(self, world, index, intention, a_x, a_y, game):
        return self.inner.build(world, index, intention, a_x, a_y, game)


@pytest.mark.parametrize("observer", [_Duck(), _Gaps(12), OBSERVERS["default"], OBSERVERS["grid_all_channels"]], ids=["duck", "user", "default", "grid"])
def test_observe_all_is_build_row_by_row_for_any_observer(observer):
    w = EDGE_WORLDS["followers"]
    out = observe_all(make_observer(observer), w, (-1, 1), 1.0, 0.2, GAME)
    ref = np.stack([observer.build(w, i, (-1, 1), 1.0, 0.2, GAME) for i in range(w.n)])
    assert out.dtype == np.float32 and out.shape == ref.shape and out.tobytes() == ref.tobytes()


def test_default_build_all_of_an_empty_world_has_no_rows():
    w = EDGE_WORLDS["alone"]
    empty = replace(w, x=w.x[:0], y=w.y[:0], v=w.v[:0], phi=w.phi[:0], length=w.length[:0], width=w.width[:0], names=(), styles=(), reactive=(), cruise_speed=w.cruise_speed[:0])
    out = _Gaps(3).build_all(empty, (0,), 0.0, 0.0, GAME)
    assert out.shape == (0, _Gaps(3).size) and out.dtype == np.float32


def test_the_built_in_observers_have_their_own_build_all():
    for name, observer in OBSERVERS.items():
        assert type(observer).build_all is not Observer.build_all, name


def test_a_wrong_row_is_caught():
    """The check of this file can fail: a build_all with one entry off by one float32 ulp."""

    class OffByOne(type(OBSERVERS["default"])):
        def build_all(self, world, intention, a_x, a_y, game):
            out = super().build_all(world, intention, a_x, a_y, game)
            out[-1, 0] = np.nextafter(out[-1, 0], np.float32(np.inf))
            return out

    with pytest.raises(AssertionError):
        assert_rows_are_build(OffByOne(), EDGE_WORLDS["ties"], (0,), 0.0, 0.0)
