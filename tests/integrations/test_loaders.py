"""The loaders of user content as an API: every problem a ValueError naming the spec or the file,
policies that fail during a run reported with the vehicle and the moment, strict JSON meta files."""

import json
import sys
import zipfile

import numpy as np
import pytest

from stackelberg_env.integrations import rllib as R
from stackelberg_env.integrations.guard import GuardedPolicy, PolicyFailure
from stackelberg_env.integrations.sb3 import check_policy_callable, load_policy, parse_follower_specs
from stackelberg_env.rollout.episode import play_episode
from stackelberg_env.scenarios.loading import read_toml
from stackelberg_env.strict_json import loads_strict

MODULE = """
import numpy as np


def ok(obs):
    return np.array([0.0], dtype=np.float32)


class Needs:
    def __init__(self, gain):
        self.gain = gain


class Fails:
    def __init__(self):
        raise RuntimeError("no licence")
"""


@pytest.fixture
def modules(tmp_path, monkeypatch):
    (tmp_path / "l8pols.py").write_text(MODULE)
    (tmp_path / "l8inner.py").write_text("import l8_nowhere_to_be_found\n")
    monkeypatch.chdir(tmp_path)
    yield tmp_path
    for name in ("l8pols", "l8inner"):
        sys.modules.pop(name, None)


@pytest.mark.parametrize(
    "spec, match",
    [
        ("l8pols:Needs", r"class Needs\(gain\) needs constructor arguments"),
        ("l8pols:Fails", r"Fails\(\) failed: RuntimeError: no licence"),
        ("os:getcwd", r"getcwd\(\) cannot be called as policy\(observation\)"),
        (":ok", "needs MODULE:CALLABLE .* the module part is empty"),
        ("l8pols:", "needs MODULE:CALLABLE .* the callable part is empty"),
        ("l8_missing:ok", "cannot import follower policy module 'l8_missing': no such module"),
        ("l8inner:ok", "follower policy module 'l8inner' failed to import: ModuleNotFoundError: No module named 'l8_nowhere_to_be_found'"),
        ("./l8inner.py:ok", "follower policy file l8inner.py failed to import: ModuleNotFoundError: No module named 'l8_nowhere_to_be_found'"),
    ],
)
def test_bad_policy_specs_name_the_problem(spec, match, modules):
    with pytest.raises(ValueError, match=match):
        load_policy(spec)


def test_a_good_spec_still_loads_and_signatures_are_checked(modules):
    policy = load_policy("l8pols:ok")
    assert float(policy(np.zeros(38))[0]) == 0.0
    assert check_policy_callable(lambda obs, extra=1: obs, "f") is not None  # one positional argument is enough

    class Actor:
        def act(self, obs, *, deterministic=True):
            return obs

    assert check_policy_callable(Actor(), "actor").__name__ == "act"
    with pytest.raises(ValueError, match="cannot be called as policy"):
        check_policy_callable(lambda: 0, "f")


def test_repeated_vehicle_is_refused(modules):
    with pytest.raises(ValueError, match="--follower V2 is given twice"):
        parse_follower_specs(["V2=l8pols:ok", " V2 = l8pols:ok"])
    with pytest.raises(ValueError, match=r"^--follower V2=l8pols:Needs: class Needs"):
        parse_follower_specs(["V2=l8pols:Needs"])


def _zip(path, entries):
    with zipfile.ZipFile(path, "w") as zf:
        for name, data in entries.items():
            zf.writestr(name, data)
    return path


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda p: p.write_text("plain text"), "is not a zip file"),
        (lambda p: _zip(p, {}), "has no 'data' entry"),
        (lambda p: _zip(p, {"policy.pth": b"\0"}), "has no 'data' entry"),
        (lambda p: _zip(p, {"data": "{oops"}), "'data' entry is not valid JSON"),
        (lambda p: _zip(p, {"data": b"\xff\xfe"}), "cannot be read: UnicodeDecodeError"),
        (lambda p: _zip(p, {"data": json.dumps({"policy_class": "x"})}), "cannot be loaded as a Stable-Baselines3 PPO model"),
        (lambda p: p.mkdir(), "is a folder"),
    ],
)
def test_bad_sb3_files_name_the_file(make, match, tmp_path):
    pytest.importorskip("stable_baselines3")
    path = tmp_path / "model.zip"
    make(path)
    with pytest.raises(ValueError, match=match) as info:
        load_policy(str(path))
    assert str(path) in str(info.value)


