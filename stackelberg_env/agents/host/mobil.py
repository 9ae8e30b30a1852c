"""The "mobil" host: no game; IDM longitudinal control and the MOBIL lane-change rule.

A baseline that is not in the paper (highway-env's traffic drives this way). The decision
(alpha, a_x, intention) comes from :func:`planners.idm.decide_mobil` instead of the Stackelberg
game; the rest of the Fig. 7 loop is the Stackelberg host's, unchanged: the MPC (eq. 32-42)
plans the lateral motion toward lane delta + alpha at the decided a_x, and an emergency-braking
plan still overrides a_x.

How the world is read (conventions of :mod:`stackelberg_env.sim.world`: lane 1 is the leftmost,
alpha = -1 is a change to the left, X grows forward):

* each vehicle's lane is the lane of its centre, and a follower straddling two lanes during its
  lane change (``World.other_lanes``) is in both; in a lane, "ahead" is the nearest vehicle with
  X >= the host's, "behind" the nearest with X < the host's (highway-env's rule, as
  :class:`planners.idm.LaneNeighbours` documents); every vehicle on the road counts, however far;
* desired speeds [m/s]: the host's is the speed limit (the v^max of eq. 10), an obstacle
  vehicle's its cruise speed (a non-reactive vehicle's too: MOBIL only predicts its IDM);
* IDM gaps are bumper to bumper from the vehicles' own lengths [m].

State (the adapter's job, see :mod:`planners.idm`): MOBIL is evaluated at t = 0 and then every
``MOBILParams.decision_interval`` seconds, never while a change is under way. A change is under
way from the decision until the host's centre is within ``settle_tol`` of the target lane's centre
line; meanwhile alpha points to the target lane (0 once the centre has crossed into it), the
intention announces it until the crossing, and a_x is the smaller IDM behind the leaders of the
origin and target lanes. a_x is clipped to the host's action bounds of :class:`GameConfig`.
"""

from __future__ import annotations

from dataclasses import replace

from planners.game import HostDecision
from planners.idm import IDMParams, LaneCar, LaneNeighbours, MOBILParams, clip_command, decide_mobil, follow_leader
from planners.mpc import MPCConfig
from planners.params import GameConfig

from stackelberg_env.agents.followers.idm import lane_car
from stackelberg_env.agents.host.stackelberg import DecisionPlanner
from stackelberg_env.sim.world import World

__all__ = ["MobilHost", "lane_neighbours_alongside_ahead"]


def lane_neighbours_alongside_ahead(world: World, lane: int, host: int = 0) -> tuple[int | None, int | None]:
    """(index ahead, index behind) of ``host`` in ``lane``: nearest with X >= the host's, nearest with X < it.

    A vehicle exactly alongside (same X) counts as the one *ahead*: MOBIL's leader in that lane,
    which the IDM must follow. The observations' neighbour table
    (:func:`stackelberg_env.sim.perception.lane_neighbours`) counts it as *behind* instead. A
    vehicle straddling two lanes (``World.other_lanes``) is in both.
    """
    lanes = world.lanes()
    others = world.other_lanes() if world.changing else None
    x0 = world.x[host]
    ahead = behind = None
    for j in range(world.n):
        if j == host or (lanes[j] != lane and (others is None or others[j] != lane)):
            continue
        dx = world.x[j] - x0
        if dx >= 0.0 and (ahead is None or dx < world.x[ahead] - x0):
            ahead = j
        elif dx < 0.0 and (behind is None or dx > world.x[behind] - x0):
            behind = j
    return ahead, behind


