"""Wall time of ``stackelberg-sim reproduce`` as a whole process, side by side with a baseline.

Each run is a fresh interpreter doing what the console script does (imports, the nine Section VI
episodes, the figures, ``summary.json``), timed with ``time.perf_counter`` around
``subprocess.run``. Baseline and candidate runs alternate (B, C, B, C, ...) so that the noise of a
shared machine falls on both; the medians and their ratio are printed::

    python examples/bench_reproduce.py --baseline /work/venv-base/bin/python --runs 7 --json bench.json
    python examples/bench_reproduce.py --baseline /work/venv-base/bin/python -- --workers 1

The candidate is the interpreter running this script unless ``--candidate`` names another one.
Options after ``--`` go to the candidate's ``reproduce`` (e.g. ``--workers 1``). Next to the wall
time, the CPU time (user + system) of each run's whole process tree is printed where the OS lets
this script adopt the pool's orphaned processes (Linux), a steadier number on a busy machine.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from stackelberg_env.strict_json import write_json

_MAIN = "import sys; from stackelberg_env.cli import main; sys.exit(main())"


def adopt_orphans() -> bool:
    """Make this process a child subreaper (Linux ``prctl``), so that the processes a run leaves
    behind (a pool's server and workers) become our children and their CPU time is counted."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(36, 1, 0, 0, 0) == 0  # PR_SET_CHILD_SUBREAPER
    except (OSError, AttributeError):
        return False


def run_once(python: str, out: Path, extra: list[str]) -> tuple[float, float]:
    """(wall, CPU) seconds of one ``reproduce --out out --quiet`` process of ``python``; the wall
    time ends when that process exits, the CPU time is that of every process it started, once
    they are gone. Raises if the run fails."""
    # -P: the working directory is not put on sys.path, so a run from a checkout measures each
    # interpreter's own install, not the checkout (found measuring from the repository's root)
    cmd = [python, "-P", "-c", _MAIN, "reproduce", "--out", str(out.resolve()), "--quiet", *extra]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, cwd=tempfile.gettempdir())
    elapsed = time.perf_counter() - start
    while True:  # reap what the run left behind (adopted by adopt_orphans)
        try:
            os.waitpid(-1, 0)
        except ChildProcessError:
            break
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode:
        raise RuntimeError(f"{' '.join(cmd)} failed ({done.returncode}):\n{done.stderr}")
    return elapsed, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", required=True, help="interpreter of the baseline install, e.g. /work/venv-base/bin/python")
    parser.add_argument("--candidate", default=sys.executable, help="interpreter of the candidate install (default: this one)")
    parser.add_argument("--runs", type=int, default=5, help="timed runs of each (default 5)")
    parser.add_argument("--warmup", type=int, default=1, help="untimed runs of each first (file cache; default 1)")
    parser.add_argument("--json", metavar="FILE", help="also write the times, medians and ratio to FILE")
    parser.add_argument("extra", nargs="*", help="after --: options of the candidate's reproduce")
    args = parser.parse_args(argv)
    if args.runs < 1 or args.warmup < 0:
        parser.error(f"--runs must be >= 1 and --warmup >= 0, got {args.runs} and {args.warmup}")

    pythons = {"baseline": args.baseline, "candidate": args.candidate}
    whole_tree = adopt_orphans()
    wall: dict[str, list[float]] = {who: [] for who in pythons}
    cpu: dict[str, list[float]] = {who: [] for who in pythons}
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.warmup + args.runs):
            for who, python in pythons.items():
                t, c = run_once(python, Path(tmp) / who, args.extra if who == "candidate" else [])
                if i >= args.warmup:
                    wall[who].append(t)
                    cpu[who].append(c)
                    print(f"run {i - args.warmup + 1:2d} {who:9s} {t:6.2f} s wall" + (f"  {c:6.2f} s CPU" if whole_tree else ""), flush=True)
    medians = {who: statistics.median(ts) for who, ts in wall.items()}
    cpu_medians = {who: statistics.median(cs) for who, cs in cpu.items()} if whole_tree else None
    ratio = medians["candidate"] / medians["baseline"]
    for who in pythons:
        command = " ".join([pythons[who], *(args.extra if who == "candidate" else [])])
        cpu_text = f"  {cpu_medians[who]:6.2f} s CPU" if cpu_medians else ""
        print(f"median {who:9s} {medians[who]:6.2f} s wall{cpu_text}  ({command})")
    print(f"ratio candidate / baseline (wall) {ratio:.3f}" + (f", (CPU) {cpu_medians['candidate'] / cpu_medians['baseline']:.3f}" if cpu_medians else ""))
    if args.json:
        record = {
            "pythons": pythons, "candidate_options": args.extra, "runs": args.runs, "load_average": os.getloadavg(),
            "wall_s": wall, "median_wall_s": medians, "ratio_wall": ratio,
            "cpu_s": cpu if whole_tree else None, "median_cpu_s": cpu_medians,
        }
        write_json(args.json, record, producer="examples/bench_reproduce.py")
    return 0


if __name__ == "__main__":
    sys.exit(main())
