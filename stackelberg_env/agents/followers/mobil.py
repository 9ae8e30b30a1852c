"""The "mobil" follower: IDM car following and the MOBIL lane-change rule (highway-env's traffic).

Not in the paper. Car following: :func:`planners.idm.follow_leader` behind the nearest vehicle
ahead in its lane (a vehicle straddling two lanes leads in both, and a straddling follower follows
the leaders of both); while its turn signal is on, the smaller of that and the IDM behind the
target lane's vehicle ahead (highway-env's rule during a change). Clipped to the IDM's command
limit and the follower bounds of :class:`GameConfig`, capped by the longitudinal safety rule of the
built-in drivers (:mod:`planners.safety`). It ignores the host's announcements, as "idm" does.

Lane choice (``follower_lane_changes=True``, :mod:`.lanes`): at its decision instants (every
``MOBILParams.decision_interval`` s) :func:`planners.idm.mobil_follower_choice` on the six IDM
accelerations of each adjacent lane (:func:`planners.idm.side_accelerations`; neighbours by
:mod:`stackelberg_env.sim.perception`: ahead dX > 0, behind dX <= 0), then only into a gap
:func:`~stackelberg_env.agents.safety.change_is_safe` accepts (MOBIL's own b_safe on the IDM too). Parameters:
:class:`planners.idm.MobilFollowerParams` (presets ``highway_env()``, ``keep_right()``).
A non-reactive vehicle keeps its speed and lane.

Lanes that end (issue 26; highway-env gives its merging lanes' ends the same role): the end of a
lane ahead is a standing car at the end in the IDM of that lane (car following brakes for the end
of its own lane, and MOBIL's accelerations of the old and the new lane see the ends), and only a
lane that is there for the whole change is a candidate
(:func:`~stackelberg_env.sim.world.lane_open_for_change`).
"""

from __future__ import annotations

import numpy as np

from planners.idm import LaneCar, MobilFollowerParams, clip_command, follow_leader, mobil_follower_choice, side_accelerations
from planners.params import GameConfig

from stackelberg_env.agents.followers.idm import lane_car
from stackelberg_env.agents.followers.lanes import lane_end_car, may_consider, ongoing_command
from stackelberg_env.agents.followers.style import capped
from stackelberg_env.agents.safety import change_is_safe
from stackelberg_env.sim.commands import HostCommand
from stackelberg_env.sim.perception import nearest_ahead, nearest_behind, own_leaders
from stackelberg_env.sim.world import World, lane_open_for_change

__all__ = ["MobilFollowerPolicy"]


class MobilFollowerPolicy:
    """IDM + MOBIL follower (see the module docstring).

    game : bounds of the follower's accelerations and the safety rule (GameConfig)
    params : :class:`planners.idm.MobilFollowerParams` (default: textbook IDM and MOBIL)
    """

    def __init__(self, game: GameConfig | None = None, params: MobilFollowerParams | None = None) -> None:
        if params is not None and not isinstance(params, MobilFollowerParams):
            raise ValueError(f"mobil follower: params must be a planners.idm.MobilFollowerParams, got {params!r}")
        self.game = game or GameConfig()
        self.params = params or MobilFollowerParams()

    def act(self, world: World, index: int, command: HostCommand) -> float:
        """IDM acceleration [m/s^2] of vehicle ``index``; ``command`` is not used (no announcements)."""
        if not world.reactive[index]:
            return 0.0
        idm, me = self.params.idm, lane_car(world, index)
        leader = int(own_leaders(world, np.array([index]), np.array([False]))[0])
        lane = int(world.lanes()[index])
        a = follow_leader(me, _with_end(world, index, lane, lane_car(world, None if leader < 0 else leader)), idm)
        m = world.maneuver(index)
        if m is not None and m.signalling(world.t):
            ahead = lane_car(world, nearest_ahead(world, m.to_lane, float(world.x[index]), exclude=(index,)))
            a = min(a, follow_leader(me, _with_end(world, index, m.to_lane, ahead), idm))
        a = float(clip_command(a, idm))
        return capped(min(max(a, self.game.follower_accel_min), self.game.follower_accel_max), world, index, self.game)

    def lane_command(self, world: World, index: int, command: HostCommand) -> int:
        """-1 / 0 / +1: MOBIL's lane choice under the rules of :mod:`.lanes`."""
        mobil = self.params.mobil
        ongoing = ongoing_command(world, index, self.game)
        if ongoing is not None:
            return ongoing
        if not may_consider(world, index, command, self.game, mobil.decision_interval):
            return 0
        alpha = mobil_follower_choice(self._sides(world, index), float(world.v[index]), self.params)
        if alpha and change_is_safe(world, index, alpha, self.game.safety):
            return alpha
        return 0

    def _sides(self, world: World, index: int) -> dict:
        """:class:`planners.idm.MobilSide` of each adjacent lane that exists."""
        lanes, x = world.as_lists()[2], float(world.x[index])
        lane = lanes[index]

        def car(lane_: int, ahead: bool):
            if ahead:
                return _with_end(world, index, lane_, lane_car(world, nearest_ahead(world, lane_, x, exclude=(index,))))
            return lane_car(world, nearest_behind(world, lane_, x, exclude=(index,)))

        me, old_ahead, old_behind = lane_car(world, index), car(lane, True), car(lane, False)
        sides = {}
        for alpha in (-1, 1):
            if lane_open_for_change(world, index, lane + alpha):
                sides[alpha] = side_accelerations(me, old_ahead, old_behind, car(lane + alpha, True), car(lane + alpha, False), self.params.idm)
        return sides


def _with_end(world: World, index: int, lane: int, ahead: "LaneCar | None") -> "LaneCar | None":
    """``ahead`` or, if nearer, the end of ``lane`` ahead of ``index`` as a standing car of zero
    length at the end (the IDM gap is then the distance from ``index``'s front to the end)."""
    end = lane_end_car(world, index, lane)
    if end is None:
        return ahead
    stop = LaneCar(end[0] - 0.5 * float(world.length[index]), 0.0, 0.1, 0.0)
    return stop if ahead is None or stop.x < ahead.x - 0.5 * ahead.length else ahead
