"""Ray RLlib: train the followers together (multi-agent PPO) and plug a checkpoint in as a follower.

Install: ``pip install torch==2.13.0 && pip install -e ".[rllib]"`` (RLlib's own dependencies
without ``ray[rllib]``'s ``gymnasium==1.2.2`` pin; RLlib 2.61 runs this env with gymnasium 1.4).

What RLlib sees
---------------
:func:`make_rllib_env` builds RLlib's ``ParallelPettingZooEnv`` around
:class:`FollowerFeatureEnv`, itself around :func:`stackelberg_env.parallel_env`: the followers act
at once after the host's commitment (the host is the built-in planner).

* **One policy shared by every follower, its style in the observation.** Each follower's
  observation is :func:`follower_features`: the env's observation divided by a typical range and
  clipped to [-1, 1] (:func:`observation_scale`) followed by the Table II weights (safety, comfort, efficiency) of the
  follower's own style. Why one conditioned policy rather than one per style: every follower's
  experience trains the same driving skill (keeping a gap, reading the host's announcement),
  which triples the data per network on a 2-CPU budget, and the weights (not a one-hot of the
  three presets) also describe styles registered by users.
* **Reward**: the follower's own AEC reward (the negative of its eq. (20) cost with its style's
  weights) times ``reward_scale``; a follower that collides also gets ``collision_penalty``
  (a training choice, not part of the env's reward: without it, ending the episode early by a
  crash stops the stream of negative rewards and looks attractive to the learner).
* **Actions**: the env's Box(1,) a_x in m/s^2. RLlib's policy acts in [-1, 1] and un-squashes
  linearly onto [follower_accel_min, follower_accel_max] (its ``normalize_actions`` default);
  :class:`RLlibFollowerPolicy` does the same.

RLlib's ``ParallelPettingZooEnv`` takes its agents and spaces from one reset. With scenes of
varying size that reset may draw a small scene, so :func:`make_rllib_env` uses a subclass that
takes them from ``possible_agents`` (those of the largest scene).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from styles import resolve_style

from stackelberg_env.envs.parallel import ParallelFollowerEnv, parallel_env
from stackelberg_env.observations.default import OBS_HIGH, OBS_LOW, OBS_SIZE, Obs

__all__ = [
    "POLICY_ID",
    "STYLE_FEATURES",
    "follower_features",
    "FollowerFeatureEnv",
    "make_rllib_env",
    "register",
    "ENV_NAME",
    "RLlibFollowerPolicy",
    "load_rllib_policy",
    "write_policy_meta",
    "ppo_config",
    "minibatch_size",
]

POLICY_ID = "follower"
ENV_NAME = "stackelberg_followers"
STYLE_FEATURES = ("safety", "comfort", "efficiency")
META_FILE = "stackelberg_policy.json"


def style_weights(style: Any) -> np.ndarray:
    """(safety, comfort, efficiency) Table II weights of a style name or DrivingStyle."""
    w = resolve_style(style).weights
    return np.array([w.safety, w.comfort, w.efficiency], dtype=np.float32)


def follower_features(obs: np.ndarray, style: Any, obs_scale: np.ndarray) -> np.ndarray:
    """The shared policy's input: ``obs / obs_scale`` then the style's three Table II weights.

    obs : one observation (d,) or a batch (n, d) of the env's layout
    style : the follower's own style (name or DrivingStyle)
    obs_scale : (d,) positive bounds, max(|low|, |high|) of the observation space
    Returns float32 of shape (d + 3,) or (n, d + 3).
    """
    x = np.asarray(obs, dtype=np.float32)
    scale = np.asarray(obs_scale, dtype=np.float32)
    if x.shape[-1] != scale.shape[0]:
        raise ValueError(f"observation must have {scale.shape[0]} entries (the policy's layout), got shape {x.shape}")
    w = style_weights(style)
    scaled = np.clip(x / scale, -1.0, 1.0)
    if x.ndim == 1:
        return np.concatenate([scaled, w])
    return np.concatenate([scaled, np.broadcast_to(w, (x.shape[0], 3))], axis=1).astype(np.float32)


def default_layout_scale() -> np.ndarray:
    """Typical ranges of the default 38-float layout (:mod:`stackelberg_env.observations.default`):
    speed 30 m/s, lateral offset 2 m, relative dX 50 m, dY 7 m, dv 10 m/s, the host's
    accelerations 4 m/s^2; lane numbers 5; flags 1. Values beyond them are clipped to +-1: a car
    more than 50 m away matters as little as one at 50 m, and the near range keeps its resolution
    (with the bounds, 200 m, a 5 m gap would be 0.025)."""
    scale = np.maximum(np.abs(OBS_LOW), np.abs(OBS_HIGH)).astype(np.float32)
    scale[Obs.SPEED], scale[Obs.LATERAL_OFFSET] = 30.0, 2.0
    for first in [Obs.NEIGHBOURS + 4 * k for k in range(6)] + [Obs.HOST_DX - 1]:
        scale[first + 1 : first + 4] = (50.0, 7.0, 10.0)
    scale[Obs.HOST_A_X], scale[Obs.HOST_A_Y] = 4.0, 4.0
    return scale


def observation_scale(space: spaces.Box) -> np.ndarray:
    """The divisor of :func:`follower_features`: :func:`default_layout_scale` for the default layout,
    else max(|low|, |high|) per entry (1 where both bounds are 0)."""
    if space.shape == (OBS_SIZE,) and np.array_equal(space.low, OBS_LOW) and np.array_equal(space.high, OBS_HIGH):
        return default_layout_scale()
    scale = np.maximum(np.abs(space.low), np.abs(space.high)).astype(np.float32)
    return np.where(scale > 0, scale, 1.0).astype(np.float32)


class FollowerFeatureEnv(ParallelEnv):
    """The Parallel follower env with :func:`follower_features` observations and the training reward.

    env : a :class:`ParallelFollowerEnv`
    reward_scale : factor on the env's reward (eq. (20) costs reach thousands per step near a crash)
    collision_penalty : added (before scaling) to the reward of a follower whose episode ends in a
        collision; <= 0
    """

    metadata = ParallelFollowerEnv.metadata

    def __init__(self, env: ParallelFollowerEnv, reward_scale: float = 0.01, collision_penalty: float = -2000.0) -> None:
        if not (np.isfinite(reward_scale) and reward_scale > 0):
            raise ValueError(f"reward_scale must be a finite number > 0, got {reward_scale!r}")
        if not (np.isfinite(collision_penalty) and collision_penalty <= 0):
            raise ValueError(f"collision_penalty must be a finite number <= 0, got {collision_penalty!r}")
        self.env = env
        self.reward_scale = float(reward_scale)
        self.collision_penalty = float(collision_penalty)
        self.possible_agents = list(env.possible_agents)
        self.agents: list[str] = []
        base = env.observation_space(self.possible_agents[0])
        self.obs_scale = observation_scale(base)
        d = base.shape[0] + len(STYLE_FEATURES)
        self._obs_space = spaces.Box(-1.0, 1.0, shape=(d,), dtype=np.float32)
        self.render_mode = env.render_mode

    def observation_space(self, agent: str) -> spaces.Space:
        return self._obs_space

    def action_space(self, agent: str) -> spaces.Space:
        return self.env.action_space(agent)

    def _features(self, obs: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        return {a: follower_features(o, self.env.style_of(a), self.obs_scale) for a, o in obs.items()}

    def reset(self, seed: int | None = None, options: dict | None = None):
        obs, infos = self.env.reset(seed=seed, options=options)
        self.agents = list(self.env.agents)
        return self._features(obs), infos

    def step(self, actions):
        obs, rew, term, trunc, infos = self.env.step(actions)
        self.agents = list(self.env.agents)
        out = {}
        for a, r in rew.items():
            crash = self.collision_penalty if infos[a].get("collision") else 0.0
            out[a] = (r + crash) * self.reward_scale
        # RLlib's connectors copy infos into episodes; keep them small (the host's decision is in obs)
        slim = {a: {"collision": bool(i.get("collision", False)), "t": i.get("t")} for a, i in infos.items()}
        return self._features(obs), out, term, trunc, slim

    def render(self):
        return self.env.render()

    def close(self) -> None:
        self.env.close()


def make_rllib_env(config: Mapping[str, Any] | None = None) -> Any:
    """RLlib's ``ParallelPettingZooEnv`` of :class:`FollowerFeatureEnv` (agents and spaces from
    ``possible_agents``). ``config``: ``reward_scale``, ``collision_penalty`` and any keyword of
    :func:`stackelberg_env.parallel_env` (default scene: random, 2-4 lanes, 3-10 vehicles)."""
    from gymnasium.spaces import Dict
    from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv

    class AllAgentsParallelPettingZooEnv(ParallelPettingZooEnv):
        def __init__(self, env: Any) -> None:
            super().__init__(env)
            self.possible_agents = list(env.possible_agents)
            self.agents = list(env.agents)
            self._agent_ids = set(self.possible_agents)
            self.observation_space = Dict({a: env.observation_space(a) for a in self.possible_agents})
            self.action_space = Dict({a: env.action_space(a) for a in self.possible_agents})

        def reset(self, *, seed=None, options=None):
            out = super().reset(seed=seed, options=options)
            self.agents = list(self.par_env.agents)
            return out

        def step(self, action_dict):
            out = super().step(action_dict)
            self.agents = list(self.par_env.agents)
            return out

    cfg = dict(config or {})
    reward_scale = cfg.pop("reward_scale", 0.01)
    collision_penalty = cfg.pop("collision_penalty", -2000.0)
    cfg.setdefault("scenario", "random")
    if cfg["scenario"] == "random":
        cfg.setdefault("random_lanes", (2, 4))
        cfg.setdefault("random_vehicles", (3, 10))
    for key in ("random_lanes", "random_vehicles"):  # RLlib may hand configs over as lists
        if isinstance(cfg.get(key), list):
            cfg[key] = tuple(cfg[key])
    env = FollowerFeatureEnv(parallel_env(**cfg), reward_scale=reward_scale, collision_penalty=collision_penalty)
    return AllAgentsParallelPettingZooEnv(env)


def register(name: str = ENV_NAME) -> str:
    """Register :func:`make_rllib_env` with Ray Tune under ``name`` and return the name."""
    from ray.tune.registry import register_env

    register_env(name, make_rllib_env)
    return name


def write_policy_meta(checkpoint_dir: str | Path, obs_scale: np.ndarray, action_low: float, action_high: float, extra: Mapping[str, Any] | None = None) -> Path:
    """Write what :class:`RLlibFollowerPolicy` needs next to an RLlib checkpoint (``stackelberg_policy.json``)."""
    from stackelberg_env.strict_json import write_json

    path = Path(checkpoint_dir) / META_FILE
    meta = {
        "policy_id": POLICY_ID,
        "features": "observation / obs_scale, then the style's Table II weights (safety, comfort, efficiency)",
        "obs_scale": [float(v) for v in obs_scale],
        "action_low": float(action_low),
        "action_high": float(action_high),
        **dict(extra or {}),
    }
    return write_json(path, meta, producer="stackelberg_env.integrations.rllib.write_policy_meta")


def read_policy_meta(root: Path) -> dict:
    """The checked contents of ``root``'s :data:`META_FILE`; every problem is a ValueError naming the file."""
    meta_path = root / META_FILE
    if not meta_path.is_file():
        raise ValueError(f"{root} is not a follower checkpoint of examples/train_followers_rllib.py: {META_FILE} is missing")
    try:
        meta = json.loads(meta_path.read_text(encoding="utf-8"))
    except (ValueError, OSError) as exc:  # UnicodeDecodeError and JSONDecodeError are ValueErrors
        raise ValueError(f"{meta_path}: not a readable JSON file ({type(exc).__name__}: {exc})") from None
    if not isinstance(meta, dict):
        raise ValueError(f"{meta_path}: must hold a JSON object, got {type(meta).__name__}")
    missing = [k for k in ("policy_id", "obs_scale", "action_low", "action_high") if k not in meta]
    if missing:
        raise ValueError(f"{meta_path}: missing {missing}; write it with write_policy_meta")
    if not isinstance(meta["policy_id"], str) or not meta["policy_id"] or "/" in meta["policy_id"] or meta["policy_id"] in (".", ".."):
        raise ValueError(f"{meta_path}: policy_id must be a non-empty name (no '/'), got {meta['policy_id']!r}")
    try:
        scale = np.asarray(meta["obs_scale"], dtype=np.float32)
        low, high = float(meta["action_low"]), float(meta["action_high"])
    except (TypeError, ValueError):
        raise ValueError(f"{meta_path}: obs_scale must be a list of numbers and action_low, action_high numbers") from None
    if scale.ndim != 1 or not np.all(np.isfinite(scale)) or not np.all(scale > 0) or not (np.isfinite(low) and np.isfinite(high) and low < high):
        raise ValueError(f"{meta_path}: obs_scale must be finite numbers > 0 and action_low < action_high, finite")
    return {**meta, "obs_scale": scale, "action_low": low, "action_high": high}


