"""Interaction models side by side: every host model x follower model on the same scenes.

    stackelberg-sim compare --host-models stackelberg,nash,level-k,mobil [--follower-model style|idm|level-k[,...]]
                            --scenes SPEC[,SPEC...] --out DIR [--k K] [--workers N] [--baseline MODEL]
                            [--bootstrap N] [--level P] [--bootstrap-seed S] [--no-decisions]
                            [--follower-lane-changes] [--quiet]

Scenes (comma separated; duplicates dropped):

- ``cases``: the nine Section VI runs (:data:`~.reproduce.REPRODUCTION_RUNS`, reset seed 0, named
  like ``case3[V2=aggressive+V4=normal]``);
- ``random:N[:LANES[:VEHICLES]]``: ``random_scenario(s, lanes, vehicles)`` run with reset seed s,
  for s = 0..N-1. LANES (2-5) and VEHICLES (host included, 2-100) are an integer or a range
  ``A-B``, drawn per scene by ``default_rng([s, 1])`` (:func:`random_scenes`); ``random:N`` is 3
  lanes and 6 vehicles, named ``random[seed=s]`` as before, other sizes
  ``random[seed=s,lanes=L,vehicles=V]``. Example: ``random:50:3-5:12-20``;
- ``roads``: the scenes of roads beyond a straight segment (issue 26, docs/roads.md): ``merge`` for
  each style of V1 and ``lane_drop`` for each style of V2 (reset seed 0, named like
  ``merge[V1=aggressive]``);
- ``bend:R``: the nine Section VI runs on an arc of radius R metres (50-100000; ``road={"curvature":
  1/R}``), named like ``case1[V2=normal]@R500``;
- ``contested:N``: members 0..N-1 of the family where the Stackelberg and the Nash host choose
  different lanes at t = 0 (:mod:`.contested`), named ``contested[seed=s]``;
- a ``.toml`` scenario file, or a folder: its ``*.toml`` files by name (reset seed 0, named
  ``file[PATH]``); each is loaded before any run, so a bad file fails at once. Paths with a comma
  cannot be given.

Each run is the pure function :func:`run_compare_point` (run spec -> row), executed in a plain loop
(``workers=1``) or on a local process pool; the rows are the same either way and hold no timings.

Output in DIR:

- ``compare.csv``: one row per (host model, follower model, scene), columns :data:`COLUMNS`. Rows
  are appended (fsync'ed) as runs finish, so an interrupted comparison resumes where it stopped;
  when all are done the file is rewritten in request order with ``differs_from_stackelberg``.
- ``spec.json``: what was compared (host models, follower models, scene names, the level-k host's
  k) and its fingerprint, plus the ``provenance`` (:mod:`stackelberg_env.provenance`: versions,
  git commit, kernel backend, GameConfig / MPCConfig, every scene with its seed, and a generated
  scene's vehicles and styles); a different comparison pointed at the same DIR is refused, naming
  what differs. While a comparison runs it holds DIR's lock (:func:`~.sweep_store.lock_dir`, the
  sweep's): a second sweep or comparison into DIR is refused.
- ``paired.csv``: paired per-scene differences of every outcome against the baseline host model
  (``--baseline``, default stackelberg) with seeded bootstrap intervals (:mod:`.paired`).
- ``decisions.csv``: the decision-level comparison (:mod:`.decisions`): per (model, follower
  model, scene), the share of the baseline run's host steps where the model would decide
  differently in the same state (lane, a_x, signal); resumable like compare.csv.
- ``summary.csv``: one row per (host model, follower model) (:func:`summarize`);
  ``summary.md``: that table with a legend of every column, the paired differences and the
  decision shares; ``summary.json``: all three plus the bootstrap settings and the provenance.
- ``compare.png``: the figure (:func:`compare_figure`; ``compare.pdf`` or ``.svg`` with ``--format``).

Outcome definitions (per row):

- lane changes: :func:`stackelberg_env.rollout.metrics.lane_changes` (start: last instant within
  0.2 m of the origin centre line; end: first within 0.2 m of the target's).
- ``faster_changes``: completed (settled) lane changes into a faster lane. A lane is faster when
  its eq. (10) speed at the change's start, min(v^max, speed of the nearest vehicle ahead of the
  host in that lane, bumpers not overlapping, within ``GameConfig.ahead_range``), exceeds the
  origin lane's by more than ``GameConfig.desire_margin`` (1 m/s: the host's own "faster lane" of
  its turn signal). ``faster_lane_at_start``: an adjacent lane is faster in that sense at t = 0.
- ``host_collision``: a collision event involving the host; ``collision``: any collision event
  (the first one ends the episode for everyone).
- ``min_gap_m``, ``min_ttc_s``: :func:`stackelberg_env.rollout.metrics.min_gap_and_ttc` (host vs
  the vehicles overlapping it laterally; TTC 999 s = never closing).
- ``change_time_s``: mean t_end - t_start of the settled lane changes [s].
- ``host_mean_speed``: the host's mean speed over the episode [m/s].
- ``host_cost`` = -sum of the host's rewards; ``followers_cost`` = -sum of all followers' rewards
  over the episode (each reward is minus that agent's own cost of the cycle, eq. 11 / eq. 20).
  The host's eq. (11) reward takes alpha = its committed turn signal, so a host that signals
  toward an occupied lane pays that lane's safety cost eq. (5) while it signals, and the
  followers' eq. (12) costs count the host as engaging them while it announces: the costs
  measure announcing as well as driving.
- ``outcome``: the sequence of lane changes "2->1;1->2" ("none"), plus ";collision" if the host
  collided and ";off_road" if it left the road. ``differs_from_stackelberg``: the outcome differs
  from the Stackelberg host's with the same follower model on the same scene (empty when there
  is no such row).
"""

from __future__ import annotations

import argparse
import hashlib
import math
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Iterator, Mapping, Sequence

import numpy as np

from stackelberg_env.integrations.models import is_model_spec, load_follower_model, load_host_model
from stackelberg_env.strict_json import dumps, produced_by, write_json

from . import paired as paired_mod
from .pool import WorkerDied, process_pool
from .sweep_store import AppendLog, cell_text, csv_line, fsync_write, lock_dir, out_folder, parse_cell, read_meta

__all__ = [
    "COLUMNS",
    "SUMMARY_COLUMNS",
    "Scene",
    "parse_scenes",
    "compare_runs",
    "run_compare_point",
    "mark_differences",
    "summarize",
    "format_summary",
    "plot_compare",
    "compare_figure",
    "run_compare",
    "register",
]

REFERENCE = "stackelberg"

# compare.csv columns: name -> kind
COLUMNS: dict[str, type] = {
    "host_model": str,
    "follower_model": str,
    "scene": str,
    "seed": int,
    "status": str,
    "steps": int,
    "n_lane_changes": int,
    "lane_changes": str,
    "final_lane": int,
    "faster_lane_at_start": bool,
    "faster_changes": int,
    "n_settled_changes": int,
    "change_time_s": float,
    "host_collision": bool,
    "collision": bool,
    "off_road": bool,
    "min_gap_m": float,
    "min_ttc_s": float,
    "host_mean_speed": float,
    "host_cost": float,
    "followers_cost": float,
    "outcome": str,
    "differs_from_stackelberg": bool,
}

SUMMARY_COLUMNS: tuple[str, ...] = (
    "host_model", "follower_model", "runs", "errors",
    "faster_change_rate", "faster_change_rate_when_available",
    "host_collisions", "collisions",
    "min_ttc_min_s", "min_ttc_p10_s", "min_ttc_median_s", "ttc_below_3s_rate",
    "change_time_mean_s", "host_speed_mean", "host_cost_mean", "followers_cost_mean",
    "differs_from_stackelberg", "differs_rate",
)


