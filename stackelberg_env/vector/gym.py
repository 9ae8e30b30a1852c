"""The single-follower view of a vector env as a Gymnasium ``VectorEnv`` (the batched
:class:`~stackelberg_env.envs.gym_follower.FollowerEnv`), and an adapter to Stable-Baselines3's
``VecEnv``.

:class:`FollowerVectorEnv` (``gymnasium.vector.VectorEnv``, autoreset mode SAME_STEP): sub-env k
is scene k of a :class:`~stackelberg_env.vector.env.VectorStackelbergEnv` seen by one follower
(``follower="V2"``), the others built-in and the host played by its model; observations (K, D),
actions (K, 1) (or (K,) ints with ``follower_actions="discrete"``), rewards, terminated, truncated
(K,), as ``FollowerEnv`` gives them one at a time (its reward is the follower's AEC reward of the
cycle, times ``reward_scale``). Sub-env k's episode ends when the follower's does; when it crashed
while its scene could go on, the scene restarts at once. An ended sub-env's last observation is
``infos["final_obs"][k]`` where ``infos["_final_obs"][k]`` (gymnasium 1.x's SAME_STEP keys).
CleanRL-style PPO loops step it directly; :class:`SB3VecEnv` makes it a Stable-Baselines3
``VecEnv`` (``PPO("MlpPolicy", SB3VecEnv(FollowerVectorEnv(...)))``, examples/vector_ppo.py).
"""

from __future__ import annotations

from typing import Any, Mapping

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from stackelberg_env.envs.config import check_flag, check_number
from stackelberg_env.envs.gym_follower import smallest_scene
from stackelberg_env.vector.env import vector_env

__all__ = ["FollowerVectorEnv", "SB3VecEnv"]


class FollowerVectorEnv(gym.vector.VectorEnv):
    """K scenes seen by follower ``follower`` (module docstring). The keywords are
    ``FollowerEnv``'s (``reward_style``, ``styles``, ``normalize_actions``, ``reward_scale``) and
    :func:`~stackelberg_env.vector.env.vector_env`'s (scenario, host_model, random_vehicles, ...)."""

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(
        self, num_envs: int, scenario: Any = "case1", follower: str = "V2", reward_style: "str | None" = None,
        styles: "Mapping[str, str] | None" = None, normalize_actions: bool = False, reward_scale: float = 1.0, **env_kwargs: Any,
    ) -> None:
        self.reward_scale = check_number("reward_scale", reward_scale, "a finite number > 0", lambda x: x > 0)
        self.normalize_actions = check_flag("normalize_actions", normalize_actions)
        styles = dict(styles or {})
        if reward_style is not None:
            styles[follower] = reward_style
        self.venv = v = vector_env(num_envs, scenario, learned=[follower], styles=styles or None, **env_kwargs)
        names = [s.name for s in v.template.scenario.vehicles]
        always = names[1 : smallest_scene(v.template)]
        if follower not in always:
            raise ValueError(f"follower must be a follower of every scene, one of {always}, got {follower!r}")
        self.follower, self.column = follower, names.index(follower)
        self.num_envs = v.num_envs
        self.single_observation_space = v.observation_space
        raw_space = v.action_space
        if self.normalize_actions and not isinstance(raw_space, gym.spaces.Box):
            raise ValueError("normalize_actions needs continuous follower actions")
        self.single_action_space = gym.spaces.Box(-1.0, 1.0, shape=raw_space.shape, dtype=np.float32) if self.normalize_actions else raw_space
        self._raw_space = raw_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._obs: "np.ndarray | None" = None

    def reset(self, *, seed: "int | None" = None, options: "dict | None" = None) -> tuple[np.ndarray, dict]:
        """Every sub-env's first observation (sub-env k: scene seed ``seed + k``)."""
        self._obs, info = self.venv.reset(seed=seed)
        return self._obs[:, self.column].copy(), {}

    def _full_actions(self, actions: Any) -> np.ndarray:
        v, k_n = self.venv, self.num_envs
        a = np.asarray(actions)
        if isinstance(self._raw_space, gym.spaces.Discrete):
            full = np.zeros((k_n, v.n_agents), dtype=np.int64)
            full[:, self.column] = a.reshape(k_n) if a.size == k_n and a.dtype.kind in "iu" else a
            return full
        if a.shape not in ((k_n, 1), (k_n,)):
            raise ValueError(f"actions must have shape ({k_n}, 1), got {a.shape}")
        a = a.reshape(k_n).astype(np.float64)
        if self.normalize_actions:
            bad = ~np.isfinite(a) | (np.abs(a) > 1.0 + 1e-6)
            if bad.any() and not (v.config.clip_actions and np.isfinite(a).all()):
                k = int(np.flatnonzero(bad)[0])
                raise ValueError(f"action of {self.follower} in sub-env {k} with normalize_actions=True must lie in [-1, 1], got {a[k]}")
            lo, hi = float(self._raw_space.low[0]), float(self._raw_space.high[0])
            a = (lo + 0.5 * (np.clip(a, -1.0, 1.0) + 1.0) * (hi - lo)).astype(np.float32)
        full = np.zeros((k_n, v.n_agents, 1))
        full[:, self.column, 0] = a
        return full

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        if self._obs is None:
            raise RuntimeError("call reset() before step()")
        v, c = self.venv, self.column
        obs, reward, terminated, truncated, info = v.step(self._full_actions(actions))
        term, trunc = terminated[:, c].copy(), truncated[:, c].copy()
        done = term | trunc
        final = np.zeros((self.num_envs,) + self.single_observation_space.shape, dtype=np.float32)
        ended = list(info.get("final_scenes", []))
        for j, k in enumerate(ended):
            final[k] = info["final_observation"][j, c]
        alone = np.flatnonzero(done & ~info["episode_over"])  # the follower's episode ended, its scene's did not
        final[alone] = obs[alone, c]
        if alone.size:
            v.restart(alone, obs)
        self._obs = obs
        infos = {"final_obs": final, "_final_obs": done, "collision": info["collision"][:, c], "a_x": info["a_x"][:, c]}
        return obs[:, c].copy(), reward[:, c] * self.reward_scale, term, trunc, infos