class RLlibFollowerPolicy:
    """A trained RLlib follower checkpoint as a plain callable ``observation -> action``.

    checkpoint_dir : the directory written by ``algo.save_to_path`` (with ``stackelberg_policy.json``
        from :func:`write_policy_meta`)
    style : the style of the vehicle it drives (its weights enter the policy's input); default "normal"
    Calls take the env's observation (d,) or a batch (n, d) and return float32 actions (1,) or (n, 1)
    in m/s^2: the deterministic (mean) action, un-squashed as RLlib does.

    Security: RLlib unpickles the checkpoint (``class_and_ctor_args.pkl`` and the module state),
    which can run arbitrary code; load only checkpoints you trust as you would a program.
    """

    def __init__(self, checkpoint_dir: str | Path, style: Any = "normal") -> None:
        root = Path(checkpoint_dir)
        meta = read_policy_meta(root)
        try:
            import torch
            from ray.rllib.core.rl_module.rl_module import RLModule
        except ImportError as exc:  # pragma: no cover - depends on the rllib extra
            raise ValueError(f"loading {root} needs the rllib extra: pip install torch==2.13.0 && pip install '.[rllib]' ({exc})") from None
        module_dir = root / "learner_group" / "learner" / "rl_module" / meta["policy_id"]
        if not module_dir.is_dir():
            raise ValueError(f"{root} has no RLModule {meta['policy_id']!r} (expected {module_dir})")
        self._torch = torch
        try:
            self.module = RLModule.from_checkpoint(str(module_dir))
        except Exception as exc:  # a damaged checkpoint fails in many ways inside RLlib
            raise ValueError(f"{module_dir} cannot be loaded as an RLlib module: {type(exc).__name__}: {str(exc).strip().splitlines()[0] if str(exc).strip() else ''}") from None
        self.module.eval()
        self.style = resolve_style(style)
        self.path = root
        self.obs_scale = meta["obs_scale"]
        self.low, self.high = meta["action_low"], meta["action_high"]

    def with_style(self, style: Any) -> "RLlibFollowerPolicy":
        """The same network driving a vehicle of another style (no reload)."""
        other = object.__new__(RLlibFollowerPolicy)
        other.__dict__.update(self.__dict__)
        other.style = resolve_style(style)
        return other

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        x = np.asarray(obs, dtype=np.float32)
        single = x.ndim == 1
        feats = follower_features(x.reshape(1, -1) if single else x, self.style, self.obs_scale)
        with self._torch.no_grad():
            out = self.module.forward_inference({"obs": self._torch.from_numpy(np.ascontiguousarray(feats))})
        dist = out["action_dist_inputs"].numpy()
        mean = np.clip(dist[:, :1], -1.0, 1.0).astype(np.float64)  # [mean, log_std] of the Gaussian
        action = (self.low + 0.5 * (mean + 1.0) * (self.high - self.low)).astype(np.float32)
        return action[0] if single else action