@dataclass(frozen=True)
class Scene:
    """One scene of the comparison: ``case`` with ``styles`` (a Section VI run), a TOML ``path``, a
    member of a generated ``family`` ("contested") or a random scene of ``n_lanes`` x ``n_vehicles``;
    ``seed`` is the episode's reset seed (and a random or generated scene's seed)."""

    name: str
    case: str | None
    styles: tuple[tuple[str, str], ...]
    seed: int
    path: str | None = None
    n_lanes: int = 3
    n_vehicles: int = 6
    family: str | None = None
    road: tuple = ()  # the road= of run_episode as (key, value) pairs (() : the scene's own road)

    def scenario(self):
        """What :func:`~stackelberg_env.rollout.episode.run_episode` drives: a case name or a Scenario."""
        from stackelberg_env.scenarios import load_scenario, random_scenario

        if self.case is not None:
            return self.case
        if self.path is not None:
            return load_scenario(self.path)
        if self.family == "contested":
            from .contested import contested_scenario

            return contested_scenario(self.seed)
        return random_scenario(self.seed, self.n_lanes, self.n_vehicles)


MAX_SCENES = 100000
SCENES_SYNTAX = "'cases', 'roads', 'bend:R', 'random:N[:LANES[:VEHICLES]]', 'contested:N', a .toml file or a folder of .toml files"


def _range(text: str, what: str, bounds: tuple[int, int], item: str) -> tuple[int, int]:
    """``"4"`` or ``"3-5"`` as an inclusive (low, high) within ``bounds``."""
    parts = text.split("-")
    lo, hi = bounds
    if not (1 <= len(parts) <= 2 and all(p.isdigit() for p in parts)):
        raise ValueError(f"--scenes: {what} in {item!r} must be an integer or a range A-B, each in [{lo}, {hi}], got {text!r}")
    a, b = int(parts[0]), int(parts[-1])
    if not lo <= a <= b <= hi:
        raise ValueError(f"--scenes: {what} in {item!r} must be in [{lo}, {hi}] with A <= B, got {text!r}")
    return a, b


def _count(text: str, item: str) -> int:
    if not text.isdigit() or not 1 <= int(text) <= MAX_SCENES:
        raise ValueError(f"--scenes: N in {item!r} must be an integer in [1, {MAX_SCENES}], got {text!r}")
    return int(text)


def random_scenes(item: str) -> list[Scene]:
    """``random:N[:LANES[:VEHICLES]]``: seeds 0..N-1; LANES / VEHICLES an integer or a range A-B
    (default 3 and 6). A range is drawn per scene, uniformly over its integers, by
    ``numpy.random.default_rng([seed, 1])``, then the scene is ``random_scenario(seed, lanes, vehicles)``.
    ``random:N`` keeps its meaning (3 lanes, 6 vehicles, named ``random[seed=s]``); other sizes are
    named ``random[seed=s,lanes=L,vehicles=V]``."""
    from stackelberg_env.scenarios.random import LANES_RANGE, VEHICLES_RANGE

    parts = item.split(":")
    if not 2 <= len(parts) <= 4:
        raise ValueError(f"--scenes: random takes 'random:N[:LANES[:VEHICLES]]', got {item!r}")
    n = _count(parts[1], item)
    lanes = _range(parts[2], "LANES", LANES_RANGE, item) if len(parts) > 2 else (3, 3)
    vehicles = _range(parts[3], "VEHICLES", VEHICLES_RANGE, item) if len(parts) > 3 else (6, 6)
    out = []
    for seed in range(n):
        rng = np.random.default_rng([seed, 1])
        n_lanes, n_vehicles = (int(rng.integers(lo, hi + 1)) for lo, hi in (lanes, vehicles))
        name = f"random[seed={seed}]" if (n_lanes, n_vehicles) == (3, 6) else f"random[seed={seed},lanes={n_lanes},vehicles={n_vehicles}]"
        out.append(Scene(name, None, (), seed, n_lanes=n_lanes, n_vehicles=n_vehicles))
    return out


def toml_scenes(item: str) -> list[Scene]:
    """A TOML scenario file, or every ``*.toml`` of a folder (sorted by name); each is loaded here so a
    bad file fails before any run. Reset seed 0; named ``file[PATH]``."""
    from stackelberg_env.scenarios import load_scenario

    path = Path(item)
    if path.is_dir():
        files = sorted(path.glob("*.toml"))
        if not files:
            raise ValueError(f"--scenes: folder {item!r} holds no .toml scenario files")
    elif path.suffix == ".toml":
        files = [path]
    else:
        raise ValueError(f"--scenes: each item must be one of {SCENES_SYNTAX}; got {item!r}")
    for f in files:
        try:
            load_scenario(f)
        except ValueError as exc:
            raise ValueError(f"--scenes: {exc}") from None
    return [Scene(f"file[{f}]", None, (), 0, path=str(f)) for f in files]


def parse_scenes(text: str) -> list[Scene]:
    """Scenes from ``"cases,random:50:3-5:12-20,contested:20,scenes/"`` (see the module docstring);
    duplicates are dropped."""
    from .reproduce import REPRODUCTION_RUNS

    out: list[Scene] = []
    items = [s.strip() for s in str(text).split(",") if s.strip()]
    if not items:
        raise ValueError(f"--scenes must list {SCENES_SYNTAX}; got {text!r}")
    for item in items:
        if item == "cases":
            for case, styles in REPRODUCTION_RUNS:
                label = "+".join(f"{k}={v}" for k, v in styles.items())
                out.append(Scene(f"{case}[{label}]", case, tuple(styles.items()), 0))
        elif item == "roads":
            for case, key in (("merge", "V1"), ("lane_drop", "V2")):
                out.extend(Scene(f"{case}[{key}={style}]", case, ((key, style),), 0) for style in ("aggressive", "normal", "cautious"))
        elif item.startswith("bend:"):
            radius = item.split(":", 1)[1]
            if not radius.isdigit() or not 50 <= int(radius) <= 100000:
                raise ValueError(f"--scenes: R in {item!r} must be an integer radius in [50, 100000] m, got {radius!r}")
            for case, styles in REPRODUCTION_RUNS:
                label = "+".join(f"{k}={v}" for k, v in styles.items())
                out.append(Scene(f"{case}[{label}]@R{radius}", case, tuple(styles.items()), 0, road=(("curvature", 1.0 / int(radius)),)))
        elif item.startswith("random:"):
            out.extend(random_scenes(item))
        elif item.startswith("contested:"):
            n = _count(item.split(":", 1)[1], item)
            out.extend(Scene(f"contested[seed={s}]", None, (), s, family="contested") for s in range(n))
        else:
            out.extend(toml_scenes(item))
    seen: set[str] = set()
    return [s for s in out if not (s.name in seen or seen.add(s.name))]


def _names(text: "str | Sequence[str]", option: str, allowed: Sequence[str], load: Any = None) -> list[str]:
    """The listed model names, each registered or (with ``load``) a ``module:factory`` /
    ``./file.py:factory`` spec, which ``load`` imports, checks and registers."""
    items = [s.strip() for s in text.split(",")] if isinstance(text, str) else [str(s) for s in text]
    items = [s for s in items if s]
    if not items:
        raise ValueError(f"{option} must list at least one of {', '.join(allowed)}")
    items = [_absolute_file_spec(s) if load is not None and is_model_spec(s) else s for s in items]
    for s in items:
        if load is not None and is_model_spec(s):
            load(s)
        elif s not in allowed:
            extra = " (or module:factory / ./file.py:factory)" if load is not None else ""
            raise ValueError(f"{option}: {s!r} is not one of {', '.join(allowed)}{extra}")
    return list(dict.fromkeys(items))


