"""A PettingZoo wrapper that plays the host (leader) with the built-in Stackelberg planner.

Seen through :class:`StackelbergWrapper` the environment has only the
followers as agents: each time the host's turn comes, the wrapper runs the
integrated decision + MPC loop (Fig. 7) and commits its command, so the next
follower to act already observes it. The host's decision, predicted follower
responses and plan status are added to the followers' ``infos`` under
``"host"``; wall-clock timings stay on ``wrapper.planner.stats``. ``render()`` draws the host's
current decision in the HUD and its planned MPC path.

With several hosts (:mod:`stackelberg_env.envs.hosts`) every host is played by its own policy of
the host model (``wrapper.planners``, {host agent: policy}; ``wrapper.planner`` is ``host_0``'s),
each on its own view; ``infos[agent]["host"]`` is then the decision of that follower's concerning
host and ``host_rewards`` holds every host's reward of the last cycle.
"""

from __future__ import annotations

from typing import Any

from pettingzoo.utils.wrappers import BaseWrapper

from stackelberg_env.agents.host.stackelberg import DecisionPlanner, HostStep
from stackelberg_env.envs.aec import HOST, raw_env
from stackelberg_env.envs.cycle import CycleLoop
from stackelberg_env.envs.hosts import host_team, is_host_agent
from stackelberg_env.envs.host_info import host_info
from stackelberg_env.envs.host_spec import HostSpec

__all__ = ["StackelbergWrapper", "host_info"]


