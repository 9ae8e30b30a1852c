"""``stackelberg-sim``: reproduce the paper, run one episode, show the game, benchmark the planner.

    stackelberg-sim reproduce --out DIR [--workers N]   Cases 1-3 under every style setting of Section VI
    stackelberg-sim run case1 --style V2=aggressive [--follower V2=mypol:policy | V2=./mypol.py:policy | V2=model.zip]
                        [--json FILE [--trajectory]] [--video out.gif]
                        [--host-model NAME | module:factory] [--follower-model NAME | ./file.py:factory]
                        [--observation TYPE] [--duration SECONDS] [--set game.X=VALUE | mpc.X=VALUE]
                        [--follower-lane-changes]
    stackelberg-sim demo                     Table I equilibrium and a Case-1 decision per style
    stackelberg-sim bench [--json FILE] [--quick]   MPC planner, closed loop and environment benchmark
    stackelberg-sim sweep SPEC.toml --out DIR [--backend local|ray]   phase diagrams of outcomes
    stackelberg-sim compare --out DIR [--host-models A,B] [--scenes SPEC]   host models x follower models, paired

Exit codes: 0 done; 2 bad input (one ``error:`` line on stderr naming the option or the file,
before any work where it can be seen before); 130 interrupted (Ctrl-C); 1 the run failed: a plugged-in ``--follower``
policy raised or returned no finite action during the episode (one ``error:`` line naming the
vehicle, the cycle and the time; with --json the run up to that cycle is written, with
``"stopped"`` saying who failed, when and how, and the trajectory of the completed cycles), or an
unexpected internal error (one line, please report it; ``STACKELBERG_DEBUG=1`` shows its traceback).

The run file (--json) is strict JSON (:mod:`stackelberg_env.strict_json`) with ``produced_by``;
a number that could not be measured is ``null``: ``min_gap_m`` when no vehicle ever shared the
host's lane (no gap to measure), a vehicle's x, y, v, phi, a_x in the trajectory once it has left.
``min_ttc_s`` is 999 when the host never closed in on a vehicle in its lane.

Security: ``--follower``, ``--host-model`` and ``--follower-model`` run user content with the
user's rights: ``module:fn`` imports the module (sys.path first, then the current folder),
``./file.py:fn`` executes the file, ``NAME=model.zip`` is unpickled by Stable-Baselines3 and
``NAME=rllib:DIR`` by RLlib. A TOML scenario is parsed as data only (tomllib).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from stackelberg_env.experiments.reproduce import OBSTACLE_OF_CASE, REPRODUCTION_RUNS, format_table, reproduce

__all__ = ["main", "REPRODUCTION_RUNS", "OBSTACLE_OF_CASE", "format_table"]

def _parse_pairs(items: "list[str] | None", option: str, example: str, what: str = "vehicle") -> dict[str, str]:
    """{name: value} from ``NAME=VALUE`` items of ``option`` (``what`` the names are: vehicles, or
    keys for --set); a name given twice is refused."""
    out: dict[str, str] = {}
    for item in items or []:
        if "=" not in item:
            raise ValueError(f"{option} expects NAME=VALUE (e.g. {example}), got {item!r}")
        k, v = (part.strip() for part in item.split("=", 1))
        if not k:
            raise ValueError(f"{option} {item!r}: the {what} name before '=' is empty")
        if k in out:
            raise ValueError(f"{option} {k} is given twice ({k}={out[k]}, {item}); give each {what} once")
        out[k] = v
    return out


def _parse_styles(items: list[str] | None) -> dict[str, str]:
    return _parse_pairs(items, "--style", "V2=aggressive")


def _nonempty(path: str, option: str) -> Path:
    if not isinstance(path, str) or not path.strip():
        raise ValueError(f"{option} is empty; give a path")
    return Path(path)


def _existing_ancestor_is_folder(p: Path, option: str) -> None:
    """Refuse ``p`` when the nearest of its folders that exists is a file."""
    for parent in p.parents:
        if parent.exists():
            if not parent.is_dir():
                raise ValueError(f"{option} {p}: {parent} is a file, not a folder")
            return


def writable_file(path: str, option: str) -> Path:
    """``path`` as a file we can write, checked (and its folder created) before any work is done.

    The check opens the file for appending (an existing file is left as it is; a new one is
    created and removed again), so a path the system refuses (``/proc/x.gif``) fails here.
    """
    p = _nonempty(path, option)
    _existing_ancestor_is_folder(p, option)
    parent = p.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"{option} {p}: cannot create folder {parent}: {exc.strerror}") from None
    if p.is_dir():
        raise ValueError(f"{option} {p} is a folder; give a file name")
    existed = p.exists()
    try:
        with open(p, "ab"):
            pass
    except OSError as exc:
        raise ValueError(f"{option} {p}: cannot write it: {exc.strerror}") from None
    if not existed:
        p.unlink()
    return p


def writable_dir(path: str, option: str) -> Path:
    """``path`` as a folder we can write into, created if needed, checked before any work is done."""
    p = _nonempty(path, option)
    if p.exists() and not p.is_dir():
        raise ValueError(f"{option} {p} is a file, not a folder")
    _existing_ancestor_is_folder(p, option)
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"{option} {p}: cannot create it: {exc.strerror}") from None
    import tempfile

    try:
        with tempfile.TemporaryFile(dir=p):
            pass
    except OSError as exc:
        raise ValueError(f"{option} {p} is not writable: {exc.strerror}") from None
    return p



def cmd_reproduce(args: argparse.Namespace) -> int:
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers must be an integer >= 1 (processes), got {args.workers}")
    out = writable_dir(args.out, "--out")
    summary = reproduce(out, quiet=args.quiet, workers=args.workers, fmt=args.format)
    print(format_table(summary["runs"]))
    print(f"\n{len(summary['runs'])} episodes in {summary['elapsed_s']:.1f} s; wrote {out / 'summary.json'} and {len(summary['figures'])} figures to {out}/")
    return 0

def _run_styles(tr, scenario: str, styles: dict[str, str]) -> dict[str, str]:
    """The styles the printed table shows: for a built-in case the ones given with --style (the
    others are the case's own, as in the paper's tables); for a random scene or a scenario file
    every follower's style, read from the scenario the episode ran."""
    if scenario in ("case1", "case2", "case3"):
        return dict(styles)
    return {v.name: v.driving_style.name for v in tr.scenario.vehicles[tr.scenario.n_hosts :]}


