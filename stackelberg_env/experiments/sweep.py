"""Parameter sweeps: phase diagrams of interaction outcomes, on a local process pool or on Ray.

    stackelberg-sim sweep SPEC.toml --out DIR [--backend local|ray] [--workers N] [--address ADDR [--ray-timeout S]]
                                             [--plot X,Y[,FACET]:OUTCOME ...] [--quiet]

A sweep is a list of independent points (see :mod:`.sweep_spec` for the spec);
each is run by the pure function :func:`run_point` (point -> result row), the
same function whether a ``ProcessPoolExecutor`` or a Ray task runs it.

Output in DIR:

- ``results.csv``: one row per point: the axis columns, then the outcomes
  (:data:`OUTCOME_COLUMNS`), then ``seed`` (the reset seed used) and ``point``
  (its index in the expansion). Empty cell = no value (no lane change, or the
  point is invalid). Booleans are ``true``/``false``; the axis columns hold the
  value the point ran with, in full (``repr``: two grid values that differ only
  past the 6th decimal stay two values); outcome floats are rounded to 6
  decimals and written with ``repr``, so the same spec gives byte-identical rows
  on every backend. No timings: those go to ``timings.csv``.
- ``spec.json``: the normalized spec and its fingerprint; a different spec
  pointed at the same DIR is refused.
- ``phase_*.png``: heatmaps (see :mod:`.phase`).

Durability: each finished row is appended as one write of a complete line and
fsync'ed. A rerun truncates a trailing partial line, skips the points already
on disk and computes only the missing ones. A row on disk that is not one of the
spec's points (its ``point`` is out of range, or its axis values are not that
point's) is refused, naming the file and line: it would be plotted as if it were.
When every point is done, the file is rewritten sorted by ``point`` (atomically:
temporary file + rename).

Ray: ``--backend ray`` alone starts a private Ray on this machine (``ray.init``). ``--address
HOST:PORT`` joins a running cluster, which must have this package installed on every node; the
sweep waits at most ``--ray-timeout`` seconds (default 30) for it to answer, then stops with one
line naming the address (``ray.init`` alone would wait for ever). Ray 2.61 has token
authentication on by default: ``ray get-auth-token --generate`` once on the head before
``ray start --head``, and the same ``~/.ray/auth_token`` (or ``RAY_AUTH_TOKEN_PATH``) on every
node and on the machine that runs the sweep; a missing or wrong token is one ``error:`` line too.

Pool processes (:mod:`.pool`) die with the sweep; a worker that dies (killed,
out of memory) ends the sweep with :class:`WorkerDied`, one ``error:`` line on the
command line, and the finished rows stay on disk for a rerun.
"""

from __future__ import annotations

import argparse
import logging
import math
import os
import socket
import sys
import time
from pathlib import Path
from typing import Any, Iterator, Mapping, Sequence

import numpy as np

from .pool import WorkerDied, process_pool
from .sweep_spec import SweepSpec, build_point, load_spec, parse_spec, point_seed
from .sweep_store import OUTCOME_COLUMNS, cell_text, csv_line, exact_text, fsync_write, load_results, lock_dir, open_dir, out_folder, parse_cell

BACKENDS = ("local", "ray")
RAY_TIMEOUT_S = 30.0

