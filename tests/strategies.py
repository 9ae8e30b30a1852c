"""Hypothesis strategies shared by the test modules (one definition each).

* :func:`bimatrix_games`: finite two-player cost games with small integer costs (many ties);
* :func:`random_scenes`: (seed, lanes, vehicles) of ``random_scenario``;
* :data:`cars`, :data:`maybe_cars`, :data:`followers`, :data:`sides` and :func:`situations`:
  the host's decision situations of :mod:`planners.game` (1-3 lanes, any side present or not,
  followers of every registered paper style, with or without the MPC's a_y feedback).
"""

from __future__ import annotations

from hypothesis import strategies as st

from planners.game import Car, Follower, Side, Situation
from styles import get_style

STYLES = ("aggressive", "normal", "cautious")


def bimatrix_games(max_rows: int = 6, max_cols: int = 6, max_cost: int = 4):
    """(leader costs, follower costs): m x n lists of integers in [0, max_cost], m <= max_rows, n <= max_cols."""

    def of_shape(m: int, n: int):
        matrix = st.lists(st.lists(st.integers(0, max_cost), min_size=n, max_size=n), min_size=m, max_size=m)
        return st.tuples(matrix, matrix)

    return st.integers(1, max_rows).flatmap(lambda m: st.integers(1, max_cols).flatmap(lambda n: of_shape(m, n)))


def random_scenes(max_vehicles: int = 12):
    """(reset seed, lanes in [2, 5], vehicles in [2, max_vehicles]) of :func:`stackelberg_env.scenarios.random_scenario`."""
    return st.tuples(st.integers(0, 10**6), st.integers(2, 5), st.integers(2, max_vehicles))


cars = st.builds(Car, st.floats(-80, 80), st.floats(0, 35))
maybe_cars = st.one_of(st.none(), cars)
followers = st.one_of(st.none(), st.builds(lambda c, s, a: Follower(c, get_style(s).weights, a), cars, st.sampled_from(STYLES), maybe_cars))
sides = st.builds(Side, followers, maybe_cars, st.one_of(st.none(), st.floats(0.05, 2.5)))


@st.composite
def situations(draw):
    """A host at X = 0 in lane 1..n_lanes of 1-3 lanes, with a side where a lane exists."""
    n_lanes = draw(st.integers(1, 3))
    lane = draw(st.integers(1, n_lanes))
    left = draw(sides) if lane > 1 else None
    right = draw(sides) if lane < n_lanes else None
    host = Car(0.0, draw(st.floats(0, 35)))
    return Situation(host, lane, n_lanes, draw(st.floats(10, 40)), draw(maybe_cars), left, right)