def _trajectory_json(tr) -> dict:
    """The per-cycle record of a run as plain JSON (NaN -> null once a vehicle has left)."""
    def num(value: float) -> "float | None":
        return None if value != value else round(float(value), 6)

    def vehicle(k: int, j: int) -> dict:
        row = {"x": num(tr.x[k, j]), "y": num(tr.y[k, j]), "v": num(tr.v[k, j]), "phi": num(tr.phi[k, j]), "a_x": num(tr.a_x[k, j])}
        if tr.lanes is not None:  # the lane of its centre and its turn signal; lane 0 once it has left
            row.update(lane=int(tr.lanes[k, j]), signal=int(tr.signals[k, j]))
        return row

    steps = []
    for k in range(len(tr.t)):
        steps.append({
            "t": round(float(tr.t[k]), 6),
            "vehicles": {n: vehicle(k, j) for j, n in enumerate(tr.names)},
            "host": {
                "alpha": int(tr.alpha[k]), "turn_signal": int(tr.turn_signal[k]), "lane": int(tr.host_lane[k]), "intention": list(tr.intention[k]),
                "a_y": round(float(tr.host_a_y[k]), 6), "plan_source": tr.plan_source[k], "predicted_responses": dict(tr.predicted_responses[k]),
            },
        })
    return {
        "conventions": "lane 1 = leftmost; alpha -1 = change left, 0 = keep lane, +1 = change right; intention: announced sides (-1 left, +1 right); SI units (m, m/s, rad, m/s^2); x, y, v, phi, lane and signal (-1 left, 0 none, +1 right) at the start of each cycle, a_x applied during it",
        "names": list(tr.names), "styles": list(tr.styles), "dt": tr.scenario.dt, "steps": steps,
    }