__all__ = ["run_point", "run_sweep", "load_results", "register", "cmd_sweep", "OUTCOME_COLUMNS", "BACKENDS", "RAY_TIMEOUT_S", "WorkerDied"]


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def run_point(spec_point: Mapping[str, Any]) -> dict[str, Any]:
    """Run one point and return its row (axis values, outcomes, status, seed, point).

    spec_point : {"point": index, "base": Scenario, "values": {axis key: value}, "seed": int}
        ``seed`` is used unless the point has a ``seed`` axis.

    Outcomes: n_lane_changes; first_change_t, the start of the first change [s];
    first_change_dir, left (to a lower lane number, alpha = -1) / right / none;
    x_end_last_change, X where the last change settled [m]; final_lane; collision;
    off_road; min_gap_m, min_ttc_s (``metrics.min_gap_and_ttc``: bumper gap [m] and
    time to collision [s], 999 = never closing); host_cost, the host's summed cost
    over the cycles, -sum(rewards[:, 0]) (empty when a cycle's reward is not finite).
    status: "ok", "invalid: <reason>" for a combination the scenario or configs refuse,
    "error: <reason>" if the episode itself failed; the sweep goes on in every case.
    """
    from stackelberg_env.rollout.episode import run_episode
    from stackelberg_env.rollout.metrics import lane_changes, min_gap_and_ttc

    values = dict(spec_point["values"])
    row: dict[str, Any] = dict(values)
    row.update({k: None for k in OUTCOME_COLUMNS})
    row["point"] = int(spec_point["point"])
    try:
        scenario, game, mpc, seed = build_point(spec_point["base"], values)
    except ValueError as exc:
        row.update(status=f"invalid: {_one_line(exc)}", seed=int(values.get("seed", spec_point["seed"])))
        return row
    seed = int(spec_point["seed"]) if seed is None else seed
    row["seed"] = seed
    try:
        tr = run_episode(scenario, seed=seed, game_config=game, mpc_config=mpc)
        changes = lane_changes(tr)
        gap, ttc = min_gap_and_ttc(tr)
    except Exception as exc:  # a numerical failure of one point must not end the sweep
        row["status"] = f"error: {type(exc).__name__}: {_one_line(exc)}"
        return row
    host_rewards = np.asarray(tr.rewards, dtype=float)[:, 0] if len(tr.rewards) else np.zeros(0)
    row.update(
        n_lane_changes=len(changes),
        first_change_t=changes[0].t_start if changes else None,
        first_change_dir=("left" if changes[0].to_lane < changes[0].from_lane else "right") if changes else "none",
        x_end_last_change=changes[-1].x_end if changes else None,
        final_lane=int(tr.host_lane[-1]) if len(tr.host_lane) else int(scenario.host.lane),
        collision=bool(tr.collision),
        off_road=bool(tr.off_road),
        min_gap_m=gap,
        min_ttc_s=ttc,
        host_cost=float(-host_rewards.sum()) if np.all(np.isfinite(host_rewards)) else None,
        status="ok",
    )
    return row


def _run_timed(spec_point: Mapping[str, Any]) -> tuple[dict[str, Any], float, str, int]:
    """What both backends execute: :func:`run_point` plus its wall time [s], host and pid (for timings.csv)."""
    start = time.perf_counter()
    row = run_point(spec_point)
    return row, time.perf_counter() - start, socket.gethostname(), os.getpid()


def _local_backend(todo: list[dict], workers: int) -> Iterator[tuple]:
    return process_pool(_run_timed, todo, workers)


def wait_for_address(address: str, timeout_s: float) -> None:
    """Wait until something accepts TCP connections at a Ray ``HOST:PORT`` (or ``ray://HOST:PORT``);
    ValueError naming the address after ``timeout_s`` seconds. ``ray.init`` itself would retry for
    ever. ``auto`` (Ray finds the local cluster) is left to Ray."""
    if address == "auto":
        return
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"--address must be HOST:PORT (e.g. 127.0.0.1:6379), ray://HOST:PORT or auto, got {address!r}")
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            with socket.create_connection((host.strip("[]"), int(port)), timeout=max(0.1, min(2.0, deadline - time.monotonic()))):
                return
        except OSError as exc:
            reason = exc.strerror or type(exc).__name__
        if time.monotonic() >= deadline:
            raise ValueError(
                f"no Ray cluster answered at {address} within {timeout_s:g} s ({reason}); start one there "
                "(ray start --head, see the README) or fix --address; --ray-timeout S waits longer"
            )
        time.sleep(0.25)


class _DropMessage(logging.Filter):
    """A logging filter that drops the records whose message contains ``text``."""

    def __init__(self, text: str) -> None:
        super().__init__()
        self.text = text

    def filter(self, record: logging.LogRecord) -> bool:
        return self.text not in record.getMessage()


