"""Default parameters of the decision game, Section III (one place, documented).

The paper gives the structure of the costs, eq. (1)-(20), but not the values of
kappa, upsilon, l_v, the host's weights or the decision horizon. The defaults
below are physically sensible and were calibrated once, for all scenarios
together, so that the closed loop reproduces Section VI (see README "Defaults").
With the gap-aware eq. (10) (``target_gap_time`` 1.8 s) the calibration holds all
nine outcomes with every one of ahead_range (65 m), lane_exit_time (1.5 s),
lane_speed_weight (0.4), target_gap_time, target_gap_min (2 m), desire_margin and
interaction_range moved by 20 % either way (``examples/calibration_map.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from styles import Weights

from .checks import finite
from .safety import SafetyRule

__all__ = ["CostParams", "GameConfig", "DEFAULT_HOST_WEIGHTS"]


@dataclass(frozen=True)
class CostParams:
    """Coefficients of eq. (1)-(20).

    kappa_v_log, kappa_s_log : eq. (2) and (13), relative-speed [m^2/s^2] and gap [m^2] weights
    kappa_v_lat, kappa_s_lat : eq. (5), the same for the lateral (target-lane) interaction
    kappa_ax, kappa_ay : eq. (8), host comfort weights [s^4/m^2]
    kappa_ax_ov : eq. (17), obstacle-vehicle comfort weight [s^4/m^2]
    upsilon : the small guard of the denominators in eq. (2), (5), (13) [same units as the squares]
    l_v : safety length subtracted from the gaps, eq. (3), (6), (14) [m]
    """

    kappa_v_log: float = 2.0
    kappa_s_log: float = 4000.0
    kappa_v_lat: float = 2.0
    kappa_s_lat: float = 4000.0
    kappa_ax: float = 2.0
    kappa_ay: float = 2.0
    kappa_ax_ov: float = 2.0
    upsilon: float = 1.0
    l_v: float = 5.0

    def __post_init__(self) -> None:
        for name in ("kappa_v_log", "kappa_s_log", "kappa_v_lat", "kappa_s_lat", "kappa_ax", "kappa_ay", "kappa_ax_ov"):
            finite("CostParams", name, getattr(self, name), 0.0)
        finite("CostParams", "upsilon", self.upsilon, 0.0, strict=True)
        finite("CostParams", "l_v", self.l_v, 0.0)


MAX_N_SAMPLES = 1000  # upper bound of GameConfig.n_samples (see there)

DEFAULT_HOST_WEIGHTS = Weights(safety=0.4, comfort=0.2, efficiency=0.4)


@dataclass(frozen=True)
class GameConfig:
    """How the decision game of eq. (21)-(25) is set up.

    horizon_s : decision horizon over which costs are evaluated on predicted states [s]
    n_samples : number of evenly spaced prediction instants in (0, horizon_s], an integer in
        [1, MAX_N_SAMPLES] (1000: one instant every 3 ms of the default 3 s horizon; a run's time
        grows linearly with it, about 5 s for a 15 s episode at 1000, so 100000 would not end)
    host_accel_min, host_accel_max, host_accel_step : host grid of a_x, eq. (23) [m/s^2]
    follower_accel_min, follower_accel_max, follower_accel_step : Phi^2, eq. (22) [m/s^2]
    interaction_range : a target-lane vehicle farther than this (|dX|) is not a follower [m]
    ahead_range : a vehicle ahead farther than this does not bound eq. (10)/(19) or eq. (2) [m]
    desire_margin : the host signals a lane change it has not yet chosen when the target
        lane's eq. (10) speed exceeds the current lane's by this much [m/s]
    nominal_lateral_accel : |a_y| of eq. (8) before the MPC has fed back a plan [m/s^2]
    tie_tolerance : follower costs within this (absolute + relative) of the minimum are ties
    keep_longitudinal_safety : during a lane change (|alpha| = 1) also count eq. (2) against the
        vehicle ahead in the current lane and in the target lane (see :mod:`planners.game`);
        False gives eq. (1) exactly
    lane_exit_time : time a lane change takes to cross into the target lane; with
        ``keep_longitudinal_safety`` the current lane's leader counts before it, the target lane's after [s]
    target_gap_min, target_gap_time : gap-aware eq. (10): a vehicle ahead bounds the host's v_bar
        only at prediction instants where its gap (at the host's current speed) is below
        ``target_gap_min + target_gap_time * v_host`` [m, s]; ``target_gap_time = inf`` gives
        eq. (10) exactly (see ``planners.costs.gap_bounded_leader_speed``)
    target_gap_hysteresis : a leader that bounded v_bar at the previous decision keeps bounding it
        until its gap exceeds that desired gap by ``target_gap_hysteresis * v_host`` [s] (>= 0; not in
        the paper, it stops the host's a_x chattering at the threshold; see
        ``planners.game.bounding_lanes``); 0 turns it off
    lane_speed_weight : weight of the host's lane-speed deficit (v^max - v_bar)^2 added to
        eq. (9); 0 gives eq. (9) exactly (see ``planners.costs.lane_speed_deficit``)
    lane_end_weight, lane_end_time : the deadline of a lane that ends (issue 26, not in the paper:
        its roads go on): at a prediction instant where the host is in such a lane, eq. (1)'s safety
        term gains ``lane_end_weight * max(0, 1 - tau / lane_end_time)^2``, tau the time to the end at
        the speed limit [-, s] (:func:`planners.game.tables.lane_end_cost`); also, while keeping
        a lane that ends, the host intends every side that goes on further (its turn signal is on)
    host_weights : varpi^hv of eq. (11)
    cost : coefficients of eq. (1)-(20)
    safety : the longitudinal safety rule the built-in host and followers apply on top of the game
        (not in the paper; see :mod:`planners.safety`); ``SafetyRule(enabled=False)`` is the paper's
        costs alone
    """

    horizon_s: float = 3.0
    n_samples: int = 6
    host_accel_min: float = -4.0
    host_accel_max: float = 2.0
    host_accel_step: float = 0.5
    follower_accel_min: float = -4.0
    follower_accel_max: float = 3.0
    follower_accel_step: float = 0.5
    interaction_range: float = 60.0
    ahead_range: float = 65.0
    desire_margin: float = 1.0
    nominal_lateral_accel: float = 0.8
    tie_tolerance: float = 1e-9
    lane_speed_weight: float = 0.4
    target_gap_min: float = 2.0
    target_gap_time: float = 1.8
    target_gap_hysteresis: float = 0.3
    keep_longitudinal_safety: bool = True
    lane_exit_time: float = 1.5
    lane_end_weight: float = 50.0
    lane_end_time: float = 20.0
    host_weights: Weights = DEFAULT_HOST_WEIGHTS
    cost: CostParams = field(default_factory=CostParams)
    safety: SafetyRule = field(default_factory=SafetyRule)

    def __post_init__(self) -> None:
        finite("GameConfig", "horizon_s", self.horizon_s, 0.0, strict=True)
        if isinstance(self.n_samples, bool) or not isinstance(self.n_samples, int) or not 1 <= self.n_samples <= MAX_N_SAMPLES:
            raise ValueError(f"GameConfig.n_samples must be an integer in [1, {MAX_N_SAMPLES}], got {self.n_samples!r}")
        for prefix in ("host", "follower"):
            lo, hi, step = (getattr(self, f"{prefix}_accel_{k}") for k in ("min", "max", "step"))
            for k, v in (("min", lo), ("max", hi), ("step", step)):
                finite("GameConfig", f"{prefix}_accel_{k}", v)
            if not lo < 0.0 < hi:
                raise ValueError(
                    f"GameConfig.{prefix}_accel_min < 0 < {prefix}_accel_max required, got {lo!r}, {hi!r}"
                )
            if not 0.0 < step <= hi - lo:
                raise ValueError(f"GameConfig.{prefix}_accel_step must lie in (0, {hi - lo}], got {step!r}")
        for name in ("interaction_range", "ahead_range", "nominal_lateral_accel", "tie_tolerance"):
            finite("GameConfig", name, getattr(self, name), 0.0, strict=True)
        finite("GameConfig", "desire_margin", self.desire_margin, 0.0)
        finite("GameConfig", "lane_speed_weight", self.lane_speed_weight, 0.0)
        finite("GameConfig", "lane_exit_time", self.lane_exit_time, 0.0)
        finite("GameConfig", "lane_end_weight", self.lane_end_weight, 0.0)
        finite("GameConfig", "lane_end_time", self.lane_end_time, 0.0, strict=True)
        finite("GameConfig", "target_gap_min", self.target_gap_min, 0.0)
        finite("GameConfig", "target_gap_hysteresis", self.target_gap_hysteresis, 0.0)
        if isinstance(self.target_gap_time, bool) or not isinstance(self.target_gap_time, (int, float)) or math.isnan(self.target_gap_time) or self.target_gap_time < 0:
            raise ValueError(f"GameConfig.target_gap_time must be a number >= 0 (inf: eq. (10) exactly), got {self.target_gap_time!r}")
        if not isinstance(self.host_weights, Weights):
            raise ValueError("GameConfig.host_weights must be a styles.Weights")
        if not isinstance(self.cost, CostParams):
            raise ValueError("GameConfig.cost must be a CostParams")
        if not isinstance(self.safety, SafetyRule):
            raise ValueError("GameConfig.safety must be a planners.safety.SafetyRule")

    @staticmethod
    def _grid(lo: float, hi: float, step: float) -> np.ndarray:
        n = int(math.floor((hi - lo) / step + 1e-9)) + 1
        grid = lo + step * np.arange(n)
        if hi - grid[-1] > 1e-9:
            grid = np.append(grid, hi)
        # 0 (hold speed) is always a candidate, so "do nothing" is never off-grid.
        if not np.any(np.abs(grid) < 1e-12):
            grid = np.sort(np.append(grid, 0.0))
        return grid

    def host_grid(self) -> np.ndarray:
        """Candidate host accelerations a_x^hv [m/s^2]."""
        return self._grid(self.host_accel_min, self.host_accel_max, self.host_accel_step)

    def follower_grid(self) -> np.ndarray:
        """Phi^2, the follower's candidate accelerations [m/s^2]."""
        return self._grid(self.follower_accel_min, self.follower_accel_max, self.follower_accel_step)

    def sample_times(self) -> np.ndarray:
        """Prediction instants in (0, horizon_s] [s]."""
        return self.horizon_s * np.arange(1, self.n_samples + 1) / self.n_samples
