"""The PettingZoo AEC environment: a Stackelberg highway, Sections V.C and VI.

=================  ==================================================================
Import             ``from stackelberg_env import env, raw_env`` (``parallel_env``: the followers at once)
Agents             ``host_0`` (the leader, the paper's HV) and ``vehicle_1`` ... ``vehicle_m``
Turn order         host first, then the followers in scenario order; one cycle = one ``dt``
Action space       host Box(4,) [a_x, a_y, left, right]; follower Box(1,) [a_x] or Discrete(n)
                   (with lane changes: Box(2,) [a_x, lane] or Discrete(3n))
Observation space  Box(38,) float32 "kinematics" by default (``observation=`` chooses)
State              ``state()`` Box(7 N + 5,) float32, N = len(possible_agents) (:mod:`~stackelberg_env.envs.state`)
Rewards            minus the agent's own cost: eq. (11) for the host, eq. (20) for a follower; a
                   crash also costs ``collision_cost`` (default: more than the rest could cost)
Termination        a collision (those involved); the host off the road or in a collision (everyone)
Truncation         ``max_steps`` cycles (default: the scenario's duration / dt), unless terminated
Options            :class:`~stackelberg_env.envs.config.EnvConfig` (``raw_env.default_config()``)
=================  ==================================================================

Agents and turn order
---------------------
Agents are ``host_0`` (the leader, the paper's HV) and ``vehicle_1`` ...
``vehicle_m`` (the obstacle vehicles V1..Vm, in scenario order). Every cycle
(one sampling period ``dt``):

1. ``host_0`` acts first and *commits* its decision: lane-change intention
   (which adjacent lanes it wants), a_x, a_y.
2. Each follower acts in turn. Its observation already contains the decision
   the host committed in this cycle (intention, a_x, a_y, and whether it is the
   obstacle vehicle of an announced lane).
3. After the last live follower has acted, all vehicles advance one step of the
   kinematic model (eq. 35; followers keep their lane unless ``follower_lane_changes=True``,
   see docs/traffic.md), then rewards,
   terminations and truncations are computed for everyone at once.

Several hosts (``VehicleSpec(host=True)``, ``random_hosts=``; not in the paper): the agents are
``host_0`` .. ``host_{k-1}`` and ``vehicle_k`` ..; the hosts act first each cycle, front to back,
each on its own view of the world, then the followers (:mod:`stackelberg_env.envs.hosts`,
docs/traffic.md).

The env does not choose how the host is played: an agent's actions drive it. The
:class:`~stackelberg_env.envs.host_wrapper.StackelbergWrapper` (``host_model=``, see
:class:`~stackelberg_env.envs.host_spec.HostSpec`) plays it with a host model through the cycle
loop of :mod:`stackelberg_env.envs.cycle`, as ``run_episode`` does.

Scenes of varying size (``scenario="random"`` with ranges): ``possible_agents`` are those of the
largest scene; ``agents`` after a reset are only the ones with a vehicle in the drawn scene
(``vehicle_1`` ... ``vehicle_m``), so an agent without a vehicle simply does not take part in
that episode. The observation layout is the same whatever the scene's size.

Action space
------------
=========  ============================  ==========================================
agent      space                         meaning
=========  ============================  ==========================================
host_0     Box(4,): [a_x, a_y, left,     a_x in [host_accel_min, host_accel_max] m/s^2,
           right]                        a_y in [-a_y_max, a_y_max] m/s^2; left, right in
                                         [0, 1]: > 0.5 announces the wish to move to that lane
vehicle_i  Box(1,): [a_x]                a_x in [follower_accel_min, follower_accel_max] m/s^2
vehicle_i  Discrete(n) (option)          index into the follower grid Phi^2
vehicle_i  Box(2,): [a_x, lane]          ``follower_actions="continuous_lane"``: lane < -0.5
           (option)                      asks for the left lane, > 0.5 the right one
vehicle_i  Discrete(3n) (option)         ``follower_actions="discrete_lane"``: index k * 3 + c,
                                         k into Phi^2, c 0 left, 1 keep, 2 right
=========  ============================  ==========================================

A follower's lane change (``follower_lane_changes=True``, built-in or learned) is a real lateral
motion: its turn signal first, then a minimum-jerk lateral profile
(:mod:`stackelberg_env.sim.world`); with the one-dimensional layouts the follower's built-in
model picks its lane.

The bounds come from ``game_config`` / ``mpc_config``. An invalid action (wrong shape, NaN/inf,
outside the space) raises ``ValueError`` naming the agent. With ``clip_actions=True``
out-of-bounds (finite) actions are clipped instead and ``info["action_clipped"]`` is True.
An announcement toward a lane that does not exist is ignored.

Observation space
-----------------
Chosen with ``observation=`` (:mod:`stackelberg_env.observations`), one layout for every
agent. Default "kinematics": the 38 floats of :mod:`stackelberg_env.observations.default`; options of
that type (features, number of nearest vehicles, relative or absolute, normalized) in
:mod:`stackelberg_env.observations.kinematics`; "occupancy_grid" (lanes x cells around the agent, channels
such as presence, speed, style) in :mod:`stackelberg_env.observations.occupancy`. Each type holds the
host's commitment (``env.observer.slices["commitment"]``) and its Box is exact. A custom
observer's output is checked at reset and at every ``observe`` (float32, its Box's shape, finite,
inside the Box): a ValueError names the observer and what was wrong.

Global state
------------
``state()`` (and ``state_space``) is the whole game in one float32 vector for centralized critics
(MAPPO, QMIX): for every slot of ``possible_agents`` (host first) [present, x - x_host [m], y [m],
v_x [m/s], w_safety, w_comfort, w_efficiency], zeros for an agent without a vehicle, then the host's
committed [a_x, a_y, left, right] and ``steps / max_steps``; the table is in
:mod:`stackelberg_env.envs.state`. The Parallel view's ``state()`` is the same vector.

Rewards
-------
The negative of each agent's own cost, eq. (11) for the host and eq. (20) for a follower (its
style's Table II weights), on the state after the step (``NONFINITE_REWARD`` = -1e6 of
:mod:`stackelberg_env.sim.rewards` should a cost ever not be finite). A crash ends a vehicle's
costs early, so by itself it could pay; the vehicles in a crash (and the host when it leaves the
road) therefore also pay ``collision_cost`` in that step's reward. The default "bound" is
C * (max_steps - steps): C bounds one step's cost whatever the state
(:func:`~stackelberg_env.sim.rewards.follower_cost_bound` for eq. (20), C_f = w_s *
max(kappa_v_log + kappa_s_log, kappa_v_lat + kappa_s_lat) / upsilon + w_c * kappa_ax_ov *
max(a_min^2, a_max^2) + w_e * v_limit^2; :func:`~stackelberg_env.sim.rewards.host_cost_bound` for
eq. (11)), so a crash costs at least what the rest of the episode could have cost.
``collision_cost=0`` gives the rewards of eq. (11) / (20) alone; ``info["collision_cost"]`` is what
was subtracted. A reward becomes visible
through ``last()`` when that agent is next selected, i.e. in the next cycle (PettingZoo's
accumulated-reward convention).

Starting state, termination and truncation
------------------------------------------
``reset(seed=)`` places the scenario's vehicles (Cases 1-3 as in Section VI, or a random scene
drawn from the seed). A collision (footprint overlap) terminates the vehicles involved; the host
leaving the road, or the host colliding, ends the game and terminates everyone. On a road whose
lanes end (``Scenario.road``, :mod:`planners.road`) reaching the end of one's lane counts as a
collision (:func:`~stackelberg_env.sim.world.lane_end_hits`). Reaching
``max_steps`` (default: the scenario's duration) truncates everyone not terminated in that step
(Gymnasium's meaning: terminated = a terminal state, bootstrap nothing; truncated = cut by the time
limit only).

Infos
-----
Every agent: ``t`` [s] (world time after the step), ``lane`` (1 = leftmost, of its centre),
``lanes`` (the lanes it is in: two while a follower straddles them in a lane change), ``signal``
(its turn signal: -1 left, +1 right, 0 off; the host's is its command's),
``intention`` (the host's committed sides, -1 left / +1 right), ``a_x`` (the acceleration
applied [m/s^2]), ``collision``, ``action_clipped``; the host also ``a_y`` [m/s^2] and
``off_road``; a follower also ``engaged`` (the host announced a change into its lane and it is
that side's follower); ``collision_cost`` (the crash cost subtracted from this step's reward, 0.0
without a crash); on a road whose lanes end, every agent also ``lane_end`` (it reached the end of
its lane this step). The Stackelberg wrapper adds ``host`` (the host's decision and plan). No
wall-clock times (see ``DecisionPlanner.stats``).

Version history
---------------
The env keeps the name ``stackelberg_highway_v0``; its contract changed so:

* 557e0f0 (2026-12-13): the AEC env: host and style followers, Box actions, the 38-float
  observation, rewards of eq. (11) / (20).
* 84bde6e (2026-12-14): outcomes read from the world; a scenario whose dt differs from the MPC's
  is refused; Gymnasium seeding (a seed re-seeds, no seed continues).
* 892d4c3, 37318f0, 9612e3a, 5418431 (2026-12-14): ``observation=`` (kinematics options,
  occupancy grid); host and follower models (``host_model=``, ``follower_model=``,
  ``infer_styles=``); ``parallel_env``; random scenes of varying size.
* 66f8948, 71e4941 (2026-12-19): the Parallel view checks the whole actions dict before applying
  any; a custom observer's output is checked.
* 2026-12-20: ``raw_env(config, **overrides)`` takes an :class:`EnvConfig` (every earlier
  keyword still works); the host keywords (``host_model``, ``host_options``, ``infer_styles``,
  ``inference``) leave ``raw_env``, which never used them, for the layers that play the host
  (``env()``, ``parallel_env``, ``FollowerEnv``, ``StackelbergWrapper``, ``run_episode``):
  ``raw_env(host_model=...)`` is a TypeError saying where they go. Frames are drawn by
  :mod:`stackelberg_env.envs.render` (``stackelberg_env.viz.render`` still imports).
  Moved without an old path (the old one would make a package cycle or an upward import):
  ``stackelberg_env.sim.observation``, ``.observations``, ``.observers``, ``.kinematics`` and
  ``.occupancy`` are :mod:`stackelberg_env.observations` (``.default``, the package itself,
  ``.base``, ``.kinematics``, ``.occupancy``); ``planners.field_clearance`` is
  :mod:`stackelberg_env.experiments.field_clearance`; MOBIL's ``lane_neighbours`` (a vehicle
  alongside counts as ahead) is ``lane_neighbours_alongside_ahead``, so that it no longer shares
  a name with the observations' rule (:func:`stackelberg_env.sim.perception.lane_neighbours`,
  alongside counts as behind). Every host model returns
  :class:`planners.game.HostDecision` (the old per-model names are aliases of it; a model's extras
  are in ``details`` and still read as attributes).
  ``follower_lane_changes`` (default False: the paper's assumption, followers keep their lanes)
  and the lane action layouts ``continuous_lane`` / ``discrete_lane``.
* 2026-12-20 (issue 28): ``collision_cost`` (default "bound": a crash never pays) and
  ``info["collision_cost"]``; a crash on the last step is terminated, not truncated; ``state()`` /
  ``state_space``; envs pickle and deep-copy; ``gymnasium.make("stackelberg_env/Follower-v0")``.
* 2026-12-24 (issue 25 part 2): several hosts (``VehicleSpec(host=True)``, agents ``host_0`` ..
  ``host_{k-1}``, ``random_hosts``, ``platoon_merge``); every agent's info has ``signal`` and
  ``lanes`` (two while a follower straddles them); the occupancy grid shows a straddling vehicle
  in both lanes. Single-host scenes are unchanged.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np
from gymnasium import spaces
from pettingzoo import AECEnv
from pettingzoo.utils import AgentSelector, wrappers

from planners.mpc import MPCConfig

from stackelberg_env.agents.followers import resolve_follower_models
from stackelberg_env.envs.actions import box_bounds, check_action, decode_follower_action, encode_follower_action, encode_host_action
from stackelberg_env.envs import copying  # noqa: F401 (registers how the host planner's QP is copied)
from stackelberg_env.envs.config import RENDER_MODES, EnvConfig, check_flag, check_number, check_random_size  # noqa: F401 (check_* re-exported)
from stackelberg_env.envs.host_spec import HOST_KEYWORDS, HostSpec
from stackelberg_env.envs.hosts import HostsMixin, agent_names, is_host_agent
from stackelberg_env.envs.lanes import cycle_lane_changes
from stackelberg_env.envs.render import RenderMixin
from stackelberg_env.envs.state import GlobalStateMixin
from stackelberg_env.envs.spaces import follower_action_space, host_action_box, observation_box
from stackelberg_env.observations import OutputCheck, is_builtin, make_observer, observe_all
from stackelberg_env.sim.perception import engaged_followers
from stackelberg_env.sim.commands import HostCommand
from stackelberg_env.sim.rewards import collision_costs, cycle_rewards
from stackelberg_env.scenarios import Scenario, check_seed, get_scenario, random_scenario
from stackelberg_env.scenarios.random import LANES_RANGE, VEHICLES_RANGE
from stackelberg_env.sim.hosts import advance_hosts
from stackelberg_env.sim.world import World, advance, collisions, lane_end_hits, off_road, without_vehicle, world_from_scenario

__all__ = ["raw_env", "env", "HOST", "EnvConfig"]

HOST = "host_0"

# From this many vehicles on, the followers' observations of a cycle are built in one vectorized pass
# (Observer.build_all) instead of one by one: measured by examples/bench_observations.py, the pass
# costs about as much as 2-3 single observations whatever the scene's size.
_BATCH_OBSERVATIONS_FROM = 4


def check_dt(scenario: Scenario, mpc: MPCConfig) -> None:
    """The host plans with the simulation's sampling time, or the run is refused."""
    if abs(scenario.dt - mpc.dt) > 1e-12:
        raise ValueError(
            f"scenario {scenario.name!r} has dt {scenario.dt} s but the host plans with MPCConfig.dt {mpc.dt} s; "
            f"plan with the scenario's sampling time by passing mpc_config=MPCConfig(dt={scenario.dt})"
        )