@pytest.mark.parametrize(
    "text, match",
    [
        (None, "stackelberg_policy.json is missing"),
        ("{bad", "not a readable JSON file"),
        (b"\xff\xfe{}", "not a readable JSON file"),
        ("[1, 2]", "must hold a JSON object"),
        ('{"obs_scale": [1.0], "action_low": -4, "action_high": 3}', r"missing \['policy_id'\]"),
        ('{"policy_id": "../x", "obs_scale": [1.0], "action_low": -4, "action_high": 3}', "policy_id must be a non-empty name"),
        ('{"policy_id": "follower", "obs_scale": "wide", "action_low": -4, "action_high": 3}', "obs_scale must be"),
        ('{"policy_id": "follower", "obs_scale": [0.0], "action_low": -4, "action_high": 3}', "obs_scale must be finite numbers > 0"),
        ('{"policy_id": "follower", "obs_scale": [1.0], "action_low": 3, "action_high": -4}', "action_low < action_high"),
    ],
)
def test_bad_rllib_meta_files_name_the_file(text, match, tmp_path):
    if text is not None:
        meta = tmp_path / R.META_FILE
        meta.write_bytes(text) if isinstance(text, bytes) else meta.write_text(text)
    with pytest.raises(ValueError, match=match) as info:
        R.read_policy_meta(tmp_path)
    assert str(tmp_path) in str(info.value)


def test_policy_meta_is_strict_json_and_reads_back(tmp_path):
    path = R.write_policy_meta(tmp_path, np.array([30.0, 2.0]), -4.0, 3.0, {"final_return": float("nan")})
    meta = loads_strict(path.read_text())  # refuses NaN
    assert meta["final_return"] is None and meta["produced_by"].endswith("write_policy_meta")
    back = R.read_policy_meta(tmp_path)
    assert back["policy_id"] == R.POLICY_ID and back["obs_scale"].tolist() == [30.0, 2.0] and back["action_low"] == -4.0


def test_toml_that_is_not_utf8_names_the_file_and_line(tmp_path):
    path = tmp_path / "scene.toml"
    path.write_bytes(b'n_lanes = 3\n# caf\xe9\n')
    with pytest.raises(ValueError, match=r"scene.toml: not UTF-8 text \(byte 0xe9 on line 2\)"):
        read_toml(path, "scenario file")
    with pytest.raises(ValueError, match="is a folder"):
        read_toml(tmp_path, "scenario file")
    path.write_text("n_lanes = \n")
    with pytest.raises(ValueError, match=r"scene.toml: TOML syntax error: .*line 1"):
        read_toml(path, "scenario file")


def test_kernels_environment_choice_names_the_variable(monkeypatch):
    from planners import kernels

    monkeypatch.setenv("STACKELBERG_KERNELS", "cuda")
    with pytest.raises(ValueError, match="STACKELBERG_KERNELS must be one of auto, numba, numpy; got 'cuda'"):
        kernels.environment_choice()
    monkeypatch.setenv("STACKELBERG_KERNELS", " NumPy ")
    assert kernels.environment_choice() == "numpy"
    monkeypatch.setenv("STACKELBERG_KERNELS", "")
    assert kernels.environment_choice() is None


def test_guarded_policy_names_the_vehicle_and_the_moment():
    def bad(obs):
        raise KeyError("lane")

    with pytest.raises(PolicyFailure) as info:
        GuardedPolicy(bad, "V2", "m:bad", lambda: (7, 0.7))(np.zeros(3))
    failure = info.value
    assert str(failure) == "the policy of V2 (m:bad) failed at cycle 7 (t = 0.70 s): KeyError: 'lane'"
    assert isinstance(failure.cause, KeyError) and failure.as_dict()["cycle"] == 7
    for action, why in [(None, "returned None"), ("fast", "not numbers"), (np.array([np.inf]), "must be finite"), ([], "not numbers")]:
        with pytest.raises(PolicyFailure, match=why):
            GuardedPolicy(lambda obs, a=action: a, "V2", "m:f", lambda: (0, 0.0))(np.zeros(3))
    assert GuardedPolicy(lambda obs: np.array([1.5]), "V2", "m:f", lambda: (0, 0.0))(np.zeros(3))[0] == 1.5


def test_play_episode_attaches_the_cycles_completed_before_a_failure():
    from stackelberg_env.envs.aec import raw_env

    env = raw_env(scenario="case1")
    calls = []

    def after_a_while(obs):
        calls.append(1)
        if env.steps >= 3:
            raise RuntimeError("tired")
        return np.array([0.0], dtype=np.float32)

    guarded = GuardedPolicy(after_a_while, "V2", "t:after_a_while", lambda: (env.steps, float(env.world.t)))
    with pytest.raises(PolicyFailure, match=r"cycle 3 \(t = 0.30 s\): RuntimeError: tired") as info:
        play_episode(env, {"V2": guarded}, anticipate=False)
    tr = info.value.partial_trajectory
    assert len(tr.t) == 3 and tr.a_x.shape == (3, 3)
    np.testing.assert_allclose(tr.t, [0.0, 0.1, 0.2], atol=1e-12)
    assert np.all(tr.a_x[:, tr.names.index("V2")] == 0.0)
