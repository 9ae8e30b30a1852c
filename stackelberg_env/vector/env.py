"""The vector environment: K scenes of the Stackelberg highway stepped in lockstep (module card in
:mod:`stackelberg_env.vector`)."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from stackelberg_env.envs.aec import HOST, next_scene_seed, raw_env, random_size
from stackelberg_env.envs.host_spec import HostSpec
from stackelberg_env.envs.spaces import LANE_ACTION_KINDS
from stackelberg_env.observations import observe_all
from stackelberg_env.scenarios import Scenario, check_seed, get_scenario, random_scenario
import stackelberg_env.vector.batched as batched
import stackelberg_env.vector.cycle as cycle
from stackelberg_env.vector.actions import decode_actions, learned_columns, policy_actions, policy_columns, round_builtin
from stackelberg_env.vector.fleet import Fleet, check_supported
from stackelberg_env.vector.hosts import HostPlayers, commit

__all__ = ["VectorStackelbergEnv", "vector_env", "AUTORESET_MODE"]

AUTORESET_MODE = "same_step"  # gymnasium.vector.AutoresetMode.SAME_STEP


def _template(scenario: Any, kwargs: dict) -> raw_env:
    """A single-scene env of the keywords (their checks, spaces, observer, follower models)."""
    return raw_env(scenario=scenario, **kwargs)


class _Observations:
    """How :class:`VectorStackelbergEnv` observes: batched for the default 38 floats where no lane
    change is under way, the observer on each scene's World elsewhere (and for any other observer)."""

    def _observations_after(self, over: np.ndarray, infos: dict) -> np.ndarray:
        """Every scene's observation; an ended scene's goes to ``infos["final_observation"]`` and
        the scene restarts (SAME_STEP autoreset), its row replaced by the new episode's first."""
        obs = self._observations()
        ended = over.nonzero()[0]
        if ended.size:
            infos["final_observation"] = obs[ended].copy()
            infos["final_agent_mask"] = self.fleet.present[ended].copy()
            infos["final_scenes"] = ended
            infos["final_world"] = [self.fleet.world(k) for k in ended.tolist()]
            for k in ended.tolist():
                self._start(k, None)
            self._observe_restarted(obs, ended)
        self.mask = self.fleet.present.copy()
        infos["agent_mask"] = self.mask.copy()
        return obs

    def _legacy(self) -> bool:
        return bool(getattr(self.observer, "_legacy", False)) and type(self.observer).__name__ == "KinematicsObserver"

    def _observations(self) -> np.ndarray:
        f, worlds = self.fleet, {}
        commands = self.commands
        if not self._legacy():
            out = np.zeros((self.num_envs, self.n_agents, self.observation_space.shape[0]), dtype=np.float32)
            self._observe_scenes(out, range(self.num_envs), worlds)
            return out
        engaged = cycle.engaged_columns(f, worlds, commands, self.cmd, self.game)
        out = batched.blockwise(batched.observations, f, batched.lanes(f), self.cmd, engaged)
        self._observe_scenes(out, f.changing().nonzero()[0].tolist(), worlds)
        return out

    def _observe_restarted(self, out: np.ndarray, scenes: np.ndarray) -> None:
        """Rows of the just restarted ``scenes``: batched (the default 38 floats, as
        :meth:`_observations` makes them) for those without a lane change under way, else the observer."""
        f = self.fleet
        if not self._legacy():
            self._observe_scenes(out, scenes.tolist(), {})
            return
        plain = scenes[~f.moving[scenes]]
        if plain.size:
            only = np.zeros_like(self.cmd)  # engagement looked up in these scenes only
            only[plain] = self.cmd[plain]
            engaged = cycle.engaged_columns(f, {}, self.commands, only, self.game)[plain]
            sub = batched.SubFleet(f, plain)
            out[plain] = batched.observations(sub, batched.lanes(sub), self.cmd[plain], engaged)
        self._observe_scenes(out, scenes[f.moving[scenes]].tolist(), {})

    def _observe_scenes(self, out: np.ndarray, scenes: Any, worlds: dict) -> None:
        """Rows of ``scenes`` from the observer on each scene's World (``observe_all``)."""
        f = self.fleet
        for k in scenes:
            c = self.commands[k]
            out[k] = 0.0
            out[k, f.rows(k)] = observe_all(self.observer, cycle.world_of(f, worlds, k), c.intention, c.a_x, c.a_y, self.game)


