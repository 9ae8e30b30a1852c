"""The Parallel (simultaneous-move) view of the followers, for multi-agent RL libraries.

:func:`parallel_env` takes the same arguments as :func:`stackelberg_env.env` and
returns a PettingZoo ``ParallelEnv`` whose agents are the followers (``vehicle_1`` ...
``vehicle_m``). The host is played by the built-in planner of the
:class:`~stackelberg_env.envs.host_wrapper.StackelbergWrapper` (``host_model=`` chooses it).

One ``step(actions)`` is one cycle of the AEC environment (one sampling period ``dt``):

1. the host has already committed its decision for this cycle (at ``reset`` for the first
   cycle, at the end of the previous ``step`` otherwise), and every observation returned to
   the followers contains it (slots 30-34 of :mod:`stackelberg_env.observations.default`);
2. all live followers act at once: ``actions`` holds one action per agent of ``agents``,
   each of that agent's AEC action space (Box(1,) a_x in m/s^2, or Discrete);
3. physics advances, then the host commits its next decision and the new observations are
   returned.

The whole ``actions`` dict is checked (one action per live agent, each valid in its space, see
:mod:`stackelberg_env.envs.actions`) before any of it is applied: a refused call raises
``ValueError`` and leaves the environment exactly as it was.

These are exactly the AEC semantics: followers respond only to the leader, never to each
other within a cycle, so acting "at once" loses nothing. (PettingZoo's ``aec_to_parallel`` of
the *raw* AEC env instead asks the host and the followers for their actions together, so the
followers would see the previous cycle's commitment; use this view to keep the leader first.)

Rewards are each follower's reward of the cycle (the negative of its eq. (20) cost under its
style's Table II weights). ``terminations``/``truncations`` follow the AEC env (collision or
the host's game ending / the step limit); an agent is reported done once, with its final
observation, and is absent from ``agents`` afterwards. With random scenes of varying size,
``possible_agents`` are those of the largest scene and ``agents`` after ``reset`` only those
with a vehicle in the drawn scene (see :mod:`stackelberg_env.envs.aec`). ``infos[agent]`` is
the AEC info of the agent plus ``"host"`` (the host's decision, see the wrapper). A scene with
several hosts (:mod:`stackelberg_env.envs.hosts`) has every host played by the wrapper, each by its
own policy of the host model.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from stackelberg_env.envs.aec import EnvConfig, raw_env
from stackelberg_env.envs.hosts import is_host_agent
from stackelberg_env.envs.host_spec import HostSpec
from stackelberg_env.envs.host_wrapper import StackelbergWrapper

__all__ = ["ParallelFollowerEnv", "parallel_env"]


class ParallelFollowerEnv(ParallelEnv):
    """Followers of the Stackelberg highway acting simultaneously after the host's commitment.

    config, kwargs : those of :func:`stackelberg_env.envs.aec.env`: the env's config and options
        (:class:`~stackelberg_env.envs.config.EnvConfig`) and the host keywords (``host_model``,
        ``host_options``, ``infer_styles``, ``inference``) of the wrapper that plays the host (see
        the module docstring for the cycle, rewards and terminations)
    """

    metadata = {"name": "stackelberg_highway_parallel_v0", "render_modes": ["human", "rgb_array"], "render_fps": 10, "is_parallelizable": True}

    def __init__(self, config: "EnvConfig | None" = None, **kwargs: Any) -> None:
        host, rest = HostSpec.split(kwargs)
        self._raw = raw_env(config, **rest)
        self._env = StackelbergWrapper(self._raw, host=host)
        self.possible_agents = list(self._env.possible_agents)
        self.agents: list[str] = []
        self.render_mode = self._raw.render_mode

    @property
    def raw(self) -> raw_env:
        """The underlying AEC environment (world, scenario, committed host decision)."""
        return self._raw

    @property
    def host_wrapper(self) -> StackelbergWrapper:
        """The wrapper that plays the host (its ``planner`` and ``last_host_step``)."""
        return self._env

    @property
    def state_space(self) -> spaces.Box:
        """The Box of :meth:`state` (that of the AEC env, :mod:`stackelberg_env.envs.state`)."""
        return self._raw.state_space

    def state(self) -> np.ndarray:
        """The global state for centralized critics: the AEC env's ``state()`` (host included)."""
        return self._raw.state()

    def observation_space(self, agent: str) -> spaces.Space:
        return self._raw.observation_space(agent)

    def action_space(self, agent: str) -> spaces.Space:
        return self._raw.action_space(agent)

    def vehicle_name(self, agent: str) -> str:
        """The scenario name ("V2") of ``agent`` ("vehicle_2") in the current scene."""
        return self._raw.scenario.vehicles[self._raw.possible_agents.index(agent)].name

    def style_of(self, agent: str) -> str:
        """The driving-style name of ``agent``'s vehicle in the current scene (its reward's weights)."""
        return self._raw.scenario.vehicles[self._raw.possible_agents.index(agent)].driving_style.name

    def _observations(self, agents: list[str]) -> dict[str, np.ndarray]:
        return {a: self._env.observe(a) for a in agents}

    def _infos(self, agents: list[str]) -> dict[str, dict]:
        infos = self._env.infos
        return {a: dict(infos[a]) for a in agents}

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        self._env.reset(seed=seed, options=options)
        self.agents = [a for a in self._env.agents if not (self._raw.terminations[a] or self._raw.truncations[a])]
        return self._observations(self.agents), self._infos(self.agents)

    def _check_actions(self, actions: Mapping[str, Any]) -> None:
        if not isinstance(actions, Mapping):
            raise ValueError(f"actions must be a dict {{agent: action}} for the live agents {self.agents}, got {type(actions).__name__}")
        missing = [a for a in self.agents if a not in actions]
        extra = [a for a in actions if a not in self.agents]
        if missing or extra:
            raise ValueError(f"actions must hold exactly one action per live agent {self.agents}; missing {missing}, not live {extra}")
        # every action against its space before any is applied: a refused call changes nothing
        for agent in self.agents:
            self._raw._check_action(agent, actions[agent])

    def step(self, actions: Mapping[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        if self._raw.world is None:
            raise RuntimeError("call reset() before step()")
        if not self.agents:
            raise RuntimeError("the episode is over (no live agent): call reset() before step()")
        self._check_actions(actions)
        env, raw = self._env, self._raw
        cycle = raw.steps
        # AEC order inside the cycle: agents reported done last cycle take their dead step (None)
        # first, then each live follower acts; the last one advances physics and the wrapper plays
        # the host's next commitment.
        while raw.steps == cycle and env.agents:
            agent = env.agent_selection
            if is_host_agent(agent) or raw.terminations[agent] or raw.truncations[agent]:
                env.step(None)
            else:
                env.step(actions[agent])
        if raw.steps == cycle:  # pragma: no cover - internal invariant: the live followers advance physics
            raise AssertionError("the cycle did not advance physics")
        previous = self.agents
        rewards = {a: float(env.cycle_rewards.get(a, 0.0)) for a in previous}
        terminations = {a: bool(raw.terminations[a]) for a in previous}
        truncations = {a: bool(raw.truncations[a]) for a in previous}
        finished = [a for a in previous if terminations[a] or truncations[a]]
        # the finished agents' last observation and info come before their vehicles leave the road
        observations, infos = self._observations(finished), self._infos(finished)
        self._flush_done()
        self.agents = [a for a in previous if a not in finished]
        observations.update(self._observations(self.agents))
        infos.update(self._infos(self.agents))
        observations = {a: observations[a] for a in previous}
        infos = {a: infos[a] for a in previous}
        return observations, rewards, terminations, truncations, infos

    def _flush_done(self) -> None:
        """Give the agents that finished this cycle their AEC dead step now, so the host (whose turn
        comes after them) commits its next decision before the live agents are observed."""
        env, raw = self._env, self._raw
        while env.agents:
            agent = env.agent_selection
            if is_host_agent(agent) or not (raw.terminations[agent] or raw.truncations[agent]):
                break
            env.step(None)

    def render(self) -> Any:
        return self._env.render()

    def close(self) -> None:
        self._raw.close()


def parallel_env(config: "EnvConfig | None" = None, **kwargs: Any) -> ParallelFollowerEnv:
    """The Parallel view of the followers (host played by the built-in planner); the same
    arguments as :func:`stackelberg_env.env` (the env's config and options, the host keywords)."""
    return ParallelFollowerEnv(config, **kwargs)