def random_size(shape: tuple, scene_seed: int) -> tuple[int, int]:
    """(n_lanes, n_vehicles) of a random scene: fixed ints, or drawn from inclusive (lo, hi) ranges
    with a generator seeded by the scene's seed (so a seed always gives the same scene).
    ``random_lanes`` lies in :data:`~stackelberg_env.scenarios.random.LANES_RANGE` ([2, 5]),
    ``random_vehicles`` (host included) in ``VEHICLES_RANGE`` ([2, 100])."""
    rng = None
    out = []
    for name, value, allowed in zip(("random_lanes", "random_vehicles"), shape, (LANES_RANGE, VEHICLES_RANGE)):
        check_random_size(name, value, allowed)
        if isinstance(value, int):
            out.append(value)
            continue
        rng = rng if rng is not None else np.random.default_rng([scene_seed, 7])
        out.append(int(rng.integers(value[0], value[1] + 1)))
    return out[0], out[1]


def next_scene_seed(rng: np.random.Generator | None, seed: object) -> tuple[np.random.Generator, int]:
    """Gymnasium's seeding rule: a seed re-seeds the generator (and is the scene's seed); without one
    the generator continues (seeded from the OS the first time) and draws the scene's seed."""
    seed = check_seed(seed)
    if seed is not None:
        return np.random.default_rng(seed), seed
    rng = rng if rng is not None else np.random.default_rng()
    return rng, int(rng.integers(0, 2**31 - 1))


