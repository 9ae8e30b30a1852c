"""Intelligent Driver Model (IDM) and the MOBIL lane-change rule, as pure functions.

Not part of the paper: these are the baseline traffic models that interaction
research compares the Stackelberg host against (highway-env's traffic is IDM
plus MOBIL). They take plain numbers or numpy arrays, so the environment's
adapters only have to find the neighbours and read their states.

IDM (Treiber, Hennecke & Helbing, Phys. Rev. E 62, 1805, 2000)::

    a = a_max * [1 - (v / v0)^delta - (s* / s)^2]
    s* = s0 + v T + v (v - v_front) / (2 sqrt(a_max b))

MOBIL (Kesting, Treiber & Helbing, Transp. Res. Rec. 1999, 2007), symmetric
form as highway-env implements it: change lanes when the new follower is not
forced to brake harder than ``b_safe`` and::

    (a_self_after - a_self) + p * (new_follower gain + old follower gain) >= a_th

Distance conventions. :func:`acceleration` always takes the bumper-to-bumper
``gap`` [m]. Each :class:`IDMParams` says how it measures distance through
``gap_offset``: the formula uses ``s = gap + gap_offset``. The textbook
parameters use the gap itself (``gap_offset = 0``). highway-env measures the
distance centre to centre (``lane_distance_to``) and sets its jam distance to
5 m + the car length (10 m, also centre to centre), so its preset has
``gap_offset`` = the vehicle length and ``jam_distance`` = 10 m: for its 5 m
cars that is 5 m bumper to bumper.

What the adapter still owns (kept out of these formulas, as highway-env keeps
it out of ``IDMVehicle.acceleration``): clipping the command to
``IDMParams.command_limit`` (:func:`clip_command`); taking the minimum of the
current and target lanes' IDM while a lane change is under way; evaluating
MOBIL only every ``MOBILParams.decision_interval`` seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .checks import finite
from .game.types import HostDecision

FloatArray = NDArray[np.float64]

__all__ = [
    "IDMParams",
    "acceleration",
    "clip_command",
    "MOBILParams",
    "LaneCar",
    "follow_leader",
    "MobilSide",
    "side_accelerations",
    "mobil_change",
    "mobil_lane_change",
    "LaneNeighbours",
    "decide_mobil",
    "MobilDecision",
    "MobilFollowerParams",
    "mobil_incentive",
    "mobil_follower_choice",
]

# The MOBIL host's own result type before every model returned HostDecision (sides and safe are
# in .details; its option costs are minus MOBIL's incentives, not comparable with the games').
MobilDecision = HostDecision

# highway-env's utils.not_zero: divisors smaller than this (in magnitude) are replaced by it.
_NOT_ZERO = 1e-2


@dataclass(frozen=True)
class IDMParams:
    """Parameters of the Intelligent Driver Model.

    The defaults are the highway values of Treiber, Hennecke & Helbing (2000):
    a_max = 0.73 m/s^2, b = 1.67 m/s^2, delta = 4, T = 1.6 s, s0 = 2 m, measured
    bumper to bumper. The desired speed v0 is an argument of :func:`acceleration`,
    not a parameter, because it differs per vehicle.

    max_accel : a_max, maximum (comfortable) acceleration [m/s^2], > 0
    comfortable_decel : b, comfortable deceleration, a positive number [m/s^2], > 0
    delta : acceleration exponent [-], > 0
    time_headway : T, desired time gap [s], >= 0
    jam_distance : s0, minimum distance at standstill [m], >= 0, in the convention of ``gap_offset``
    gap_offset : added to the bumper-to-bumper gap to get the distance the formula uses [m], >= 0
        (0: bumper to bumper; highway-env: the car length, i.e. centre to centre)
    clamp_dynamic_gap : True takes max(0, v T + v dv / (2 sqrt(a b))) in s*, as Treiber & Kesting's
        textbook does (a fast-approaching leader never *shrinks* s*); False is the 2000 paper's
        and highway-env's unclamped s*
    command_limit : bound |a| of the applied command [m/s^2], > 0 (inf: none); used by
        :func:`clip_command`, not by :func:`acceleration` (MOBIL reasons on unclipped values)
    """

    max_accel: float = 0.73
    comfortable_decel: float = 1.67
    delta: float = 4.0
    time_headway: float = 1.6
    jam_distance: float = 2.0
    gap_offset: float = 0.0
    clamp_dynamic_gap: bool = True
    command_limit: float = math.inf

    def __post_init__(self) -> None:
        finite("IDMParams", "max_accel", self.max_accel, 0.0, strict=True)
        finite("IDMParams", "comfortable_decel", self.comfortable_decel, 0.0, strict=True)
        finite("IDMParams", "delta", self.delta, 0.0, strict=True)
        finite("IDMParams", "time_headway", self.time_headway, 0.0)
        finite("IDMParams", "jam_distance", self.jam_distance, 0.0)
        finite("IDMParams", "gap_offset", self.gap_offset, 0.0)
        if not isinstance(self.clamp_dynamic_gap, bool):
            raise ValueError(f"IDMParams.clamp_dynamic_gap must be a bool, got {self.clamp_dynamic_gap!r}")
        finite("IDMParams", "command_limit", self.command_limit, 0.0, strict=True, allow_inf=True)

    @classmethod
    def highway_env(cls, vehicle_length: float = 5.0) -> "IDMParams":
        """highway-env's ``IDMVehicle``: COMFORT_ACC_MAX 3, COMFORT_ACC_MIN -5, DELTA 4, TIME_WANTED 1.5 s,
        DISTANCE_WANTED 5 m + 5 m, ACC_MAX 6, distances centre to centre, s* unclamped.

        vehicle_length : length of the two cars [m] (highway-env's is 5 m); the centre-to-centre
            distance is the gap plus this. For cars of different lengths pass the mean of the
            follower's and the leader's. DISTANCE_WANTED stays 10 m, as highway-env hard-codes
            it from its default length.

        highway-env first clips the target speed to the lane's speed limit: pass that clipped
        value as ``desired_speed``. Its lane index grows to the right (index - 1 is the left
        lane), so its side lanes map onto the paper's alpha = -1 / +1 in that order.
        """
        finite("IDMParams.highway_env", "vehicle_length", vehicle_length, 0.0)
        return cls(
            max_accel=3.0,
            comfortable_decel=5.0,
            delta=4.0,
            time_headway=1.5,
            jam_distance=10.0,
            gap_offset=float(vehicle_length),
            clamp_dynamic_gap=False,
            command_limit=6.0,
        )


def _array(name: str, value: ArrayLike) -> FloatArray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric, got {value!r}") from exc
    return arr


def acceleration(
    speed: ArrayLike,
    desired_speed: ArrayLike,
    gap: ArrayLike,
    front_speed: ArrayLike,
    params: IDMParams = IDMParams(),
) -> FloatArray:
    """IDM acceleration [m/s^2], vectorized (all arguments broadcast).

    speed : v, the vehicle's speed [m/s], finite and >= 0
    desired_speed : v0 [m/s], finite and > 0
    gap : bumper-to-bumper gap to the leader [m]; ``inf`` when there is no leader (free road).
        Overlapping cars (negative gaps) are allowed: the distance s is floored at 1 cm, so the
        result stays finite and a deeper overlap never brakes less. (highway-env's ``not_zero``
        keeps the sign instead; the two agree whenever its leader is ahead, s >= 0, which is
        how its ``neighbour_vehicles`` picks leaders.)
    front_speed : the leader's speed [m/s], finite and >= 0; ignored (may be NaN) where gap is inf

    Returns a_max [1 - (v/v0)^delta - (s*/s)^2] with s = gap + gap_offset. With
    :meth:`IDMParams.highway_env` this is exactly ``IDMVehicle.acceleration`` for
    aligned cars on a straight lane.
    """
    p = params
    v = _array("speed", speed)
    v0 = _array("desired_speed", desired_speed)
    s_gap = _array("gap", gap)
    v_front = _array("front_speed", front_speed)
    if not np.all(np.isfinite(v)) or np.any(v < 0):
        raise ValueError(f"speed must be finite and >= 0 [m/s], got {speed!r}")
    if not np.all(np.isfinite(v0)) or np.any(v0 <= 0):
        raise ValueError(f"desired_speed must be finite and > 0 [m/s], got {desired_speed!r}")
    if np.any(np.isnan(s_gap)) or np.any(s_gap == -np.inf):
        raise ValueError(f"gap must be a number or +inf (no leader) [m], got {gap!r}")
    has_leader = np.isfinite(s_gap)
    front_ok = np.isfinite(v_front) & (v_front >= 0)
    if np.any(has_leader & ~np.broadcast_to(front_ok, np.broadcast_shapes(has_leader.shape, front_ok.shape))):
        raise ValueError(f"front_speed must be finite and >= 0 [m/s] where there is a leader, got {front_speed!r}")

    free = p.max_accel * (1.0 - np.power(v / np.maximum(v0, _NOT_ZERO), p.delta))
    dynamic = v * p.time_headway + v * (v - np.where(has_leader, v_front, 0.0)) / (2.0 * math.sqrt(p.max_accel * p.comfortable_decel))
    if p.clamp_dynamic_gap:
        dynamic = np.maximum(dynamic, 0.0)
    desired = p.jam_distance + dynamic
    distance = np.maximum(np.where(has_leader, s_gap + p.gap_offset, 1.0), _NOT_ZERO)
    interaction = np.where(has_leader, p.max_accel * (desired / distance) ** 2, 0.0)
    return np.asarray(free - interaction, dtype=float)


def clip_command(accel: ArrayLike, params: IDMParams = IDMParams()) -> FloatArray:
    """The applied command: ``accel`` [m/s^2] clipped to [-command_limit, command_limit] (highway-env's ACC_MAX)."""
    return np.clip(_array("accel", accel), -params.command_limit, params.command_limit)


# ---------------------------------------------------------------------------
# MOBIL
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class MOBILParams:
    """Parameters of the MOBIL lane-change rule (symmetric form, no keep-right bias).

    Defaults are typical textbook values (Kesting, Treiber & Helbing 2007): p = 0.5,
    a_th = 0.1 m/s^2, b_safe = 4 m/s^2; no minimum speed.

    politeness : p, weight of the other drivers' acceleration gains [-], in [0, 1]
    min_accel_gain : a_th, the change must gain at least this much acceleration [m/s^2], >= 0
    max_braking_imposed : b_safe, the new follower may not have to brake harder than this [m/s^2], >= 0
    min_speed : no lane change below this speed [m/s], >= 0 (highway-env: 1)
    decision_interval : how often the adapter should evaluate the rule [s], > 0 (highway-env's
        LANE_CHANGE_DELAY; not used by the pure functions)
    """

    politeness: float = 0.5
    min_accel_gain: float = 0.1
    max_braking_imposed: float = 4.0
    min_speed: float = 0.0
    decision_interval: float = 1.0

    def __post_init__(self) -> None:
        finite("MOBILParams", "politeness", self.politeness, 0.0)
        if self.politeness > 1.0:
            raise ValueError(f"MOBILParams.politeness must lie in [0, 1], got {self.politeness!r}")
        finite("MOBILParams", "min_accel_gain", self.min_accel_gain, 0.0)
        finite("MOBILParams", "max_braking_imposed", self.max_braking_imposed, 0.0)
        finite("MOBILParams", "min_speed", self.min_speed, 0.0)
        finite("MOBILParams", "decision_interval", self.decision_interval, 0.0, strict=True)

    @classmethod
    def highway_env(cls) -> "MOBILParams":
        """highway-env's ``IDMVehicle``: POLITENESS 0, LANE_CHANGE_MIN_ACC_GAIN 0.2, LANE_CHANGE_MAX_BRAKING_IMPOSED 2,
        LANE_CHANGE_DELAY 1 s, and no change below 1 m/s."""
        return cls(politeness=0.0, min_accel_gain=0.2, max_braking_imposed=2.0, min_speed=1.0, decision_interval=1.0)


class MobilSide(NamedTuple):
    """The six IDM accelerations [m/s^2] MOBIL compares for one candidate lane.

    ``*_after`` are those after the change. A vehicle that does not exist has 0 before and
    after (highway-env's rule: the IDM of a missing vehicle is 0), so it neither vetoes the
    change nor counts in the politeness term.

    self_accel : host behind its current leader; self_accel_after : host behind the target lane's leader
    new_follower_accel : target lane's follower behind the target lane's leader; ..._after : behind the host
    old_follower_accel : current lane's follower behind the host; ..._after : behind the current leader
    """

    self_accel: float
    self_accel_after: float
    new_follower_accel: float
    new_follower_accel_after: float
    old_follower_accel: float
    old_follower_accel_after: float


@dataclass(frozen=True)
class LaneCar:
    """One vehicle as IDM/MOBIL see it: centre position x [m], speed v [m/s] (>= 0), desired speed [m/s] (> 0), length [m]."""

    x: float
    v: float
    desired_speed: float
    length: float = 5.0

    def __post_init__(self) -> None:
        finite("LaneCar", "x", self.x)
        finite("LaneCar", "v", self.v, 0.0)
        finite("LaneCar", "desired_speed", self.desired_speed, 0.0, strict=True)
        finite("LaneCar", "length", self.length, 0.0)


def follow_leader(ego: LaneCar | None, front: LaneCar | None, params: IDMParams = IDMParams()) -> float:
    """IDM acceleration [m/s^2] of ``ego`` behind ``front`` in its lane (None: free road).

    The gap is the centre distance minus half of each car's length. A missing ``ego`` gives 0
    (highway-env's rule, which MOBIL relies on). This is the "idm" follower: it sees the host
    only as ``front``, once the host is the nearest car ahead in its lane.
    """
    if ego is None:
        return 0.0
    if front is None:
        return float(acceleration(ego.v, ego.desired_speed, math.inf, 0.0, params))
    gap = front.x - ego.x - 0.5 * (front.length + ego.length)
    return float(acceleration(ego.v, ego.desired_speed, gap, front.v, params))


def side_accelerations(
    host: LaneCar,
    old_ahead: LaneCar | None,
    old_behind: LaneCar | None,
    new_ahead: LaneCar | None,
    new_behind: LaneCar | None,
    params: IDMParams = IDMParams(),
) -> MobilSide:
    """The :class:`MobilSide` of one candidate lane, from the states of the four neighbours.

    Which vehicles count (highway-env's ``Road.neighbour_vehicles``): in each lane, the
    nearest vehicle with x >= the host's is "ahead", the nearest with x < the host's is
    "behind"; None when the lane has no such vehicle. The gap is centre distance minus
    half of each car's length.
    """
    pairs = (
        (host, old_ahead), (host, new_ahead), (new_behind, new_ahead),
        (new_behind, host), (old_behind, host), (old_behind, old_ahead),
    )
    # one vectorized IDM call for the pairs whose follower exists (a missing one gives 0)
    present = [(ego, front) for ego, front in pairs if ego is not None]
    out = np.zeros(len(pairs))
    if present:
        speed = [ego.v for ego, _ in present]
        desired = [ego.desired_speed for ego, _ in present]
        gap = [math.inf if f is None else f.x - e.x - 0.5 * (f.length + e.length) for e, f in present]
        front = [0.0 if f is None else f.v for _, f in present]
        out[[i for i, (ego, _) in enumerate(pairs) if ego is not None]] = acceleration(speed, desired, gap, front, params)
    return MobilSide(*(float(a) for a in out))


def mobil_change(
    self_accel: ArrayLike,
    self_accel_after: ArrayLike,
    new_follower_accel: ArrayLike,
    new_follower_accel_after: ArrayLike,
    old_follower_accel: ArrayLike,
    old_follower_accel_after: ArrayLike,
    params: MOBILParams = MOBILParams(),
    speed: ArrayLike | None = None,
) -> NDArray[np.bool_]:
    """MOBIL for one candidate lane, vectorized: True where the change should be made.

    Accelerations [m/s^2] as in :class:`MobilSide`; pass 0 before and after for a vehicle
    that does not exist. The change is made when, as in highway-env's ``IDMVehicle.mobil``
    (its route branch aside):

    * safety: ``new_follower_accel_after >= -max_braking_imposed`` (highway-env rejects when
      it is strictly below), and
    * incentive: ``(self_accel_after - self_accel) + politeness * (new_follower_accel_after -
      new_follower_accel + old_follower_accel_after - old_follower_accel) >= min_accel_gain``, and
    * ``|speed| >= min_speed`` when ``speed`` [m/s] is given.
    """
    values = [_array(n, a) for n, a in (
        ("self_accel", self_accel), ("self_accel_after", self_accel_after),
        ("new_follower_accel", new_follower_accel), ("new_follower_accel_after", new_follower_accel_after),
        ("old_follower_accel", old_follower_accel), ("old_follower_accel_after", old_follower_accel_after),
    )]
    for name, arr in zip(MobilSide._fields, values):
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} must be finite [m/s^2] (use 0 for a missing vehicle), got {arr!r}")
    a_self, a_self_new, a_nf, a_nf_new, a_of, a_of_new = values
    safe = a_nf_new >= -params.max_braking_imposed
    gain = (a_self_new - a_self) + params.politeness * (a_nf_new - a_nf + a_of_new - a_of)
    change = safe & (gain >= params.min_accel_gain)
    if speed is not None:
        v = _array("speed", speed)
        if not np.all(np.isfinite(v)):
            raise ValueError(f"speed must be finite [m/s], got {speed!r}")
        change = change & (np.abs(v) >= params.min_speed)
    return np.asarray(change, dtype=bool)


def mobil_lane_change(
    left: MobilSide | None, right: MobilSide | None, speed: float, params: MOBILParams = MOBILParams()
) -> int:
    """The lane change alpha in {-1, 0, +1} that MOBIL recommends (paper convention: -1 = left).

    left, right : the candidate lanes' accelerations, None where that lane does not exist
    speed : the host's speed [m/s]

    highway-env checks the lane of index - 1 (its left) and then index + 1 (its right), each
    passing check overwriting the target, so when both sides pass the right one wins. We keep
    that rule for comparability.
    """
    alpha = 0
    for side, candidate in ((-1, left), (1, right)):
        if candidate is not None and bool(mobil_change(*candidate, params=params, speed=speed)):
            alpha = side
    return alpha


# ---------------------------------------------------------------------------
# The host as an IDM + MOBIL driver, in the common decision form
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class LaneNeighbours:
    """The host's neighbours in one lane (highway-env's rule: ahead has x >= the host's, behind x <)."""

    ahead: LaneCar | None = None
    behind: LaneCar | None = None


def decide_mobil(
    host: LaneCar,
    current: LaneNeighbours,
    left: LaneNeighbours | None,
    right: LaneNeighbours | None,
    idm: IDMParams = IDMParams(),
    mobil: MOBILParams = MOBILParams(),
) -> HostDecision:
    """The host's (alpha, a_x) from MOBIL and IDM as a :class:`~planners.game.types.HostDecision`
    with ``model == "mobil"`` (no game, no tables), the form the Fig. 7 loop and the MPC take.

    ``option_costs`` are *minus* MOBIL's incentive per side [m/s^2] (0 for keeping the lane), so
    lower is better as for the game models, but the units differ: do not compare them with
    game costs. ``leader_cost`` is that of the chosen option. ``details``: ``sides`` (the
    :class:`MobilSide` accelerations of each existing adjacent lane) and ``safe`` (per side, whether
    the new follower's braking stays within ``max_braking_imposed``).

    host : the host, with its desired speed
    current : its neighbours in its own lane; left, right : in the adjacent lanes (None: no lane)

    alpha is :func:`mobil_lane_change`; a_x is the IDM behind the current lane's leader and, when
    changing, the smaller of that and the IDM behind the target lane's leader (highway-env, while
    a change is under way), clipped by :func:`clip_command`. The decision announces only a
    chosen change (``intention`` = (alpha,)); ``responses`` is empty, since MOBIL predicts no
    follower reaction beyond the IDM. Re-evaluating only every ``decision_interval`` and not
    during a change is the caller's job (it holds the state).
    """
    sides: dict[int, MobilSide] = {}
    for alpha, lane in ((-1, left), (1, right)):
        if lane is not None:
            sides[alpha] = side_accelerations(host, current.ahead, current.behind, lane.ahead, lane.behind, idm)
    alpha = mobil_lane_change(sides.get(-1), sides.get(1), host.v, mobil)
    safe = {a: bool(s.new_follower_accel_after >= -mobil.max_braking_imposed) for a, s in sides.items()}
    option_costs = {0: 0.0}
    for a, s in sides.items():
        gain = (s.self_accel_after - s.self_accel) + mobil.politeness * (
            s.new_follower_accel_after - s.new_follower_accel + s.old_follower_accel_after - s.old_follower_accel
        )
        option_costs[a] = float(-gain)
    accel = follow_leader(host, current.ahead, idm)
    if alpha != 0:
        target = left if alpha == -1 else right
        assert target is not None
        accel = min(accel, follow_leader(host, target.ahead, idm))
    return HostDecision(
        alpha=alpha,
        accel=float(clip_command(accel, idm)),
        turn_signal=alpha,
        intention=(alpha,) if alpha != 0 else (),
        leader_cost=option_costs[alpha],
        option_costs=option_costs,
        responses={},
        model="mobil",
        details={"sides": sides, "safe": safe},
    )


# ---------------------------------------------------------------------------
# The "mobil" follower: IDM car following and MOBIL lane choice for traffic
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class MobilFollowerParams:
    """Parameters of the "mobil" follower (IDM plus MOBIL, the traffic of highway-env).

    idm : car following (:class:`IDMParams`); mobil : the lane-change rule (:class:`MOBILParams`)
    right_bias : a_bias [m/s^2], >= 0, the keep-right incentive of the asymmetric MOBIL (Kesting,
        Treiber & Helbing 2007): added to the incentive of a change to the right, subtracted from
        one to the left. highway-env's ``IDMVehicle`` has none (0, the default and its preset).

    Presets: ``MobilFollowerParams()`` (textbook IDM of Treiber et al. 2000, MOBIL of Kesting et al.
    2007, p = 0.5), :meth:`highway_env` (highway-env's IDMVehicle constants), :meth:`keep_right`
    (the textbook values with the European keep-right bias, a_bias = 0.3 m/s^2).
    """

    idm: IDMParams = IDMParams()
    mobil: MOBILParams = MOBILParams()
    right_bias: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.idm, IDMParams):
            raise ValueError(f"MobilFollowerParams.idm must be an IDMParams, got {self.idm!r}")
        if not isinstance(self.mobil, MOBILParams):
            raise ValueError(f"MobilFollowerParams.mobil must be a MOBILParams, got {self.mobil!r}")
        finite("MobilFollowerParams", "right_bias", self.right_bias, 0.0)

    @classmethod
    def highway_env(cls, vehicle_length: float = 5.0) -> "MobilFollowerParams":
        """highway-env's ``IDMVehicle``: :meth:`IDMParams.highway_env` and :meth:`MOBILParams.highway_env`
        (politeness 0, a_th 0.2, b_safe 2, a decision every second, none below 1 m/s), no bias."""
        return cls(IDMParams.highway_env(vehicle_length), MOBILParams.highway_env(), 0.0)

    @classmethod
    def keep_right(cls) -> "MobilFollowerParams":
        """The textbook values with a_bias = 0.3 m/s^2 (Kesting et al. 2007's asymmetric example)."""
        return cls(right_bias=0.3)


