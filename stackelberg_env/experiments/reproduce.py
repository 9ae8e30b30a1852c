"""Reproduction of the paper's Section VI: Cases 1-3 under every style setting.

:func:`reproduce` runs the nine episodes, writes ``summary.json`` and the figures, and returns the
summary; ``stackelberg-sim reproduce --out DIR`` calls it. On more than one CPU the figures are
drawn by a pool of worker processes (:func:`~.pool.process_pool`) while the episodes run; the files
are the same either way.
"""

from __future__ import annotations

import itertools
import os
import time
from collections import Counter
from pathlib import Path
from typing import Iterator

from stackelberg_env.viz.formats import figure_suffix

__all__ = ["REPRODUCTION_RUNS", "OBSTACLE_OF_CASE", "format_table", "reproduce"]

# (case, scenario name, styles) of Section VI
REPRODUCTION_RUNS: tuple[tuple[str, dict[str, str]], ...] = (
    ("case1", {"V2": "aggressive"}),
    ("case1", {"V2": "normal"}),
    ("case1", {"V2": "cautious"}),
    ("case2", {"V1": "aggressive"}),
    ("case2", {"V1": "normal"}),
    ("case2", {"V1": "cautious"}),
    ("case3", {"V2": "aggressive", "V4": "aggressive"}),
    ("case3", {"V2": "aggressive", "V4": "normal"}),
    ("case3", {"V2": "normal", "V4": "normal"}),
)

OBSTACLE_OF_CASE = {"case1": "V2", "case2": "V1", "case3": "V4"}



def format_table(runs: list[dict]) -> str:
    head = f"{'case':6} {'styles':28} {'lane changes (t_start-t_end s, X_end m, from->to)':52} {'final':5} {'gap m':>6} {'TTC s':>6} {'coll':>4} {'ms':>5}  (ms: median host planner time per step)"
    lines = [head, "-" * len(head)]
    for r in runs:
        styles = ", ".join(f"{k}={v}" for k, v in r["styles"].items())
        ch = "; ".join(f"{c['t_start']:.1f}-{c['t_end']:.1f}, {c['x_end']:.0f}, {c['from_lane']}->{c['to_lane']}" for c in r["lane_changes"]) or "none"
        lines.append(
            f"{r['case']:6} {styles:28} {ch:52} {r['final_lane']:5d} {r['min_gap_m']:6.1f} {r['min_ttc_s']:6.1f} {'yes' if r['collision'] else 'no':>4} {r['planner_ms_median']:5.1f}"
        )
    return "\n".join(lines)



def _render(task: tuple) -> tuple[str, str | None, list[Path]]:
    """Draw one figure task ``(kind, case, runs, path, format)`` and write its file(s); returns (kind, case,
    paths). Module-level, so that a pool worker can run it."""
    from stackelberg_env.viz.figures import plot_fields, plot_paths, plot_space_time, plot_time_series

    kind, case, items, path, fmt = task
    if kind == "fields":
        return kind, case, plot_fields(path, fmt=fmt)
    if kind == "paths":
        return kind, case, [plot_paths(case, items, path / f"{case}_paths.{fmt}"), plot_space_time(case, items, path / f"{case}_space_time.{fmt}")]
    return kind, case, [plot_time_series(case, items, OBSTACLE_OF_CASE[case], path / f"{case}_time_series.{fmt}")]


def _render_on_pool(tasks: Iterator[tuple], workers: int) -> list[tuple]:
    """:func:`_render` of every task on :func:`~.pool.process_pool`, fed from a thread.

    ``tasks`` runs the episodes in this (main) thread; the thread only hands their figure tasks
    to the pool, so that starting the pool's processes (which waits for their imports) and the
    pickling overlap the episodes.
    """
    import queue
    from concurrent.futures import ThreadPoolExecutor

    from .pool import process_pool

    todo: queue.SimpleQueue = queue.SimpleQueue()

    def handed() -> Iterator[tuple]:
        while (task := todo.get()) is not None:
            if isinstance(task, BaseException):
                raise task  # process_pool cancels what has not started
            yield task

    with ThreadPoolExecutor(max_workers=1) as feeder:
        drawn = feeder.submit(lambda: list(process_pool(_render, handed(), workers)))
        try:
            for task in tasks:
                todo.put(task)
        except BaseException:
            todo.put(RuntimeError("an episode failed; figures cancelled"))
            raise
        todo.put(None)  # the pool draws what it has, then the thread ends
        return drawn.result()