def cycle_infos(
    world: World, rows: "Mapping[Any, int]", command: HostCommand, a_x: "Mapping[Any, float]", clipped: "Mapping[Any, bool]",
    crashed: "set[int] | frozenset[int]", host_off: bool, engaged: "set[int] | frozenset[int]",
    collision_cost: "np.ndarray | None" = None,
) -> dict:
    """The ``infos`` of every agent of ``rows`` (agent -> row of ``world``) after a step, in one pass.

    a_x, clipped : per agent; crashed, engaged : sets of rows; host_off : the host left the road;
    collision_cost : per row, the cost of a crash subtracted from the reward (None: all 0).
    """
    t = round(float(world.t), 9)
    lanes = world.lanes().tolist()
    others = world.other_lanes() if world.changing else lanes
    signals = world.signals()
    intention = list(command.intention)
    out = {}
    for agent, i in rows.items():
        info = {"t": t, "lane": lanes[i], "intention": list(intention), "collision": i in crashed, "action_clipped": bool(clipped.get(agent, False)), "a_x": float(a_x[agent])}
        info["signal"] = int(command.signal if i == 0 else signals[i])
        info["lanes"] = sorted({lanes[i], others[i]})
        info["collision_cost"] = 0.0 if collision_cost is None else float(collision_cost[i])
        if i == 0:
            info["a_y"] = float(command.a_y)
            info["off_road"] = bool(host_off)
        else:
            info["engaged"] = i in engaged
        out[agent] = info
    return out


