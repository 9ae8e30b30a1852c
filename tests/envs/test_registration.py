"""``gymnasium.make("stackelberg_env/Follower-v0")`` and ``make_vec`` after ``import stackelberg_env``."""

import subprocess
import sys

import gymnasium
import numpy as np
from gymnasium.utils.env_checker import check_env

import stackelberg_env  # noqa: F401 (registers the ids)
from stackelberg_env.envs.gym_follower import FollowerEnv

ID = "stackelberg_env/Follower-v0"


def test_make_gives_the_follower_env_and_it_passes_gymnasiums_checker():
    env = gymnasium.make(ID, follower="V2", reward_style="aggressive", max_steps=20)
    assert isinstance(env.unwrapped, FollowerEnv) and env.unwrapped.follower == "V2"
    check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset(seed=1)
    assert env.unwrapped.normalize_actions  # the id's default: actions in [-1, 1]
    direct = FollowerEnv("case1", "V2", reward_style="aggressive", max_steps=20)
    np.testing.assert_array_equal(obs, direct.reset(seed=1)[0])


def test_make_vec_steps_several_envs():
    vec = gymnasium.make_vec(ID, num_envs=2, follower="V1", max_steps=5)
    obs, _ = vec.reset(seed=0)
    assert obs.shape == (2, 38)
    _, rewards, term, trunc, _ = vec.step(np.zeros((2, 1), dtype=np.float32))
    assert rewards.shape == (2,) and np.isfinite(rewards).all()
    vec.close()


def test_importing_the_package_registers_without_loading_gymnasium_first():
    code = (
        "import sys, stackelberg_env\n"
        "assert 'gymnasium' not in sys.modules\n"
        "import gymnasium\n"
        f"env = gymnasium.make({ID!r}, follower='V1', max_steps=3)\n"
        "print(type(env.unwrapped).__name__)\n"
    )
    out = subprocess.run([sys.executable, "-W", "error", "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "FollowerEnv"