def _absolute_file_spec(spec: str) -> str:
    """``./file.py:factory`` with the file's absolute path, so that worker processes (and a resumed
    run from another folder) load the same file; ``module:factory`` unchanged."""
    module, _, attr = spec.rpartition(":")
    return f"{Path(module).resolve()}:{attr}" if module.endswith(".py") else spec


def _ensure_loaded(run: Mapping[str, Any]) -> None:
    """In a worker process (a fresh interpreter under forkserver), register the run's user models
    again: the registration made in the parent process is not inherited."""
    from stackelberg_env.agents.followers import FOLLOWER_MODELS
    from stackelberg_env.agents.host import HOST_MODELS

    if is_model_spec(run["host_model"]) and run["host_model"] not in HOST_MODELS:
        load_host_model(run["host_model"])
    if is_model_spec(run["follower_model"]) and run["follower_model"] not in FOLLOWER_MODELS:
        load_follower_model(run["follower_model"])


def compare_runs(
    host_models: "str | Sequence[str]", follower_models: "str | Sequence[str]", scenes: "str | Sequence[Scene]", k: int = 2,
    follower_lane_changes: bool = False,
) -> list[dict[str, Any]]:
    """The run specs of a comparison, in request order (host model, then follower model, then scene);
    ``follower_lane_changes``: the built-in followers choose lanes too (docs/traffic.md)."""
    from stackelberg_env.agents.followers import follower_model_names
    from stackelberg_env.agents.host import host_model_names

    hosts = _names(host_models, "--host-models", host_model_names(), load_host_model)
    followers = _names(follower_models, "--follower-model", follower_model_names(), load_follower_model)
    scene_list = parse_scenes(scenes) if isinstance(scenes, str) else list(scenes)
    if isinstance(k, bool) or not isinstance(k, int) or k < 1:
        raise ValueError(f"--k must be an integer >= 1, got {k!r}")
    if not isinstance(follower_lane_changes, (bool, np.bool_)):
        raise ValueError(f"follower_lane_changes must be True or False, got {follower_lane_changes!r}")
    return [
        {"host_model": h, "follower_model": f, "scene": s, "host_options": {"k": k} if h == "level-k" else {},
         "follower_lane_changes": bool(follower_lane_changes)}
        for h in hosts
        for f in followers
        for s in scene_list
    ]


def _lane_of(y: float, n_lanes: int, lane_width: float) -> int:
    """Lane (1 = leftmost) of lateral position y [m] (Y from the right road edge)."""
    return int(min(max(n_lanes - math.floor(y / lane_width), 1), n_lanes))


def lane_speed(tr, i: int, lane: int, game) -> float:
    """Eq. (10) speed [m/s] of ``lane`` for the host at cycle ``i``: min(v^max, the nearest vehicle
    ahead of the host in that lane, bumpers clear, within ``game.ahead_range``)."""
    sc = tr.scenario
    v = float(sc.speed_limit)
    hx = tr.x[i, 0]
    best = np.inf
    for j in range(1, len(tr.names)):
        xj, yj = tr.x[i, j], tr.y[i, j]
        if not np.isfinite(xj) or _lane_of(yj, sc.n_lanes, sc.lane_width) != lane:
            continue
        dx = xj - hx
        clear = 0.5 * (sc.vehicles[0].length + sc.vehicles[j].length)
        if clear < dx <= game.ahead_range and dx < best:
            best, v = dx, min(float(sc.speed_limit), float(tr.v[i, j]))
    return v


def faster_lane_changes(tr, changes, game) -> int:
    """How many settled lane changes went into a lane faster than the origin at the change's start."""
    count = 0
    for c in changes:
        if not c.settled:
            continue
        i = int(np.argmin(np.abs(tr.t - c.t_start)))
        if lane_speed(tr, i, c.to_lane, game) > lane_speed(tr, i, c.from_lane, game) + game.desire_margin:
            count += 1
    return count


def _faster_lane_at_start(tr, game) -> bool:
    lane = int(tr.host_lane[0])
    here = lane_speed(tr, 0, lane, game)
    return any(
        1 <= lane + a <= tr.scenario.n_lanes and lane_speed(tr, 0, lane + a, game) > here + game.desire_margin for a in (-1, 1)
    )


def outcome_of(changes, host_collision: bool, off_road: bool) -> str:
    text = ";".join(f"{c.from_lane}->{c.to_lane}" for c in changes) or "none"
    return text + (";collision" if host_collision else "") + (";off_road" if off_road else "")


def run_compare_point(run: Mapping[str, Any]) -> dict[str, Any]:
    """Run one (host model, follower model, scene) episode and return its row (no timings).

    run : {"host_model", "follower_model", "scene": Scene, "host_options": {...}}
    A failing episode gives a row with ``status`` "error: ..." and empty outcomes.
    """
    from planners.params import GameConfig
    from stackelberg_env.rollout.episode import run_episode
    from stackelberg_env.rollout.metrics import lane_changes, min_gap_and_ttc
    scene: Scene = run["scene"]
    row: dict[str, Any] = {k: None for k in COLUMNS}
    row.update(host_model=run["host_model"], follower_model=run["follower_model"], scene=scene.name, seed=scene.seed)
    game = GameConfig()
    try:
        _ensure_loaded(run)
        scenario = scene.scenario()
        tr = run_episode(
            scenario, dict(scene.styles) or None, seed=scene.seed, game_config=game,
            host_model=run["host_model"], host_options=dict(run.get("host_options") or {}), follower_model=run["follower_model"],
            follower_lane_changes=bool(run.get("follower_lane_changes", False)), road=dict(scene.road) or None,
        )
        changes = lane_changes(tr)
        gap, ttc = min_gap_and_ttc(tr)
    except Exception as exc:  # one failing run must not end the comparison
        row["status"] = f"error: {type(exc).__name__}: {' '.join(str(exc).split())}"
        return row
    host = tr.names[0]
    host_collision = any(e["kind"] in ("collision", "lane_end") and host in e["vehicles"] for e in tr.events)  # a lane end counts
    settled = [c for c in changes if c.settled]
    rewards = np.asarray(tr.rewards, dtype=float)
    host_cost = -float(np.nansum(rewards[:, 0])) if rewards.size else 0.0
    followers_cost = -float(np.nansum(rewards[:, 1:])) if rewards.size else 0.0
    row.update(
        status="ok",
        steps=int(len(tr.t)),
        n_lane_changes=len(changes),
        lane_changes=";".join(f"{c.from_lane}->{c.to_lane}" for c in changes),
        final_lane=int(tr.host_lane[-1]) if len(tr.host_lane) else None,
        faster_lane_at_start=_faster_lane_at_start(tr, game) if len(tr.t) else None,
        faster_changes=faster_lane_changes(tr, changes, game),
        n_settled_changes=len(settled),
        change_time_s=float(np.mean([c.t_end - c.t_start for c in settled])) if settled else None,
        host_collision=host_collision,
        collision=bool(tr.collision),
        off_road=bool(tr.off_road),
        min_gap_m=gap,
        min_ttc_s=ttc,
        host_mean_speed=float(np.nanmean(tr.v[:, 0])),
        host_cost=host_cost if math.isfinite(host_cost) else None,
        followers_cost=followers_cost if math.isfinite(followers_cost) else None,
        outcome=outcome_of(changes, host_collision, bool(tr.off_road)),
    )
    return row


def mark_differences(rows: Iterable[dict[str, Any]], reference: str = REFERENCE) -> list[dict[str, Any]]:
    """Copies of ``rows`` with ``differs_from_stackelberg``: outcome != the ``reference`` host's row
    with the same follower model and scene (None when that row is missing or either failed)."""
    rows = [dict(r) for r in rows]
    ref = {(r["follower_model"], r["scene"]): r for r in rows if r["host_model"] == reference}
    for r in rows:
        base = ref.get((r["follower_model"], r["scene"]))
        ok = base is not None and r.get("status") == "ok" and base.get("status") == "ok"
        r["differs_from_stackelberg"] = (r["outcome"] != base["outcome"]) if ok else None
    return rows


