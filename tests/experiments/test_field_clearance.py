"""The clearance instance lives in experiments; the planner benchmark's copy of it is the same problem."""

import numpy as np
import pytest

from planners.benchmark import field_heavy_instances
from planners.mpc import MPCConfig
from stackelberg_env.experiments.field_clearance import ClearanceInstance, clearance_problem


@pytest.mark.parametrize("cfg", [MPCConfig(), MPCConfig(n_p=12, n_c=6)])
def test_the_benchmark_drifting_neighbour_is_the_clearance_problem_bit_for_bit(cfg):
    bench = dict(field_heavy_instances(cfg))["drifting_neighbour"]
    ref, _ = clearance_problem("aggressive", cfg)
    assert ClearanceInstance() == ClearanceInstance(speed=20.0, behind=8.0, drift=0.7)  # the copy's numbers
    assert np.array_equal(bench.state, ref.state) and (bench.a_x, bench.target_y, bench.v_max, bench.u_prev) == (ref.a_x, ref.target_y, ref.v_max, ref.u_prev)
    assert bench.road == ref.road
    for name in ("x", "y", "v"):
        assert np.array_equal(getattr(bench.obstacles, name), getattr(ref.obstacles, name)), name
    assert bench.obstacles.shapes == ref.obstacles.shapes
