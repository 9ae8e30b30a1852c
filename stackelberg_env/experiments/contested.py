"""A scene family where the Stackelberg and the Nash host must choose different lanes at t = 0.

In the paper's Table I the two solution concepts of one bimatrix game differ: the Stackelberg
leader, who anticipates the follower's reply, plays (Stay, Accelerate), the simultaneous-move Nash
equilibrium is (Change, Decelerate). Whether that happens on the road depends on the scene, so this
family is selected by the game itself, not by hand:

1. draw a candidate scene from ``numpy.random.default_rng([seed, 2])`` (:func:`draw_candidate`):
   three lanes, the host (12-20 m/s) in the middle lane behind a slower vehicle (12-50 m ahead,
   6 m/s slower at most down to 6 m/s, constant speed or a normal driver), in each side lane a
   reactive follower near the host (X in [-20, 12] m, 8-22 m/s, a Table II style) and, with
   probability 1/2, a constant-speed vehicle ahead of it (X in [20, 60] m);
2. discard it unless it is a valid start (:class:`~stackelberg_env.scenarios.spec.Scenario`'s checks);
3. build the world at reset and the host's inputs at its first step (its Situation and the
   followers' predicted responses, exactly as the Stackelberg host builds them) and solve both
   games on those tables: :func:`planners.game.decide` (eq. 21-25) and
   :func:`planners.game.decide_nash`;
4. keep the first candidate whose lane decisions (alpha) differ; otherwise draw again (at most
   :data:`MAX_DRAWS` times; about 1 candidate in 100-200 qualifies).

``contested:N`` in ``stackelberg-sim compare --scenes`` is members 0..N-1 (reset seed = member
index). Whether the closed loop then differs too (the host re-decides every step, the followers
react) is what a comparison on this family measures.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

__all__ = ["MAX_DRAWS", "draw_candidate", "first_decisions", "contested_scenario"]

MAX_DRAWS = 20000
_STYLES = ("aggressive", "normal", "cautious")


def draw_candidate(rng: np.random.Generator, name: str):
    """One candidate scene (step 1 of the module docstring); a ValueError when it is not a valid start."""
    from stackelberg_env.scenarios.spec import Scenario, VehicleSpec

    def r(lo: float, hi: float) -> float:
        return round(float(rng.uniform(lo, hi)), 2)

    v_host = r(12.0, 20.0)
    ahead_normal = bool(rng.integers(2))
    vehicles = [VehicleSpec("HV", 2, 0.0, v_host), VehicleSpec("V1", 2, r(12.0, 50.0), r(max(6.0, v_host - 6.0), v_host), reactive=ahead_normal)]
    for lane in (1, 3):
        vehicles.append(VehicleSpec(f"V{len(vehicles)}", lane, r(-20.0, 12.0), r(8.0, 22.0), style=_STYLES[int(rng.integers(3))]))
        if rng.random() < 0.5:
            vehicles.append(VehicleSpec(f"V{len(vehicles)}", lane, r(20.0, 60.0), r(6.0, 20.0), reactive=False))
    return Scenario(name, 3, tuple(vehicles), duration_s=15.0)


def first_decisions(scenario, seed: int = 0, models=("stackelberg", "nash")) -> dict[str, tuple[int, float, tuple]]:
    """{model: (alpha, a_x, intention)} of the host's first step in ``scenario`` (reset with ``seed``),
    every model on the Stackelberg host's inputs (:func:`.decisions.decide_all`)."""
    from planners.mpc import MPCConfig
    from planners.params import GameConfig
    from stackelberg_env.agents.host import make_host
    from stackelberg_env.envs.aec import raw_env

    from .decisions import decide_all

    env = raw_env(scenario=scenario)
    env.reset(seed=seed)
    host = make_host("stackelberg", GameConfig(), MPCConfig())
    return decide_all(env.world, host, list(models))


@lru_cache(maxsize=1024)
def contested_scenario(seed: int):
    """Member ``seed`` of the family (see the module docstring): the first candidate drawn by
    ``default_rng([seed, 2])`` on which Stackelberg and Nash choose different lanes at t = 0."""
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"contested scene: seed must be an integer >= 0, got {seed!r}")
    rng = np.random.default_rng([seed, 2])
    for _ in range(MAX_DRAWS):
        try:
            scenario = draw_candidate(rng, f"contested_{seed}")
        except ValueError:  # overlapping or too close: not a valid start
            continue
        d = first_decisions(scenario, seed)
        if d["stackelberg"][0] != d["nash"][0]:
            return scenario
    raise RuntimeError(f"contested scene {seed}: no candidate in {MAX_DRAWS} draws where Stackelberg and Nash choose different lanes")