def summarize(rows: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per (host model, follower model), in first-seen order (see :data:`SUMMARY_COLUMNS`).

    Rates are over the runs that finished (status ok); ``faster_change_rate`` is the share of runs
    with at least one completed change into a faster lane, ``..._when_available`` that share among
    the runs that had a faster adjacent lane at t = 0; ``host_collisions`` / ``collisions`` count
    runs; TTC quantiles are of the per-run minimum TTC [s] (999 = never closing);
    ``change_time_mean_s`` is the mean over all settled changes; costs are means per run.
    """
    groups: dict[tuple[str, str], list[dict]] = {}
    for r in rows:
        groups.setdefault((r["host_model"], r["follower_model"]), []).append(r)
    out = []
    for (h, f), group in groups.items():
        ok = [r for r in group if r.get("status") == "ok"]
        avail = [r for r in ok if r["faster_lane_at_start"]]
        ttc = np.array([r["min_ttc_s"] for r in ok], dtype=float)
        n_settled = sum(r["n_settled_changes"] for r in ok)
        change_time = sum(r["change_time_s"] * r["n_settled_changes"] for r in ok if r["n_settled_changes"])
        diffs = [r["differs_from_stackelberg"] for r in ok if r.get("differs_from_stackelberg") is not None]

        def mean(key: str) -> float | None:
            vals = [r[key] for r in ok if r[key] is not None]
            return float(np.mean(vals)) if vals else None

        out.append({
            "host_model": h,
            "follower_model": f,
            "runs": len(group),
            "errors": len(group) - len(ok),
            "faster_change_rate": float(np.mean([r["faster_changes"] > 0 for r in ok])) if ok else None,
            "faster_change_rate_when_available": float(np.mean([r["faster_changes"] > 0 for r in avail])) if avail else None,
            "host_collisions": sum(bool(r["host_collision"]) for r in ok),
            "collisions": sum(bool(r["collision"]) for r in ok),
            "min_ttc_min_s": float(ttc.min()) if ttc.size else None,
            "min_ttc_p10_s": float(np.quantile(ttc, 0.1)) if ttc.size else None,
            "min_ttc_median_s": float(np.median(ttc)) if ttc.size else None,
            "ttc_below_3s_rate": float(np.mean(ttc < 3.0)) if ttc.size else None,
            "change_time_mean_s": change_time / n_settled if n_settled else None,
            "host_speed_mean": mean("host_mean_speed"),
            "host_cost_mean": mean("host_cost"),
            "followers_cost_mean": mean("followers_cost"),
            "differs_from_stackelberg": sum(diffs) if diffs else (0 if h == REFERENCE else None),
            "differs_rate": float(np.mean(diffs)) if diffs else None,
        })
    return out


def _fmt(value: Any, digits: int = 2) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


_SUMMARY_HEAD = (
    ("host", "host_model", 11), ("followers", "follower_model", 9), ("runs", "runs", 4), ("err", "errors", 3),
    ("faster", "faster_change_rate", 6), ("f avail", "faster_change_rate_when_available", 7),
    ("hostcol", "host_collisions", 7), ("allcol", "collisions", 6),
    ("ttc min", "min_ttc_min_s", 7), ("ttc p10", "min_ttc_p10_s", 7), ("ttc med", "min_ttc_median_s", 7), ("ttc<3s", "ttc_below_3s_rate", 6),
    ("chg s", "change_time_mean_s", 5), ("v host", "host_speed_mean", 6), ("host cost", "host_cost_mean", 9), ("foll cost", "followers_cost_mean", 9),
    ("differs", "differs_from_stackelberg", 7), ("diff%", "differs_rate", 5),
)


def format_summary(summary: Sequence[Mapping[str, Any]]) -> str:
    """The per-model summary as a fixed-width table (rates as fractions, times in s, costs per run)."""
    head = " ".join(f"{t:>{w}}" if i > 1 else f"{t:<{w}}" for i, (t, _, w) in enumerate(_SUMMARY_HEAD))
    lines = [head, "-" * len(head)]
    for s in summary:
        cells = []
        for i, (_, key, w) in enumerate(_SUMMARY_HEAD):
            digits = 0 if key.endswith("cost_mean") else 2
            text = _fmt(s[key], digits)
            cells.append(f"{text:<{w}}" if i <= 1 else f"{text:>{w}}")
        lines.append(" ".join(cells))
    return "\n".join(lines)


# summary.md's columns: header -> what it is (the legend under the table)
_LEGEND = {
    "host": "host (leader) model",
    "followers": "follower model",
    "runs": "runs (scenes)",
    "err": "runs that ended with an error (not counted in the rates)",
    "faster": "share of runs with at least one settled lane change into a faster lane",
    "f avail": "the same share among the runs that had a faster adjacent lane at t = 0",
    "hostcol": "runs in which the host collided",
    "allcol": "runs with any collision",
    "ttc min": "smallest per-run minimum time to collision [s] (999 = never closing)",
    "ttc p10": "10 % quantile of the per-run minimum TTC [s]",
    "ttc med": "median of the per-run minimum TTC [s]",
    "ttc<3s": "share of runs whose minimum TTC is below 3 s",
    "chg s": "mean duration of a settled lane change [s]",
    "v host": "host's mean speed [m/s]",
    "host cost": "host's mean cost per run (-sum of its rewards)",
    "foll cost": "followers' mean summed cost per run (-sum of their rewards)",
    "differs": "runs whose outcome (sequence of lane changes, collision, off road) differs from the Stackelberg host's",
    "diff%": "that count as a share of the runs (a fraction, like every rate here)",
}


def format_markdown(summary: Sequence[Mapping[str, Any]]) -> str:
    """summary.md's per-model table: one cell per column (no ``|`` inside a cell), the legend under it."""
    heads = [t for t, _, _ in _SUMMARY_HEAD]
    lines = ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    for s in summary:
        cells = [_fmt(s[key], 0 if key.endswith("cost_mean") else 2).replace("|", "/") for _, key, _ in _SUMMARY_HEAD]
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "Columns: " + "; ".join(f"**{t}** = {_LEGEND[t]}" for t in heads) + ". `-` = not defined (no run to measure it on)."]
    return "\n".join(lines) + "\n"


_COLOURS = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple"]


@dataclass(frozen=True)
class _Panels:
    """What every panel of the comparison figure shares: models, positions, the summary rows and the runs."""

    hosts: list
    followers: list
    by: dict  # (host model, follower model) -> summary row
    x: np.ndarray
    width: float
    runs: dict  # (host model, follower model) -> the finished rows

    def offset(self, i: int) -> float:
        return (i - (len(self.followers) - 1) / 2) * self.width

    def finish(self, ax, title: str, ylabel: str) -> None:
        ax.set_xticks(self.x, self.hosts)
        ax.set_title(title, fontsize=10)
        ax.set_ylabel(ylabel)
        ax.grid(axis="y", alpha=0.3)

    def without(self, host: str) -> "_Panels":
        hosts = [h for h in self.hosts if h != host]
        return _Panels(hosts, self.followers, self.by, np.arange(len(hosts)), self.width, self.runs)


FIGURE_BOOT = 1000  # resamples of the runs behind each bar's 95 % interval


def _run_ci(runs: Sequence[Mapping[str, Any]], stat) -> tuple[float, float]:
    """95 % percentile bootstrap interval of ``stat(runs)`` over resampled runs (default_rng(0)); nan when undefined."""
    if not runs:
        return (np.nan, np.nan)
    rng = np.random.default_rng(0)
    vals = [stat([runs[i] for i in idx]) for idx in rng.integers(0, len(runs), size=(FIGURE_BOOT, len(runs)))]
    vals = np.array([np.nan if v is None else v for v in vals], dtype=float)
    vals = vals[np.isfinite(vals)]
    return (float(np.quantile(vals, 0.025)), float(np.quantile(vals, 0.975))) if vals.size else (np.nan, np.nan)


