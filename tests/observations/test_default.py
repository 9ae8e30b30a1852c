"""Direct tests of stackelberg_env.observations.default.build_observation on hand-built worlds.

3 lanes of 4 m: lane centres Y = 10 (lane 1), 6 (lane 2), 2 (lane 3) m (tests.sim.worlds).
"""

import numpy as np
import pytest

from planners.params import GameConfig

from stackelberg_env.observations.default import NEIGHBOUR_SLOTS, OBS_HIGH, OBS_LOW, OBS_SIZE, Obs, build_observation, neighbour_slot

from tests.sim.worlds import car, make_world

GAME = GameConfig()
COMMAND_SLOTS = [Obs.HOST_LEFT, Obs.HOST_RIGHT, Obs.HOST_A_X, Obs.HOST_A_Y, Obs.ENGAGED]


def _world():
    return make_world(
        [
            car(100.0, y=6.3, v=15.0, phi=0.02),  # 0 host, lane 2, 0.3 m left of its centre
            car(130.0, 2, v=12.0),  # 1 own lane ahead
            car(80.0, 2, v=16.0),  # 2 own lane behind
            car(102.0, 1, v=14.0),  # 3 left lane, dX = 2: the host's left follower
            car(120.0, 1, v=18.0),  # 4 left lane, farther ahead
            car(90.0, 1, v=17.0),  # 5 left lane behind
            car(400.0, 3, v=10.0),  # 6 right lane, 300 m ahead (dX clips to 200)
        ]
    )


def _slots(obs):
    return {NEIGHBOUR_SLOTS[k]: obs[neighbour_slot(k)] for k in range(6)}


def test_layout_is_the_documented_table():
    assert OBS_SIZE == 38 == OBS_LOW.size == OBS_HIGH.size
    assert NEIGHBOUR_SLOTS == ((0, "ahead"), (0, "behind"), (-1, "ahead"), (-1, "behind"), (1, "ahead"), (1, "behind"))
    assert [neighbour_slot(k) for k in (0, 5)] == [slice(6, 10), slice(26, 30)]
    assert [int(Obs.HOST_LEFT), int(Obs.ENGAGED), int(Obs.HOST_DV)] == [30, 34, 37]
    np.testing.assert_array_equal(OBS_LOW[neighbour_slot(3)], [0, -200, -20, -60])
    np.testing.assert_array_equal(OBS_HIGH[neighbour_slot(3)], [1, 200, 20, 60])
    assert (OBS_LOW[Obs.SPEED], OBS_HIGH[Obs.SPEED]) == (0.0, 60.0)
    assert (OBS_LOW[Obs.HOST_A_X], OBS_HIGH[Obs.HOST_A_Y]) == (-10.0, 10.0)


def test_host_observation_slot_by_slot():
    obs = build_observation(_world(), 0, (-1,), 1.5, -0.4, GAME)
    assert obs.dtype == np.float32 and obs.shape == (OBS_SIZE,)
    expected = np.zeros(OBS_SIZE)
    expected[Obs.SPEED] = 15.0
    expected[Obs.HEADING] = 0.02
    expected[Obs.LATERAL_OFFSET] = 6.3 - 6.0
    expected[Obs.LANE] = 2
    expected[Obs.N_LANES] = 3
    expected[Obs.IS_HOST] = 1.0
    # neighbours' minus own (X, Y, v)
    expected[neighbour_slot(0)] = (1, 130 - 100, 6 - 6.3, 12 - 15)  # own lane ahead: 1
    expected[neighbour_slot(1)] = (1, 80 - 100, 6 - 6.3, 16 - 15)  # own lane behind: 2
    expected[neighbour_slot(2)] = (1, 102 - 100, 10 - 6.3, 14 - 15)  # left ahead: 3 (dX 2 beats 4's 20)
    expected[neighbour_slot(3)] = (1, 90 - 100, 10 - 6.3, 17 - 15)  # left behind: 5
    expected[neighbour_slot(4)] = (1, 200.0, 2 - 6.3, 10 - 15)  # right ahead: 6, dX 300 clipped to 200
    # right behind: nobody -> zeros
    expected[Obs.HOST_LEFT] = 1.0
    expected[Obs.HOST_RIGHT] = 0.0
    expected[Obs.HOST_A_X] = 1.5
    expected[Obs.HOST_A_Y] = -0.4
    expected[Obs.ENGAGED] = 0.0  # the host is never its own follower
    # HOST_DX.. are zeros for the host
    np.testing.assert_allclose(obs, expected.astype(np.float32), rtol=0, atol=1e-6)


