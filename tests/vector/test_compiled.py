"""The numba twins of the batched functions (stackelberg_env.vector._compiled) give the numpy
versions' bits: fleets of varying size, a host that steers (heading != 0), random engagement."""

from __future__ import annotations

import numpy as np
import pytest

from planners import kernels
import stackelberg_env.vector.batched as batched
from stackelberg_env.vector import vector_env


@pytest.mark.parametrize("seed", [0, 1])
def test_compiled_batched_functions_equal_numpy(seed):
    env = vector_env(70, "random", host_model="scripted", host_options={"a_y": 1.5, "a_x": -0.5}, random_vehicles=(3, 14), random_lanes=(2, 4))
    env.reset(seed=seed)
    for _ in range(8):
        env.step()
    f = env.fleet
    rng = np.random.default_rng(seed)
    for k in range(0, f.k, 9):  # put vehicle 2 of every 9th scene just behind vehicle 1 (their boxes meet)
        f.x[k, 2], f.y[k, 2] = f.x[k, 1] - 4.0, f.y[k, 1] + 0.3
    lane = batched.lanes(f)
    skip = rng.random((f.k, f.n)) < 0.3
    cmd = np.column_stack([rng.random(f.k) < 0.5, rng.random(f.k) < 0.5, rng.uniform(-4, 2, f.k), rng.uniform(-2, 2, f.k)]).astype(float)
    engaged = (rng.random((f.k, f.n)) < 0.2) & f.present
    assert (f.phi[:, 0] != 0.0).any() and not f.present.all()
    scenes, cols = np.nonzero(f.present & (np.arange(f.n) > 0))
    out = {}
    for backend in ("numpy", "numba"):
        with kernels.using(backend):
            leader = batched.blockwise(batched.own_leaders, f, lane, skip)
            rows = batched.follower_rows(f, scenes, cols, engaged, leader)
            fields = ("x", "v", "safety", "comfort", "efficiency", "ahead_x", "ahead_v", "v_limit", "v_cap")
            out[backend] = (
                leader, np.stack([getattr(rows, n) for n in fields]), rows.engaged, *kernels.pack(rows),
                batched.blockwise(lambda b: batched.safety_limits(b, env.game.safety), f),
                batched.blockwise(batched.observations, f, lane, cmd, engaged),
                batched.blockwise(batched.collision_candidates, f),
                batched.host_costs(f, leader, cmd[:, 2], cmd[:, 3], env.game),
            )
    assert out["numpy"][7].any() and not out["numpy"][7].all()  # some scenes have boxes that meet
    ahead = out["numpy"][0][:, 0]
    assert (ahead >= 0).any() and (ahead < 0).any()  # hosts with a leader and without
    assert (out["numpy"][0] >= 0).any() and (out["numpy"][0] < 0).any() and out["numpy"][2].any()  # leaders and none; engaged rows
    for name, a, b in zip(("own_leaders", "follower_rows", "follower_rows.engaged", "packed rows", "packed flags", "safety_limits", "observations", "collision_candidates", "host_costs"), *out.values()):
        assert a.dtype == b.dtype and a.tobytes() == b.tobytes(), name


def test_keep_packed_refuses_writable_arrays():
    from planners.game.followers import FollowerBatch, keep_packed

    a = np.zeros(3)
    batch = FollowerBatch(x=a, v=a, safety=a, comfort=a, efficiency=a, ahead_x=a, ahead_v=a, engaged=np.zeros(3, dtype=bool), v_limit=a, v_cap=a)
    with pytest.raises(ValueError, match="read-only"):
        keep_packed(batch, np.zeros((3, 11)), np.zeros(3, dtype=bool))


def test_fleet_trig_follows_every_change_of_phi():
    env = vector_env(5, "random", host_model="scripted", host_options={"a_y": 1.0}, random_vehicles=6)
    env.reset(seed=3)
    f = env.fleet
    for _ in range(3):
        env.step()  # the host steers: phi changes every step
        cos, sin = f.trig()
        assert cos.tobytes() == np.cos(f.phi).tobytes() and sin.tobytes() == np.sin(f.phi).tobytes()
    f.phi[1, 0] = -0.0  # the same value as 0.0, other bits: sin(-0.0) is -0.0
    assert np.signbit(f.trig()[1][1, 0])
    f.phi[2, 1] = 0.25
    assert f.trig()[0][2, 1] == np.cos(0.25)


def test_compiled_advance_equals_numpy():
    import copy

    env = vector_env(40, "random", host_model="scripted", host_options={"a_y": 2.0}, random_vehicles=(3, 12))
    env.reset(seed=5)
    env.step()
    f = env.fleet
    rng = np.random.default_rng(5)
    f.phi[::3, 1] = -0.0  # numpy's phi + 0.0 turns it into 0.0
    f.v[::4, 0] = 0.3  # below v_min: the heading rate's floor
    a_x = rng.uniform(-6.0, 3.0, (f.k, f.n))
    a_y = rng.uniform(-3.0, 3.0, f.k)
    out = {}
    for backend in ("numpy", "numba"):
        g = copy.deepcopy(f)
        with kernels.using(backend):
            batched.advance(g, a_x, a_y, slice(None))
        out[backend] = [getattr(g, n).tobytes() for n in ("x", "y", "v", "phi", "t")]
    assert out["numpy"] == out["numba"]
    assert not np.signbit(g.phi[::3, 1]).any() and (g.v == 0.0).any()


def test_compiled_broad_phase_flags_a_heading_that_is_not_finite():
    env = vector_env(6, "random", host_model="scripted", random_vehicles=5)
    env.reset(seed=1)
    f = env.fleet
    f.phi[2, 3] = np.nan
    f.phi[4, 0] = np.nan
    out = {}
    for backend in ("numpy", "numba"):
        with kernels.using(backend):
            out[backend] = batched.blockwise(batched.collision_candidates, f)
    assert out["numpy"].tolist() == out["numba"].tolist()
    assert out["numba"][2] and out["numba"][4]