def _config_of(config: Any, overrides: Mapping[str, Any]) -> EnvConfig:
    """The checked EnvConfig of ``raw_env(config, **overrides)``."""
    host = sorted(set(overrides) & set(HOST_KEYWORDS))
    if host:
        raise TypeError(
            f"raw_env() got the host keyword(s) {host}: the env does not play the host; give them to the layer that "
            "does: env(...), parallel_env(...), StackelbergWrapper(env, ...), run_episode(...) or play_episode(env, host=HostSpec(...))"
        )
    if config is None or isinstance(config, EnvConfig):
        return (config or EnvConfig()).replace(**overrides)
    if "scenario" in overrides:
        raise TypeError(f"raw_env() got the scenario twice: as config ({config!r}) and as scenario=")
    return EnvConfig().replace(scenario=config, **overrides)  # raw_env("case1"), as before the config object


class AgentSpacesMixin:
    """Spaces, action encoding and checks, and agent bookkeeping of :class:`raw_env`."""

    def _make_spaces(self, observer, follower_actions: str) -> None:
        self.observer = observer
        self._obs_space = observation_box(observer)
        self._host_space = host_action_box(self.game, self.mpc_config)
        self._follower_grid = self.game.follower_grid()
        self._follower_space = follower_action_space(self.game, follower_actions)
        self._spaces = {a: (self._host_space if is_host_agent(a) else self._follower_space) for a in self.possible_agents}
        self._obs_spaces = {a: self._obs_space for a in self.possible_agents}
        self._box_bounds: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    def observation_space(self, agent: str) -> spaces.Space:
        return self._obs_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space:
        return self._spaces[agent]

    @property
    def max_steps(self) -> int:
        return self._max_steps_arg if self._max_steps_arg is not None else self.scenario.n_steps

    # -- helpers -----------------------------------------------------------------

    def index_of(self, agent: str) -> int:
        """Row of ``agent`` in the current :attr:`world` arrays."""
        if agent not in self._index:
            raise ValueError(f"agent {agent!r} is not in the environment (alive: {list(self._index)})")
        return self._index[agent]

    @property
    def committed(self) -> HostCommand:
        """The host's decision committed in the current cycle (or the last one)."""
        return self._command

    def encode_follower_action(self, a_x: float, lane: int = 0) -> Any:
        """The action in a follower's space that applies acceleration ``a_x`` (the nearest grid index if
        discrete) and, in a layout with one, the lane command ``lane`` (-1 left, 0 keep, +1 right)."""
        return encode_follower_action(self._follower_space, self._follower_grid, a_x, lane)

    def encode_host_action(self, command: HostCommand) -> np.ndarray:
        """The host action [a_x, a_y, left, right] of ``command``, clipped to the space."""
        return encode_host_action(self._host_space, command)

    def label(self, agent: str) -> str:
        """``vehicle_2 (V2)``: the agent name and the scenario's vehicle name."""
        j = self.possible_agents.index(agent)
        return f"{agent} ({self.scenario.vehicles[j].name})"

    def _check_action(self, agent: str, action: Any) -> tuple[Any, bool]:
        space = self._spaces[agent]
        bounds = self._box_bounds.get(id(space))
        if bounds is None and isinstance(space, spaces.Box):
            bounds = self._box_bounds[id(space)] = box_bounds(space)
        return check_action(space, action, lambda: self.label(agent), self.clip_actions, bounds)