def mobil_incentive(side: MobilSide, alpha: int, params: MobilFollowerParams) -> float:
    """MOBIL's incentive [m/s^2] for the change alpha (-1 left, +1 right): own gain plus politeness
    times the followers' gains, plus ``right_bias`` for a change to the right (minus it to the left)."""
    m = params.mobil
    gain = (side.self_accel_after - side.self_accel) + m.politeness * (
        side.new_follower_accel_after - side.new_follower_accel + side.old_follower_accel_after - side.old_follower_accel
    )
    return float(gain + (params.right_bias if alpha == 1 else -params.right_bias))


def mobil_follower_choice(sides: "dict[int, MobilSide]", speed: float, params: MobilFollowerParams) -> int:
    """The change alpha in {-1, 0, +1} MOBIL recommends to a follower: among the candidate sides whose
    new follower need not brake harder than ``b_safe`` and whose incentive (:func:`mobil_incentive`)
    reaches a_th, the one of the larger incentive (left on a tie); 0 below ``min_speed`` [m/s].

    Departure from highway-env's order (the right side wins when both pass): the larger incentive
    wins, so with a bias the preferred side is the one the bias favours."""
    m = params.mobil
    if abs(speed) < m.min_speed:
        return 0
    best, best_gain = 0, -math.inf
    for alpha in (-1, 1):
        side = sides.get(alpha)
        if side is None or side.new_follower_accel_after < -m.max_braking_imposed:
            continue
        gain = mobil_incentive(side, alpha, params)
        if gain >= m.min_accel_gain and gain > best_gain:
            best, best_gain = alpha, gain
    return best