class MobilHost(DecisionPlanner):
    """IDM + MOBIL host on the Stackelberg host's Fig. 7 loop and MPC (see the module docstring).

    game, mpc : as for :class:`DecisionPlanner` (the game's host bounds clip a_x)
    idm : IDM parameters (default: Treiber et al. 2000 highway values, bumper-to-bumper gaps)
    mobil : MOBIL parameters (default: p = 0.5, a_th = 0.1 m/s^2, b_safe = 4 m/s^2, every 1 s)
    settle_tol : a change is over when the host's centre is this close to the target centre line [m]
    """

    def __init__(
        self,
        game: GameConfig | None = None,
        mpc: MPCConfig | None = None,
        response_model=None,
        idm: IDMParams | None = None,
        mobil: MOBILParams | None = None,
        settle_tol: float = 0.2,
    ) -> None:
        if idm is not None and not isinstance(idm, IDMParams):
            raise ValueError(f"mobil host: idm must be a planners.idm.IDMParams, got {idm!r}")
        if mobil is not None and not isinstance(mobil, MOBILParams):
            raise ValueError(f"mobil host: mobil must be a planners.idm.MOBILParams, got {mobil!r}")
        if isinstance(settle_tol, bool) or not isinstance(settle_tol, (int, float)) or not settle_tol > 0:
            raise ValueError(f"mobil host: settle_tol must be a number > 0 [m], got {settle_tol!r}")
        super().__init__(game=game, mpc=mpc, response_model=response_model)
        self.idm = idm or IDMParams()
        self.mobil = mobil or MOBILParams()
        self.settle_tol = float(settle_tol)

    def reset(self) -> None:
        super().reset()
        self._target: int | None = None  # lane of the change under way
        self._origin: int | None = None  # the lane it started from
        self._next_eval = 0.0  # time of the next MOBIL evaluation [s]
        self._cached: tuple[World, HostDecision] | None = None

    def _clip(self, a_x: float) -> float:
        a = float(clip_command(a_x, self.idm))
        return min(max(a, self.game.host_accel_min), self.game.host_accel_max)

    def _decide(self, world: World, ctx, situation, predicted: dict) -> HostDecision:
        # the Fig. 7 loop re-decides with the MPC's a_y feedback, which MOBIL does not use:
        # decide once per world snapshot, so the state advances once per cycle
        if self._cached is not None and self._cached[0] is world:
            return self._cached[1]
        decision = self._mobil_decision(world)
        self._cached = (world, decision)
        return decision

    def mobil_decision(self, world: World) -> HostDecision:
        """MOBIL's decision in ``world`` (what :meth:`act` uses; it advances the model's own lane-change
        state: the target lane and the next evaluation time)."""
        return self._mobil_decision(world)

    def _mobil_decision(self, world: World) -> HostDecision:
        lane = int(world.lanes()[0])
        n_lanes = world.road.n_lanes
        host = lane_car(world, 0, desired_speed=float(world.speed_limit))
        if self._target is not None:
            if lane == self._target and abs(float(world.y[0]) - float(world.road.lane_center(lane))) <= self.settle_tol:
                self._target = None
                self._next_eval = float(world.t) + self.mobil.decision_interval
            else:
                return self._ongoing(world, host, lane)
        neighbours = {}
        for alpha in (-1, 0, 1):
            if 1 <= lane + alpha <= n_lanes:
                ahead, behind = lane_neighbours_alongside_ahead(world, lane + alpha)
                neighbours[alpha] = LaneNeighbours(lane_car(world, ahead), lane_car(world, behind))
        decision = decide_mobil(host, neighbours[0], neighbours.get(-1), neighbours.get(1), self.idm, self.mobil)
        if world.t + 1e-9 < self._next_eval:
            # between evaluations: keep the lane, IDM behind the current leader
            return replace(
                decision, alpha=0, turn_signal=0, intention=(), leader_cost=decision.option_costs[0],
                accel=self._clip(follow_leader(host, neighbours[0].ahead, self.idm)),
            )
        self._next_eval = float(world.t) + self.mobil.decision_interval
        if decision.alpha != 0:
            self._target, self._origin = lane + decision.alpha, lane
        return replace(decision, accel=self._clip(decision.accel))

    def _ongoing(self, world: World, host: LaneCar, lane: int) -> HostDecision:
        """The decision while a change toward ``self._target`` is under way (no MOBIL evaluation)."""
        target = self._target
        assert target is not None
        alpha = target - lane
        if abs(alpha) > 1:  # pushed two lanes away (cannot happen with the MPC tracking one lane): re-aim
            alpha = 1 if alpha > 0 else -1
        accel = follow_leader(host, lane_car(world, lane_neighbours_alongside_ahead(world, lane)[0]), self.idm)
        for other in (target, self._origin):
            if other is not None and other != lane and 1 <= other <= world.road.n_lanes:
                accel = min(accel, follow_leader(host, lane_car(world, lane_neighbours_alongside_ahead(world, other)[0]), self.idm))
        return HostDecision(
            alpha=alpha,
            accel=self._clip(accel),
            turn_signal=alpha,
            intention=(alpha,) if alpha != 0 else (),
            leader_cost=0.0,
            option_costs={0: 0.0, alpha: 0.0},
            responses={},
            tables={},
            model="mobil",
            details={"sides": {}, "safe": {}},
        )