class SB3VecEnv:
    """A :class:`FollowerVectorEnv` as a Stable-Baselines3 ``VecEnv`` (built on first use, so that
    this module does not import SB3): ``terminal_observation`` and ``TimeLimit.truncated`` in the
    infos, as SB3's own vector envs give them."""

    def __new__(cls, env: FollowerVectorEnv):
        from stable_baselines3.common.vec_env import VecEnv

        class _Adapter(VecEnv):
            def __init__(self, inner: FollowerVectorEnv) -> None:
                self.inner = inner
                super().__init__(inner.num_envs, inner.single_observation_space, inner.single_action_space)

            def reset(self):
                seed = self._seeds[0]
                obs, _ = self.inner.reset(seed=seed)
                self._reset_seeds()
                return obs

            def step_async(self, actions) -> None:
                self._actions = actions

            def step_wait(self):
                obs, reward, term, trunc, info = self.inner.step(self._actions)
                dones = term | trunc
                infos = [{} for _ in range(self.num_envs)]
                for k in np.flatnonzero(dones).tolist():
                    infos[k] = {"terminal_observation": info["final_obs"][k], "TimeLimit.truncated": bool(trunc[k] and not term[k])}
                return obs, reward.astype(np.float32), dones, infos

            def close(self) -> None:
                pass

            def get_attr(self, attr_name, indices=None):
                return [getattr(self.inner, attr_name)] * len(self._get_indices(indices))

            def set_attr(self, attr_name, value, indices=None) -> None:
                setattr(self.inner, attr_name, value)

            def env_method(self, method_name, *args, indices=None, **kwargs):
                raise AttributeError(f"SB3VecEnv: sub-envs of a vector env have no method {method_name!r}")

            def env_is_wrapped(self, wrapper_class, indices=None):
                return [False] * len(self._get_indices(indices))

        return _Adapter(env)