def _join_ray(ray: Any, address: str, wait_s: float, timeout_s: float) -> None:
    """``ray.init(address=...)`` in a helper thread, given ``wait_s`` seconds: something that accepts
    connections but is not a Ray cluster's GCS would keep ``ray.init`` waiting for ever. Its error
    (a wrong token, say) is raised here."""
    import threading

    outcome: list[BaseException | None] = []

    def connect() -> None:
        try:
            ray.init(address=address)
            outcome.append(None)
        except BaseException as exc:  # handed to the caller's thread
            outcome.append(exc)

    # Ray only notes that it cannot set its SIGTERM handler (sys.exit) off the main thread: without
    # it a SIGTERM ends this process at once, and the cluster drops its tasks as for any dead driver
    quiet = _DropMessage("SIGTERM handler is not set")
    ray_log = logging.getLogger("ray._private.worker")
    ray_log.addFilter(quiet)
    worker = threading.Thread(target=connect, name="ray-connect", daemon=True)
    try:
        worker.start()
        worker.join(wait_s)
    finally:
        ray_log.removeFilter(quiet)
    if not outcome:
        raise ValueError(
            f"no Ray cluster answered at {address} within {timeout_s:g} s (something accepts connections there, "
            "but it is not a Ray head, or Ray connects to another address of this machine); check --address, --ray-timeout S waits longer"
        )
    if outcome[0] is not None:
        raise outcome[0]


def _ray_backend(todo: list[dict], workers: int, address: str | None, timeout_s: float = RAY_TIMEOUT_S) -> Iterator[tuple]:
    """Start (or join) Ray now, so that its start-up is not in the progress bar's ETA; yield results as they finish."""
    try:
        import ray
    except ImportError:
        raise ValueError('backend "ray" needs Ray: pip install "stackelberg-highway[ray]" (or pip install "ray>=2.9")') from None
    started = not ray.is_initialized()
    if started and address:
        deadline = time.monotonic() + timeout_s
        wait_for_address(address, timeout_s)
        _join_ray(ray, address, max(1.0, deadline - time.monotonic()), timeout_s)
    elif started:
        ray.init(num_cpus=workers, include_dashboard=False)

    def results() -> Iterator[tuple]:
        try:
            task = ray.remote(num_cpus=1)(_run_timed)
            window = 4 * max(1, int(ray.cluster_resources().get("CPU", workers)))
            pending: list = []
            queue = iter(todo)
            try:
                while True:
                    for p in queue:
                        pending.append(task.remote(p))
                        if len(pending) >= window:
                            break
                    if not pending:
                        return
                    done, pending = ray.wait(pending, num_returns=1)
                    for ref in done:
                        yield ray.get(ref)
            except BaseException:
                for ref in pending:
                    ray.cancel(ref, force=True)
                raise
        finally:
            if started:
                ray.shutdown()

    return results()


def run_sweep(
    spec: "str | Path | Mapping[str, Any] | SweepSpec",
    out_dir: str | Path,
    backend: str = "local",
    workers: int | None = None,
    address: str | None = None,
    plots: Sequence[str] | None = None,
    progress: bool = True,
    ray_timeout_s: float = RAY_TIMEOUT_S,
    fmt: str = "png",
) -> Path:
    """Run (or resume) a sweep into ``out_dir`` and return the path of its results.csv.

    spec : TOML path, spec dict (relative base paths from the working folder) or SweepSpec
    out_dir : the folder (created); not empty (that would be the current folder), not a file or under one
    backend : "local" (process pool) or "ray" (``ray.init()`` here, or ``address`` of a cluster,
        which must have this package installed; an already initialized Ray is used as is)
    workers : processes / Ray CPUs (default: the CPUs this process may use); with ``address``, the cluster's size is used
    plots : phase plots "X,Y[,FACET]:OUTCOME" (default: the spec's ``plot`` list, else a guess; [] = none)
    progress : tqdm bar with ETA and a one-line summary on stderr / stdout
    ray_timeout_s : how long to wait for ``address`` to accept a connection [s] (ValueError naming it after)
    fmt : file type of the phase plots, png (default), pdf or svg
    """
    from stackelberg_env.viz.formats import figure_suffix

    from .phase import check_plot_requests

    figure_suffix(fmt, "fmt")

    if isinstance(spec, SweepSpec):
        checked = spec
    elif isinstance(spec, Mapping):
        checked = parse_spec(spec)
    else:
        checked = load_spec(spec)
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    _check_timeout(ray_timeout_s, "ray_timeout_s")
    workers = workers or _usable_cpus()
    requests = check_plot_requests(checked, list(plots) if plots is not None else (list(checked.plots) or None))
    out = out_folder(out_dir, "out_dir")
    lock = lock_dir(out)
    try:
        how = {"backend": backend, "workers": workers, "address": address, "ray_timeout_s": float(ray_timeout_s), "figure_format": fmt}
        return _run_locked(checked, out, how, requests, progress)
    finally:
        os.close(lock)


