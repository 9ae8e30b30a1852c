"""examples/inference_robustness.py: the noisy style follower is the built-in one plus seeded noise
under the safety cap, and a one-scene run reports numbers that follow from its per-scene rows."""

import numpy as np
import pytest

from stackelberg_env.agents.followers.style import StyleFollowerPolicy
from stackelberg_env.agents.safety import safe_accel_limit
from stackelberg_env.envs.aec import raw_env
from stackelberg_env.strict_json import loads_strict
from tests.example_modules import load_example


@pytest.fixture(scope="module")
def robust():
    return load_example("inference_robustness.py")


def _scene():
    env = raw_env("random", random_vehicles=8, random_lanes=2)
    env.reset(seed=4)
    return env


def test_the_noisy_follower_is_the_style_follower_plus_seeded_noise_under_the_cap(robust):
    env = _scene()
    world, command = env.world, env.committed
    plain, quiet = StyleFollowerPolicy(env.game), robust.NoisyStyleFollower(env.game, noise=0.0, seed=1)
    noisy, again = robust.NoisyStyleFollower(env.game, noise=0.5, seed=1), robust.NoisyStyleFollower(env.game, noise=0.5, seed=1)
    other = robust.NoisyStyleFollower(env.game, noise=0.5, seed=2)
    a = [noisy.act(world, i, command) for i in range(1, world.n)]
    assert [quiet.act(world, i, command) for i in range(1, world.n)] == [plain.act(world, i, command) for i in range(1, world.n)]
    assert a == [again.act(world, i, command) for i in range(1, world.n)]
    assert a != [other.act(world, i, command) for i in range(1, world.n)]
    assert a != [plain.act(world, i, command) for i in range(1, world.n)]
    for i, ai in zip(range(1, world.n), a):
        assert env.game.follower_accel_min <= ai <= max(env.game.follower_accel_min, min(env.game.follower_accel_max, safe_accel_limit(world, i, env.game.safety)))


def test_a_one_scene_run_reports_what_its_rows_say(robust, tmp_path, capsys):
    out = tmp_path / "robust.json"
    result = robust.main(["--scenes", "1", "--kinds", "noisy", "--out", str(out)])
    written = loads_strict(out.read_text())
    assert written["summary"] == result["summary"] and written["provenance"]["seeds"] == {"scene_seeds": [2**31 - 1, 2**31 - 1]}
    row, s = result["per_scene"]["noisy"][0], result["summary"]["noisy"]
    assert row["seed"] == 2**31 - 1
    judged = row["recognition"]
    assert s["followers_judged"] == len(judged) >= 1 and np.sum(s["confusion_rows_nominal_columns_map"]) == len(judged)
    for f in judged:
        assert 1 / 3 <= f["p"] <= 1 and f["engaged_cycles"] >= robust.ENGAGED_CYCLES and 1 <= f["settled_after"] <= f["engaged_cycles"]
        assert f["cycles_to_first_nominal"] is None or 1 <= f["cycles_to_first_nominal"] <= f["engaged_cycles"]
    assert s["map_is_nominal"] == sum(f["map"] == f["nominal"] for f in judged)
    assert s["excess_mean"] == pytest.approx(row["cost"]["inferring"] - row["cost"]["oracle"])
    printed = capsys.readouterr().out
    assert "Price of not knowing" in printed and f"{s['excess_mean']:11.2f}" in printed


def test_bad_options_are_named(robust):
    with pytest.raises(SystemExit):
        robust.main(["--noise", "5"])