def _print_host_steps(tr, print_every: float) -> None:
    """The host's state and decision every ``print_every`` seconds."""
    print("lane 1 = leftmost; alpha: -1 change left, 0 keep lane, +1 change right; intent: sides the host announces (L/R)")
    every = max(1, int(round(print_every / tr.scenario.dt)))
    print(f"{'t [s]':>6} {'X [m]':>7} {'Y [m]':>6} {'v [m/s]':>7} {'a_x':>5} {'a_y':>5} {'alpha':>5} {'intent':>7} lane plan")
    for k in range(0, len(tr.t), every):
        intent = ",".join({-1: "L", 1: "R"}[s] for s in tr.intention[k]) or "-"
        print(
            f"{tr.t[k]:6.1f} {tr.x[k, 0]:7.1f} {tr.y[k, 0]:6.2f} {tr.v[k, 0]:7.2f} {tr.a_x[k, 0]:5.1f} {tr.host_a_y[k]:5.2f} {int(tr.alpha[k]):5d} {intent:>7} {int(tr.host_lane[k]):4d} {tr.plan_source[k]}"
        )


def _print_final_beliefs(final: dict) -> None:
    shown = (f"{n} {max(b, key=b.get)} {max(b.values()):.2f}" if max(b.values()) > min(b.values()) else f"{n} undecided" for n, b in final.items())
    print("inferred styles at the end (MAP, probability): " + ", ".join(shown))


def _check_run_numbers(args: argparse.Namespace) -> None:
    """--print-every, --seed and --k, checked before any work."""
    import math

    if not (math.isfinite(args.print_every) and args.print_every > 0):
        raise ValueError(f"--print-every must be a finite number > 0 (seconds of simulated time), got {args.print_every}")
    if args.seed < 0:
        raise ValueError(f"--seed must be an integer >= 0, got {args.seed}")
    if args.k is not None and args.host_model != "level-k":
        raise ValueError(f"--k is the reasoning depth of the level-k host: it applies only with --host-model level-k, not {args.host_model}")
    if args.k is not None and not 1 <= args.k <= MAX_K:
        raise ValueError(f"--k must be an integer in [1, {MAX_K}], got {args.k}")


MAX_K = 100  # the CLI's bound on --k: each level is one more best-response round in every decision


def _check_video_every(every: int, env) -> None:
    """--video-every within [1, N]: at least one frame of the episode, at least MIN_FPS frames/s."""
    from stackelberg_env.viz.video import MIN_FPS

    cycles = int(env.max_steps)
    most = max(1, min(cycles, int(1.0 / (MIN_FPS * env.scenario.dt) + 1e-9)))
    if not 1 <= every <= most:
        raise ValueError(
            f"--video-every must be an integer in [1, {most}] (cycles per frame; the episode has {cycles} cycles of "
            f"{env.scenario.dt:g} s and a video needs >= {MIN_FPS:g} frames/s), got {every}"
        )


def _check_follower_names(specs: dict[str, str], env) -> None:
    """Every --follower vehicle is a follower of the scene (checked before any policy is loaded)."""
    names = [v.name for v in env.scenario.vehicles]
    agents = list(env.possible_agents)
    for name in specs:
        if name not in names[1:] and name not in agents[1:]:
            raise ValueError(f"--follower {name}: scenario {env.scenario.name!r} has no follower {name!r}; followers are {names[1:]}")


def _guard_followers(followers: dict, specs: dict[str, str], env) -> dict:
    """Every plugged-in policy wrapped so that its failure names the vehicle, the cycle and the time."""
    from stackelberg_env.integrations.guard import GuardedPolicy

    def clock() -> "tuple[int, float]":
        return int(env.steps), float(env.world.t) if env.world is not None else 0.0

    return {name: GuardedPolicy(p, name, specs[name], clock) for name, p in followers.items()}


def _make_env(args: argparse.Namespace, styles: dict[str, str], video: bool):
    from stackelberg_env.envs.aec import raw_env

    game, mpc = args.configs
    return raw_env(
        scenario=args.scenario, styles=styles, follower_model=args.follower_model, game_config=game, mpc_config=mpc,
        observation=args.observation_spec, max_steps=_max_steps(args.duration, mpc.dt), follower_lane_changes=args.follower_lane_changes,
        road=parse_road(args.road),
        render_mode="rgb_array" if video else None, render_options=({"field": True} if args.video_field else None) if video else None,
    )