class BookkeepingMixin:
    """PettingZoo's reward and dead-agent bookkeeping of :class:`raw_env` without its scan of every
    agent at every step: rewards are non-zero only right after a cycle's physics step, and agents
    die only there."""

    def _clear_rewards(self) -> None:
        if self._rewards_set:
            super()._clear_rewards()
            self._rewards_set = False

    def _accumulate_rewards(self) -> None:
        if self._rewards_set:
            super()._accumulate_rewards()

    def _deads_step_first(self) -> str:
        return super()._deads_step_first() if self._any_done else self.agent_selection

    def _was_dead_step(self, action: Any) -> None:
        agent = self.agent_selection
        super()._was_dead_step(action)
        # keep the world consistent with the live agents: a removed vehicle leaves the road
        if agent in self._index and self.world is not None and not is_host_agent(agent) and self.agents:
            self._remove_vehicle(agent)

    def _remove_vehicle(self, agent: str) -> None:
        i = self._index.pop(agent)
        self.world = without_vehicle(self.world, i)
        self._index = {a: (j if j < i else j - 1) for a, j in self._index.items()}


class StepInfoMixin:
    """The infos and crash costs of a step of :class:`raw_env`."""

    def _infos(self, crashed: "set[int]" = frozenset(), host_off: bool = False, penalty: "np.ndarray | None" = None) -> dict:
        applied = {a: (self._command.a_x if a == HOST else self._pending.get(a, 0.0)) for a in self._index}
        if self.multi_host:
            applied.update({a: self.command_of(a).a_x for a in self.host_agents()})
            off = host_off if isinstance(host_off, dict) else {}
            infos = cycle_infos(self.world, self._index, self._command, applied, self._clipped, crashed, bool(off.get(0)), frozenset(), penalty)
            return self._hosts_infos(infos, self.world, off)
        engaged = engaged_followers(self.world, self._command.intention, self.game)
        return cycle_infos(self.world, self._index, self._command, applied, self._clipped, crashed, host_off, engaged, penalty)

    def _collision_costs(self, crashed: "set[int]", host_off: bool) -> np.ndarray:
        """Per row, what this step's crash costs (``collision_cost`` of the config): the vehicles in a
        crash, and the host if it left the road."""
        off = host_off if isinstance(host_off, dict) else {0: host_off}
        ended = set(crashed) | {j for j, o in off.items() if o}
        setting = self.config.collision_cost
        if setting == "bound":
            return collision_costs(self.world, ended, self.max_steps - self.steps, self.game, self.mpc_config.a_y_max, hosts=self.host_rows())
        return np.array([float(setting) if i in ended else 0.0 for i in range(self.world.n)])


