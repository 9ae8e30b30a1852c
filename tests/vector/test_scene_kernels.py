"""The many-scene entries of the followers' costs equal the one-scene ones scene by scene, bit for
bit, on both backends (random batches: mixed engagement, followers without a leader, hosts
anywhere)."""

from __future__ import annotations

from dataclasses import fields

import numpy as np
import pytest

from planners import kernels
from planners.game.followers import FollowerBatch, best_responses_after, best_responses_after_scenes, follower_cost_now, follower_cost_now_rows
from planners.params import GameConfig


def _batch(rng, m):
    x = rng.uniform(0, 200, m)
    v = rng.uniform(0, 25, m)
    w = rng.dirichlet([1, 1, 1], m)
    has = rng.random(m) < 0.7
    ahead_x = np.where(has, x + rng.uniform(-2, 60, m), np.inf)
    ahead_v = np.where(has, rng.uniform(0, 25, m), np.inf)
    engaged = rng.random(m) < 0.3
    limit = np.full(m, 20.0)
    v_limit = np.where(engaged, limit, np.maximum(np.minimum(np.maximum(v, rng.uniform(10, 25, m)), limit), 1e-6))
    return FollowerBatch(x, v, w[:, 0].copy(), w[:, 1].copy(), w[:, 2].copy(), ahead_x, ahead_v, engaged, v_limit, limit)


def _rows(batch, idx):
    return FollowerBatch(**{f.name: getattr(batch, f.name)[idx] for f in fields(FollowerBatch)})


@pytest.mark.parametrize("backend", ["numpy", "numba"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_scene_batches_equal_one_scene_calls(backend, seed):
    rng = np.random.default_rng(seed)
    game = GameConfig()
    k_n, m = 7, 60
    batch = _batch(rng, m)
    scene = np.sort(rng.integers(0, k_n, m))
    hosts = np.stack([rng.uniform(0, 200, k_n), rng.uniform(0, 25, k_n), rng.choice(game.follower_grid(), k_n), np.full(k_n, 20.0)], axis=1)
    t, grid = game.sample_times(), game.follower_grid()
    accels = rng.choice(grid, m)
    with kernels.using(backend):
        together = best_responses_after_scenes(batch, hosts, scene, t, grid, game)
        now = follower_cost_now_rows(batch, hosts[scene, 0], hosts[scene, 1], accels, game)
        for k in range(k_n):
            idx = np.flatnonzero(scene == k)
            if idx.size == 0:
                continue
            alone = best_responses_after(_rows(batch, idx), tuple(hosts[k]), t, grid, game)
            assert together[idx].tobytes() == alone.tobytes(), k
            cost = follower_cost_now(_rows(batch, idx), float(hosts[k, 0]), float(hosts[k, 1]), accels[idx], game)
            assert now[idx].tobytes() == cost.tobytes(), k
    with kernels.using("numpy"):
        reference = best_responses_after_scenes(batch, hosts, scene, t, grid, game)
    assert together.tobytes() == reference.tobytes()