def parse_road(text: "str | None") -> "dict | None":
    """``--road``: a JSON object of :func:`planners.road.road_from_spec` ('{"curvature": 0.002}') or
    ``KEY=NUMBER`` pairs separated by commas (``curvature=0.002,length=2000``); None: the scenario's
    road. A bad value is a ValueError naming --road."""
    import json

    if text is None:
        return None
    text = text.strip()
    try:
        if text.startswith("{"):
            spec = json.loads(text)
            if not isinstance(spec, dict):
                raise ValueError("not an object")
        else:
            spec = {}
            for item in text.split(","):
                key, sep, value = item.partition("=")
                if not sep:
                    raise ValueError(f"{item!r} is not KEY=NUMBER")
                spec[key.strip()] = float(value)
    except ValueError as exc:
        raise ValueError(f"--road must be a JSON object such as '{{\"curvature\": 0.002}}' or KEY=NUMBER pairs such as curvature=0.002, got {text!r} ({exc})") from None
    from planners.road import road_from_spec

    try:
        road_from_spec({k: v for k, v in spec.items() if k != "lanes"}, 5, 3.5)  # the keys and numbers now; the lanes with the scenario
    except ValueError as exc:
        raise ValueError(f"--road: {str(exc).removeprefix('road: ')}") from None
    return spec


def _host_spec(args: argparse.Namespace):
    """The host model of ``run`` (--host-model, --k, --infer-styles)."""
    from stackelberg_env.envs.host_spec import HostSpec

    return HostSpec(args.host_model, {"k": args.k} if args.k is not None else {}, args.infer_styles)


MAX_DURATION_S = 3600.0  # the CLI's bound on --duration, as a scenario file's duration_s


def _max_steps(duration: "float | None", dt: float) -> "int | None":
    """--duration [s] as the episode's cycle limit (None: the scenario's own duration); checked."""
    import math

    if duration is None:
        return None
    if not (math.isfinite(duration) and dt <= duration <= MAX_DURATION_S):
        raise ValueError(f"--duration must be a number of seconds in [{dt:g}, {MAX_DURATION_S:g}] (one cycle of {dt:g} s at least), got {duration}")
    return max(1, int(round(duration / dt)))


def _parse_set(items: "list[str] | None"):
    """(GameConfig, MPCConfig) from ``--set game.X=VALUE`` / ``--set mpc.X=VALUE`` items: the sweep
    spec's keys and checks (:func:`stackelberg_env.experiments.sweep_spec.config_overrides`); VALUE
    is read as a TOML value (``4``, ``2.5``, ``true``, ``"text"``), else as a bare string."""
    import tomllib

    from stackelberg_env.experiments.sweep_spec import config_overrides

    values: dict = {}
    for key, text in _parse_pairs(items, "--set", "game.cost.l_v=4", what="key").items():
        try:
            values[key] = tomllib.loads(f"v = {text}")["v"]
        except tomllib.TOMLDecodeError:
            values[key] = text
        try:
            config_overrides({key: values[key]})
        except ValueError as exc:
            raise ValueError(f"--set {key}={text}: {exc}") from None
    try:
        return config_overrides(values)
    except ValueError as exc:  # a combination (e.g. mpc.n_c above mpc.n_p)
        raise ValueError(f"--set: {exc}") from None


def _check_dt(scenario, mpc) -> None:
    """The scenario's sampling time is the planner's (a ``--set mpc.dt`` that differs is refused)."""
    if abs(scenario.dt - mpc.dt) > 1e-12:
        raise ValueError(f"--set mpc.dt={mpc.dt:g}: scenario {scenario.name!r} samples at dt = {scenario.dt:g} s; mpc.dt must be the same")


def _parse_observation(text: str):
    """--observation NAME or a JSON object ({"type": "occupancy_grid", "cells": 12}), checked."""
    import json

    from stackelberg_env.observations import observation_spec

    spec = text
    if text.lstrip().startswith("{"):
        try:
            spec = json.loads(text)
        except ValueError as exc:
            raise ValueError(f"--observation {text}: not a JSON object ({exc})") from None
    try:
        observation_spec(spec)
    except (ValueError, TypeError) as exc:
        raise ValueError(f"--observation {text}: {_one_line(exc)}") from None
    return spec