def _share(key: str):
    def stat(runs):
        vals = [bool(r[key]) for r in runs if r[key] is not None]
        return float(np.mean(vals)) if vals else None

    return stat


def _mean_of(key: str):
    def stat(runs):
        vals = [r[key] for r in runs if r[key] is not None]
        return float(np.mean(vals)) if vals else None

    return stat


def _change_time(runs) -> float | None:
    n = sum(r["n_settled_changes"] or 0 for r in runs)
    return sum(r["change_time_s"] * r["n_settled_changes"] for r in runs if r["n_settled_changes"]) / n if n else None


def _faster(runs) -> float:
    return float(np.mean([(r["faster_changes"] or 0) > 0 for r in runs]))


def _bars(ax, pn: _Panels, key: str, title: str, ylabel: str, stat, scale: float = 1.0, **style) -> None:
    """Bars of the summary's ``key`` per host model, one per follower model, with 95 % bootstrap intervals of ``stat``."""
    for i, f in enumerate(pn.followers):
        vals = np.array([np.nan if pn.by.get((h, f), {}).get(key) is None else pn.by[h, f][key] * scale for h in pn.hosts])
        ci = np.array([_run_ci(pn.runs.get((h, f), []), stat) for h in pn.hosts]).reshape(-1, 2) * scale
        err = np.vstack([np.clip(vals - ci[:, 0], 0, None), np.clip(ci[:, 1] - vals, 0, None)])
        ax.bar(pn.x + pn.offset(i), vals, pn.width, label=f"followers: {f}", color=_COLOURS[i % len(_COLOURS)], **style)
        ax.errorbar(pn.x + pn.offset(i), vals, yerr=np.nan_to_num(err), fmt="none", ecolor="black", capsize=3, lw=1)
    pn.finish(ax, title, ylabel)


def _collision_panel(ax, pn: _Panels) -> None:
    for i, f in enumerate(pn.followers):
        allc = [pn.by.get((h, f), {}).get("collisions") or 0 for h in pn.hosts]
        hostc = [pn.by.get((h, f), {}).get("host_collisions") or 0 for h in pn.hosts]
        ax.bar(pn.x + pn.offset(i), allc, pn.width, color=_COLOURS[i % len(_COLOURS)], alpha=0.35, label=f"all ({f})")
        ax.bar(pn.x + pn.offset(i), hostc, pn.width * 0.6, color=_COLOURS[i % len(_COLOURS)], label=f"host ({f})")
    pn.finish(ax, "runs with a collision (light: any, dark: host)", "runs")
    ax.yaxis.get_major_locator().set_params(integer=True)


def _ttc_panel(ax, pn: _Panels, cap: float = 15.0) -> None:
    for i, f in enumerate(pn.followers):
        data = [np.minimum([r["min_ttc_s"] for r in pn.runs.get((h, f), [])], cap) for h in pn.hosts]
        pos = pn.x + pn.offset(i)
        keep = [j for j, d in enumerate(data) if len(d)]
        if keep:
            bp = ax.boxplot(
                [data[j] for j in keep], positions=pos[keep], widths=pn.width * 0.8, patch_artist=True, showfliers=True,
                medianprops={"color": "black"}, flierprops={"markersize": 3},
            )
            for box in bp["boxes"]:
                box.set_facecolor(_COLOURS[i % len(_COLOURS)])
                box.set_alpha(0.6)
    pn.finish(ax, f"minimum TTC per run (capped at {cap:.0f} s)", "s")
    ax.set_ylim(0, cap + 0.5)


def _paired_panel(ax, paired: Sequence[Mapping[str, Any]], outcome: str, title: str, unit: str) -> None:
    """Forest plot: the paired mean difference of ``outcome`` vs the baseline with its bootstrap interval."""
    cells = [p for p in paired if p["outcome"] == outcome and p["mean_diff"] is not None]
    y = np.arange(len(cells))
    for k, p in enumerate(cells):
        ax.errorbar(p["mean_diff"], k, xerr=[[p["mean_diff"] - p["ci_low"]], [p["ci_high"] - p["mean_diff"]]], fmt="o", color="tab:blue", capsize=3)
    ax.axvline(0.0, color="0.4", lw=1, ls="--")
    ax.set_yticks(y, [f"{p['host_model']} ({p['follower_model']})" for p in cells], fontsize=8)
    ax.set_title(title, fontsize=10)
    ax.set_xlabel(unit)
    ax.grid(axis="x", alpha=0.3)


def _panel_list(pn: _Panels, paired: Sequence[Mapping[str, Any]], baseline: str, shares: Sequence[Mapping[str, Any]] = ()) -> list:
    """The panels that say something: no all-zero collision panel, no baseline-vs-itself column."""
    panels = [
        lambda ax: (_bars(ax, pn, "faster_change_rate", "completed changes into a faster lane (95 % CI)", "% of runs", _faster, 100.0), ax.legend(fontsize=8)),
        lambda ax: _ttc_panel(ax, pn),
        lambda ax: _bars(ax, pn, "change_time_mean_s", "mean time to complete a lane change (95 % CI)", "s", _change_time),
        lambda ax: _bars(ax, pn, "host_cost_mean", "host's mean cost per run (95 % CI)", "cost (-sum of rewards)", _mean_of("host_cost")),
        lambda ax: _bars(ax, pn, "followers_cost_mean", "followers' mean summed cost per run (95 % CI)", "cost (-sum of rewards)", _mean_of("followers_cost")),
    ]
    if any((s.get("collisions") or 0) > 0 for s in pn.by.values()):
        panels.insert(1, lambda ax: _collision_panel(ax, pn))
    others = pn.without(REFERENCE)
    if others.hosts and REFERENCE in pn.hosts:
        panels.append(lambda ax: _bars(ax, others, "differs_rate", f"outcome differs from {REFERENCE}'s (95 % CI)", "% of runs", _share("differs_from_stackelberg"), 100.0))
    if any(p["mean_diff"] is not None for p in paired):
        panels.append(lambda ax: _paired_panel(ax, paired, "host_mean_speed", f"host mean speed minus {baseline}'s, paired by scene (95 % CI)", "m/s"))
    if any(s["steps"] for s in shares):
        panels.append(lambda ax: _decision_panel(ax, shares))
    return panels


DECISION_BARS = (  # (key of summarize_decisions, legend label, colour)
    ("alpha_differ", "lane (alpha)", "tab:orange"),
    ("intention_differ", "announced sides", "tab:green"),
    ("accel_differ", "a_x (exact)", "0.65"),
)


def _decision_panel(ax, shares: Sequence[Mapping[str, Any]]) -> None:
    """Share of the baseline run's host steps where each model decides differently, by part: the
    lane (alpha), the announced sides and a_x. The combined "alpha or a_x" share is not drawn: a_x is
    compared exactly, so for a model whose a_x is continuous (MOBIL's IDM) it is 100 % whatever the
    lane decisions are, and the bar would say nothing (decisions.csv keeps it as ``differ``)."""
    cells = [s for s in shares if s["steps"]]
    x = np.arange(len(cells))
    width = 0.8 / len(DECISION_BARS)
    for i, (key, label, colour) in enumerate(DECISION_BARS):
        values = [100.0 * (s[key] or 0.0) for s in cells]
        bars = ax.bar(x + (i - (len(DECISION_BARS) - 1) / 2) * width, values, width, label=label, color=colour)
        ax.bar_label(bars, fmt="%.0f", fontsize=7, padding=1)
    one_follower = len({s["follower_model"] for s in cells}) == 1
    names = [s["model"] if one_follower else f"{s['model']}\n({s['follower_model']})" for s in cells]
    ax.set_xticks(x, names, fontsize=8)
    followers = f" ({cells[0]['follower_model']} followers)" if one_follower else ""
    ax.set_title(f"host steps where the decision differs from\n{cells[0]['baseline']}'s in the same state{followers}", fontsize=10)
    ax.set_ylabel("% of host steps")
    ax.set_xlabel("a_x is compared exactly: a continuous a_x (MOBIL's IDM) differs in every step", fontsize=7)
    ax.set_ylim(0, 125)  # room for the value labels and the legend
    ax.legend(fontsize=7, loc="upper center", ncol=len(DECISION_BARS))
    ax.grid(axis="y", alpha=0.3)