def test_follower_observation_slot_by_slot():
    # vehicle 3: lane 1 (leftmost: no left lane), X=102, v=14, on its centre line Y=10
    obs = build_observation(_world(), 3, (-1,), 1.5, -0.4, GAME)
    expected = np.zeros(OBS_SIZE)
    expected[Obs.SPEED] = 14.0
    expected[Obs.LANE] = 1
    expected[Obs.N_LANES] = 3
    expected[neighbour_slot(0)] = (1, 120 - 102, 0, 18 - 14)  # own lane ahead: 4
    expected[neighbour_slot(1)] = (1, 90 - 102, 0, 17 - 14)  # own lane behind: 5
    # slots 2, 3: no lane to the left -> zeros
    expected[neighbour_slot(4)] = (1, 130 - 102, 6 - 10, 12 - 14)  # right (lane 2) ahead: 1
    expected[neighbour_slot(5)] = (1, 100 - 102, 6.3 - 10, 15 - 14)  # right behind: the host (dX = -2)
    expected[Obs.HOST_LEFT] = 1.0
    expected[Obs.HOST_A_X] = 1.5
    expected[Obs.HOST_A_Y] = -0.4
    expected[Obs.ENGAGED] = 1.0  # host announces lane 1 and 3 is its follower there
    expected[Obs.HOST_DX : Obs.HOST_DV + 1] = (100 - 102, 6.3 - 10, 15 - 14)
    np.testing.assert_allclose(obs, expected.astype(np.float32), rtol=0, atol=1e-6)


def test_a_non_follower_in_the_announced_lane_is_not_engaged():
    w = _world()
    obs5 = build_observation(w, 5, (-1,), 0.0, 0.0, GAME)  # left lane, but 3 is nearer the host
    assert obs5[Obs.ENGAGED] == 0.0
    np.testing.assert_allclose(obs5[Obs.HOST_DX : Obs.HOST_DV + 1], (100 - 90, 6.3 - 10, 15 - 17), atol=1e-6)
    obs7 = build_observation(w, 6, (1,), 0.0, 0.0, GAME)  # 300 m ahead: out of interaction range
    assert obs7[Obs.ENGAGED] == 0.0 and obs7[Obs.HOST_RIGHT] == 1.0
    np.testing.assert_allclose(obs7[Obs.HOST_DX : Obs.HOST_DV + 1], (-200.0, 6.3 - 2, 15 - 10), atol=1e-6)


