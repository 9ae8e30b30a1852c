"""Benchmark the MPC planner against differential evolution and SLSQP.

    python examples/benchmark_planner.py [--json bench.json] [--n-c 20]
"""

import sys

from planners.benchmark import main

if __name__ == "__main__":
    sys.exit(main())