def plot_compare(
    summary: Sequence[Mapping[str, Any]], rows: Sequence[Mapping[str, Any]], path: Path, paired: Sequence[Mapping[str, Any]] = (),
    baseline: str = REFERENCE, shares: Sequence[Mapping[str, Any]] = (),
) -> Path:
    """The comparison figure (:func:`compare_figure`) written to ``path``."""
    import matplotlib.pyplot as plt

    from stackelberg_env.viz.figures import save_figure

    fig = compare_figure(summary, rows, paired, baseline, shares)
    save_figure(fig, path, 110)
    plt.close(fig)
    return path


def compare_figure(
    summary: Sequence[Mapping[str, Any]], rows: Sequence[Mapping[str, Any]], paired: Sequence[Mapping[str, Any]] = (), baseline: str = REFERENCE,
    shares: Sequence[Mapping[str, Any]] = (),
):
    """The comparison figure over the host models, one bar / box per follower model, 95 % bootstrap
    intervals on the bars: faster-lane change rate, runs with collisions (only when there was one),
    minimum TTC, lane-change time, host and followers' costs, outcome differs from Stackelberg's (the
    other models only), the paired host-speed difference vs ``baseline`` (from ``paired``) and the
    decision-level shares (from ``shares``, :func:`summarize_decisions`)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    hosts = list(dict.fromkeys(s["host_model"] for s in summary))
    followers = list(dict.fromkeys(s["follower_model"] for s in summary))
    by = {(s["host_model"], s["follower_model"]): s for s in summary}
    runs: dict = {}
    for r in rows:
        if r.get("status") == "ok":
            runs.setdefault((r["host_model"], r["follower_model"]), []).append(r)
    pn = _Panels(hosts, followers, by, np.arange(len(hosts)), 0.8 / len(followers), runs)
    panels = _panel_list(pn, paired, baseline, shares)
    ncols = 3
    nrows = -(-len(panels) // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(15, 4.25 * nrows), squeeze=False)
    for ax, draw in zip(axes.flat, panels):
        draw(ax)
    for ax in list(axes.flat)[len(panels):]:
        ax.remove()
    n_scenes = len({r["scene"] for r in rows})
    fig.suptitle(f"Host models x follower models on {n_scenes} scenes")
    fig.tight_layout()
    return fig


def _row_cells(row: Mapping[str, Any]) -> list[str]:
    return [cell_text(row.get(k)) for k in COLUMNS]


def _load_rows(log: AppendLog) -> list[dict[str, Any]]:
    """compare.csv's rows, typed; a short row or a bad cell names the file, line (and column)."""
    return [dict(zip(COLUMNS, cells)) for cells in log.typed_rows(list(COLUMNS.values()))]


_META_LABELS = {"host_models": "host models", "follower_models": "follower models", "scenes": "scenes", "k": "k"}


def _what(runs: Sequence[Mapping[str, Any]], k: int) -> dict[str, Any]:
    """What a comparison compares (spec.json without its fingerprint); k only matters to a level-k host."""
    hosts = list(dict.fromkeys(r["host_model"] for r in runs))
    what = {
        "host_models": hosts,
        "follower_models": list(dict.fromkeys(r["follower_model"] for r in runs)),
        "scenes": list(dict.fromkeys(r["scene"].name for r in runs)),
        "k": k if "level-k" in hosts else None,
    }
    if any(r.get("follower_lane_changes") for r in runs):  # only when on: earlier folders keep their fingerprint
        what["follower_lane_changes"] = True
    return what


def _listed(value: Any) -> str:
    if not isinstance(value, list):
        return str(value)
    shown = value if len(value) <= 6 else value[:3] + ["..."] + value[-2:]
    return ",".join(map(str, shown)) + (f" ({len(value)})" if len(value) > 6 else "")


def _check_same_comparison(out: Path, what: Mapping[str, Any], runs: Sequence[Mapping[str, Any]] = ()) -> None:
    """Write DIR/spec.json (with the provenance of the runs), or refuse a DIR that holds another
    comparison, naming what differs."""
    path = out / "spec.json"
    fingerprint = hashlib.sha256(dumps(what, sort_keys=True).encode()).hexdigest()
    if not path.exists():
        if (out / "compare.csv").exists():
            raise ValueError(f"{out} has a compare.csv but no spec.json; use a new --out DIR")
        meta = {"produced_by": produced_by("stackelberg-sim compare"), "fingerprint": fingerprint, **what, "provenance": _provenance(runs)}
        fsync_write(path, dumps(meta, indent=2) + "\n")
        return
    meta = read_meta(path, {"fingerprint": str, "host_models": list, "follower_models": list, "scenes": list})
    if meta["fingerprint"] == fingerprint:
        return
    diffs = [f"{label} {_listed(meta.get(key))} != {_listed(what[key])}" for key, label in _META_LABELS.items() if meta.get(key) != what[key]]
    raise ValueError(
        f"{out} holds a different comparison: {'; '.join(diffs) or 'fingerprint ' + meta['fingerprint'][:12]}; "
        "use a new --out DIR, or delete the old one to start over"
    )


def _pool(todo: list[dict], workers: int) -> Iterator[dict]:
    yield from _pool_of(run_compare_point, todo, workers)


def _pool_of(fn, todo: list[dict], workers: int) -> Iterator:
    if workers <= 1:
        for run in todo:
            yield fn(run)
        return
    yield from process_pool(fn, todo, workers)


def run_compare(
    host_models: "str | Sequence[str]",
    follower_models: "str | Sequence[str]",
    scenes: "str | Sequence[Scene]",
    out_dir: "str | Path",
    k: int = 2,
    workers: int | None = None,
    progress: bool = True,
    figure: bool = True,
    baseline: str | None = None,
    n_boot: int = paired_mod.N_BOOT,
    level: float = paired_mod.LEVEL,
    boot_seed: int = 0,
    decisions: bool = True,
    fmt: str = "png",
    follower_lane_changes: bool = False,
) -> list[dict[str, Any]]:
    """Run (or resume) a comparison into ``out_dir``; return the summary rows (see the module docstring).

    out_dir : the folder (created); not empty (that would be the current folder), not a file or under one
    workers : processes (default: the CPUs this process may use; 1 = a plain loop in this process)
    baseline : the host model the paired differences are taken against, one of the host models
        (default: stackelberg when it is one of them, otherwise the first)
    n_boot, level, boot_seed : the bootstrap of the paired differences (:mod:`.paired`)
    decisions : also run the decision-level comparison (:mod:`.decisions`, decisions.csv): one more
        probed baseline episode per (follower model, scene)
    fmt : file type of the figure compare.<fmt>: png (default), pdf or svg
    follower_lane_changes : the built-in followers change lanes too (default False, the paper's assumption)
    """
    from stackelberg_env.viz.formats import figure_suffix

    suffix = figure_suffix(fmt, "fmt")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    runs = compare_runs(host_models, follower_models, scenes, k, follower_lane_changes)
    baseline = _check_paired_options(runs, baseline, n_boot, level, boot_seed)
    if workers is None:
        workers = max(1, len(os.sched_getaffinity(0))) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    out = out_folder(out_dir, "out_dir")
    lock = lock_dir(out)
    try:  # the lock is held until the last file is written
        what = _what(runs, k)
        _check_same_comparison(out, what, runs)
        rows = _run_into(out / "compare.csv", runs, workers, progress)
        summary = summarize(rows)
        paired = paired_mod.paired_differences(rows, baseline, n_boot=n_boot, level=level, seed=boot_seed)
        probed = _run_decisions(out / "decisions.csv", runs, baseline, k, workers, progress) if decisions else []
        shares = summarize_decisions(probed)
        _write_tables(out, summary, paired, shares)
        bootstrap = {"baseline": baseline, "n_boot": n_boot, "level": level, "seed": boot_seed}
        body = {"summary": summary, "paired": paired, "decisions": shares, "bootstrap": bootstrap, **what}
        write_json(out / "summary.json", body,
                   producer="stackelberg-sim compare", provenance=_provenance(runs))
        if figure:
            plot_compare(summary, rows, out / f"compare{suffix}", paired, baseline, shares)
    finally:
        os.close(lock)
    return summary


