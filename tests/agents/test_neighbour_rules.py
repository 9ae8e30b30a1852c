"""The two "nearest in a lane" searches say in their names which way a vehicle alongside counts."""

from stackelberg_env.agents.host import mobil
from stackelberg_env.agents.host.mobil import lane_neighbours_alongside_ahead
from stackelberg_env.sim.perception import lane_neighbours
from tests.sim.worlds import car, make_world


def test_a_vehicle_alongside_is_ahead_for_mobil_and_behind_for_the_observations():
    # host in lane 2 at X = 0; V1 alongside in lane 1 (X = 0), V2 behind it in lane 1
    w = make_world([car(0.0, 2, 15.0), car(0.0, 1, 15.0), car(-20.0, 1, 15.0)])
    assert lane_neighbours_alongside_ahead(w, 1) == (1, 2)
    table = lane_neighbours(w, ((-1, "ahead"), (-1, "behind")))  # the host's row: lane 2 - 1 = lane 1
    assert table[0].tolist() == [-1, 1]


def test_mobil_has_no_function_of_the_observations_name():
    assert not hasattr(mobil, "lane_neighbours")
