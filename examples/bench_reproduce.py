"""Wall time of ``stackelberg-sim reproduce`` as a whole process, side by side with a baseline.

Each run is a fresh interpreter doing what the console script does (imports, the nine Section VI
episodes, the figures, ``summary.json``), timed with ``time.perf_counter`` around
``subprocess.run``. Baseline and candidate runs alternate (B, C, B, C, ...) so that the noise of a
shared machine falls on both; the medians and their ratio are printed::

    python examples/bench_reproduce.py --baseline /work/venv-base/bin/python --runs 7 --json bench.json
    python examples/bench_reproduce.py --baseline /work/venv-base/bin/python -- --workers 1

The candidate is the interpreter running this script unless ``--candidate`` names another one.
Options after ``--`` go to the candidate's ``reproduce`` (e.g. ``--workers 1``). Only wall time is
reported: the CPU time of pool workers is not charged to the process that waits for them.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

_MAIN = "import sys; from stackelberg_env.cli import main; sys.exit(main())"


def run_once(python: str, out: Path, extra: list[str]) -> float:
    """Wall seconds of one ``reproduce --out out --quiet`` process of ``python``; raises if it fails."""
    cmd = [python, "-c", _MAIN, "reproduce", "--out", str(out), "--quiet", *extra]
    start = time.perf_counter()
    done = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    elapsed = time.perf_counter() - start
    if done.returncode:
        raise RuntimeError(f"{' '.join(cmd)} failed ({done.returncode}):\n{done.stderr}")
    return elapsed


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
    times: dict[str, list[float]] = {who: [] for who in pythons}
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.warmup + args.runs):
            for who, python in pythons.items():
                t = run_once(python, Path(tmp) / who, args.extra if who == "candidate" else [])
                if i >= args.warmup:
                    times[who].append(t)
                    print(f"run {i - args.warmup + 1:2d} {who:9s} {t:6.2f} s", flush=True)
    medians = {who: statistics.median(ts) for who, ts in times.items()}
    ratio = medians["candidate"] / medians["baseline"]
    print(f"median baseline  {medians['baseline']:.2f} s  ({args.baseline})")
    print(f"median candidate {medians['candidate']:.2f} s  ({args.candidate} {' '.join(args.extra)})".rstrip())
    print(f"ratio candidate / baseline {ratio:.3f}")
    if args.json:
        record = {"pythons": pythons, "candidate_options": args.extra, "runs": args.runs, "wall_s": times, "median_s": medians, "ratio": ratio}
        Path(args.json).write_text(json.dumps(record, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