class raw_env(StepInfoMixin, HostsMixin, AgentSpacesMixin, BookkeepingMixin, GlobalStateMixin, RenderMixin, AECEnv):
    """Stackelberg highway AEC environment (the module docstring is its card).

    Parameters
    ----------
    config : an :class:`~stackelberg_env.envs.config.EnvConfig` (None: :meth:`default_config`);
        as before the config object, a scenario may also be given here ("case1", a path, a Scenario)
    overrides : options of EnvConfig replacing the config's, e.g. ``raw_env(scenario="case3",
        styles={"V2": "aggressive"})`` (every keyword of earlier versions but the host's): scenario,
        styles, render_mode, render_options, follower_actions, clip_actions, max_steps,
        game_config, mpc_config, random_lanes, random_vehicles, follower_model, observation. An
        unknown keyword is a TypeError naming it. The host model (``host_model``, ``host_options``,
        ``infer_styles``, ``inference``) is chosen by the layer that plays the host:
        ``env(...)``, ``parallel_env(...)``, ``StackelbergWrapper(env, ...)``, ``run_episode(...)``.

    ``env.config`` is the checked config; ``env.game``, ``env.mpc_config``, ``env.scenario``,
    ``env.observer`` what the env was built with.
    """

    metadata = {"name": "stackelberg_highway_v0", "render_modes": list(RENDER_MODES), "render_fps": 10, "is_parallelizable": True}  # aec_to_parallel works (parallel_api_test); for the host-first semantics use envs.parallel.parallel_env

    @classmethod
    def default_config(cls) -> EnvConfig:
        """The options of an env made without any (highway-env's ``default_config()``)."""
        return EnvConfig()

    def __init__(self, config: "EnvConfig | str | Scenario | None" = None, **overrides: Any) -> None:
        super().__init__()
        self.config = cfg = _config_of(config, overrides)
        self.game, self.mpc_config = cfg.game_config, cfg.mpc_config
        self.render_mode, self.render_options = cfg.render_mode, cfg.render_options
        self.follower_actions, self.clip_actions = cfg.follower_actions, cfg.clip_actions
        self._random = isinstance(cfg.scenario, str) and cfg.scenario == "random"
        self._random_shape = (cfg.random_lanes, cfg.random_vehicles)
        self._styles = cfg.styles
        self._rng: np.random.Generator | None = None
        if self._random:
            largest = [r if isinstance(r, int) else max(r) for r in self._random_shape]
            self.scenario = get_scenario(random_scenario(0, *largest, n_hosts=cfg.random_hosts, road=cfg.random_road), cfg.styles, cfg.road)
        else:
            self.scenario = get_scenario(cfg.scenario, cfg.styles, cfg.road)
        check_dt(self.scenario, self.mpc_config)
        # the names from the last host on: resolve_follower_models takes every name after the first as a follower
        self.follower_models = resolve_follower_models(cfg.follower_model, [v.name for v in self.scenario.vehicles[self.scenario.n_hosts - 1 :]])
        self._max_steps_arg = cfg.max_steps
        self.possible_agents = agent_names(self.scenario.n_hosts, len(self.scenario.vehicles))
        self._make_spaces(make_observer(cfg.observation), cfg.follower_actions)
        self.world: World | None = None
        self._renderer = None
        self._checker: OutputCheck | None = None

    # -- AEC API -----------------------------------------------------------------

    def reset(self, seed: int | None = None, options: dict | None = None) -> None:
        """Start an episode. Seeds follow Gymnasium: ``reset(seed=s)`` seeds the generator (and,
        for ``scenario="random"``, draws the scene ``random_scenario(s)``); a later ``reset()``
        without a seed continues the generator, so it draws a new scene; a first reset without
        any seed takes one from the OS."""
        self._rng, scene_seed = next_scene_seed(self._rng, seed)
        if self._random:
            base = random_scenario(scene_seed, *random_size(self._random_shape, scene_seed), n_hosts=self.config.random_hosts, road=self.config.random_road)
            self.scenario = get_scenario(base, self._styles, self.config.road) if self._styles or self.config.road is not None else base
        self.world = world_from_scenario(self.scenario)
        self.agents = self.possible_agents[: len(self.scenario.vehicles)]
        self._index = {a: i for i, a in enumerate(self.agents)}
        self.rewards = {a: 0.0 for a in self.agents}
        self._cumulative_rewards = {a: 0.0 for a in self.agents}
        self.terminations = {a: False for a in self.agents}
        self.truncations = {a: False for a in self.agents}
        self._command = HostCommand()
        self._commands = {a: self._command for a in self.agents if is_host_agent(a)}
        self._pending: dict[str, float] = {}
        self._lane_commands: dict[str, int] = {}  # this cycle's followers' lane commands (lane layouts)
        self._clipped: dict[str, bool] = {}
        self.steps = 0
        self.applied_a_x: dict[str, float] = {}
        self._obs_rows: tuple | None = None  # (world, command, observer, game, build_all rows) of the followers' turn
        self._obs_views: list = []  # with several hosts: the rows of the last views observed
        self._rewards_set = False  # rewards hold a step's values (else they are all 0)
        self._any_done = False  # some agent in self.agents is terminated or truncated
        self.infos = self._infos()
        self._agent_selector = AgentSelector(self.cycle_order(self.agents))
        self.agent_selection = self._agent_selector.next()
        if not is_builtin(self.observer):
            self.observe(HOST)  # a broken custom observer fails here, naming itself, not in a learner

    def observe(self, agent: str) -> np.ndarray:
        """``agent``'s observation; a custom observer's output is checked (see :meth:`_output_check`)."""
        if self.world is None:
            raise RuntimeError("call reset() before observe()")
        c, w, i = self._command, self.world, self.index_of(agent)
        check = None if is_builtin(self.observer) else self._output_check()
        # a custom observer without its own build_all is asked one row at a time (each one checked)
        one_by_one = check is not None and not callable(getattr(self.observer, "build_all", None))
        if is_host_agent(agent) and self.multi_host:
            w, i, c = self.host_view_of(agent), 0, self.command_of(agent)
        elif self.multi_host:
            w, i, c, _ = self.follower_view(i)
        if is_host_agent(agent) or w.n < _BATCH_OBSERVATIONS_FROM or one_by_one:
            out = self.observer.build(w, i, c.intention, c.a_x, c.a_y, self.game)
            return out if check is None else check(out, f"{agent} at t = {w.t:g} s")
        # the followers all observe one snapshot under one commitment: every row at once, kept until
        # either changes (both are replaced, never mutated)
        kept = self._obs_rows
        if kept is None or kept[0] is not w or kept[1] is not c or kept[2] is not self.observer or kept[3] is not self.game:
            kept = next((k for k in self._obs_views if k[0] is w and k[1] is c and k[2] is self.observer and k[3] is self.game), None)
        if kept is None:
            rows = observe_all(self.observer, w, c.intention, c.a_x, c.a_y, self.game)
            if check is not None:
                check(rows, f"build_all at t = {w.t:g} s ({w.n} rows, one per vehicle, host first)", rows=w.n)
            kept = (w, c, self.observer, self.game, rows)
            self._obs_views = self._obs_views[-3:] + [kept] if self.multi_host else []  # one per host view
        self._obs_rows = kept
        return kept[4][i].copy()

    def _output_check(self) -> OutputCheck:
        """The :class:`OutputCheck` of the current custom observer (made once per observer: the
        observer may be replaced between calls)."""
        check = self._checker
        if check is None or check.observer is not self.observer:
            check = self._checker = OutputCheck(self.observer)
        return check

    def last(self, observe: bool = True):
        if self.world is None:
            raise RuntimeError("call reset() before last()")
        return super().last(observe)

    def step(self, action: Any) -> None:
        if self.world is None:
            raise RuntimeError("call reset() before step()")
        if not self.agents:
            raise RuntimeError("the episode is over (every agent is done): call reset() before step()")
        agent = self.agent_selection
        if self.terminations[agent] or self.truncations[agent]:
            if action is not None:
                raise ValueError(f"{agent} is done (terminated or truncated): step it with None, got {action!r}")
            self._was_dead_step(action)
            return
        value, clipped = self._check_action(agent, action)
        self._clipped[agent] = clipped
        self._cumulative_rewards[agent] = 0.0
        if is_host_agent(agent):
            lane = int(self.world.lanes()[self._index[agent]])
            left = bool(value[2] > 0.5) and lane > 1
            right = bool(value[3] > 0.5) and lane < self.world.road.n_lanes
            self._commands[agent] = command = HostCommand(float(value[0]), float(value[1]), left, right)
            if agent == HOST:
                self._command = command
        else:
            accel, lane = decode_follower_action(value, self._follower_grid, self.follower_actions)
            self._pending[agent] = accel
            if lane is not None:
                self._lane_commands[agent] = lane
        if self._agent_selector.is_last():
            self._advance()
        else:
            self._clear_rewards()
        self.agent_selection = self._agent_selector.next()
        self._deads_step_first()
        self._accumulate_rewards()

    def _advance(self) -> None:
        w = cycle_lane_changes(self, self.world, self._lane_commands)
        a_x = np.zeros(w.n)
        for agent, i in self._index.items():
            a_x[i] = self.command_of(agent).a_x if is_host_agent(agent) else self._pending.get(agent, 0.0)
        if self.multi_host:
            w = advance_hosts(w, a_x, {self._index[a]: self.command_of(a).a_y for a in self.host_agents()}, self.scenario.dt)
        else:
            w = advance(w, a_x, self._command.a_y, self.scenario.dt)
        self.world = w
        self.steps += 1
        self.applied_a_x = dict(zip(self._index, a_x[list(self._index.values())].tolist()))
        ended_lane = set(lane_end_hits(w))  # reaching a lane's end counts as a crash (issue 26)
        crashed = {i for pair in collisions(w) for i in pair} | ended_lane
        hosts = self.host_rows()
        off = {j: off_road(w, j) for j in hosts}
        game_over = any(off.values()) or any(j in crashed for j in hosts)
        host_off = off if self.multi_host else off[0]
        penalty = self._collision_costs(crashed, host_off)
        step_rewards = self._hosts_rewards(w, a_x, cycle_rewards) if self.multi_host else cycle_rewards(w, self._command, a_x, self.game)
        rewards = (step_rewards - penalty).tolist()
        truncated = self.steps >= self.max_steps
        for agent, i in self._index.items():
            self.rewards[agent] = rewards[i]
            # Gymnasium's meaning: terminated = a terminal state (a crash, the game over); truncated =
            # cut by the step limit only, so a crash on the last step is a termination
            self.terminations[agent] = ended = bool(game_over or i in crashed)
            self.truncations[agent] = truncated and not ended
        self.infos.update(self._infos(crashed, host_off, penalty))
        if w.road.geometry is not None and w.road.geometry.spans:  # a road with lanes that end
            for agent, i in self._index.items():
                self.infos[agent]["lane_end"] = i in ended_lane
        self._rewards_set = True
        live = [a for a in self.agents if not (self.terminations[a] or self.truncations[a])]
        self._any_done = len(live) < len(self.agents)
        self._agent_selector.reinit(self.cycle_order(live if live else self.agents))
        self._pending = {}
        self._lane_commands = {}

def env(config: "EnvConfig | str | Scenario | None" = None, **kwargs: Any) -> AECEnv:
    """:class:`raw_env` ``(config, **kwargs)`` in PettingZoo's order-enforcing wrapper. The host
    keywords (``host_model``, ``host_options``, ``infer_styles``, ``inference``) are kept on it as
    ``host_spec`` (a :class:`~stackelberg_env.envs.host_spec.HostSpec`), the host model of a
    :class:`~stackelberg_env.envs.host_wrapper.StackelbergWrapper` put around it."""
    host, rest = HostSpec.split(kwargs)
    wrapped = wrappers.OrderEnforcingWrapper(raw_env(config, **rest))
    wrapped.host_spec = host
    return wrapped
