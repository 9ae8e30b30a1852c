"""Regression tests of bugs found while writing the direct tests (each failed before its fix).

1. ``stackelberg_env.sim.world.collisions`` skips a pair when |dX| > (l_i + l_j) / 2 before running the separating-axis test.
That bound holds only for aligned cars: a car at heading phi reaches (l/2) cos(phi) + (w/2) |sin(phi)|
along X, which is more than l/2 for any small phi != 0 (up to the half-diagonal sqrt(l^2 + w^2) / 2).
A bound that holds for every heading is the sum of the two half-diagonals.

2. ``stackelberg_env.sim.perception``: the module docstring says a side's "vehicle ahead" is "the
nearest at least ``l_v`` in front", and ``side_follower`` takes only dX < l_v; but ``host_context``
asks ``nearest_ahead(..., min_dx=l_v)``, which wants dX > l_v strictly. A car exactly l_v ahead
in the target lane is then neither the follower nor the side's ahead car: the host's game ignores it.
"""

import numpy as np

from planners.params import GameConfig
from planners.stackelberg import Car

from stackelberg_env.sim.perception import host_context
from stackelberg_env.sim.world import collisions

from tests.sim.worlds import car, make_world


def test_collisions_sees_a_turning_host_corner_beyond_half_the_lengths():
    # Default 4.8 m x 1.8 m cars; the host (centre at X = 0) turns at phi = 0.1 rad. Its front-right
    # corner (2.4, -0.9) in its own frame is at X = 2.4 cos 0.1 + 0.9 sin 0.1 = 2.478 m,
    # Y = 2.4 sin 0.1 - 0.9 cos 0.1 = -0.656 m. An aligned car centred 4.85 m ahead at that Y has
    # its rear bumper at X = 2.45 m and spans Y in [-1.556, 0.244] m: the corner is 2.8 cm inside it.
    phi = 0.1
    corner_x = 2.4 * np.cos(phi) + 0.9 * np.sin(phi)
    corner_y = 2.4 * np.sin(phi) - 0.9 * np.cos(phi)
    dx = 4.85
    assert dx - 2.4 < corner_x < dx + 2.4  # the corner is inside the other car along X (and centred on it in Y)
    w = make_world([car(0.0, y=6.0, phi=phi, length=4.8, width=1.8), car(dx, y=6.0 + corner_y, length=4.8, width=1.8)])
    assert collisions(w) == [(0, 1)]


def test_side_ahead_at_exactly_l_v_is_the_vehicle_ahead():
    game = GameConfig()
    l_v = game.cost.l_v  # 5 m
    w = make_world([car(100.0, 2), car(90.0, 1), car(100.0 + l_v, 1, v=11.0)])
    ctx = host_context(w, game, lambda j: w.styles[j].weights)
    assert ctx.followers == {-1: 1}
    assert ctx.situation.left.ahead == Car(100.0 + l_v, 11.0)  # "the nearest at least l_v in front"
