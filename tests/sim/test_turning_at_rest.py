"""A vehicle at rest cannot turn: the host's heading rate a_y / max(v_x, v_min) is limited to
|v_x| * KAPPA_MAX (a minimum turning radius), which only binds at walking pace."""

import math

import numpy as np
import pytest

from stackelberg_env import HOST, raw_env
from stackelberg_env.scenarios import Scenario, VehicleSpec
from stackelberg_env.sim.world import KAPPA_MAX, MIN_TURN_RADIUS, advance, off_road

from tests.sim.worlds import car, make_world

DT = 0.1
A_Y_MAX = 2.0  # MPCConfig.a_y_max: the bound of the host's a_y action


def test_a_host_at_rest_does_not_pivot():
    w = make_world([car(0.0, 2, v=0.0), car(60.0, 1, v=10.0)])
    for _ in range(30):
        w = advance(w, np.zeros(2), A_Y_MAX, DT)
    assert w.phi[0] == 0.0 and w.x[0] == 0.0
    assert not off_road(w, 0)


def test_the_heading_rate_at_low_speed_follows_the_turning_radius():
    for v in (0.2, 0.5, 1.0, 2.0):
        w = make_world([car(0.0, 2, v=v)])
        nxt = advance(w, np.zeros(1), -A_Y_MAX, DT)
        assert nxt.phi[0] == pytest.approx(-DT * min(A_Y_MAX / max(v, 1.0), v * KAPPA_MAX), abs=1e-15)
        # the path's curvature |phi_dot| / v never exceeds 1 / MIN_TURN_RADIUS
        assert abs(nxt.phi[0]) / (DT * v) <= 1.0 / MIN_TURN_RADIUS + 1e-12


@pytest.mark.parametrize("v", [math.sqrt(A_Y_MAX * MIN_TURN_RADIUS) + 1e-9, 5.0, 12.0, 20.0])
def test_the_limit_never_binds_at_road_speeds(v):
    # a_y / v <= v / R_min as soon as v >= sqrt(a_y_max R_min) (3.2 m/s): eq. (32) unchanged
    for a_y in (A_Y_MAX, -A_Y_MAX, 0.7):
        w = make_world([car(0.0, 2, v=v, phi=0.03)])
        assert advance(w, np.zeros(1), a_y, DT).phi[0] == 0.03 + DT * (a_y / v)


def test_a_host_starting_at_rest_stays_on_the_road_in_the_env():
    sc = Scenario("standstill", 2, (VehicleSpec("HV", 2, 0.0, 0.0), VehicleSpec("V1", 1, 40.0, 10.0)), duration_s=5.0)
    env = raw_env(scenario=sc)
    env.reset(seed=0)
    while env.agents:
        agent = env.agent_selection
        if env.terminations[agent] or env.truncations[agent]:
            env.step(None)
            continue
        env.step(np.array([0.0, -A_Y_MAX, 0.0, 0.0], dtype=np.float32) if agent == HOST else np.zeros(1, dtype=np.float32))
        if agent == HOST:
            continue
        assert not env.infos[HOST]["off_road"]
    assert env.steps == sc.n_steps  # truncated, not ended by leaving the road