def load_rllib_policy(spec: str) -> RLlibFollowerPolicy:
    """``DIR`` or ``DIR@STYLE`` (the part after ``rllib:``): the checkpoint and the style it drives as.

    Security: loading unpickles the checkpoint (see :class:`RLlibFollowerPolicy`)."""
    path, _, style = spec.partition("@")
    if not path:
        raise ValueError(f"rllib follower must be 'rllib:CHECKPOINT_DIR' or 'rllib:CHECKPOINT_DIR@STYLE', got {spec!r}")
    try:
        resolved = resolve_style(style or "normal")
    except (KeyError, ValueError) as exc:
        raise ValueError(f"rllib follower {spec!r}: unknown style {style!r} ({exc})") from None
    return RLlibFollowerPolicy(path, resolved)


def minibatch_size(train_batch: int, minibatch: int | None = None) -> int:
    """PPO's SGD minibatch for a ``train_batch`` of agent steps: ``minibatch`` if given, else
    min(256, train_batch // 4) (at least 1: four minibatches per epoch, 256 from a batch of 1024 on).
    A train_batch < 1, or a minibatch outside [1, train_batch], is a ValueError naming it."""
    if isinstance(train_batch, bool) or not isinstance(train_batch, int) or train_batch < 1:
        raise ValueError(f"train_batch must be an integer >= 1 (agent steps per PPO iteration), got {train_batch!r}")
    if minibatch is None:
        return max(1, min(256, train_batch // 4))
    if isinstance(minibatch, bool) or not isinstance(minibatch, int) or not 1 <= minibatch <= train_batch:
        raise ValueError(f"minibatch must be an integer in [1, train_batch = {train_batch}], got {minibatch!r}")
    return minibatch


def ppo_config(
    env_config: Mapping[str, Any] | None = None,
    seed: int = 0,
    train_batch: int = 4000,
    minibatch: int | None = None,
    epochs: int = 6,
    lr: float = 3e-4,
    gamma: float = 0.98,
    hidden: tuple[int, ...] = (64, 64),
    env_runners: int = 0,
) -> Any:
    """RLlib's new-API-stack multi-agent PPO config: every follower maps to the one policy
    :data:`POLICY_ID` (parameter sharing). ``train_batch`` counts agent steps per iteration;
    ``env_runners=0`` samples in the driver process (the cheapest on 2 CPUs); ``minibatch``: see
    :func:`minibatch_size` (default derived from ``train_batch``)."""
    minibatch = minibatch_size(train_batch, minibatch)
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig
    from ray.rllib.core.rl_module.multi_rl_module import MultiRLModuleSpec
    from ray.rllib.core.rl_module.rl_module import RLModuleSpec

    name = register()
    return (
        PPOConfig()
        .environment(name, env_config=dict(env_config or {}))
        .framework("torch")
        .env_runners(num_env_runners=env_runners, num_envs_per_env_runner=1, num_cpus_per_env_runner=1)
        .learners(num_learners=0)
        .multi_agent(policies={POLICY_ID}, policy_mapping_fn=lambda agent_id, episode, **kwargs: POLICY_ID)
        .rl_module(
            rl_module_spec=MultiRLModuleSpec(
                rl_module_specs={POLICY_ID: RLModuleSpec(model_config=DefaultModelConfig(fcnet_hiddens=list(hidden), vf_share_layers=False))}
            )
        )
        .training(train_batch_size_per_learner=train_batch, minibatch_size=minibatch, num_epochs=epochs, lr=lr, gamma=gamma, lambda_=0.95)
        .debugging(seed=seed)
    )
