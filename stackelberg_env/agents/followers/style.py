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

from planners import costs
from planners.game.followers import best_responses_after
from planners.game.joint import joint_best_response
from planners.game.ties import smallest_best_response, smallest_best_responses
from planners.params import GameConfig
from styles import Weights

from stackelberg_env.agents.safety import safe_accel_limit
from stackelberg_env.sim.commands import HostCommand
from stackelberg_env.sim.follower_setup import cruise_limit, follower_batch, follower_cost_table
from stackelberg_env.sim.perception import nearest_ahead
from stackelberg_env.sim.world import World

# the follower's tie rule lives with the game (planners.game.ties); its names stay importable here
__all__ = ["StyleFollowerPolicy", "smallest_best_response", "smallest_best_responses", "joint_setup"]


class StyleFollowerPolicy:
    """Acceleration of an obstacle vehicle from its style-weighted cost, eq. (12)-(20).

    All followers respond to the same committed command, so the first ``act`` of a cycle computes
    every reactive follower's best response in one vectorized evaluation
    (:func:`planners.game.followers.best_responses_after`) and the others read it.
    """

    def __init__(self, game: GameConfig | None = None) -> None:
        self.game = game or GameConfig()
        self._grid = _read_only(self.game.follower_grid())
        self._t = _read_only(self.game.sample_times())
        # (world, command, {index: a_x}) of the current cycle, one per view of the world with several
        # hosts (stackelberg_env.sim.hosts: the followers of one cycle alternate between the views)
        self._memo: list = []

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
            xs, vs, _ = world.as_lists()
            batch = follower_batch(world, range(1, world.n), command.intention, self.game)
            host = (xs[0], vs[0], float(command.a_x), float(world.speed_limit))
            rows = None if len(reactive) == world.n - 1 else [j - 1 for j in reactive]
            best = best_responses_after(batch, host, self._t, self._grid, self.game, rows)
            out.update(zip(reactive, best.tolist()))
        return out

    def act(self, world: World, index: int, command: HostCommand) -> float:
        """Best response [m/s^2] (ties go to the smallest |a|), capped by the safety rule."""
        if not world.reactive[index]:
            return 0.0
        memo = next((m for m in self._memo if m[0] is world and m[1] == command), None)
        if memo is None:
            memo = (world, command, self.responses(world, command))
            self._memo = self._memo[-(_MEMO_VIEWS - 1) :] + [memo]
        return capped(memo[2][index], world, index, self.game)

    def joint_act(self, world: World, index: int, hosts: "dict[int, HostCommand]") -> float:
        """Best response [m/s^2] of follower ``index`` engaged by several hosts at once (``hosts``:
        host row -> its committed command, each announcing a change into its lane with it as that
        side's follower): :func:`planners.game.joint.joint_best_response` on its style's weights,
        its own vehicle ahead being the nearest non-host ahead in its lanes, v^max the speed limit
        (eq. 19 while engaged); capped by the safety rule as :meth:`act`."""
        if not world.reactive[index]:
            return 0.0
        best = joint_best_response(*joint_setup(world, index, hosts), self._t, self._grid, self.game)
        return capped(best, world, index, self.game)

    def lane_command(self, world: World, index: int, command: HostCommand) -> int:
        """-1 / 0 / +1: the style-weighted lane choice of :mod:`.lanes` (``follower_lane_changes=True``)."""
        from stackelberg_env.agents.followers.lanes import style_lane_command  # lanes imports this module's neighbours

        return style_lane_command(world, index, command, self.game)


_MEMO_VIEWS = 4  # cycles' responses kept: one per host view (a scene has rarely more hosts)


def joint_setup(world: World, index: int, hosts: "dict[int, HostCommand]") -> tuple:
    """The arguments (follower, weights, own vehicle ahead, v^max, host tracks) of
    :func:`planners.game.joint.joint_follower_costs` for follower ``index`` engaged by ``hosts``
    (row -> committed command): its state and speed bound, its style's weights, the nearest
    vehicle ahead in its lanes that is not a host, the speed limit (eq. 19 while engaged), and each
    host's (X, v_x, a_x, speed bound)."""
    xs, vs, lanes = world.as_lists()
    limit = float(world.speed_limit)
    exclude = (index, *hosts)
    found = [nearest_ahead(world, lane, xs[index], exclude=exclude) for lane in {lanes[index], world.other_lanes()[index]}]
    found = [j for j in found if j is not None]
    ahead = min(found, key=lambda j: (xs[j], j)) if found else None
    own = None if ahead is None else (xs[ahead], vs[ahead])
    tracks = [(xs[k], vs[k], float(c.a_x), limit) for k, c in sorted(hosts.items())]
    return (xs[index], vs[index], limit), world.styles[index].weights, own, cruise_limit(world, index, True), tracks


def _read_only(a: np.ndarray) -> np.ndarray:
    """``a`` made read-only: the grids are shared by every call and must not change."""
    a.flags.writeable = False
    return a


def capped(a_x: float, world: World, index: int, game: GameConfig) -> float:
    """``a_x`` [m/s^2] capped by the safety rule of ``game`` for vehicle ``index`` (never below the
    grid's lowest acceleration)."""
    limit = safe_accel_limit(world, index, game.safety)
    if a_x <= limit:
        return a_x
    return max(limit, game.follower_accel_min)