def _plug_in_models(args: argparse.Namespace) -> None:
    """--host-model / --follower-model given as module:factory or ./file.py:factory: loaded and
    registered under that name (:mod:`stackelberg_env.integrations.models`; this runs user code)."""
    from stackelberg_env.integrations.models import is_model_spec, load_follower_model, load_host_model

    if is_model_spec(args.host_model):
        load_host_model(args.host_model)
    if is_model_spec(args.follower_model):
        load_follower_model(args.follower_model)


def _follower_specs(items: "list[str] | None") -> dict[str, str]:
    return _parse_pairs(items, "--follower", "V2=mypol:policy")


def _stopped_run(failure, args: argparse.Namespace, styles: dict[str, str], specs: dict[str, str]) -> dict:
    """The run file of an episode a policy stopped: the outcome up to the failing cycle, its
    trajectory, and ``"stopped"`` (who failed, when, how)."""
    from stackelberg_env.rollout.metrics import summarize

    tr = failure.partial_trajectory
    cycles = 0 if tr is None else len(tr.t)
    run = summarize(tr, tr.scenario.name, _run_styles(tr, args.scenario, styles)) if cycles else {"case": args.scenario, "styles": dict(styles)}
    run.update(followers=specs, stopped=failure.as_dict(), cycles_completed=cycles)
    if tr is not None:
        run["trajectory"] = _trajectory_json(tr)
    return run


def cmd_run(args: argparse.Namespace) -> int:
    """One episode (see the module docstring). Exit 0 when it ran to its end, 2 for bad input
    (before the run), 1 when a plugged-in policy failed during it (one ``error:`` line naming the
    vehicle, the cycle and the time; with --json the run up to there, ``"stopped"`` saying why)."""
    from stackelberg_env.integrations.guard import PolicyFailure
    from stackelberg_env.integrations.sb3 import parse_follower_specs
    from stackelberg_env.scenarios import get_scenario

    json_path = writable_file(args.json, "--json") if args.json is not None else None
    if args.trajectory and json_path is None:
        raise ValueError("--trajectory adds the per-step record to the --json file: give --json FILE too")
    _check_run_numbers(args)
    args.configs = _parse_set(args.set)
    args.observation_spec = _parse_observation(args.observation)
    _max_steps(args.duration, args.configs[1].dt)
    _plug_in_models(args)
    video_path = None
    if args.video is not None:
        from stackelberg_env.viz.video import check_video_path

        check_video_path(_nonempty(args.video, "--video"))
        video_path = writable_file(args.video, "--video")
    styles = _parse_styles(args.style)
    if args.scenario != "random":
        _check_dt(get_scenario(args.scenario, styles, parse_road(args.road)), args.configs[1])  # a bad name, file, style or road fails here, before any work
    env = _make_env(args, styles, video_path is not None)
    from stackelberg_env.rollout.episode import host_for

    host_for(env, {}, anticipate=False, host=_host_spec(args))  # the host model and its options fail here, before any policy loads
    if video_path is not None:
        _check_video_every(args.video_every, env)
    specs = _follower_specs(args.follower)
    _check_follower_names(specs, env)
    followers = _guard_followers(parse_follower_specs(args.follower), specs, env)
    try:
        tr, frames = _play(env, args, followers, video_path)
    except PolicyFailure as failure:
        print(f"error: {failure}".splitlines()[0], file=sys.stderr)
        _save_partial_video(failure, video_path, env.scenario.dt * args.video_every)
        if json_path is not None:
            _write_run(json_path, _stopped_run(failure, args, styles, specs), args, env.scenario)
            print(f"wrote {json_path} (the run up to cycle {failure.cycle}, stopped: the policy of {failure.vehicle} failed)")
        return 1
    _report_run(tr, args, styles, specs, json_path)
    if video_path is not None:
        print(f"wrote {video_path} ({len(frames)} frames)")
    return 0


def _save_partial_video(failure, video_path: "Path | None", frame_dt: float) -> None:
    """The video of the cycles before a policy failed (when --video was asked and a frame exists)."""
    frames = getattr(failure, "partial_frames", None)
    if video_path is None or not frames:
        return
    from stackelberg_env.viz.video import save_video

    save_video(frames, video_path, fps=1.0 / frame_dt)
    print(f"wrote {video_path} ({len(frames)} frames, up to cycle {failure.cycle})")


