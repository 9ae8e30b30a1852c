"""The single-scene reference of the vector env's equality tests: one scene of the AEC env played
cycle by cycle (host by its model through CycleLoop, built-in followers by FollowerDriver, as
run_episode plays them), every cycle recorded from the env's own state."""

from __future__ import annotations

import numpy as np

from stackelberg_env.envs.aec import HOST, raw_env
from stackelberg_env.envs.cycle import CycleLoop
from stackelberg_env.envs.driving import FollowerDriver
from stackelberg_env.envs.host_spec import HostSpec
from stackelberg_env.vector.hosts import ScriptedHost, scripted_command


def host_policy(env, host_model="scripted", host_options=None):
    if host_model == "scripted":
        return ScriptedHost(scripted_command(host_options))
    return HostSpec(model=host_model, options=host_options or {}).make(env.game, env.mpc_config)


def _snapshot(env):
    w = env.world
    rows = {a: i for a, i in env._index.items()}
    return {"t": w.t, "x": w.x.copy(), "y": w.y.copy(), "v": w.v.copy(), "phi": w.phi.copy(), "agents": list(rows)}


def play(scenario, seed, cycles, host_model="scripted", host_options=None, episodes=1, **kwargs):
    """[(observations after the host's decision {agent: obs}, then per cycle {world, rewards,
    terminations, truncations, observations})] for ``episodes`` episodes (the first with ``seed``,
    the next continuing the generator, as the vector env's autoreset does)."""
    env = raw_env(scenario=scenario, **kwargs)
    host = host_policy(env, host_model, host_options)
    driver = FollowerDriver(env)
    out = []
    for e in range(episodes):
        env.reset(seed=seed if e == 0 else None)
        host.reset()
        cycles_rec = []
        record = lambda: cycles_rec.append({  # noqa: E731
            **_snapshot(env), "rewards": dict(env.rewards), "terminations": dict(env.terminations), "truncations": dict(env.truncations),
        })
        loop = CycleLoop(env, host, on_cycle_end=record)
        loop.host_turns()
        first = {a: env.observe(a) for a in env.agents}
        while env.agents and len(cycles_rec) < cycles:
            agent = env.agent_selection
            if env.terminations[agent] or env.truncations[agent]:
                env.step(None)
            elif agent == HOST:
                before = len(cycles_rec)
                loop.host_turn()
                if before:
                    cycles_rec[-1]["observations"] = {a: env.observe(a) for a in env.agents}
            else:
                loop.step(driver.action(agent))
        out.append((first, cycles_rec))
    return out


def scene_rows(venv, k):
    """Column -> agent name of scene k's present columns."""
    return [venv.possible_agents[c] for c in venv.fleet.rows(k)]


def assert_same(a, b, what):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape and a.tobytes() == b.tobytes(), f"{what}: {a!r} != {b!r}"