class VectorStackelbergEnv(_Observations):
    """K scenes in lockstep (see :mod:`stackelberg_env.vector`). Build it with :func:`vector_env`."""

    def __init__(self, num_envs: int, scenario: Any = "case1", host: HostSpec | None = None, learned: Any = None, follower_policies: Any = None, **kwargs: Any) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or not 1 <= num_envs <= 100_000:
            raise ValueError(f"num_envs must be an integer in [1, 100000], got {num_envs!r}")
        self.num_envs = k = int(num_envs)
        scenes = list(scenario) if isinstance(scenario, (list, tuple)) else None
        if scenes is not None and len(scenes) != k:
            raise ValueError(f"scenario: a list of scenes must hold num_envs = {k} scenes, got {len(scenes)}")
        largest = max(scenes, key=lambda s: len(get_scenario(s).vehicles)) if scenes else scenario
        self.template = t = _template(largest, kwargs)
        cfg = t.config
        if cfg.follower_actions in LANE_ACTION_KINDS:
            raise ValueError(f"vector_env: follower_actions={cfg.follower_actions!r} is not supported yet; use 'continuous' or 'discrete'")
        if set(t.follower_models.values()) != {"style"} and t.follower_models:
            raise ValueError(f"vector_env: follower_model {sorted(set(t.follower_models.values()))} is not supported yet; the built-in followers are 'style'")
        self._fixed = [get_scenario(s, cfg.styles) for s in scenes] if scenes else None
        for s in self._fixed or [t.scenario]:
            check_supported(s)
        self.config, self.game, self.mpc_config, self.observer = cfg, t.game, t.mpc_config, t.observer
        self.possible_agents = list(t.possible_agents)
        self.n_agents = len(self.possible_agents)
        self.observation_space, self.action_space = t.observation_space(HOST), t.action_space("vehicle_1") if self.n_agents > 1 else None
        self.host = HostPlayers(k, host or HostSpec(), self.game, self.mpc_config)
        self.learned = learned_columns(learned, t)
        self.policies = policy_columns(follower_policies, t)
        clash = [t.possible_agents[c] for c in self.policies if self.learned[c]]
        if clash:
            raise ValueError(f"follower_policies: {clash} take their actions from step(); a follower is learned or has a policy, not both")
        for c in self.policies:
            self.learned[c] = True
        self._obs: "np.ndarray | None" = None
        self.fleet = Fleet(k, self.n_agents)
        self._rngs: list = [None] * k
        self.steps = np.zeros(k, dtype=np.int64)
        self.max_steps = np.zeros(k, dtype=np.int64)
        self.commands: list = [None] * k  # the committed HostCommand of every scene
        self.cmd = np.zeros((k, 4))  # the same as [left, right, a_x, a_y] rows
        self._grid, self._t = self.game.follower_grid(), self.game.sample_times()
        self._views: list = [None] * k
        if self.host.scripted:  # the commit of each lane situation (left lane exists, right lane exists)
            c = self.host.command
            made = [commit(c, t._host_space, 2 if left else 1, 3 if right else 1) for left in (False, True) for right in (False, True)]
            self._variants = [(m, (1.0 if m.left else 0.0, 1.0 if m.right else 0.0, m.a_x, m.a_y)) for m in made]
        self.mask = np.zeros((k, self.n_agents), dtype=bool)

    # -- scenes --------------------------------------------------------------------------------

    def _scene(self, k: int, seed: int) -> Scenario:
        if self._fixed is not None:
            return self._fixed[k]
        t = self.template
        if not t._random:
            return t.scenario
        base = random_scenario(seed, *random_size(t._random_shape, seed))
        return get_scenario(base, t._styles) if t._styles else base

    def _start(self, k: int, seed: "int | None") -> None:
        """Scene k's new episode (Gymnasium's seeding, as ``raw_env.reset``), its host's first decision."""
        self._rngs[k], scene_seed = next_scene_seed(self._rngs[k], seed)
        s = self._scene(k, scene_seed)
        self.fleet.load(k, s)  # refuses a scene the vector env cannot simulate (check_supported)
        self.steps[k] = 0
        self.max_steps[k] = self.config.max_steps if self.config.max_steps is not None else s.n_steps
        if self.config.follower_lane_changes:
            models = {v.name: "style" for v in s.vehicles[1:]}
            self._views[k] = cycle.scene_view(self.config, s, self.possible_agents, models, self.game)
        self.host.reset(k)
        self._decide(k, self.fleet.world(k))

    def _decide(self, k: int, world: Any) -> None:
        lane = int(world.lanes()[0])
        self._set(k, commit(self.host.decide(k, world), self.template._host_space, lane, world.road.n_lanes))

    def _set(self, k: int, c: Any) -> None:
        self.commands[k] = c
        self.cmd[k] = (1.0 if c.left else 0.0, 1.0 if c.right else 0.0, c.a_x, c.a_y)

    def _scripted_commits(self, scenes: np.ndarray, lanes: np.ndarray) -> None:
        """The scripted host's commit in ``scenes``: its command with the announcements its lane
        allows (lanes : :func:`batched.lanes` of the fleet now)."""
        lane = lanes[scenes, 0]
        code = (lane > 1).astype(int) * 2 + (lane < self.fleet.n_lanes[scenes]).astype(int)
        variants = self._variants
        for k, c in zip(scenes.tolist(), code.tolist()):
            self.commands[k] = variants[c][0]
        self.cmd[scenes] = np.array([variants[c][1] for c in range(4)])[code]

    # -- API -------------------------------------------------------------------------------------

    def reset(self, seed: "int | None" = None, options: "dict | None" = None) -> tuple[np.ndarray, dict]:
        """Start every scene: scene k with seed ``seed + k`` (None: each continues its generator).
        Returns (observations (K, N, D) float32, infos with ``agent_mask`` (K, N))."""
        seed = check_seed(seed)
        for k in range(self.num_envs):
            self._start(k, None if seed is None else seed + k)
        self.mask = self.fleet.present.copy()
        self._obs = self._observations()
        return self._obs, {"agent_mask": self.mask.copy()}

    def step(self, actions: Any = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        """One cycle of every scene (module docstring of :mod:`stackelberg_env.vector`). Returns
        (observations (K, N, D), rewards (K, N), terminated (K, N), truncated (K, N), infos)."""
        f = self.fleet
        if self.commands[0] is None:
            raise RuntimeError("call reset() before step()")
        acted = f.present.copy()
        commands, cmd = list(self.commands), self.cmd.copy()
        if self.policies:
            actions = policy_actions(self.policies, self._obs, actions, self.mask, self.action_space, self.n_agents)
        a_x, clipped = self._accelerations(actions, commands, cmd)
        worlds: dict = {}
        if self.config.follower_lane_changes:
            cycle.lane_changes(f, worlds, self._views, commands)
        cycle.physics(f, worlds, a_x, cmd[:, 3])
        self.steps += 1
        return self._finish(acted, a_x, clipped, commands, cmd)

    def _accelerations(self, actions: Any, commands: list, cmd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        f, worlds = self.fleet, {}
        lane = batched.lanes(f)
        changing = f.changing()
        engaged = cycle.engaged_columns(f, worlds, commands, cmd, self.game)
        batch, scenes, cols, _ = cycle.follower_setup(f, worlds, lane, engaged, changing, commands, self.game)
        a = cycle.builtin_accelerations(f, worlds, batch, scenes, cols, cmd[:, 2], changing, self.game, self._t, self._grid)
        a = round_builtin(a, self.template._follower_space, self._grid)
        a_x, clipped = decode_actions(actions, a, self.learned, f.present, self.template, self.config)
        a_x[:, 0] = cmd[:, 2]
        a_x[~f.present] = 0.0
        return a_x, clipped

    def _finish(self, acted: np.ndarray, a_x: np.ndarray, clipped: np.ndarray, commands: list, cmd: np.ndarray) -> tuple:
        f, worlds = self.fleet, {}
        crashed, host_off = cycle.outcomes(f)
        engaged = cycle.engaged_columns(f, worlds, commands, cmd, self.game)
        lane = batched.lanes(f)
        reward = cycle.rewards(f, worlds, commands, cmd, a_x, engaged, self.game, lane)
        game_over = host_off | crashed[:, 0]
        limit = self.steps >= self.max_steps
        terminated = np.where(game_over[:, None], acted, crashed)
        truncated = acted & ~terminated & limit[:, None]
        over = game_over | limit
        ended = crashed.copy()
        ended[:, 0] |= host_off
        penalty = np.zeros_like(reward)
        for k in ended.any(axis=1).nonzero()[0].tolist():
            remaining = int(self.max_steps[k] - self.steps[k])
            penalty[k] = cycle.crash_costs(f, worlds, k, set(ended[k].nonzero()[0].tolist()), remaining, self.config.collision_cost, self.game, self.mpc_config.a_y_max)
        reward = reward - penalty
        infos = {
            "t": np.round(f.t, 9), "lane": np.where(acted, lane, 0), "a_x": a_x, "action_clipped": clipped,
            "collision": crashed, "off_road": host_off, "engaged": engaged & acted, "collision_cost": penalty,
            "command": cmd, "acted": acted, "episode_over": over, "steps": self.steps.copy(),
        }
        self._next_cycle(worlds, commands, a_x, over, terminated, lane)
        self._obs = self._observations_after(over, infos)
        return self._obs, reward, terminated, truncated, infos

    def _next_cycle(self, worlds: dict, commands: list, a_x: np.ndarray, over: np.ndarray, terminated: np.ndarray, lanes: np.ndarray) -> None:
        """The host sees the cycle; crashed followers leave; the hosts of the scenes that go on
        decide the next cycle (the ended ones restart in :meth:`_observations_after`)."""
        f = self.fleet
        gone = terminated & f.present & ~over[:, None]
        if not self.host.scripted:
            for k in range(self.num_envs):
                w = cycle.world_of(f, worlds, k)
                self.host.after_cycle(k, w, commands[k], dict(zip(w.names, a_x[k, f.rows(k)].tolist())))
        for k in gone.any(axis=1).nonzero()[0].tolist():
            f.remove(k, gone[k])
        going = (~over).nonzero()[0]
        if self.host.scripted:
            self._scripted_commits(going, lanes)
            return
        for k in going.tolist():
            self._decide(k, f.world(k) if gone[k].any() else cycle.world_of(f, worlds, k))

    def restart(self, scenes: Any, obs: np.ndarray) -> None:
        """Start a new episode now in each of ``scenes`` (each continuing its generator, as an
        autoreset does) and put its first observation in ``obs`` (K, N, D) in place; the agent
        mask follows. For views that end an agent's episode before its scene's (a crashed follower)."""
        scenes = [int(k) for k in scenes]
        for k in scenes:
            self._start(k, None)
        self._observe_scenes(obs, scenes, {})
        self.mask = self.fleet.present.copy()

    def world(self, k: int):
        """Scene k's current World (what the single-scene env would hold)."""
        return self.fleet.world(k)

    def memory_per_scene(self) -> int:
        """Bytes of the struct-of-arrays state per scene."""
        return self.fleet.nbytes() // self.num_envs


def vector_env(
    num_envs: int, scenario: "str | Scenario | Sequence[Any]" = "case1", *, learned: Any = None, follower_policies: Any = None, **kwargs: Any
) -> VectorStackelbergEnv:
    """K = ``num_envs`` scenes in lockstep (:mod:`stackelberg_env.vector`): the keywords of
    :func:`stackelberg_env.env` (the host's ``host_model`` etc. included; ``host_model="scripted"``
    too), ``learned`` (which followers take their accelerations from ``step``'s actions) and
    ``follower_policies`` ({follower: policy}: a batched policy, called once per step with that
    follower's observations of every scene (K, D), returning (K, 1) actions, or (K,) ints)."""
    host, rest = HostSpec.split(kwargs)
    return VectorStackelbergEnv(num_envs, scenario, host=host, learned=learned, follower_policies=follower_policies, **rest)