def _play(env, args: argparse.Namespace, followers: dict, video_path: "Path | None"):
    from stackelberg_env.rollout.episode import play_episode

    anticipate = not args.no_anticipate
    if video_path is None:
        return play_episode(env, followers, seed=args.seed, anticipate=anticipate, host=_host_spec(args)), []
    from stackelberg_env.viz.video import record_env_episode, save_video

    tr, frames = record_env_episode(env, followers, seed=args.seed, every=args.video_every, anticipate=anticipate, host=_host_spec(args))
    save_video(frames, video_path, fps=1.0 / (tr.scenario.dt * args.video_every))
    return tr, frames


def _write_run(path: Path, run: dict, args: argparse.Namespace, scenario=None) -> None:
    """The run file, strict JSON with ``produced_by`` and ``provenance`` (versions, configuration,
    the scenario that ran, the reset seed, the run's options)."""
    from stackelberg_env.provenance import provenance
    from stackelberg_env.strict_json import write_json

    options = {
        "host_model": args.host_model, "k": args.k, "follower_model": args.follower_model, "infer_styles": args.infer_styles,
        "anticipate": not args.no_anticipate, "followers": dict(_follower_specs(args.follower)),
        "observation": args.observation_spec, "duration_s": args.duration, "set": list(args.set or []), "follower_lane_changes": args.follower_lane_changes,
    }
    game, mpc = args.configs
    prov = provenance(game=game, mpc=mpc, scenario=scenario if scenario is not None else args.scenario, seeds={"reset_seed": args.seed})
    prov["options"] = options
    write_json(path, run, producer=f"stackelberg-sim run {args.scenario}", provenance=prov)


def _report_run(tr, args: argparse.Namespace, styles: dict[str, str], specs: dict[str, str], json_path: "Path | None") -> None:
    """Print the host's steps and the outcome table; write the run file (``min_gap_m`` and the
    other numbers are ``null`` where there was nothing to measure, e.g. no vehicle ever shared the
    host's lane)."""
    from stackelberg_env.rollout.metrics import summarize

    _print_host_steps(tr, args.print_every)
    run = summarize(tr, tr.scenario.name, _run_styles(tr, args.scenario, styles))
    if specs:
        run["followers"] = specs
    print()
    print(format_table([run]))
    if specs:
        how = "the host queries them for its anticipation" if not args.no_anticipate else "the host assumes their styles (--no-anticipate)"
        print("followers plugged in: " + ", ".join(f"{n}={s}" for n, s in specs.items()) + f"; {how}")
    if args.trajectory:
        run["trajectory"] = _trajectory_json(tr)
    if tr.style_posterior:
        _print_final_beliefs(tr.style_posterior[-1])
    if json_path is not None:
        _write_run(json_path, run, args, tr.scenario)
        print(f"wrote {json_path}")


def cmd_demo(args: argparse.Namespace) -> int:
    from planners.game import Car, Follower, Side, Situation, decide, solve_matrix_game
    from styles import get_style

    host = [[1, 3], [2, 4]]
    obstacle = [[6, 4], [3, 5]]
    r = solve_matrix_game(host, obstacle)
    rows, cols = ("Change Lane", "Stay"), ("Accelerate", "Decelerate")
    print("Table I: costs (host, obstacle); rows: the host's action, columns: the obstacle vehicle's action")
    print("  " + f"{'host / obstacle':16} " + "  ".join(f"{c:>10}" for c in cols))
    for i, row in enumerate(rows):
        print(f"  {row:16} " + "  ".join(f"{'(%d, %d)' % (host[i][j], obstacle[i][j]):>10}" for j in range(2)))
    print(f"Stackelberg equilibrium: host {rows[r.leader_action]}, obstacle {cols[r.follower_action]}, costs ({r.leader_cost:g}, {r.follower_cost:g})\n")
    print("Case-1-like situation: host 20 m/s in lane 2, V1 40 m ahead at 15 m/s, V2 10 m behind in lane 1 at 12 m/s")
    print("(lane 1 = leftmost; alpha -1 = change left, 0 = keep lane, +1 = change right; a_x and the response in m/s^2)")
    print(f"  {'V2 style':10} {'alpha*':>6} {'a_x*':>6} {'V2 response':>11}  option costs (alpha: cost)")
    for style in ("aggressive", "normal", "cautious"):
        s = Situation(Car(10.0, 20.0), 2, 2, 20.0, ahead=Car(50.0, 15.0), left=Side(Follower(Car(0.0, 12.0), get_style(style).weights)))
        d = decide(s)
        costs = ", ".join(f"{a:+d}: {c:.2f}" for a, c in sorted(d.option_costs.items()))
        print(f"  {style:10} {d.alpha:6d} {d.accel:6.1f} {d.responses.get(-1, float('nan')):11.1f}  {costs}")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    """The bench command (:mod:`stackelberg_env.experiments.bench`), its --json path checked first."""
    from stackelberg_env.experiments.bench import cmd_bench as bench

    if args.json is not None:
        writable_file(args.json, "--json")
    return bench(args)


