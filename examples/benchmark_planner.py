"""Benchmark the MPC planner against differential evolution and SLSQP, then the closed loop and the environment.

    python examples/benchmark_planner.py [--json bench.json] [--n-c 20] [--quick] [--planner-only]

Same as ``stackelberg-sim bench``. Solver times are wall times (time.perf_counter around
Clarabel's solve()); the closed-loop part reports the host's step time over the 9 Section VI
episodes (median, p90, mean) and the environment part one cycle per scene (case1, random with
6 / 12 / 50 vehicles) with built-in followers and a scripted host.
"""

import sys

from stackelberg_env.experiments.bench import main

if __name__ == "__main__":
    sys.exit(main())
