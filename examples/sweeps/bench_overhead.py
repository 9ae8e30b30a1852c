"""Sweep overhead: N Case 1 episodes one after another with run_episode vs one sweep on W workers.

    python examples/sweeps/bench_overhead.py [--repeats 3] [--workers 2] [--json bench.json]

Both sides run the same points (case1, 15 s, V1.x x V2.x x V2.style: 24 runs by
default). The sequential side builds each point's scenario and calls
``run_episode`` in this process; the sweep side is a whole ``run_sweep`` into a
fresh folder (pool start-up, fsync per row and the final sort included, no
plots). Printed: each repeat's wall times, the medians and the ratio of the
medians; the runs' summed time inside the workers (if it exceeds the
sequential time, the runs themselves were slowed by other load on the
machine) and how busy the pool kept its workers; as a reference for what the
CPUs give right now, the same runs split over W plain processes that share
nothing (their interpreter start and imports, about 1 s, included); the load
average.
"""

from __future__ import annotations

import argparse
import csv
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import stackelberg_env as se
from stackelberg_env.experiments.sweep_spec import build_point, parse_spec, point_seed
from stackelberg_env.strict_json import write_json
from stackelberg_env.sweep import run_sweep

SPEC = {
    "base": "case1",
    "duration_s": 15.0,
    "grid": {"V1.x": [40, 45, 50, 55], "V2.x": [-4, -2], "V2.style": ["aggressive", "normal", "cautious"]},
}


def sequential(spec) -> float:
    start = time.perf_counter()
    for values in spec.points():
        scenario, game, mpc, seed = build_point(spec.base, values)
        se.run_episode(scenario, seed=point_seed(values) if seed is None else seed, game_config=game, mpc_config=mpc)
    return time.perf_counter() - start


def independent(workers: int) -> float:
    """Wall time of the same runs split over ``workers`` plain processes (no pool, no files): what the CPUs give now."""
    start = time.perf_counter()
    procs = [subprocess.Popen([sys.executable, __file__, "--share", f"{k}/{workers}"]) for k in range(workers)]
    if any(p.wait() != 0 for p in procs):
        raise RuntimeError("a reference process failed")
    return time.perf_counter() - start


def run_share(share: str) -> None:
    k, n = (int(v) for v in share.split("/"))
    spec = parse_spec(SPEC)
    for values in spec.points()[k::n]:
        scenario, game, mpc, seed = build_point(spec.base, values)
        se.run_episode(scenario, seed=point_seed(values) if seed is None else seed, game_config=game, mpc_config=mpc)


def swept(workers: int) -> tuple[float, float]:
    """(wall time of the whole sweep, sum of the per-run wall times the workers measured) [s]."""
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        run_sweep(SPEC, Path(tmp) / "out", workers=workers, plots=[], progress=False)
        wall = time.perf_counter() - start
        with open(Path(tmp) / "out" / "timings.csv", newline="") as fh:
            busy = sum(float(r["wall_s"]) for r in csv.DictReader(fh))
        return wall, busy


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=3, help="measurements of each side (median reported)")
    parser.add_argument("--workers", type=int, default=2, help="sweep workers")
    parser.add_argument("--json", metavar="FILE", help="also write the numbers as JSON")
    parser.add_argument("--share", metavar="K/N", help=argparse.SUPPRESS)  # internal: one reference process
    args = parser.parse_args(argv)
    if args.share:
        run_share(args.share)
        return 0
    spec = parse_spec(SPEC)
    seq, par, busy, ref = [], [], [], []
    for k in range(args.repeats):
        seq.append(sequential(spec))
        wall, in_runs = swept(args.workers)
        par.append(wall)
        busy.append(in_runs)
        ref.append(independent(args.workers))
        print(
            f"repeat {k + 1}: sequential {seq[-1]:.2f} s, sweep x{args.workers} {wall:.2f} s, ratio {seq[-1] / wall:.2f}; "
            f"{args.workers} plain processes {ref[-1]:.2f} s, ratio {seq[-1] / ref[-1]:.2f}; "
            f"the runs took {in_runs:.2f} s of worker time ({in_runs / seq[-1]:.2f}x the sequential time), "
            f"pool busy {in_runs / (args.workers * wall):.0%}"
        )
    result = {
        "runs": spec.n_points,
        "workers": args.workers,
        "cpus": os.cpu_count(),
        "sequential_s": [round(v, 3) for v in seq],
        "sweep_s": [round(v, 3) for v in par],
        "sequential_median_s": round(statistics.median(seq), 3),
        "sweep_median_s": round(statistics.median(par), 3),
        "speedup_of_medians": round(statistics.median(seq) / statistics.median(par), 3),
        "worker_run_time_s": [round(v, 3) for v in busy],
        "plain_processes_s": [round(v, 3) for v in ref],
        "plain_processes_median_s": round(statistics.median(ref), 3),
        "speedup_of_plain_processes": round(statistics.median(seq) / statistics.median(ref), 3),
        "pool_busy_fraction_median": round(statistics.median(b / (args.workers * p) for b, p in zip(busy, par)), 3),
        "load_average_1min_after": round(os.getloadavg()[0], 2) if hasattr(os, "getloadavg") else None,
    }
    print(
        f"{result['runs']} runs: sequential median {result['sequential_median_s']:.2f} s, sweep x{args.workers} median "
        f"{result['sweep_median_s']:.2f} s, speed-up {result['speedup_of_medians']:.2f}x; {args.workers} plain processes median "
        f"{result['plain_processes_median_s']:.2f} s, speed-up {result['speedup_of_plain_processes']:.2f}x (load average {result['load_average_1min_after']})"
    )
    if args.json:
        write_json(args.json, result, producer="examples/sweeps/bench_overhead.py")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