class _OneLineErrors(argparse.ArgumentParser):
    """argparse, but a usage error is one line on stderr (exit 2), like every other user error."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"error: {message} (see {self.prog} --help)\n")


def _check_environment() -> None:
    """Environment variables the run will read, checked before any work (STACKELBERG_KERNELS)."""
    from planners import kernels  # its import checks the variable too (a ValueError)

    kernels.environment_choice()


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def main(argv: list[str] | None = None) -> int:
    """The command line; returns the exit code: 0 done, 2 bad input (one ``error:`` line on stderr,
    before any work where it can be seen before), 1 the run failed (a plugged-in policy failed
    during the episode, or an unexpected internal error: one ``error:`` line, no traceback)."""
    try:
        _check_environment()
    except ValueError as exc:
        print(f"error: {_one_line(exc)}", file=sys.stderr)
        return 2
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help (0), or a usage error already printed on one line (2)
        return int(exc.code or 0)
    try:
        return int(args.func(args))
    except (ValueError, OSError) as exc:  # user errors: one line, no traceback
        print(f"error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("error: interrupted (Ctrl-C)", file=sys.stderr)
        return 130
    except Exception as exc:  # a bug: still one line; STACKELBERG_DEBUG=1 shows the traceback to developers
        if os.environ.get("STACKELBERG_DEBUG"):
            raise
        print(f"error: internal error, please report it with the command line: {type(exc).__name__}: {_one_line(exc)}", file=sys.stderr)
        return 1


def _parser() -> argparse.ArgumentParser:
    """The parser of every subcommand; each subcommand's options are written once: reproduce, run and
    demo here, bench, sweep and compare in their experiment modules (``register(subparsers)``)."""
    from stackelberg_env.experiments.bench import register as register_bench
    from stackelberg_env.experiments.compare import register as register_compare
    from stackelberg_env.experiments.sweep import register as register_sweep

    parser = _OneLineErrors(prog="stackelberg-sim", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    _add_reproduce(sub)
    _add_run(sub)
    sub.add_parser("demo", help="Table I equilibrium and a Case-1 decision per style").set_defaults(func=cmd_demo)
    register_bench(sub).set_defaults(func=cmd_bench)
    register_sweep(sub)
    register_compare(sub)
    return parser


def _add_reproduce(sub) -> None:
    p = sub.add_parser("reproduce", help="run Cases 1-3 with every style setting of Section VI")
    p.add_argument("--out", default="out", help="output folder (summary.json, figures)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--workers", type=int, metavar="N", help="processes to use: this one runs the episodes, the other N-1 draw the figures meanwhile (default: all CPUs; 1 = no pool); the outputs do not depend on it")
    from stackelberg_env.viz.formats import FIGURE_FORMATS

    p.add_argument("--format", choices=FIGURE_FORMATS, default="png", help="file type of the figures: png (default), pdf or svg")
    p.set_defaults(func=cmd_reproduce)


def _add_run(sub) -> None:
    from stackelberg_env.agents.followers import follower_model_names
    from stackelberg_env.agents.host import host_model_names

    p = sub.add_parser("run", help="run one closed-loop episode and print the host's decisions")
    p.add_argument("scenario", help="case1 | case2 | case3 | merge | lane_drop | random | path to a .toml scenario")
    p.add_argument("--seed", type=int, default=0, help="reset seed; for 'random' it chooses the scene (default 0)")
    p.add_argument("--style", action="append", metavar="NAME=STYLE", help="style of a vehicle, e.g. V2=aggressive (repeatable)")
    p.add_argument("--follower-lane-changes", action="store_true", help="the built-in followers change lanes too (docs/traffic.md; default: they keep their lanes, as the paper assumes)")
    p.add_argument("--road", metavar="SPEC", help="replace the scenario's road: curvature=0.002 (the whole road one arc of radius 500 m) or a JSON object "
                   "('{\"segments\": [{\"length\": 100}, {\"length\": 300, \"curvature\": 0.004}]}'; docs/roads.md)")
    p.add_argument("--duration", type=float, metavar="SECONDS", help=f"simulated time of the episode, rounded to whole cycles, at most {MAX_DURATION_S:g} s (default: the scenario's duration_s)")
    p.add_argument("--json", metavar="FILE", help="write the run in summary.json's run format")
    p.add_argument("--trajectory", action="store_true", help="with --json: add the per-step record (every vehicle's state, the host's decisions and plan sources)")
    p.add_argument("--video", metavar="FILE", help="write a top-down video of the episode with the host's plan: FILE.gif (Pillow) or FILE.mp4 (needs imageio[ffmpeg])")
    p.add_argument("--video-every", type=int, default=1, metavar="N", help="one video frame every N cycles, N from 1 to min(cycles of the episode, 100 at dt = 0.1 s) (default 1: real time at 10 frames/s)")
    p.add_argument("--video-field", action="store_true", help="tint the video's road with the potential field of eq. (31)")
    p.add_argument(
        "--follower", action="append", metavar="NAME=SPEC",
        help="drive a follower with your policy (repeatable): V2=mypol:policy (mypol.py in the current folder or on sys.path), "
        "V2=./mypol.py:policy (a file), V2=model.zip (a saved Stable-Baselines3 model), or "
        "V2=rllib:CHECKPOINT_DIR[@STYLE] (examples/train_followers_rllib.py; STYLE: the vehicle's style, default normal), "
        "or V2=pretrained:STYLE (a shipped policy cloned from a built-in style: aggressive, normal, cautious). "
        "Each vehicle once. This runs your code: the module or file is executed, a .zip or checkpoint unpickled. "
        "If the policy raises during the run: exit code 1, with --json the run up to there",
    )
    p.add_argument("--observation", default="kinematics", metavar="TYPE", help="what every follower (and a plugged-in policy) observes: kinematics (default), "
                   "occupancy_grid, or a JSON object such as '{\"type\": \"occupancy_grid\", \"cells\": 12}' (options: docs/observations.md)")
    p.add_argument("--no-anticipate", action="store_true", help="the host keeps its style model of plugged-in followers")
    p.add_argument("--host-model", default="stackelberg", metavar="NAME", help=f"host decision model: {', '.join(host_model_names())} (default stackelberg), "
                   "or your own as module:factory or ./file.py:factory, factory(game, mpc, response_model=None) -> host model (runs your code; docs/cli.md)")
    p.add_argument("--k", type=int, metavar="K", help="reasoning depth of the level-k host, 1 to 100 (default 2); only with --host-model level-k")
    p.add_argument("--follower-model", metavar="NAME", help=f"model of every follower without --follower: {', '.join(follower_model_names())} (default style), "
                   "or your own as module:factory or ./file.py:factory, factory(game) -> follower model (runs your code; docs/cli.md)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="a planner parameter, game.<field>=VALUE or mpc.<field>=VALUE with the keys and checks "
                   "of a sweep spec (e.g. game.cost.l_v=4, mpc.n_c=10; repeatable; docs/experiments.md)")
    p.add_argument("--infer-styles", action="store_true", help="the host is not told the followers' styles and infers them online")
    p.add_argument("--print-every", type=float, default=0.5, metavar="SECONDS", help="print one row of the host's decisions every SECONDS of simulated time (default 0.5)")
    p.set_defaults(func=cmd_run)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
