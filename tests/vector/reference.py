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


def host_policy(env, host_model="scripted", host_options=None, infer_styles=False):
    if host_model == "scripted":
        return ScriptedHost(scripted_command(host_options))
    return HostSpec(model=host_model, options=host_options or {}, infer_styles=infer_styles).make(env.game, env.mpc_config)


def _snapshot(env):
    w = env.world
    rows = {a: i for a, i in env._index.items()}
    return {"t": w.t, "x": w.x.copy(), "y": w.y.copy(), "v": w.v.copy(), "phi": w.phi.copy(), "agents": list(rows)}


def play(scenario, seed, cycles, host_model="scripted", host_options=None, episodes=1, actions=None, plugged=None, infer_styles=False, **kwargs):
    """[(observations after the host's decision {agent: obs}, then per cycle {world, rewards,
    terminations, truncations, observations})] for ``episodes`` episodes (the first with ``seed``,
    the next continuing the generator, as the vector env's autoreset does). actions(cycle, agent):
    the followers' actions (None: the built-in drivers)."""
    env = raw_env(scenario=scenario, **kwargs)
    host = host_policy(env, host_model, host_options, infer_styles)
    driver = FollowerDriver(env, plugged)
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
                loop.step(driver.action(agent) if actions is None else actions(len(cycles_rec), agent))
        out.append((first, cycles_rec))
    return out


def scene_rows(venv, k):
    """Column -> agent name of scene k's present columns."""
    return [venv.possible_agents[c] for c in venv.fleet.rows(k)]


def assert_same(a, b, what):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape and a.tobytes() == b.tobytes(), f"{what}: {a!r} != {b!r}"


def record_vector(venv, seed, cycles, actions=None):
    """Per scene, its episodes as the vector env played them: [(first observations {agent: obs},
    [per cycle {x, y, v, phi, rewards, terminations, truncations, observations}])]."""
    obs, info = venv.reset(seed=seed)
    k_n = venv.num_envs
    episodes = [[(_obs_of(venv, obs, info["agent_mask"], k), [])] for k in range(k_n)]
    for step in range(cycles):
        act = None if actions is None else actions(step, obs, info)
        obs, r, te, tr, info = venv.step(act)
        ended = list(info.get("final_scenes", []))
        for k in range(k_n):
            acted = info["acted"][k]
            names = [venv.possible_agents[c] for c in np.flatnonzero(acted)]
            if k in ended:
                j = ended.index(k)
                w = info["final_world"][j]
                final_obs = _obs_of(venv, info["final_observation"][j], info["final_agent_mask"][j], None)
            else:
                w = venv.world(k)
                final_obs = _obs_of(venv, obs, info["agent_mask"], k)
            cols = [venv.possible_agents.index(a) for a in names]
            rec = {"t": w.t, "x": w.x.copy(), "y": w.y.copy(), "v": w.v.copy(), "phi": w.phi.copy(),
                   "rewards": dict(zip(names, r[k, cols].tolist())), "terminations": dict(zip(names, te[k, cols].tolist())),
                   "truncations": dict(zip(names, tr[k, cols].tolist()))}
            if k not in ended or any(not (rec["terminations"][a] or rec["truncations"][a]) for a in names):
                rec["observations"] = final_obs
            episodes[k][-1][1].append(rec)
            if k in ended:
                episodes[k].append((_obs_of(venv, obs, info["agent_mask"], k), []))
    return episodes


def _obs_of(venv, obs, mask, k):
    o, m = (obs, mask) if k is None else (obs[k], mask[k])
    return {venv.possible_agents[c]: o[c] for c in np.flatnonzero(m)}


def compare(vector_eps, reference_eps, label):
    """Every cycle of every episode the reference played equals the vector env's, bit for bit;
    returns the number of cycles compared."""
    n = 0
    for e, ((v_first, v_cycles), (r_first, r_cycles)) in enumerate(zip(vector_eps, reference_eps)):
        assert sorted(v_first) == sorted(r_first), f"{label} episode {e}: agents {sorted(v_first)} != {sorted(r_first)}"
        for a in r_first:
            assert_same(v_first[a], r_first[a], f"{label} episode {e} first observation of {a}")
        for c, (vr, rr) in enumerate(zip(v_cycles, r_cycles)):
            where = f"{label} episode {e} cycle {c}"
            assert vr["t"] == rr["t"], f"{where}: t {vr['t']} != {rr['t']}"
            for name in ("x", "y", "v", "phi"):
                assert_same(vr[name], rr[name], f"{where} {name}")
            for what in ("rewards", "terminations", "truncations"):
                assert vr[what] == rr[what], f"{where} {what}: {vr[what]} != {rr[what]}"
            if "observations" in rr:
                assert sorted(vr["observations"]) == sorted(rr["observations"]), f"{where}: observed agents differ"
                for a, o in rr["observations"].items():
                    assert_same(vr["observations"][a], o, f"{where} observation of {a}")
            n += 1
    return n