def _check_paired_options(runs: Sequence[Mapping[str, Any]], baseline: str | None, n_boot: int, level: float, boot_seed: int) -> str:
    """The baseline (None: stackelberg if compared, else the first host model); ValueError for a bad option."""
    hosts = list(dict.fromkeys(r["host_model"] for r in runs))
    if baseline is None:
        baseline = REFERENCE if REFERENCE in hosts else hosts[0]
    if baseline not in hosts:
        raise ValueError(f"--baseline must be one of the --host-models ({', '.join(hosts)}), got {baseline!r}")
    paired_mod.bootstrap_ci([0.0], n_boot, level, 0)
    if isinstance(boot_seed, bool) or not isinstance(boot_seed, int) or boot_seed < 0:
        raise ValueError(f"--bootstrap-seed must be an integer >= 0, got {boot_seed!r}")
    return baseline


def _write_tables(out: Path, summary: Sequence[Mapping[str, Any]], paired: Sequence[Mapping[str, Any]], shares: Sequence[Mapping[str, Any]] = ()) -> None:
    """summary.csv, paired.csv and summary.md (the per-model table, the paired differences, the decisions)."""
    fsync_write(out / "summary.csv", csv_line(list(SUMMARY_COLUMNS)) + "".join(csv_line([cell_text(s[c]) for c in SUMMARY_COLUMNS]) for s in summary))
    cols = paired_mod.PAIRED_COLUMNS
    fsync_write(out / "paired.csv", csv_line(list(cols)) + "".join(csv_line([cell_text(p[c]) for c in cols]) for p in paired))
    base = paired[0]["baseline"] if paired else REFERENCE
    text = format_markdown(summary)
    if paired:
        text += f"\n## Paired differences against {base}\n\n" + paired_mod.format_paired_markdown(paired)
    if shares:
        text += f"\n## Decisions against {shares[0]['baseline']} in the same states\n\n" + format_decisions_markdown(shares)
    fsync_write(out / "summary.md", text)


DECISION_SUMMARY_COLUMNS = ("baseline", "model", "follower_model", "scenes", "errors", "steps", "differ", "alpha_differ", "accel_differ", "intention_differ")


