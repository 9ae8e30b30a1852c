"""A single-agent Gymnasium view of one follower, for any Gymnasium RL library.

The host is played by the Stackelberg wrapper; the other followers by their
built-in style policies (or given policies). One ``step`` is one cycle of the
AEC environment: the chosen follower acts (having seen the host's committed
decision), then the others, then physics. The reward is the chosen follower's
AEC reward: the negative of its eq. (20) cost with the weights of
``reward_style`` (which also becomes the vehicle's style in the scenario, so
the host models it as that style unless told otherwise).

Scene variety: ``FollowerEnv("random", "V1", random_lanes=(2, 4), random_vehicles=(3, 10))``
draws a new scene (size, positions, speeds, the other vehicles' styles) at every reset, seeded as
:class:`~stackelberg_env.envs.aec.raw_env` is (``reset(seed=s)`` gives scene ``s``; a reset without a
seed continues the generator). The chosen follower must exist in *every* scene: with
``random_vehicles=(lo, hi)`` it is one of V1 .. V{lo-1} (V1 always exists), else a ValueError.
With ``reward_style`` the chosen follower has that style in every scene; without it, the style the
scene drew (the reward's weights then change from episode to episode, and the observation does not
say which: pass ``reward_style`` to train one policy per style).
"""

from __future__ import annotations

from typing import Any, Mapping

import gymnasium as gym
import numpy as np

from planners.mpc import MPCConfig
from planners.params import GameConfig

from stackelberg_env.envs.actions import box_bounds, check_action
from stackelberg_env.envs.aec import raw_env
from stackelberg_env.envs.config import check_flag, check_number
from stackelberg_env.envs.driving import FollowerDriver, resolve_followers
from stackelberg_env.envs.host_spec import HostSpec
from stackelberg_env.envs.host_wrapper import StackelbergWrapper

__all__ = ["FollowerEnv"]


def smallest_scene(env: raw_env) -> int:
    """Number of vehicles (host included) of the smallest scene ``env`` can draw."""
    if not env._random:
        return len(env.scenario.vehicles)
    vehicles = env._random_shape[1]
    return vehicles if isinstance(vehicles, int) else int(min(vehicles))


