"""One cycle of K scenes at once: the followers' accelerations, lane changes, physics, outcomes.

The order is the AEC env's (:mod:`stackelberg_env.envs.aec`, one cycle): every follower acts on
the world the host committed its command on (the built-in ones with the eq. (22) best response of
all scenes in one call, capped by the safety rule; learned ones with the action given), lane
commands start or cancel changes, every vehicle advances (eq. 35), then collisions, the host
leaving the road, rewards (eq. 11 / 20, the crash cost) and terminations. Scenes with a lane
change under way, with an announcement (engagement, eq. 12) or with a crash run those parts
through the single-scene functions on :meth:`Fleet.world` (see :mod:`.batched` for the rest).
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np

from planners.game.followers import FollowerBatch, best_responses_after_scenes, follower_cost_now_rows

from stackelberg_env.agents.safety import safe_accel_limit
from stackelberg_env.envs.lanes import cycle_lane_changes
from stackelberg_env.sim.perception import engaged_followers
from stackelberg_env.sim.rewards import NONFINITE_REWARD, collision_costs, host_step_cost
from stackelberg_env.sim.follower_setup import follower_batch
from stackelberg_env.sim.world import advance as advance_world, collisions, off_road
import stackelberg_env.vector.batched as batched
from stackelberg_env.vector.fleet import Fleet

__all__ = ["engaged_columns", "follower_setup", "builtin_accelerations", "lane_changes", "physics", "outcomes"]


def _batch_concat(parts: "list[FollowerBatch]") -> FollowerBatch:
    names = ("x", "v", "safety", "comfort", "efficiency", "ahead_x", "ahead_v", "engaged", "v_limit", "v_cap")
    return FollowerBatch(**{n: np.concatenate([np.asarray(getattr(b, n), dtype=bool if n == "engaged" else float) for b in parts]) for n in names})


def engaged_columns(f: Fleet, worlds: dict, commands: list, cmd: np.ndarray, game: Any) -> np.ndarray:
    """(K, N) bool: the followers the host's announcement engages (eq. 12), per scene with one
    (``engaged_followers`` on its World); False elsewhere. cmd : (K, 4) [left, right, a_x, a_y]."""
    out = np.zeros((f.k, f.n), dtype=bool)
    for k in (cmd[:, 0] + cmd[:, 1]).nonzero()[0].tolist():
        cols = f.rows(k)
        for i in engaged_followers(world_of(f, worlds, k), commands[k].intention, game):
            out[k, cols[i]] = True
    return out


def world_of(f: Fleet, worlds: dict, k: int):
    """Scene k's World, made once per phase of a cycle (``worlds`` is the phase's memo)."""
    w = worlds.get(k)
    if w is None:
        w = worlds[k] = f.world(k)
    return w


def follower_setup(f: Fleet, worlds: dict, lane: np.ndarray, engaged: np.ndarray, changing: np.ndarray, commands: list, game: Any) -> tuple[FollowerBatch, np.ndarray, np.ndarray, np.ndarray]:
    """The FollowerBatch of every present follower of every scene (``follower_batch``), with its
    (scene, column) per row: batched for the scenes without a lane change under way, from the
    single-scene set-up on the World for the others. Also returns the (K, N) own leaders it used
    (:func:`batched.own_leaders` with the host skipped where ``engaged``); their column 0, the
    host's own leader, does not depend on ``engaged`` (a vehicle never skips itself)."""
    follower = f.present.copy()
    follower[:, 0] = False
    follower[changing] = False
    leader = batched.blockwise(batched.own_leaders, f, lane, engaged)
    scenes, cols = np.nonzero(follower)
    parts, s_all, c_all = [batched.follower_rows(f, scenes, cols, engaged, leader)], [scenes], [cols]
    for k in changing.nonzero()[0].tolist():
        w = world_of(f, worlds, k)
        if w.n > 1:
            parts.append(follower_batch(w, np.arange(1, w.n), commands[k].intention, game))
            s_all.append(np.full(w.n - 1, k))
            c_all.append(f.rows(k)[1:])
    order_s, order_c = np.concatenate(s_all), np.concatenate(c_all)
    return (_batch_concat(parts) if len(parts) > 1 else parts[0]), order_s, order_c, leader


