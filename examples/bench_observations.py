"""Cost of every agent's observation: n calls of ``observer.build`` against one ``observer.build_all``.

For each scene size n (random scenes, ``random_scenario(seed, lanes, n)``; n = 3 is Case 1) the two
ways of building the full set of observations alternate (A, B, A, B, ...) so that the noise of a
shared machine falls on both; the script prints the median microseconds of each and their ratio,
after checking that both give the same bytes::

    python examples/bench_observations.py
    python examples/bench_observations.py --sizes 3 12 100 --repeats 400 --observation occupancy_grid

``--observation`` takes a type name or a JSON dict (as the env's ``observation=`` keyword).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np

from planners.params import GameConfig

from stackelberg_env.scenarios import random_scenario
from stackelberg_env.scenarios.cases import case1
from stackelberg_env.observations import make_observer
from stackelberg_env.sim.world import World, world_from_scenario


def scene(n: int, seed: int, lanes: int) -> World:
    """Case 1 for n = 3, else a random scene of n vehicles."""
    scenario = case1() if n == 3 else random_scenario(seed, lanes, n)
    world = world_from_scenario(scenario)
    world.lanes()  # the lanes are computed once per snapshot; keep that out of both timings
    return world


def measure(observer, world: World, repeats: int, commitment: tuple) -> tuple[float, float]:
    """Median seconds of (n build calls, one build_all), interleaved."""
    intention, a_x, a_y = commitment
    game = GameConfig()
    one_by_one = np.stack([observer.build(world, i, intention, a_x, a_y, game) for i in range(world.n)])
    if observer.build_all(world, intention, a_x, a_y, game).tobytes() != one_by_one.tobytes():
        raise AssertionError("build_all differs from the build rows")
    loop, batch = [], []
    for _ in range(repeats):
        start = time.perf_counter()
        for i in range(world.n):
            observer.build(world, i, intention, a_x, a_y, game)
        loop.append(time.perf_counter() - start)
        start = time.perf_counter()
        observer.build_all(world, intention, a_x, a_y, game)
        batch.append(time.perf_counter() - start)
    return statistics.median(loop), statistics.median(batch)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[3, 6, 12, 50])
    parser.add_argument("--repeats", type=int, default=300, help="timed (A, B) pairs per size")
    parser.add_argument("--lanes", type=int, default=3)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--observation", default="kinematics", help='type name or JSON dict, e.g. \'{"type": "kinematics", "vehicles_count": 5}\'')
    args = parser.parse_args(argv)
    spec = json.loads(args.observation) if args.observation.lstrip().startswith("{") else args.observation
    observer = make_observer(spec)
    commitment = ((-1,), 1.0, 0.5)
    print(f"observation {args.observation!r}, {args.repeats} interleaved pairs per size, medians")
    print(f"{'n':>4} {'n x build [us]':>15} {'build_all [us]':>15} {'ratio':>7}")
    for n in args.sizes:
        loop, batch = measure(observer, scene(n, args.seed, args.lanes), args.repeats, commitment)
        print(f"{n:>4} {loop * 1e6:>15.1f} {batch * 1e6:>15.1f} {batch / loop:>7.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