def _check_timeout(value: Any, name: str) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise ValueError(f"{name} must be a number of seconds > 0, got {value!r}")


def _usable_cpus() -> int:
    """CPUs this process may run on (the affinity mask where the OS has one, else the CPU count)."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return os.cpu_count() or 1  # pragma: no cover - macOS / Windows


def _points_on_disk(results: Any, columns: Mapping[str, type], checked: SweepSpec, points: list[dict]) -> set[int]:
    """The points results.csv already holds; a row that is not one of the spec's points is refused
    (file, line and why), and so is a cell that is not of its column's kind."""
    names = list(columns)
    axes = [a.key for a in checked.axes]
    done: set[int] = set()
    for line, cells in enumerate(results.typed_rows(list(columns.values())), start=2):
        p = cells[names.index("point")]
        if p is None or not 0 <= p < checked.n_points:
            raise ValueError(
                f"{results.path}: line {line}: point {p} is not in this sweep (points 0..{checked.n_points - 1}); "
                "the file was edited or comes from another sweep: delete that line or use a new --out"
            )
        for key in axes:
            got, want = exact_text(cells[names.index(key)]), exact_text(points[p][key])
            if got != want:
                raise ValueError(
                    f"{results.path}: line {line}: point {p} has {key} = {got}, the spec's point {p} has {want}; "
                    "the file was edited or comes from another sweep: delete that line or use a new --out"
                )
        done.add(p)
    return done


def _backend_run(todo: list[dict], how: Mapping[str, Any]) -> Iterator[tuple]:
    if not todo:
        return iter(())
    if how["backend"] == "local":
        return _local_backend(todo, how["workers"])
    return _ray_backend(todo, how["workers"], how["address"], how["ray_timeout_s"])


def _run_locked(checked: SweepSpec, out: Path, how: Mapping[str, Any], requests: list, progress: bool) -> Path:
    from .phase import write_phase_plots

    results, timings, columns = open_dir(checked, out)
    start = time.perf_counter()
    points = checked.points()
    try:
        done_ids = _points_on_disk(results, columns, checked, points)
        todo = [
            {"point": i, "base": checked.base, "values": values, "seed": point_seed(values)}
            for i, values in enumerate(points)
            if i not in done_ids
        ]
        already = checked.n_points - len(todo)
        _record(_backend_run(todo, how), results, timings, columns, {a.key for a in checked.axes}, how["backend"], checked.n_points, already, progress, out)
        rows = results.rows()
    finally:
        results.close()
        timings.close()
    point_col = list(columns).index("point")
    unique = {int(r[point_col]): r for r in reversed(rows)}  # first write of a point wins
    if len(unique) == checked.n_points and (len(rows) != len(unique) or [int(r[point_col]) for r in rows] != sorted(unique)):
        fsync_write(out / "results.csv", csv_line(list(columns)) + "".join(csv_line(unique[i]) for i in sorted(unique)))
    written = write_phase_plots(out, checked, requests, load_results(out), fmt=how.get("figure_format", "png"))
    if progress:
        status = [r[list(columns).index("status")].split(":")[0] for r in unique.values()]
        counts = ", ".join(f"{status.count(s)} {s}" for s in ("ok", "invalid", "error") if status.count(s))
        print(
            f"sweep: {checked.n_points} points ({counts}); computed {len(todo)} now, {already} were on disk; "
            f"{time.perf_counter() - start:.1f} s on {how['backend']} x{how['workers']}; wrote {out / 'results.csv'}"
            + (f" and {len(written)} phase plot(s)" if written else "")
        )
    return out / "results.csv"


