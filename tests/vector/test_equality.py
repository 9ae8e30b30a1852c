"""Scene k of the vector env equals the single-scene AEC env on the same scene, bit for bit: the
world states, rewards, terminations, truncations and observations of every cycle, with both kernel
backends (issue 27). The reference (tests/vector/reference.py) plays the AEC env as run_episode
does: the host by its model through CycleLoop, the built-in followers by FollowerDriver."""

from __future__ import annotations

import numpy as np
import pytest

from planners import kernels
from stackelberg_env.experiments.reproduce import REPRODUCTION_RUNS
from stackelberg_env.scenarios import get_scenario
from stackelberg_env.vector import vector_env

from tests.vector.reference import compare, play, record_vector

BACKENDS = ["numpy", "numba"]


def _check(k_n, scenario, seed, cycles, episodes=1, host_model="scripted", host_options=None, scenes=None, **kw):
    venv = vector_env(k_n, scenario if scenes is None else scenes, host_model=host_model, host_options=host_options, **kw)
    got = record_vector(venv, seed, cycles)
    total = 0
    for k in range(k_n):
        ref_scene = scenario if scenes is None else scenes[k]
        ref = play(ref_scene, seed + k, cycles, host_model=host_model, host_options=host_options, episodes=episodes, **kw)
        total += compare(got[k], ref, f"scene {k}")
    return got, total


@pytest.mark.parametrize("backend", BACKENDS)
def test_random_scenes_scripted_host(backend):
    """12-vehicle random scenes (some end in a crash before the limit), the benchmark's setting."""
    with kernels.using(backend):
        got, n = _check(4, "random", 0, 60, random_vehicles=12)
    assert n >= 200
    assert any(len(eps) > 1 for eps in got)  # a scene ended and restarted within the 60 cycles


@pytest.mark.parametrize("backend", BACKENDS)
def test_autoreset_continues_each_scenes_generator(backend):
    """A scene that ends restarts in the same step with the next scene of its own generator, as
    the single env's reset() without a seed: the second episode matches too."""
    with kernels.using(backend):
        got, _ = _check(3, "random", 5, 50, episodes=2, random_vehicles=(4, 9), max_steps=20)
    assert all(len(eps) >= 2 for eps in got)


@pytest.mark.parametrize("backend", BACKENDS)
def test_announcing_host_engages_followers(backend):
    """A scripted host that announces a change to the right every cycle: the engaged followers'
    eq. (12) lateral term, in the responses, rewards and observations."""
    with kernels.using(backend):
        _, n = _check(3, "random", 11, 40, host_options={"right": True, "a_x": 0.5}, random_vehicles=10, random_lanes=3)
    assert n > 0


@pytest.mark.parametrize("backend", BACKENDS)
def test_lane_changing_traffic(backend):
    """follower_lane_changes=True: the followers' lane changes (signal, lateral motion), straddling
    vehicles in perception and the safety rule."""
    with kernels.using(backend):
        venv = vector_env(2, "random", host_model="scripted", random_vehicles=20, follower_lane_changes=True)
        got = record_vector(venv, 3, 60)
        started = 0
        for k in range(2):
            ref = play("random", 3 + k, 60, random_vehicles=20, follower_lane_changes=True)
            compare(got[k], ref, f"scene {k}")
        started = sum(1 for eps in got for _, cycles in eps for c in cycles if np.any(c["phi"][1:] != 0.0))
    assert started > 0  # some follower moved sideways


def _nine_scenes():
    return [get_scenario(case, styles) for case, styles in REPRODUCTION_RUNS]


@pytest.mark.parametrize("backend", BACKENDS)
def test_nine_cases_stackelberg_host_first_cycles(backend):
    """The nine Section VI runs as nine scenes of one vector env with the Stackelberg host (its
    decision game and MPC per scene), their first 25 cycles."""
    scenes = _nine_scenes()
    with kernels.using(backend):
        _, n = _check(9, None, 0, 25, host_model="stackelberg", scenes=scenes)
    assert n == 9 * 25


@pytest.mark.slow
@pytest.mark.parametrize("backend", BACKENDS)
def test_nine_cases_stackelberg_host_whole_episodes(backend):
    scenes = _nine_scenes()
    with kernels.using(backend):
        got, n = _check(9, None, 0, max(s.n_steps for s in scenes), host_model="stackelberg", scenes=scenes)
    assert n == sum(s.n_steps for s in scenes)


@pytest.mark.slow
@pytest.mark.parametrize("backend", BACKENDS)
def test_mobil_host(backend):
    with kernels.using(backend):
        _, n = _check(3, "random", 21, 40, host_model="mobil", random_vehicles=8)
    assert n > 0


@pytest.mark.parametrize("backend", BACKENDS)
def test_other_observations_and_a_fixed_crash_cost(backend):
    """An observation other than the default 38 floats (the observer runs on each scene's World)
    and ``collision_cost`` as a number, on dense scenes where vehicles crash."""
    with kernels.using(backend):
        got, n = _check(3, "random", 0, 45, random_vehicles=12, observation="occupancy_grid", collision_cost=5.0)
    assert n > 0
    crashes = [r for eps in got for _, cycles in eps for r in cycles if any(r["terminations"].values())]
    assert crashes and any(v <= -5.0 for r in crashes for v in r["rewards"].values())


@pytest.mark.slow
def test_host_inferring_styles_sees_every_cycle():
    """A host that infers the followers' styles from what they did (after_cycle, per scene)."""
    venv = vector_env(2, "case1", host_model="stackelberg", infer_styles=True, styles={"V2": "aggressive"})
    got = record_vector(venv, 0, 40)
    for k in range(2):
        compare(got[k], play("case1", k, 40, host_model="stackelberg", infer_styles=True, styles={"V2": "aggressive"}), f"scene {k}")
