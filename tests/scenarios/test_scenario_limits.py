"""Limits of a scenario: its duration (at least one sampling period, at most MAX_DURATION_S) and a
start where no two vehicles of one lane touch (min_headway > 0)."""

import math

import numpy as np
import pytest

from stackelberg_env import raw_env
from stackelberg_env.scenarios import Scenario, VehicleSpec, load_scenario
from stackelberg_env.scenarios.spec import MAX_DURATION_S
from stackelberg_env.sim.world import collisions, world_from_scenario

ALONE = (VehicleSpec("HV", 2, 0.0, 18.0),)


@pytest.mark.parametrize("duration", [0.04, 0.0499, 0.09, 0.0, -1.0, MAX_DURATION_S + 0.1, 1e9])
def test_duration_outside_its_range_is_refused(duration):
    with pytest.raises(ValueError, match=r"duration_s must lie in \[dt, 3600\] s = \[0\.1, 3600\] s"):
        Scenario("short", 2, ALONE, duration_s=duration, dt=0.1)


@pytest.mark.parametrize("duration", [math.nan, math.inf, True, "15"])
def test_duration_must_be_a_finite_number(duration):
    with pytest.raises(ValueError, match="duration_s must be a finite number"):
        Scenario("short", 2, ALONE, duration_s=duration)


@pytest.mark.parametrize("duration, dt, steps", [(0.1, 0.1, 1), (0.05, 0.05, 1), (MAX_DURATION_S, 0.1, 36000), (2.5, 0.1, 25)])
def test_durations_inside_the_range_give_at_least_one_cycle(duration, dt, steps):
    assert Scenario("ok", 2, ALONE, duration_s=duration, dt=dt).n_steps == steps


def test_a_toml_scenario_with_a_too_short_duration_names_the_field(tmp_path):
    p = tmp_path / "short.toml"
    p.write_text('n_lanes = 2\nduration_s = 0.01\n[[vehicles]]\nname = "HV"\nlane = 2\nx = 0.0\nspeed = 18.0\n')
    with pytest.raises(ValueError, match="duration_s must lie in"):
        load_scenario(p)


@pytest.mark.parametrize("headway", [0.0, -1.0, math.nan, True])
def test_min_headway_must_be_positive(headway):
    with pytest.raises(ValueError, match=r"min_headway must be a finite number > 0 \[m\] \(vehicles sharing a lane must not touch"):
        Scenario("touch", 2, ALONE, min_headway=headway)


def test_touching_bumpers_are_refused():
    # V1's rear bumper is exactly at HV's front bumper (centres 4.8 m apart, both 4.8 m long)
    touching = (VehicleSpec("HV", 2, 0.0, 18.0), VehicleSpec("V1", 2, 4.8, 18.0))
    assert collisions(world_from_scenario(_unchecked(touching))) == [(0, 1)]  # what the env would do at t = 0
    with pytest.raises(ValueError):
        Scenario("touch", 2, touching, min_headway=0.0)
    with pytest.raises(ValueError, match="'HV' and 'V1' overlap or are closer than min_headway"):
        Scenario("touch", 2, touching, min_headway=0.5)


def test_a_small_positive_headway_starts_without_a_collision():
    sc = Scenario("close", 2, (VehicleSpec("HV", 2, 0.0, 18.0), VehicleSpec("V1", 2, 4.9, 18.0)), min_headway=0.1)
    env = raw_env(scenario=sc)
    env.reset(seed=0)
    assert collisions(env.world) == []


def _unchecked(vehicles):
    """A scenario with the given vehicles built past the headway check (to show what it guards)."""
    sc = Scenario("apart", 2, (vehicles[0], VehicleSpec(vehicles[1].name, 1, vehicles[1].x, vehicles[1].speed)))
    object.__setattr__(sc, "vehicles", tuple(vehicles))
    return sc
