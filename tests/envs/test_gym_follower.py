"""FollowerEnv on scenes that vary: sizes drawn per reset, the follower always present, the penalty."""

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from stackelberg_env.envs.gym_follower import FollowerEnv

RANGES = dict(random_lanes=(2, 4), random_vehicles=(3, 10))


def test_check_env_on_scenes_of_varying_size():
    check_env(FollowerEnv("random", "V1", reward_style="aggressive", max_steps=30, normalize_actions=True, **RANGES), skip_render_check=True)


def test_scenes_vary_and_a_seed_gives_its_scene():
    env = FollowerEnv("random", "V2", reward_style="cautious", **RANGES)
    sizes, first = set(), {}
    for seed in range(10):
        obs, _ = env.reset(seed=seed)
        sc = env._raw.scenario
        sizes.add((sc.n_lanes, len(sc.vehicles)))
        assert sc.vehicle("V2").driving_style.name == "cautious"
        first[seed] = obs
    assert len(sizes) >= 4
    again = FollowerEnv("random", "V2", reward_style="cautious", **RANGES)
    for seed in (3, 7):
        obs, _ = again.reset(seed=seed)
        np.testing.assert_array_equal(obs, first[seed])
    # a reset without a seed continues the generator: a new scene, not scene 7 again
    again.reset()
    assert again._raw.scenario.name != "random_7"


def test_the_follower_must_exist_in_the_smallest_scene():
    FollowerEnv("random", "V2", random_vehicles=(3, 10))  # V1, V2 exist with 3 vehicles
    with pytest.raises(ValueError, match=r"every scene.*\['V1', 'V2'\].*'V3'"):
        FollowerEnv("random", "V3", random_vehicles=(3, 10))
    with pytest.raises(ValueError, match="followers"):
        FollowerEnv("random", "V10", random_vehicles=(3, 10))


def _crash_run(penalty: float, seed: int):
    env = FollowerEnv("random", "V1", reward_scale=0.5, collision_penalty=penalty, random_lanes=2, random_vehicles=8)
    env.reset(seed=seed)
    rewards, crashed = [], False
    for _ in range(200):
        _, r, term, trunc, info = env.step(np.array([3.0], dtype=np.float32))
        rewards.append(r)
        crashed = bool(info.get("collision"))
        if term or trunc:
            break
    return rewards, crashed


def test_collision_penalty_is_added_on_the_crash_step_only():
    for seed in range(40):
        plain, crashed = _crash_run(0.0, seed)
        if crashed:
            break
    else:
        pytest.fail("V1 driving flat out never crashed in 40 two-lane scenes")
    penalised, crashed_again = _crash_run(-1000.0, seed)
    assert crashed_again and len(plain) == len(penalised)
    np.testing.assert_array_equal(plain[:-1], penalised[:-1])
    assert penalised[-1] - plain[-1] == pytest.approx(-1000.0 * 0.5)


@pytest.mark.parametrize("bad", [1.0, float("nan"), True])
def test_bad_collision_penalty_is_refused(bad):
    with pytest.raises(ValueError, match="collision_penalty"):
        FollowerEnv("case1", "V2", collision_penalty=bad)


def test_final_observation_after_the_vehicle_is_gone_lies_in_the_space():
    """When the trained vehicle is removed (it crashed), the last step returns its last observation."""
    import numpy as np

    from stackelberg_env import FollowerEnv
    from stackelberg_env.scenarios import Scenario, VehicleSpec

    # V1 starts right behind a stopped V2 in its lane and cannot avoid it at full speed
    sc = Scenario("crash", 2, (VehicleSpec("HV", 2, 0.0, 15.0), VehicleSpec("V1", 1, 0.0, 20.0), VehicleSpec("V2", 1, 9.0, 0.0, reactive=False)), duration_s=5.0)
    env = FollowerEnv(sc, "V1")
    obs, _ = env.reset(seed=0)
    for _ in range(50):
        obs, r, term, trunc, info = env.step(np.array([3.0], dtype=np.float32))
        assert env.observation_space.contains(obs)
        if term or trunc:
            break
    assert term