def _worker_count(workers: int | None) -> int:
    """``workers`` checked (an int >= 1), None read as the CPUs this process may use."""
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    if workers is None:
        return max(1, len(os.sched_getaffinity(0))) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    return workers


def _case_tasks(out: Path, fmt: str, runs: list[dict], elapsed: list[float], quiet: bool) -> Iterator[tuple]:
    """Run the episodes (their summaries appended to ``runs``, their wall time added to
    ``elapsed[0]``); yield each case's figure tasks as soon as its last run is done."""
    # imported when the first episode starts, after the pool has been handed its first task: its
    # processes start meanwhile
    from tqdm import tqdm

    from stackelberg_env.rollout import episode
    from stackelberg_env.rollout.metrics import summarize

    left = Counter(case for case, _ in REPRODUCTION_RUNS)
    by_case: dict[str, list] = {}
    for case, styles in tqdm(REPRODUCTION_RUNS, desc="reproducing Section VI", unit="run", disable=quiet or None):
        start = time.perf_counter()
        tr = episode.run_episode(case, styles)
        runs.append(summarize(tr, case, styles))
        by_case.setdefault(case, []).append((styles, tr))
        elapsed[0] += time.perf_counter() - start
        left[case] -= 1
        if not left[case]:
            yield ("paths", case, by_case[case], out, fmt)
            yield ("time_series", case, by_case[case], out, fmt)


def _figure_names(written: list[tuple]) -> list[str]:
    """The figures' file names in one fixed order (per case: paths, time series; then the fields),
    whatever order the workers finished in."""
    paths = {(kind, case): names for kind, case, names in written}
    cases = list(dict.fromkeys(case for case, _ in REPRODUCTION_RUNS))
    names = [p.name for case in cases for kind in ("paths", "time_series") for p in paths[kind, case]]
    return names + [p.name for p in paths["fields", None]]


def _write_summary(out: Path, runs: list[dict], elapsed: float, figures: list[str]) -> dict:
    """``out/summary.json`` (strict JSON: a non-finite number is null) with its provenance; returned as written."""
    from planners import kernels
    from stackelberg_env.provenance import provenance
    from stackelberg_env.strict_json import write_json

    summary: dict = {"runs": runs, "elapsed_s": round(elapsed, 2), "figures": figures}
    with kernels.preferring("numpy"):  # the backend the episodes ran on
        summary["provenance"] = provenance(scenario={"runs": [{"case": c, "styles": dict(st)} for c, st in REPRODUCTION_RUNS]}, seeds={"reset_seed": 0})
    write_json(out / "summary.json", summary, producer="stackelberg-sim reproduce")
    return summary


def reproduce(out: Path, quiet: bool = False, workers: int | None = 1, fmt: str = "png") -> dict:
    """Run the nine Section VI episodes; write ``out/summary.json`` and the figures; return the summary.

    fmt : file type of the figures, png (default), pdf or svg

    workers : processes to use, this one included (None: the CPUs this process may use; the
        ``stackelberg-sim reproduce`` command's default). This process runs the episodes; with
        ``workers`` > 1 a pool of ``workers - 1`` processes draws the figures meanwhile, each case's
        as soon as its runs are done; 1 (the default here) = everything in this process, one after
        the other, so calling this from a script starts no process. The outputs do not depend on
        it: the episodes always run here, in the same order, and each figure is drawn by the same
        code from the same trajectories. A script that calls this with ``workers`` > 1 needs
        multiprocessing's ``if __name__ == "__main__":`` guard.

    The followers' costs are evaluated by numpy here unless a backend was chosen
    (:func:`planners.kernels.preferring`): this job is too short to earn back numba's start-up.
    """
    from planners import kernels

    workers = _worker_count(workers)
    figure_suffix(fmt, "fmt")  # a bad format fails before any work
    runs: list[dict] = []
    elapsed = [0.0]  # the episodes only, not the figures drawn in between
    fields = ("fields", None, None, out, fmt)  # Figs. 3-6 need no episode
    tasks = _case_tasks(out, fmt, runs, elapsed, quiet)
    # the nine episodes are about 1,650 follower cycles: numba's start-up (about 0.5 s a process
    # with its cache, 2-3 s more the first time) costs more than its kernels save here, so numpy runs
    # them unless STACKELBERG_KERNELS names a backend (the numbers are the same bits either way)
    with kernels.preferring("numpy"):
        if workers == 1:
            written = [_render(task) for task in tasks] + [_render(fields)]
        else:  # the fields first: a worker can start on them at once
            written = _render_on_pool(itertools.chain([fields], tasks), workers - 1)
    return _write_summary(out, runs, elapsed[0], _figure_names(written))