def _record(run: Iterator[tuple], results: Any, timings: Any, columns: Mapping[str, type], axes: set, backend: str,
            n_points: int, already: int, progress: bool, out: Path) -> None:
    """Append each finished row (axis values in full, see :func:`~.sweep_store.exact_text`) and its timing."""
    from tqdm import tqdm

    bar = tqdm(total=n_points, initial=already, desc="sweep", unit="run", disable=not progress or already == n_points)
    try:
        for row, wall, host, pid in run:
            results.append([exact_text(row.get(k)) if k in axes else cell_text(row.get(k)) for k in columns])
            timings.append([str(row["point"]), cell_text(wall), backend, host, str(pid)])
            bar.update(1)
    except KeyboardInterrupt:
        bar.close()
        n_disk = len(results.rows())
        print(f"interrupted: {n_disk} of {n_points} runs are on disk in {out}; rerun the same command to continue", file=sys.stderr)
        raise
    finally:
        bar.close()


def register(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``sweep`` subcommand to a ``stackelberg-sim`` subparsers object."""
    from stackelberg_env.viz.formats import FIGURE_FORMATS

    p = subparsers.add_parser(
        "sweep",
        help="run a parameter sweep (phase diagrams of outcomes) locally or on Ray",
        description="Run every point of SPEC.toml, write DIR/results.csv, timings.csv and phase_*.png. "
        "Rerunning the same command resumes: only the missing points are computed.",
    )
    p.add_argument("spec", help="sweep spec TOML (base, duration_s, [grid], [sample], plot)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (results.csv, timings.csv, spec.json, phase_*.png)")
    p.add_argument("--backend", choices=BACKENDS, default="local", help="local process pool (default) or Ray tasks")
    p.add_argument("--workers", type=int, metavar="N", help="worker processes / Ray CPUs (default: all CPUs)")
    p.add_argument("--address", metavar="ADDR", help="address of an existing Ray cluster, HOST:PORT (with --backend ray)")
    p.add_argument(
        "--ray-timeout", type=float, default=RAY_TIMEOUT_S, metavar="S",
        help=f"with --address: seconds to wait for the cluster to answer before giving up (default {RAY_TIMEOUT_S:g})",
    )
    p.add_argument(
        "--plot", action="append", metavar="X,Y[,FACET]:OUTCOME", help="a phase plot to draw, e.g. V1.x,V2.x,V2.style:n_lane_changes (repeatable)"
    )
    p.add_argument("--format", choices=FIGURE_FORMATS, default="png", help="file type of the phase plots: png (default), pdf or svg")
    p.add_argument("--quiet", action="store_true", help="no progress bar and no summary line")
    p.set_defaults(func=cmd_sweep)
    return p


def cmd_sweep(args: argparse.Namespace) -> int:
    """``stackelberg-sim sweep``: a user error raises ValueError (the CLI prints it and exits with 2)."""
    if args.address and args.backend != "ray":
        raise ValueError("--address needs --backend ray")
    _check_timeout(args.ray_timeout, "--ray-timeout")
    out = out_folder(args.out, "--out", create=False)  # before the spec is read or anything runs
    try:
        run_sweep(
            args.spec, out, backend=args.backend, workers=args.workers, address=args.address, plots=args.plot,
            progress=not args.quiet, ray_timeout_s=args.ray_timeout, fmt=args.format,
        )
    except KeyboardInterrupt:
        return 130
    except WorkerDied as exc:
        print(f"error: {_one_line(exc)}", file=sys.stderr)
        return 1
    return 0


def main(argv: list[str] | None = None) -> int:
    """The ``sweep`` subcommand on its own: ``main(["SPEC.toml", "--out", "DIR"])`` == ``stackelberg-sim sweep SPEC.toml --out DIR``."""
    parser = argparse.ArgumentParser(prog="stackelberg-sim")
    register(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["sweep", *(sys.argv[1:] if argv is None else argv)])
    try:
        return args.func(args)
    except (ValueError, OSError) as exc:
        print(f"error: {_one_line(exc)}", file=sys.stderr)
        return 2