def summarize_decisions(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """One row per (model, follower model): the shares of all probed host steps (pooled over the scenes)."""
    groups: dict[tuple, list] = {}
    for r in rows:
        groups.setdefault((r["baseline"], r["model"], r["follower_model"]), []).append(r)
    out = []
    for (b, m, f), group in groups.items():
        ok = [r for r in group if r["status"] == "ok" and r["steps"]]
        steps = sum(r["steps"] for r in ok)
        share = {key: (sum(r[key] * r["steps"] for r in ok) / steps if steps else None) for key in DECISION_SUMMARY_COLUMNS[6:]}
        out.append({"baseline": b, "model": m, "follower_model": f, "scenes": len(group), "errors": len(group) - len(ok), "steps": steps, **share})
    return out


def format_decisions_markdown(shares: Sequence[Mapping[str, Any]]) -> str:
    heads = ["host", "followers", "scenes", "err", "steps", "differ", "lane differs", "a_x differs", "signal differs"]
    lines = ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    for s in shares:
        cells = [s["model"], s["follower_model"], s["scenes"], s["errors"], s["steps"], *(s[k] for k in DECISION_SUMMARY_COLUMNS[6:])]
        lines.append("| " + " | ".join(_fmt(c, 3) for c in cells) + " |")
    lines += [
        "",
        f"Each {shares[0]['baseline']} episode was probed at every host step: every model decided in the same state, on the same "
        "inputs (first round of the Fig. 7 loop; see docs/comparison.md). **steps** = probed host steps over the scenes; "
        "**differ** = share of them where (alpha, a_x) differs from the baseline's; **lane differs** = alpha (keep / left / right) differs; "
        "**a_x differs** = the longitudinal acceleration differs; **signal differs** = the announced intention differs; **err** = episodes that failed.",
    ]
    return "\n".join(lines) + "\n"


def _decision_key(r: Mapping[str, Any]) -> tuple:
    return (r["baseline"], r["model"], r["follower_model"], r["scene"] if isinstance(r["scene"], str) else r["scene"].name)


def _run_decisions(path: Path, runs: Sequence[Mapping[str, Any]], baseline: str, k: int, workers: int, progress: bool) -> list[dict[str, Any]]:
    """decisions.csv: the probed baseline episodes that it does not hold yet (appended as they finish)."""
    from tqdm import tqdm

    from .decisions import DECISION_COLUMNS, run_decision_point

    models = list(dict.fromkeys(r["host_model"] for r in runs))
    if len(models) < 2:
        return []
    pairs = list(dict.fromkeys((r["follower_model"], r["scene"]) for r in runs))
    lane_changes = any(r.get("follower_lane_changes") for r in runs)
    todo_all = [
        {"scene": sc, "baseline": baseline, "models": models, "follower_model": f, "k": k, "follower_lane_changes": lane_changes}
        for f, sc in pairs
    ]
    wanted = [(baseline, m, f, sc.name) for f, sc in pairs for m in models if m != baseline]
    kinds = [str, str, str, str, str, int, float, float, float, float]
    log = AppendLog(path, list(DECISION_COLUMNS))
    try:
        done = {_decision_key(r): r for r in (dict(zip(DECISION_COLUMNS, c)) for c in log.typed_rows(kinds))}
        todo = [t for t in todo_all if any((baseline, m, t["follower_model"], t["scene"].name) not in done for m in models if m != baseline)]
        bar = tqdm(total=len(todo_all), initial=len(todo_all) - len(todo), desc="decisions", unit="run", disable=not progress or not todo)
        try:
            for rows in _pool_of(run_decision_point, todo, workers):
                for row in rows:
                    cells = [cell_text(row.get(c)) for c in DECISION_COLUMNS]
                    log.append(cells)
                    done[_decision_key(row)] = {c: parse_cell(t, kind) for c, t, kind in zip(DECISION_COLUMNS, cells, kinds)}
                bar.update(1)
        finally:
            bar.close()
    finally:
        log.close()
    rows = [done[key] for key in wanted]
    fsync_write(path, csv_line(list(DECISION_COLUMNS)) + "".join(csv_line([cell_text(r[c]) for c in DECISION_COLUMNS]) for r in rows))
    return rows


def _provenance(runs: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The comparison's provenance: versions, the (default) configs every run used, its scenes and their seeds."""
    from stackelberg_env.provenance import provenance

    scenes = list({r["scene"].name: r["scene"] for r in runs}.values())
    listed = len(scenes) <= LISTED_SCENES  # beyond that the seeds and sizes rebuild every scene
    described = [{"name": s.name, "case": s.case, "styles": dict(s.styles), "seed": s.seed, **({"road": dict(s.road)} if s.road else {}), **_scene_extra(s, listed)} for s in scenes]
    options = {r["host_model"]: r["host_options"] for r in runs}
    return provenance(scenario={"scenes": described, "host_options": options}, seeds={s.name: s.seed for s in scenes})


LISTED_SCENES = 500  # a comparison of more scenes lists no vehicles in its provenance


def _scene_extra(scene: Scene, vehicles: bool = True) -> dict[str, Any]:
    """A generated, random or file scene's source and (``vehicles``) its vehicles (lane, x, speed,
    style, reactive); a case's are in the paper."""
    if scene.case is not None:
        return {}
    extra: dict[str, Any] = {"path": scene.path, "family": scene.family}
    if scene.path is None and scene.family is None:
        extra.update(n_lanes=scene.n_lanes, n_vehicles=scene.n_vehicles)
    if not vehicles:
        return extra
    try:
        sc = scene.scenario()
    except ValueError as exc:  # the run reports the same error in its row
        return {**extra, "error": str(exc)}
    extra["vehicles"] = [
        {"name": v.name, "lane": v.lane, "x": v.x, "speed": v.speed, "style": v.style if isinstance(v.style, str) else v.style.name, "reactive": v.reactive}
        for v in sc.vehicles
    ]
    return extra


def _key(r: Mapping[str, Any]) -> tuple[str, str, str]:
    return (r["host_model"], r["follower_model"], r["scene"] if isinstance(r["scene"], str) else r["scene"].name)


def _run_into(path: Path, runs: list[dict], workers: int, progress: bool) -> list[dict[str, Any]]:
    """Run what compare.csv does not hold yet, appending each row; rewrite it in request order, marked."""
    from tqdm import tqdm

    wanted = [_key(r) for r in runs]
    log = AppendLog(path, list(COLUMNS))  # cuts a partial last line, refuses a foreign header
    try:
        done = {_key(r): r for r in _load_rows(log)}
        foreign = sorted(set(done) - set(wanted))
        if foreign:
            raise ValueError(f"{path} holds runs that are not in this comparison (e.g. {foreign[0]}); use a new --out")
        todo = [r for r in runs if _key(r) not in done]
        bar = tqdm(total=len(runs), initial=len(runs) - len(todo), desc="compare", unit="run", disable=not progress or not todo)
        try:
            for row in _pool(todo, workers):
                cells = _row_cells(row)
                log.append(cells)
                # keep what the file holds (floats rounded to 6 decimals), so a resumed run summarizes the same numbers
                done[_key(row)] = {k_: parse_cell(c, kind) for (k_, kind), c in zip(COLUMNS.items(), cells)}
                bar.update(1)
        finally:
            bar.close()
    finally:
        log.close()
    rows = mark_differences([done[k_] for k_ in wanted])
    fsync_write(path, csv_line(list(COLUMNS)) + "".join(csv_line(_row_cells(r)) for r in rows))
    return rows


def register(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``compare`` subcommand to a ``stackelberg-sim`` subparsers object."""
    from stackelberg_env.viz.formats import FIGURE_FORMATS

    p = subparsers.add_parser(
        "compare",
        help="run host models x follower models on the same scenes; compare.csv, summary, figure",
        description="Run every host model x follower model on the scenes and write DIR/compare.csv, paired.csv (paired "
        "differences against --baseline with bootstrap intervals), decisions.csv (decision-level comparison), summary.csv, "
        "summary.md, summary.json and compare.png. Rerunning the same command resumes: only missing runs are computed.",
    )
    p.add_argument("--host-models", default="stackelberg,nash,level-k,mobil", metavar="A,B,...", help="host models (default: stackelberg,nash,level-k,mobil)")
    p.add_argument("--follower-model", default="style", metavar="A[,B]", help="follower model(s): style (default), idm, level-k; a comma list compares several")
    p.add_argument(
        "--scenes", default="cases", metavar="SPEC",
        help="comma separated: cases (the 9 Section VI runs), random:N[:LANES[:VEHICLES]] (seeds 0..N-1; LANES, VEHICLES an integer "
        "or a range A-B, e.g. random:50:3-5:12-20; default 3 lanes, 6 vehicles), contested:N (Stackelberg and Nash choose different "
        "lanes at t = 0), a .toml scenario file or a folder of them",
    )
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument("--k", type=int, default=2, metavar="K", help="level of the level-k host (default 2)")
    p.add_argument("--workers", type=int, metavar="N", help="worker processes (default: all CPUs; 1 = no pool)")
    p.add_argument("--baseline", metavar="MODEL", help="host model the paired differences are taken against (default: stackelberg, or the first host model when it is not compared)")
    p.add_argument("--bootstrap", type=int, default=paired_mod.N_BOOT, metavar="N", help=f"bootstrap resamples of the paired differences (default {paired_mod.N_BOOT})")
    p.add_argument("--level", type=float, default=paired_mod.LEVEL, metavar="P", help=f"level of the bootstrap intervals, in (0, 1) (default {paired_mod.LEVEL})")
    p.add_argument("--bootstrap-seed", type=int, default=0, metavar="S", help="seed of the bootstrap's numpy generator (default 0)")
    p.add_argument("--follower-lane-changes", action="store_true", help="the built-in followers change lanes too (docs/traffic.md; default: they keep their lanes, as the paper assumes)")
    p.add_argument("--no-decisions", action="store_true", help="skip the decision-level comparison (decisions.csv: one more probed baseline episode per scene)")
    p.add_argument("--format", choices=FIGURE_FORMATS, default="png", help="file type of the figure compare.FORMAT: png (default), pdf or svg")
    p.add_argument("--quiet", action="store_true", help="no progress bar and no table")
    p.set_defaults(func=cmd_compare)
    return p


def cmd_compare(args: argparse.Namespace) -> int:
    """``stackelberg-sim compare``: a user error raises ValueError (the CLI prints it and exits with 2)."""
    out = out_folder(args.out, "--out", create=False)
    runs = compare_runs(args.host_models, args.follower_model, args.scenes, args.k, args.follower_lane_changes)  # bad names fail before any work
    baseline = _check_paired_options(runs, args.baseline, args.bootstrap, args.level, args.bootstrap_seed)
    try:
        summary = run_compare(
            args.host_models, args.follower_model, args.scenes, out, k=args.k, workers=args.workers, progress=not args.quiet,
            decisions=not args.no_decisions, baseline=baseline, n_boot=args.bootstrap, level=args.level, boot_seed=args.bootstrap_seed,
            fmt=args.format, follower_lane_changes=args.follower_lane_changes,
        )
    except KeyboardInterrupt:
        print(f"interrupted: finished runs are in {out / 'compare.csv'}; rerun the same command to continue", file=sys.stderr)
        return 130
    except WorkerDied as exc:
        print(f"error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 1
    if not args.quiet:
        print(format_summary(summary))
        from stackelberg_env.strict_json import loads_strict

        shares = loads_strict((out / "summary.json").read_text())["decisions"]
        for s in shares:
            print(
                f"decisions of {s['model']} ({s['follower_model']} followers) in {s['baseline']}'s states: differ in "
                f"{_fmt(s['differ'], 3)} of {s['steps']} host steps (lane {_fmt(s['alpha_differ'], 3)}, a_x {_fmt(s['accel_differ'], 3)})"
            )
        print(f"\nwrote {out / 'compare.csv'}, paired.csv, decisions.csv, summary.csv, summary.json, summary.md and compare.{args.format} to {out}/")
    return 0