def builtin_accelerations(f: Fleet, worlds: dict, batch: FollowerBatch, scenes: np.ndarray, cols: np.ndarray, host_a_x: np.ndarray, changing: np.ndarray, game: Any, t: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """(K, N) the built-in style followers' accelerations (``StyleFollowerPolicy.act``): eq. (22)
    of every row in one call, capped by the safety rule; 0 for a non-reactive vehicle."""
    hosts = np.stack((f.x[:, 0], f.v[:, 0], host_a_x, f.speed_limit), axis=1)
    out = np.zeros((f.k, f.n))
    if scenes.size == 0:
        return out
    best = best_responses_after_scenes(batch, hosts, scenes, t, grid, game)
    limit = batched.blockwise(lambda b: batched.safety_limits(b, game.safety), f)[scenes, cols]
    for r in changing[scenes].nonzero()[0].tolist():
        k = int(scenes[r])
        limit[r] = safe_accel_limit(world_of(f, worlds, k), int(np.searchsorted(f.rows(k), cols[r])), game.safety)
    a = batched.capped(best, limit, game.follower_accel_min)
    out[scenes, cols] = np.where(f.reactive[scenes, cols], a, 0.0)
    return out


def lane_changes(f: Fleet, worlds: dict, views: list, commands: list) -> None:
    """``follower_lane_changes``: every scene's built-in lane commands (:func:`cycle_lane_changes`
    on its World, before physics); a scene whose world changes is stored back."""
    for k, view in enumerate(views):
        w = world_of(f, worlds, k)
        view._index = {view.possible_agents[c]: r for r, c in enumerate(f.rows(k).tolist())}
        view.committed = commands[k]
        out = cycle_lane_changes(view, w, {})
        if out is not w:
            f.store(k, out)
            worlds[k] = out


class SceneView(SimpleNamespace):
    """The parts of a one-host AEC env that :func:`cycle_lane_changes` reads, for one scene: its
    configuration, scenario, agents, follower models, game, the host's committed command
    (``committed``) and the live agents' rows (``_index``)."""

    def follower_view(self, i: int, world: Any = None) -> tuple:
        """(view, row, the host's command, the host's row) of follower row ``i``: with one host the
        world itself, as :meth:`~stackelberg_env.envs.hosts.HostsMixin.follower_view` gives it."""
        return world, i, self.committed, 0


def scene_view(env_config: Any, scenario: Any, possible_agents: list, follower_models: dict, game: Any) -> SceneView:
    """A :class:`SceneView` of one scene."""
    return SceneView(config=env_config, scenario=scenario, possible_agents=possible_agents, follower_models=follower_models, game=game, committed=None, _index={})


def physics(f: Fleet, worlds: dict, a_x: np.ndarray, host_a_y: np.ndarray) -> None:
    """Eq. (35) for every scene: batched where no lane change is under way, ``advance`` on the World elsewhere."""
    changing = f.changing()
    plain = (~changing).nonzero()[0]
    if plain.size == f.k:
        batched.advance(f, a_x, host_a_y, slice(None))
    elif plain.size:
        batched.advance(f, a_x, host_a_y, plain)
    for k in changing.nonzero()[0].tolist():
        w = world_of(f, worlds, k)
        f.store(k, advance_world(w, a_x[k, f.rows(k)], float(host_a_y[k]), float(f.dt[k])))


def outcomes(f: Fleet) -> tuple[np.ndarray, np.ndarray]:
    """(crashed (K, N) bool, host off the road (K,)) after the step: the exact ``collisions`` /
    ``off_road`` on the World of the scenes the broad phases cannot clear."""
    crashed = np.zeros((f.k, f.n), dtype=bool)
    host_off = np.zeros(f.k, dtype=bool)
    check = batched.blockwise(batched.collision_candidates, f)
    outside = ~batched.host_inside_road(f)
    for k in (check | outside).nonzero()[0].tolist():
        w, cols = f.world(k), f.rows(k)
        if check[k]:
            for pair in collisions(w):
                crashed[k, cols[list(pair)]] = True
        if outside[k]:
            host_off[k] = off_road(w, 0)
    return crashed, host_off


def rewards(f: Fleet, worlds: dict, commands: list, cmd: np.ndarray, a_x: np.ndarray, engaged: np.ndarray, game: Any, lane: "np.ndarray | None" = None) -> np.ndarray:
    """(K, N) every vehicle's reward of the step (``cycle_rewards``): -eq. (11) for the host
    (batched where it announces no single side and no lane change is under way, else
    ``host_step_cost`` on the World), -eq. (20) for every follower of every scene in one call;
    NONFINITE_REWARD for a cost that is not finite; 0 in absent columns. cmd : (K, 4) the
    committed [left, right, a_x, a_y]; lane : :func:`batched.lanes` of ``f`` if the caller has it."""
    changing = f.changing()
    lane = batched.lanes(f) if lane is None else lane
    batch, scenes, cols, leader = follower_setup(f, worlds, lane, engaged, changing, commands, game)
    cost = np.zeros((f.k, f.n))
    if scenes.size:
        cost[scenes, cols] = follower_cost_now_rows(batch, f.x[scenes, 0], f.v[scenes, 0], a_x[scenes, cols], game)
    signal = cmd[:, 0] != cmd[:, 1]
    cost[:, 0] = batched.host_costs(f, leader, cmd[:, 2], cmd[:, 3], game)
    for k in (signal | changing).nonzero()[0].tolist():
        c = commands[k]
        cost[k, 0] = host_step_cost(world_of(f, worlds, k), c.signal, c.a_x, c.a_y, game)
    out = np.where(np.isfinite(cost), -cost, NONFINITE_REWARD)
    out[~f.present] = 0.0
    return out


def crash_costs(f: Fleet, worlds: dict, k: int, ended: set, remaining: int, setting: Any, game: Any, a_y_max: float) -> np.ndarray:
    """Scene k's (N,) crash cost (``raw_env._collision_costs``) for the ended columns."""
    out = np.zeros(f.n)
    cols = f.rows(k)
    if setting == "bound":
        rows = {int(np.searchsorted(cols, c)) for c in ended}
        out[cols] = collision_costs(world_of(f, worlds, k), rows, remaining, game, a_y_max)
    else:
        for c in ended:
            out[c] = float(setting)
    return out
