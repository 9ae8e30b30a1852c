import pytest

from stackelberg_env.scenarios import Scenario, VehicleSpec, case1, case2, case3, load_scenario, random_scenario, with_styles


def test_paper_initial_conditions():
    c1 = case1()
    hv, v1, v2 = c1.vehicles
    assert (hv.speed, v1.speed, v2.speed) == (20.0, 15.0, 12.0)
    assert v1.x - hv.x == 50.0 and hv.x - v2.x == 2.0 and v2.lane == 1 and hv.lane == 2
    c3 = case3()
    assert c3.n_lanes == 3 and c3.vehicle("V4").x - c3.host.x == 3.0 and c3.vehicle("V1").x - c3.host.x == 30.0
    assert case2().vehicle("V3").x - case2().vehicle("V2").x == 105.0


def test_styles_configurable_per_vehicle():
    s = with_styles(case3(), {"V2": "aggressive", "V4": "cautious"})
    assert s.vehicle("V2").driving_style.name == "aggressive" and s.vehicle("V4").driving_style.name == "cautious"


@pytest.mark.parametrize("seed", range(20))
def test_random_scenarios_are_valid_and_seeded(seed):
    s = random_scenario(seed, n_lanes=2 + seed % 4, n_vehicles=2 + seed % 11)
    assert s == random_scenario(seed, n_lanes=2 + seed % 4, n_vehicles=2 + seed % 11)
    assert len(s.vehicles) == 2 + seed % 11


@pytest.mark.parametrize(
    "vehicles, n_lanes, match",
    [
        ((VehicleSpec("HV", 1, 0.0, 10.0), VehicleSpec("V1", 1, 3.0, 10.0)), 2, "'HV' and 'V1' overlap"),
        ((VehicleSpec("HV", 3, 0.0, 10.0),), 2, "'HV' lane"),
        ((VehicleSpec("HV", 1, 0.0, 10.0),), 0, "n_lanes"),
    ],
)
def test_invalid_scenarios_name_vehicle_and_field(vehicles, n_lanes, match):
    with pytest.raises(ValueError, match=match):
        Scenario("bad", n_lanes, vehicles)


def test_bad_vehicle_fields():
    with pytest.raises(ValueError, match="'V1': speed"):
        VehicleSpec("V1", 1, 0.0, -3.0)
    with pytest.raises(ValueError, match="'V1': style"):
        VehicleSpec("V1", 1, 0.0, 3.0, style="reckless")


def test_toml_loading(tmp_path):
    p = tmp_path / "mine.toml"
    p.write_text(
        'n_lanes = 2\nduration_s = 5.0\n[[vehicles]]\nname = "HV"\nlane = 2\nx = 0.0\nspeed = 18.0\n'
        '[[vehicles]]\nname = "V1"\nlane = 1\nx = -5.0\nspeed = 12.0\nstyle = "aggressive"\n'
    )
    s = load_scenario(p)
    assert s.name == "mine" and s.vehicle("V1").driving_style.name == "aggressive"
    bad = tmp_path / "bad.toml"
    bad.write_text('n_lanes = 2\nwarp = 1\n[[vehicles]]\nname = "HV"\nlane = 1\nx = 0.0\nspeed = 1.0\n')
    with pytest.raises(ValueError, match="warp"):
        load_scenario(bad)