class StackelbergWrapper(BaseWrapper):
    """Host played automatically; ``agents`` are the followers only.

    env : an env of this package (:func:`stackelberg_env.env`, :class:`raw_env` or a wrapper of one)
    planner : a ready host policy (``reset`` / ``act`` / ``after_cycle``); else one is made from
    host : the host model, a :class:`~stackelberg_env.envs.host_spec.HostSpec` (default: the
        ``host_spec`` that ``env(...)`` keeps, else the paper's Stackelberg leader)
    host_model, host_options, infer_styles, inference : the host keywords (see HostSpec); one given
        here replaces that of ``host``
    """

    def __init__(
        self, env: Any, planner: DecisionPlanner | None = None, host_model: Any = None,
        host_options: Any = None, infer_styles: bool | None = None, inference: Any = None, host: HostSpec | None = None,
    ) -> None:
        super().__init__(env)
        raw = env.unwrapped
        if not isinstance(raw, raw_env):
            raise ValueError(f"StackelbergWrapper needs a stackelberg_env environment, got {type(raw).__name__}")
        if len(raw.possible_agents) < 2:
            raise ValueError(
                f"StackelbergWrapper needs at least one follower, but scenario {raw.scenario.name!r} has only the host; "
                "run it with run_episode() or the raw env"
            )
        self._raw = raw
        given = dict(host_model=host_model, host_options=host_options, infer_styles=infer_styles, inference=inference)
        self.host = HostSpec.from_keywords(host or getattr(env, "host_spec", None), **{k: v for k, v in given.items() if v is not None})
        self.planners = host_team(raw, lambda: self.host.make(raw.game, raw.mpc_config)) if planner is None or raw.multi_host else planner
        if planner is not None and raw.multi_host:
            self.planners["host_0"] = planner
        self.planner = self.planners["host_0"] if raw.multi_host else self.planners
        self._host_infos: dict[str, dict] = {}
        self.last_host_step: HostStep | None = None
        self._host_info: dict = {}
        self._step_rewards: dict[str, float] = {}
        self.cycle_rewards: dict[str, float] = {}

    # agents without the host ------------------------------------------------

    @property
    def possible_agents(self) -> list[str]:
        return [a for a in self.env.possible_agents if not is_host_agent(a)]

    @property
    def agents(self) -> list[str]:
        return [a for a in self.env.agents if not is_host_agent(a)]

    @property
    def num_agents(self) -> int:
        return len(self.agents)

    @property
    def max_num_agents(self) -> int:
        return len(self.possible_agents)

    def _filtered(self, d: dict) -> dict:
        return {a: v for a, v in d.items() if not is_host_agent(a)}

    @property
    def rewards(self) -> dict:
        """Rewards produced during the last wrapper step (summed over the internal host step)."""
        return {a: self._step_rewards.get(a, 0.0) for a in self.agents}

    @property
    def terminations(self) -> dict:
        return self._filtered(self.env.terminations)

    @property
    def truncations(self) -> dict:
        return self._filtered(self.env.truncations)

    @property
    def infos(self) -> dict:
        return {a: {**v, "host": self._info_of(a, v)} for a, v in self._filtered(self.env.infos).items()}

    def _info_of(self, agent: str, info: dict) -> dict:
        """The "host" info of a follower: its concerning host's decision (the one host's)."""
        return self._host_infos.get(info.get("concerning_host", HOST), self._host_info) if self._raw.multi_host else self._host_info

    @property
    def host_rewards(self) -> dict:
        """Every host's reward of the last completed cycle."""
        return {a: float(self.cycle_rewards.get(a, 0.0)) for a in self._raw.host_agents()}

    @property
    def _cumulative_rewards(self) -> dict:
        return self._filtered(self.env._cumulative_rewards)

    @property
    def host_reward(self) -> float:
        """The host's reward of the last completed cycle."""
        return float(self.cycle_rewards.get(HOST, 0.0))

    # play the host ------------------------------------------------------------

    def _add_rewards(self, cycle: int = 0) -> None:
        for a, r in self.env.rewards.items():
            if not is_host_agent(a):
                self._step_rewards[a] = self._step_rewards.get(a, 0.0) + float(r)

    def _show(self, step: HostStep) -> None:
        agent = self._raw.agent_selection
        info = host_info(step, self.planner_view_names(agent))
        self._host_infos[agent] = info
        if agent != HOST:
            return
        self.last_host_step = step
        self._raw.show_host_step(step)
        self._host_info = info

    def planner_view_names(self, agent: str) -> tuple:
        """The vehicle names of host ``agent``'s view, row by row (what its step's rows refer to)."""
        return self._raw.host_view_of(agent).names

    def _end_cycle(self) -> None:
        """Physics advanced: keep every agent's reward of this cycle (the host's included)."""
        self.cycle_rewards = {a: float(r) for a, r in self.env.rewards.items()}

    def _loop(self) -> CycleLoop:
        """The cycle loop on the current planner (it may be replaced between calls)."""
        return CycleLoop(self.env, self.planners if self._raw.multi_host else self.planner, on_decision=self._show, on_committed=lambda step, cycle: self._add_rewards(), on_cycle_end=self._end_cycle)

    def reset(self, seed: int | None = None, options: dict | None = None) -> None:
        self.env.reset(seed=seed, options=options)
        (self.planners if self._raw.multi_host else self.planner).reset()
        self.last_host_step = None
        self._host_infos = {}
        self._raw.show_host_step(None)
        self._host_info = {}
        self._step_rewards: dict[str, float] = {}
        self.cycle_rewards: dict[str, float] = {}
        self._loop().host_turns()
        self._step_rewards = {}

    def step(self, action: Any) -> None:
        if self._raw.world is None:
            raise RuntimeError("call reset() before step()")
        self._step_rewards = {}
        loop = self._loop()
        loop.step(action, self._add_rewards)
        loop.host_turns()

    def last(self, observe: bool = True):
        if self._raw.world is None:
            raise RuntimeError("call reset() before last()")
        obs, rew, term, trunc, info = self.env.last(observe)
        return obs, rew, term, trunc, {**info, "host": self._info_of(self.env.agent_selection, info)}

    def render(self, plan_states: Any = None) -> Any:
        """The env's frame with the host's last decision and plan (``plan_states`` overrides the plan)."""
        if self._raw.render_mode is not None and self._raw.world is None:
            raise RuntimeError("call reset() before render()")
        return self._raw.render(plan_states=plan_states)

    def observe(self, agent: str):
        return self.env.observe(agent)

    def __str__(self) -> str:
        return f"StackelbergWrapper<{self.env}>"