class FollowerEnv(gym.Env):
    """Gymnasium environment of follower ``follower`` (a paper name such as "V2").

    scenario : as for :class:`raw_env` ("case1", "random", a Scenario, a TOML path); with "random",
        ``random_lanes=`` / ``random_vehicles=`` (ints or inclusive ranges) go through ``env_kwargs``
    follower : the paper name of the trained vehicle ("V2"); with ranges of scene sizes it must exist
        in the smallest scene (see the module docstring)
    reward_style : style whose Table II weights define the reward (None: the scenario's)
    styles : {name: style} for the scenario's other vehicles
    other_policies : optional {name: policy} for the other followers (not the trained vehicle:
        an entry for it is refused)
    max_steps, render_mode, game_config, mpc_config : as for :class:`raw_env`; other raw_env keywords
        (``observation=``, ``random_lanes=``, ...) go through ``env_kwargs``, and so do the host
        keywords of the wrapper that plays the host (``host_model=``, ``host_options=``,
        ``infer_styles=``, ``inference=``)
    reward_scale : factor applied to the reward (costs of eq. (20) reach hundreds per
        step near a collision; RL libraries learn better on a smaller scale)
    normalize_actions : expose the action as [-1, 1] (mapped linearly onto
        [follower_accel_min, follower_accel_max]); most RL libraries prefer it. A normalized
        action follows the env's action rules (:mod:`stackelberg_env.envs.actions`) against
        [-1, 1]: finite real numbers of shape (1,), no bools or complex numbers, inside [-1, 1]
        (clipped instead, with ``info["action_clipped"]``, only with ``clip_actions=True``)
    collision_penalty : added (before ``reward_scale``) to the reward of the step in which the
        follower collides, on top of the env's own ``collision_cost``; <= 0, default 0 (the AEC
        reward unchanged). The env's default ``collision_cost="bound"`` (an ``env_kwargs``
        option, :class:`~stackelberg_env.envs.config.EnvConfig`) already makes a crash cost at
        least what the rest of the episode could have cost, so a crash never pays without it
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        scenario: Any = "case1",
        follower: str = "V2",
        reward_style: str | None = None,
        styles: Mapping[str, str] | None = None,
        other_policies: Mapping[str, Any] | None = None,
        max_steps: int | None = None,
        render_mode: str | None = None,
        game_config: GameConfig | None = None,
        mpc_config: MPCConfig | None = None,
        normalize_actions: bool = False,
        reward_scale: float = 1.0,
        collision_penalty: float = 0.0,
        **env_kwargs: Any,
    ) -> None:
        self.reward_scale = check_number("reward_scale", reward_scale, "a finite number > 0", lambda x: x > 0)
        self.collision_penalty = check_number("collision_penalty", collision_penalty, "a finite number <= 0", lambda x: x <= 0)
        normalize_actions = check_flag("normalize_actions", normalize_actions)
        styles = dict(styles or {})
        if reward_style is not None:
            styles[follower] = reward_style
        host, env_kwargs = HostSpec.split(env_kwargs)
        self._kwargs = dict(scenario=scenario, styles=styles or None, max_steps=max_steps, render_mode=render_mode, game_config=game_config, mpc_config=mpc_config, **env_kwargs)
        self._raw = raw_env(**self._kwargs)
        names = [v.name for v in self._raw.scenario.vehicles]
        k = self._raw.scenario.n_hosts  # the hosts come first (several with VehicleSpec(host=True))
        if follower not in names[k:]:
            raise ValueError(f"follower must be one of the scenario's followers {names[k:]}, got {follower!r}")
        always = names[k : smallest_scene(self._raw)]
        if follower not in always:  # random_vehicles itself is checked by raw_env (see random_size)
            raise ValueError(
                f"follower must exist in every scene: with random_vehicles={self._raw._random_shape[1]!r} it is one of {always}, got {follower!r}"
            )
        self.follower = follower
        self.agent = self._raw.possible_agents[names.index(follower)]
        self.observation_space = self._raw.observation_space(self.agent)
        self._raw_space = self._raw.action_space(self.agent)
        self.normalize_actions = bool(normalize_actions)
        if self.normalize_actions:
            if not isinstance(self._raw_space, gym.spaces.Box):
                raise ValueError("normalize_actions needs continuous follower actions")
            self.action_space = gym.spaces.Box(-1.0, 1.0, shape=self._raw_space.shape, dtype=np.float32)
            self._unit_bounds = box_bounds(self.action_space)
            self._raw_bounds = box_bounds(self._raw_space)
        else:
            self.action_space = self._raw_space
        self.render_mode = render_mode
        plugged = resolve_followers(self._raw, other_policies, "other_policies")
        if self.agent in plugged:
            raise ValueError(
                f"other_policies: {follower!r} ({self.agent}) is the trained vehicle; its actions come from step(), "
                f"so it cannot also have a policy (other_policies are for the other followers {[n for n in names[k:] if n != follower]})"
            )
        self._driver = FollowerDriver(self._raw, plugged)
        self._env = StackelbergWrapper(self._raw, host=host)
        self._done: bool | None = None  # None until the first reset

    def _drive_others(self) -> bool:
        """Step other followers until it is our agent's turn; False when our agent is gone."""
        env = self._env
        while env.agents:
            agent = env.agent_selection
            if agent == self.agent:
                return True
            obs, _, term, trunc, _ = env.last()
            env.step(None if term or trunc else self._driver.action(agent))
        return False

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self._env.reset(seed=seed)
        self._drive_others()
        obs, _, _, _, info = self._env.last()
        self._done = False
        self._last_obs = obs
        return obs, dict(info)

    def _denormalize(self, action: Any) -> tuple[np.ndarray, bool]:
        """The follower-box action of a normalized one, checked by the env's action rules against
        [-1, 1] (clipped only with ``clip_actions=True``), and whether it was clipped."""
        label = lambda: f"{self.follower} ({self.agent}) with normalize_actions=True (action space [-1, 1])"  # noqa: E731
        a, clipped = check_action(self.action_space, action, label, self._raw.clip_actions, self._unit_bounds)
        lo, hi = self._raw_bounds
        return (lo + 0.5 * (a + 1.0) * (hi - lo)).astype(np.float32), clipped

    def step(self, action):
        if self._done is None:
            raise RuntimeError("call reset() before step()")
        if self._done:
            raise RuntimeError("step() after the episode ended: call reset()")
        env = self._env
        clipped = False
        if self.normalize_actions:
            action, clipped = self._denormalize(action)
        env.step(action)
        reward = 0.0
        alive = self._drive_others()
        if alive and env.agent_selection == self.agent:
            obs, reward, term, trunc, info = env.last()
            self._last_obs = obs
        else:  # our vehicle is gone (the episode ended for everyone): its last observation, inside the space
            obs = self._last_obs
            term, trunc, info = True, False, {}
        if term or trunc:
            self._done = True
        info = dict(info)
        if clipped:
            info["action_clipped"] = True
        if info.get("collision"):
            reward = float(reward) + self.collision_penalty
        return obs, float(reward) * self.reward_scale, bool(term), bool(trunc), info

    def render(self):
        return self._raw.render() if self.render_mode == "rgb_array" else None

    def close(self) -> None:
        self._raw.close()
