"""Built-in follower: the style-weighted best response of eq. (12)-(20), (22).

When the host announces a change into the follower's lane and the follower is that side's
obstacle vehicle, it plays its best response of eq. (22): the acceleration on Phi^2 minimizing its
style-weighted cost eq. (12)-(20) given the committed host acceleration. Any other time it is a
car follower: the same cost with alpha = 0 (eq. 13 against its own vehicle ahead) and its cruise
speed as v^max of eq. (19), so it keeps its speed unless it must brake. This is how the paper's V1
"moves forward at a constant speed at first" and reacts "if it finds HV has a lane change
intention" (Section VI.B). Vehicles marked non-reactive keep their speed.

Safety rule (not in the paper): the applied acceleration is the best response capped by
:func:`~stackelberg_env.agents.safety.safe_accel_limit` (``GameConfig.safety``,
:mod:`planners.safety`), so a follower never accelerates into a state where a collision with the
vehicle ahead of it is unavoidable. An engaged follower's eq. (12) weighs only the lateral term
against the host, none against its own vehicle ahead; without the cap a cautious follower with the
host just behind it accelerated at +3 m/s^2 into its leader. :meth:`StyleFollowerPolicy.responses`
stays the paper's best response (what the host anticipates and the tests compare with eq. (22)).
"""

from __future__ import annotations

import numpy as np

from planners import costs, kernels
from planners.params import GameConfig
from styles import Weights

from stackelberg_env.agents.safety import safe_accel_limit
from stackelberg_env.sim.commands import HostCommand
from stackelberg_env.sim.rewards import follower_batch, follower_cost_table, follower_cost_tables_after
from stackelberg_env.sim.world import World

__all__ = ["StyleFollowerPolicy", "smallest_best_response", "smallest_best_responses"]


def smallest_best_responses(cost: np.ndarray, grid: np.ndarray, tie_tolerance: float) -> np.ndarray:
    """Row by row, the acceleration of ``grid`` [m/s^2] with the lowest ``cost`` (m, n_a); near-ties
    (within ``tie_tolerance * (1 + |min cost|)``) go to the smallest |a|, then to the first on the grid.

    The follower's tie rule, shared with the hosts that predict it (style inference). A row with no
    cost within that bound of its minimum (a NaN in the row, or a minimum of -inf) is refused; an
    all-inf row is not (every entry ties). Neither happens with the paper's costs (gaps are clipped,
    upsilon > 0) short of degenerate parameters such as a subnormal upsilon.
    """
    cost = np.asarray(cost, dtype=float).reshape(-1, grid.size)
    best = cost.min(axis=1, keepdims=True)
    ties = cost <= best + tie_tolerance * (1.0 + np.abs(best))
    if not ties.any(axis=1).all():
        raise ValueError(f"follower cost has no finite minimum on the grid: row minima {best.ravel().tolist()}")
    return grid[np.argmin(np.where(ties, np.abs(grid), np.inf), axis=1)]


def smallest_best_response(cost: np.ndarray, grid: np.ndarray, tie_tolerance: float) -> float:
    """:func:`smallest_best_responses` of one cost row (n_a,)."""
    return float(smallest_best_responses(cost, grid, tie_tolerance)[0])


class StyleFollowerPolicy:
    """Acceleration of an obstacle vehicle from its style-weighted cost, eq. (12)-(20).

    All followers respond to the same committed command, so the first ``act`` of a cycle computes
    every reactive follower's best response in one vectorized evaluation
    (:func:`~stackelberg_env.sim.rewards.follower_cost_tables_after`) and the others read it.
    """

    def __init__(self, game: GameConfig | None = None) -> None:
        self.game = game or GameConfig()
        # read-only, as the compiled kernels take them (planners.kernels.read_only)
        self._grid = kernels.read_only(self.game.follower_grid())
        self._t = kernels.read_only(self.game.sample_times())
        self._memo: tuple | None = None  # (world, command, {index: a_x}) of the current cycle

    def cost_grid(self, world: World, index: int, command: HostCommand, weights: Weights | None = None) -> tuple[np.ndarray, bool]:
        """Horizon-averaged cost of every candidate acceleration, and whether the follower is engaged."""
        hx, hv = costs.predict_longitudinal(world.x[0], world.v[0], command.a_x, self._t, world.speed_limit)
        total, engaged = follower_cost_table(world, index, command.intention, hx, hv, self._t, self._grid, self.game, weights)
        return total.mean(axis=-1), engaged

    def responses(self, world: World, command: HostCommand) -> dict[int, float]:
        """Best response [m/s^2] of every follower of ``world`` (0 for non-reactive ones).

        Every follower's row is evaluated in the one batch (the set-up kept with the snapshot covers
        them all); only the reactive followers' rows are minimized.
        """
        out = {j: 0.0 for j in range(1, world.n) if not world.reactive[j]}
        if len(out) < world.n - 1:
            reactive = [j for j in range(1, world.n) if world.reactive[j]]
            best = self._compiled_responses(world, command, reactive)
            if best is not None:
                out.update(zip(reactive, best))
                return out
            total, _ = follower_cost_tables_after(world, command.intention, command.a_x, self._t, self._grid, self.game)
            rows = total if len(reactive) == world.n - 1 else total[[j - 1 for j in reactive]]
            # the horizon average of eq. (22): numpy's mean is this sum over n_t, without its wrapper
            best = smallest_best_responses(rows.sum(axis=-1) / rows.shape[-1], self._grid, self.game.tie_tolerance).tolist()
            out.update(zip(reactive, best))
        return out

    def _compiled_responses(self, world: World, command: HostCommand, reactive: list[int]) -> "list[float] | None":
        """The reactive followers' responses from the compiled kernel (:mod:`planners.kernels`), the
        same numbers as the numpy path below; None when numpy is in use, or when a row has no finite
        minimum (the numpy path then raises its error)."""
        xs, vs, _ = world.as_lists()
        batch = follower_batch(world, range(1, world.n), command.intention, self.game)
        best = kernels.best_responses_after(batch, (xs[0], vs[0], float(command.a_x), float(world.speed_limit)), self._t, self._grid, self.game)
        if best is None:
            return None
        picked = best.tolist() if len(reactive) == world.n - 1 else best[[j - 1 for j in reactive]].tolist()
        return None if any(b != b for b in picked) else picked

    def act(self, world: World, index: int, command: HostCommand) -> float:
        """Best response [m/s^2] (ties go to the smallest |a|), capped by the safety rule."""
        if not world.reactive[index]:
            return 0.0
        memo = self._memo
        if memo is None or memo[0] is not world or memo[1] != command:
            memo = self._memo = (world, command, self.responses(world, command))
        return capped(memo[2][index], world, index, self.game)


def capped(a_x: float, world: World, index: int, game: GameConfig) -> float:
    """``a_x`` [m/s^2] capped by the safety rule of ``game`` for vehicle ``index`` (never below the
    grid's lowest acceleration)."""
    limit = safe_accel_limit(world, index, game.safety)
    if a_x <= limit:
        return a_x
    return max(limit, game.follower_accel_min)
