"""The followers' actions of a vector env step: which columns are learned, checking and decoding
the (K, N, A) array as the AEC env checks one agent's action, and the built-in followers'
accelerations through their action space (as the single-scene env applies them)."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

__all__ = ["learned_columns", "policy_columns", "policy_actions", "round_builtin", "decode_actions"]

_TOLERANCE = 1e-6  # stackelberg_env.envs.actions: out of bounds by more than this is an error (or clipped)


def learned_columns(learned: Any, env: Any) -> np.ndarray:
    """(N,) bool: the columns whose acceleration comes from ``step``'s actions. ``learned``: None
    (every follower built-in), "all" (every follower), or vehicle names ("V2") / agent names
    ("vehicle_2")."""
    n = len(env.possible_agents)
    out = np.zeros(n, dtype=bool)
    if learned is None:
        return out
    if isinstance(learned, str) and learned == "all":
        out[1:] = True
        return out
    names = [v.name for v in env.scenario.vehicles]
    for key in [learned] if isinstance(learned, str) else list(learned):
        if key in env.possible_agents[1:]:
            out[env.possible_agents.index(key)] = True
        elif key in names[1:]:
            out[names.index(key)] = True
        else:
            raise ValueError(f"learned: no follower {key!r}; followers are {names[1:]} / {env.possible_agents[1:]} (or 'all')")
    return out


def policy_columns(policies: Any, env: Any) -> dict:
    """{column: callable} of ``follower_policies`` ({follower name or agent name: policy}; a policy
    is a callable or has ``act``)."""
    out = {}
    for key, policy in dict(policies or {}).items():
        col = int(np.flatnonzero(learned_columns([key], env))[0])
        act = policy.act if callable(getattr(policy, "act", None)) else policy
        if not callable(act):
            raise ValueError(f"follower_policies[{key!r}] must be callable or have an act(observations) method, got {type(policy).__name__}")
        out[col] = act
    return out


def policy_actions(policies: dict, obs: Any, actions: Any, mask: np.ndarray, space: Any, n: int) -> np.ndarray:
    """``actions`` with each policy's column filled by one batched call on that column's
    observations of every scene (K, D) (a scene without that vehicle gets its row too; its action
    is not read)."""
    if obs is None:
        raise RuntimeError("call reset() before step()")
    k_n = obs.shape[0]
    discrete = isinstance(space, spaces.Discrete)
    if actions is None:
        actions = np.zeros((k_n, n), dtype=np.int64) if discrete else np.zeros((k_n, n, 1))
    out = np.array(actions, copy=True)
    for col, act in policies.items():
        a = np.asarray(act(obs[:, col]))
        want = (k_n,) if discrete else (k_n, 1)
        if a.size != k_n:
            raise ValueError(f"the policy of column {col} returned shape {a.shape} for {k_n} observations; it must return {want}")
        out[:, col] = a.reshape(want if discrete else (k_n, 1))
    return out


def round_builtin(a_x: np.ndarray, space: spaces.Space, grid: np.ndarray) -> np.ndarray:
    """The built-in followers' accelerations as the AEC env applies them after
    ``encode_follower_action``: the nearest grid point in a Discrete space, else clipped to the
    box and rounded to float32."""
    if isinstance(space, spaces.Discrete):
        return grid[np.abs(grid[None, None, :] - a_x[:, :, None]).argmin(axis=2)]
    lo, hi = float(space.low[0]), float(space.high[0])
    a = np.where(hi < np.where(lo > a_x, lo, a_x), hi, np.where(lo > a_x, lo, a_x))
    return a.astype(np.float32).astype(np.float64)


def _label(env: Any, k: int, col: int) -> str:
    return f"{env.possible_agents[col]} of scene {k}"


def decode_actions(actions: Any, builtin: np.ndarray, learned: np.ndarray, present: np.ndarray, env: Any, config: Any) -> tuple[np.ndarray, np.ndarray]:
    """(a_x (K, N), clipped (K, N)): ``builtin`` with the learned columns' actions put in, checked
    as the AEC env checks an action (shape, finite, inside the space unless ``clip_actions``)."""
    a_x, clipped = builtin.copy(), np.zeros(builtin.shape, dtype=bool)
    use = present & learned[None, :]
    if not learned.any():
        return a_x, clipped
    if actions is None:
        raise ValueError(f"step(actions): the learned followers {[env.possible_agents[i] for i in np.flatnonzero(learned)]} need actions, got None")
    space = env._follower_space
    raw = np.asarray(actions)
    k_n, n = builtin.shape
    if isinstance(space, spaces.Discrete):
        raw = raw.reshape(k_n, n) if raw.shape in ((k_n, n), (k_n, n, 1)) else raw
        if raw.shape != (k_n, n) or raw.dtype.kind not in "iu":
            raise ValueError(f"step(actions): discrete actions must be integers of shape ({k_n}, {n}) or ({k_n}, {n}, 1), got {raw.dtype} {raw.shape}")
        bad = use & ((raw < 0) | (raw >= space.n))
        if bad.any():
            k, c = np.argwhere(bad)[0]
            raise ValueError(f"action of {_label(env, k, c)} must be an integer in [0, {space.n - 1}], got {raw[k, c]}")
        a_x[use] = env._follower_grid[raw[use]]
        return a_x, clipped
    if raw.shape != (k_n, n, 1) or raw.dtype.kind not in "iuf":
        raise ValueError(f"step(actions): actions must be real numbers of shape ({k_n}, {n}, 1), got {raw.dtype} {raw.shape}")
    value = raw[..., 0].astype(np.float64)
    lo, hi = float(space.low.astype(np.float64)[0]), float(space.high.astype(np.float64)[0])
    finite = np.isfinite(value)
    if (use & ~finite).any():
        k, c = np.argwhere(use & ~finite)[0]
        raise ValueError(f"action of {_label(env, k, c)} must be finite, got {[float(value[k, c])]}")
    out = use & ((value < lo - _TOLERANCE) | (value > hi + _TOLERANCE))
    if out.any() and not config.clip_actions:
        k, c = np.argwhere(out)[0]
        raise ValueError(f"action of {_label(env, k, c)} must lie in [[{lo}], [{hi}]], got {[float(value[k, c])]} (pass clip_actions=True to clip)")
    a_x[use] = np.minimum(np.maximum(value[use], lo), hi)
    clipped[use] = out[use]
    return a_x, clipped