def test_observation_is_clipped_to_the_space():
    # host: speed 70 > 60, heading 4 > pi, 8 m right of the road (lane 3, offset -10 < -5), a
    # neighbour 300 m behind, commanded accelerations +-25; vehicle 2, stopped 25 m left of the host,
    # sees the host at dY = -25 < -20 and dv = +70 > 60
    w = make_world(
        [car(0.0, y=-8.0, v=70.0, phi=4.0), car(-300.0, 3, v=69.0), car(10.0, y=17.0, v=0.0)],
        speed_limit=80.0,
    )
    obs = build_observation(w, 0, (), 25.0, -25.0, GAME)
    assert np.all(obs >= OBS_LOW) and np.all(obs <= OBS_HIGH)
    assert obs[Obs.SPEED] == 60.0
    assert obs[Obs.HEADING] == np.float32(np.pi)
    assert obs[Obs.LANE] == 3  # Y = -8 is off the road: lane_of clips to the rightmost lane
    assert obs[Obs.LATERAL_OFFSET] == -5.0  # -8 - 2 = -10, clipped
    np.testing.assert_allclose(obs[neighbour_slot(1)], (1, -200.0, 2 - (-8), 69 - 70), atol=1e-6)
    # vehicle 2 at Y = 17 is in lane 1 (clipped), two lanes left of lane 3: in no slot of the host
    assert obs[Obs.HOST_A_X] == 10.0 and obs[Obs.HOST_A_Y] == -10.0
    obs2 = build_observation(w, 2, (), 0.0, 0.0, GAME)
    np.testing.assert_allclose(obs2[Obs.HOST_DX : Obs.HOST_DV + 1], (-10.0, -20.0, 60.0), atol=1e-6)  # (-10, -25, 70)


@pytest.mark.parametrize("index", [0, 3, 5, 6])
def test_counterfactual_intention_changes_slots_30_to_34_only(index):
    w = _world()
    base = build_observation(w, index, (), 0.0, 0.0, GAME)
    rest = [k for k in range(OBS_SIZE) if k not in COMMAND_SLOTS]
    # (intention, a_x, a_y) -> expected slots 30-33; slot 34 checked separately
    for intention, a_x, a_y in [((-1,), 1.0, 0.5), ((1,), -3.0, -0.7), ((-1, 1), 2.0, 0.0), ((), -1.0, 0.2)]:
        obs = build_observation(w, index, intention, a_x, a_y, GAME)
        np.testing.assert_array_equal(obs[rest], base[rest])
        np.testing.assert_allclose(
            obs[[Obs.HOST_LEFT, Obs.HOST_RIGHT, Obs.HOST_A_X, Obs.HOST_A_Y]],
            [float(-1 in intention), float(1 in intention), a_x, a_y],
            atol=1e-6,
        )
        engaged = index == 3 and -1 in intention  # 3 is the only side follower in range
        assert obs[Obs.ENGAGED] == float(engaged)


def test_one_pass_slots_equal_the_six_searches():
    # build_observation finds its six neighbours in one pass; slot by slot it must be what
    # nearest_ahead / nearest_behind of that lane give (ties, alongside, signed zeros, inf, NaN,
    # vehicles in lanes off the road)
    from hypothesis import given, settings
    from hypothesis import strategies as st

    from stackelberg_env.observations.default import _slot_neighbours
    from stackelberg_env.sim.perception import nearest_ahead, nearest_behind

    class Lists:
        changing = False  # nobody changes lanes (World.changing)

        def __init__(self, xs, lanes):
            self.xs, self.lanes = xs, lanes

        def as_lists(self):
            return self.xs, [0.0] * len(self.xs), self.lanes

    position = st.sampled_from([0.0, -0.0, 1.0, -1.0, 2.5, 5.0, np.inf, -np.inf, np.nan]) | st.floats(-50, 50)

    @settings(max_examples=400, deadline=None)
    @given(cars=st.lists(st.tuples(position, st.integers(0, 5)), min_size=1, max_size=9), n_lanes=st.integers(1, 4))
    def check(cars, n_lanes):
        xs, lanes = [c[0] for c in cars], [c[1] for c in cars]
        world = Lists(xs, lanes)
        for i in range(len(xs)):
            expected = []
            for offset, where in NEIGHBOUR_SLOTS:
                target = lanes[i] + offset
                finder = nearest_ahead if where == "ahead" else nearest_behind
                expected.append(finder(world, target, xs[i], exclude=(i,)) if 1 <= target <= n_lanes else None)
            assert _slot_neighbours(xs, lanes, i, n_lanes) == expected

    check()
