"""The followers' costs, eq. (12)-(20), on predicted states, one follower or a batch at once.

* :func:`follower_cost_grid` : one follower over its grid Phi^2 against the host's predicted track;
* :class:`FollowerBatch` with :func:`follower_cost_batch`, :func:`follower_cost_batch_after` and
  :func:`follower_cost_now` : m followers in one vectorized evaluation (what the environment's
  followers and rewards use);
* :func:`best_responses_after` : every follower's best response eq. (22) after the host commits,
  with the one tie rule of :mod:`planners.game.ties`.

:func:`follower_cost_now` and :func:`best_responses_after` are the hot paths of an environment
cycle: each is the one entry that picks the backend (:mod:`planners.kernels`) inside, and the
numpy code here is the reference the compiled kernels are tested against bit for bit.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from styles import Weights

from .. import costs, kernels
from ..params import GameConfig
from .predictions import const_speed
from .ties import smallest_best_responses
from .types import Follower

FloatArray = NDArray[np.float64]

__all__ = [
    "FollowerBatch",
    "follower_costs_on_track",
    "follower_cost_grid",
    "follower_cost_batch",
    "follower_cost_batch_after",
    "follower_cost_now",
    "best_responses_after",
    "best_responses_after_scenes",
    "follower_cost_now_rows",
    "keep_packed",
]


def _engaged_case(engaged: "bool | NDArray[np.bool_]") -> "bool | None":
    """True / False when ``engaged`` is (or is all) one value, None when it is mixed."""
    if engaged is True or engaged is False:
        return engaged
    e = np.asarray(engaged, dtype=bool)
    return True if e.all() else (False if not e.any() else None)


def _follower_terms(
    hx: FloatArray,
    hv: FloatArray,
    fx: FloatArray,
    fv: FloatArray,
    own: tuple[FloatArray, FloatArray] | None,
    engaged: "bool | NDArray[np.bool_]",
    accels: FloatArray,
    v_limit: ArrayLike,
    weights: Weights,
    p,
    lateral_wanted: bool = True,
) -> tuple[FloatArray, "FloatArray | None"]:
    """Eq. (12)-(20), element by element, on predicted host (hx, hv) and follower (fx, fv) states.

    own : (X, v_x) of the follower's own vehicle ahead, or None (an infinitely far leader gives the
        same numbers: eq. (13) is then exactly 0 and eq. (19) takes v^max); engaged : |alpha| of
        eq. (12), a bool or a bool array broadcasting against the result (then both branches are
        computed and each element takes its own). ``weights`` may hold arrays (one per follower).
    lateral_wanted : also return the lateral term eq. (16) (else None is returned in its place).
    """
    own_v = np.inf if own is None else own[1]
    comfort = costs.obstacle_comfort(accels, p)
    case = _engaged_case(engaged)
    lateral = None
    # eq. (12) with |alpha| in {0, 1} and the other term 0 is the remaining term itself (both are >= 0,
    # so obstacle_safety's 0 * x + 1 * y gives exactly y); it is taken directly
    if case is True:
        lateral = costs.lateral_safety(hx, hv, fx, fv, p)
        v_ahead = np.where(hx > fx, hv, own_v)
        safety = lateral
    else:
        longitudinal = np.zeros_like(fx) if own is None else costs.host_longitudinal_safety(fx, fv, own[0], own[1], p)
        if case is False:
            v_ahead, safety = own_v, longitudinal
        else:
            lateral_all = costs.lateral_safety(hx, hv, fx, fv, p)
            safety = np.where(engaged, lateral_all, longitudinal)
            v_ahead = np.where(engaged, np.where(hx > fx, hv, own_v), own_v)
            lateral = np.where(engaged, lateral_all, 0.0)
    v_bar = costs.target_speed(v_limit, v_ahead)
    efficiency = costs.efficiency_cost(fv, v_bar)
    total = costs.obstacle_cost(safety, comfort, efficiency, weights)
    if not lateral_wanted:
        return total, None
    shape = np.broadcast_shapes(hx.shape, fx.shape, total.shape)
    lateral = np.zeros(shape) if lateral is None else lateral
    return (total if total.shape == shape else np.broadcast_to(total, shape)), lateral


def follower_costs_on_track(
    follower: Follower,
    hx: FloatArray,
    hv: FloatArray,
    follower_traj: tuple[FloatArray, FloatArray],
    t: FloatArray,
    follower_accels: FloatArray,
    v_limit: float,
    config: GameConfig,
    engaged: bool,
) -> tuple[FloatArray, FloatArray]:
    """Eq. (12)-(20) given the follower's predicted (X, v_x) over its grid; see :func:`follower_cost_grid`."""
    fx, fv = follower_traj
    own = const_speed(follower.ahead, t)
    return _follower_terms(hx[..., None, :], hv[..., None, :], fx, fv, own, bool(engaged), follower_accels[:, None], v_limit, follower.weights, config.cost)



class _WeightArrays(NamedTuple):
    """Table II weights as arrays (one per follower); eq. (20) reads them as it reads a Weights."""

    safety: FloatArray
    comfort: FloatArray
    efficiency: FloatArray



@dataclass(frozen=True, eq=False)
class FollowerBatch:
    """m followers as arrays of shape (m,), for :func:`follower_cost_batch`.

    x, v : position [m] and speed [m/s]; safety, comfort, efficiency : Table II weights;
    ahead_x, ahead_v : the follower's own vehicle ahead (``inf`` where there is none) [m, m/s];
    engaged : the host announces a change into its lane and it is that side's follower (eq. 12);
    v_limit : v^max of eq. (19) [m/s]; v_cap : speed bound of its predictions, eq. (23) [m/s].
    The arrays are read, never written. A batch made by :meth:`from_rows` has read-only arrays and
    keeps what is derived from them (:attr:`parts`, the kernels' packing) for its lifetime; any
    other is re-read at each use, since its owner may change its arrays in place. Batches compare
    by identity.
    """

    x: FloatArray
    v: FloatArray
    safety: FloatArray
    comfort: FloatArray
    efficiency: FloatArray
    ahead_x: FloatArray
    ahead_v: FloatArray
    engaged: NDArray[np.bool_]
    v_limit: FloatArray
    v_cap: FloatArray

    @property
    def parts(self) -> "_BatchParts":
        """The batch's arrays as they enter eq. (12)-(20) (kept for a :meth:`from_rows` batch)."""
        memo = _KEPT.get(self)
        if memo is None:
            return _BatchParts.of(self)
        kept = memo.get("parts")
        if kept is None:
            kept = memo["parts"] = _BatchParts.of(self)
        return kept

    @classmethod
    def from_rows(cls, rows: "list[tuple[float, ...]]", engaged: "list[bool]") -> "FollowerBatch":
        """A batch from one tuple per follower, (x, v, safety, comfort, efficiency, ahead_x, ahead_v,
        v_limit, v_cap) in the units of the fields, and its engaged flags. Its arrays are read-only,
        so it keeps what it derives from them (see the class docstring)."""
        table = np.array(rows, dtype=float).reshape(-1, 9).T
        table.flags.writeable = False
        flags = np.array(engaged, dtype=bool).reshape(-1)
        flags.flags.writeable = False
        batch = cls(*table[:7], flags, table[7], table[8])
        _KEPT[batch] = {}
        return batch


# what the from_rows batches derive, by batch (gone with the batch; a pickled or copied batch is a
# new object with writable arrays, so it starts without)
_KEPT: "weakref.WeakKeyDictionary[FollowerBatch, dict]" = weakref.WeakKeyDictionary()


def keep_packed(batch: FollowerBatch, rows: np.ndarray, flags: np.ndarray) -> FollowerBatch:
    """Let ``batch`` keep the compiled kernels' packing of it (:func:`planners.kernels.pack`: rows
    (m, 11), engaged (m,)), made by its owner in one pass; both, and every array of the batch,
    must be read-only (then nothing can change them, as for a :meth:`FollowerBatch.from_rows` batch)."""
    arrays = (rows, flags, batch.x, batch.v, batch.safety, batch.comfort, batch.efficiency, batch.ahead_x, batch.ahead_v, batch.engaged, batch.v_limit, batch.v_cap)
    if any(not isinstance(a, np.ndarray) or a.flags.writeable for a in arrays):
        raise ValueError("keep_packed: the batch's arrays and its packing must be read-only numpy arrays")
    _KEPT[batch] = {"kernel_rows": (rows, flags)}
    return batch


def _memo(batch: FollowerBatch) -> "dict | None":
    """What ``batch`` keeps (None: nothing may be kept, its arrays may change)."""
    return _KEPT.get(batch)


class _BatchParts(NamedTuple):
    """A batch's arrays as they enter eq. (12)-(20): (m,) and (m, 1, 1) columns, the own leader."""

    weights: "_WeightArrays"  # (m,)
    columns: "_WeightArrays"  # (m, 1, 1)
    x: FloatArray  # (m, 1, 1) ...
    v: FloatArray
    v_cap: FloatArray
    v_limit: FloatArray
    engaged: "bool | NDArray[np.bool_]"  # True / False when all alike, else the (m, 1, 1) flags
    engaged_now: "bool | NDArray[np.bool_]"  # the same, (m,)
    has_leader: NDArray[np.bool_]  # (m,)
    leader_x: FloatArray  # (m,), inf where there is none
    leader_v0: FloatArray  # (m,) its speed, 0 where there is none
    leader_v: FloatArray  # (m,) its speed, inf where there is none

    @classmethod
    def of(cls, batch: FollowerBatch) -> "_BatchParts":
        # a missing leader (ahead_x = inf) is infinitely far and fast: eq. (13) is then exactly 0 and
        # eq. (19) takes v^max
        has = np.isfinite(batch.ahead_x)
        v0 = np.where(has, batch.ahead_v, 0.0)
        engaged = np.asarray(batch.engaged, dtype=bool)
        case = _engaged_case(engaged)
        weights = _WeightArrays(*(np.asarray(w, dtype=float) for w in (batch.safety, batch.comfort, batch.efficiency)))
        return cls(
            weights=weights, columns=_WeightArrays(*(_column(w) for w in weights)),
            x=_column(batch.x), v=_column(batch.v), v_cap=_column(batch.v_cap), v_limit=_column(batch.v_limit),
            engaged=engaged[:, None, None] if case is None else case, engaged_now=engaged if case is None else case,
            has_leader=has, leader_x=np.asarray(batch.ahead_x, dtype=float), leader_v0=v0, leader_v=np.where(has, v0, np.inf),
        )



def _column(a: ArrayLike) -> FloatArray:
    """(m,) -> (m, 1, 1): one value per follower, broadcast over its grid and horizon."""
    return np.asarray(a, dtype=float)[:, None, None]


def follower_cost_batch(batch: FollowerBatch, host_x: ArrayLike, host_v: ArrayLike, t: FloatArray, accels: ArrayLike, config: GameConfig) -> FloatArray:
    """:func:`follower_cost_grid` for m followers at once (one vectorized evaluation), shape (m, n_a, n_t).

    host_x, host_v : the host's predicted trajectory at ``t``, shape (n_t,), shared by every follower;
    accels : candidate accelerations, (n_a,) shared or (m, n_a) per follower [m/s^2].
    Every element equals what :func:`follower_cost_grid` gives for that follower alone.
    """
    q = batch.parts
    t = np.asarray(t, dtype=float)[None, None, :]
    a = np.asarray(accels, dtype=float)
    a = a[None, :, None] if a.ndim == 1 else a[:, :, None]
    fx, fv = costs.predict_longitudinal(q.x, q.v, a, t, q.v_cap)
    hx = np.asarray(host_x, dtype=float)[None, None, :]
    hv = np.asarray(host_v, dtype=float)[None, None, :]
    return _batch_terms(q, fx, fv, hx, hv, t, a, config)


def follower_cost_batch_after(
    batch: FollowerBatch, host: "tuple[float, float, float, float]", t: FloatArray, accels: ArrayLike, config: GameConfig
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """:func:`follower_cost_batch` after a host committing to constant acceleration: the host's
    track is predicted in the same eq. (23) evaluation as the followers' grids (one call for all).

    host : (X [m], v_x [m/s], a_x [m/s^2], speed bound [m/s]) of the host now.
    Returns (cost (m, n_a, n_t), host X (n_t,), host v_x (n_t,)); every element equals
    :func:`follower_cost_batch` given the host's own ``predict_longitudinal``.
    """
    q = batch.parts
    m = batch.x.size
    t = np.asarray(t, dtype=float)[None, None, :]
    grid = np.asarray(accels, dtype=float)
    a = np.empty((m + 1, grid.shape[-1], 1))
    a[:m, :, 0] = grid
    a[m] = host[2]
    rows = np.array([*batch.x.tolist(), host[0], *batch.v.tolist(), host[1], *batch.v_cap.tolist(), host[3]]).reshape(3, m + 1, 1, 1)
    x, v = costs.predict_longitudinal(rows[0], rows[1], a, t, rows[2])
    hx, hv = x[m:, :1, :], v[m:, :1, :]
    return _batch_terms(q, x[:m], v[:m], hx, hv, t, a[:m], config), hx[0, 0], hv[0, 0]


def _batch_terms(q: "_BatchParts", fx: FloatArray, fv: FloatArray, hx: FloatArray, hv: FloatArray, t: FloatArray, a: FloatArray, config: GameConfig) -> FloatArray:
    """Eq. (12)-(20) of a batch on its predicted grids (m, n_a, n_t), the host's track (1, 1, n_t)."""
    # the own leader at constant speed over the horizon
    own = (np.where(q.has_leader[:, None, None], q.leader_x[:, None, None] + q.leader_v0[:, None, None] * t, np.inf), q.leader_v[:, None, None])
    total, _ = _follower_terms(hx, hv, fx, fv, own, q.engaged, a, q.v_limit, q.columns, config.cost, lateral_wanted=False)
    return total if total.shape == fx.shape else np.array(np.broadcast_to(total, fx.shape))


def follower_cost_now(batch: FollowerBatch, host_x: float, host_v: float, accels: ArrayLike, config: GameConfig) -> FloatArray:
    """Eq. (12)-(20) of each follower at its current state having applied ``accels`` (m,), shape (m,).

    No prediction: every element equals :func:`follower_cost_batch` with the single instant t = 0
    (where eq. (23) gives back the current state exactly, and the own leader is where it is) and
    one candidate per follower. host_x [m], host_v [m/s] : the host's current state.
    With the compiled kernels (:mod:`planners.kernels`) the same numbers come from one call.
    """
    a = np.asarray(accels, dtype=float)
    fast = kernels.costs_now(batch, host_x, host_v, a, config, _memo(batch))
    if fast is not None:
        return fast
    q = batch.parts
    fx, fv = np.asarray(batch.x, dtype=float), np.asarray(batch.v, dtype=float)
    # at t = 0 the own leader is where it is (X + v * 0 gives X back; its sign of zero cannot matter:
    # only X - X_follower - l_v enters eq. (13))
    own = (np.where(q.has_leader, q.leader_x, np.inf), q.leader_v)
    total, _ = _follower_terms(float(host_x), float(host_v), fx, fv, own, q.engaged_now, a, np.asarray(batch.v_limit, dtype=float), q.weights, config.cost, lateral_wanted=False)
    return total if total.shape == a.shape else np.array(np.broadcast_to(total, a.shape))


def follower_cost_grid(
    follower: Follower,
    host_x: ArrayLike,
    host_v: ArrayLike,
    t: FloatArray,
    follower_accels: FloatArray,
    v_limit: float,
    config: GameConfig,
    engaged: bool,
    v_cap: float | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Follower cost eq. (12)-(20) on a grid, before averaging over the horizon.

    host_x, host_v : predicted host trajectory, shape (..., n_t) (broadcast against the follower grid
        on a new second-to-last axis: the result has shape (..., n_f, n_t))
    engaged : True when the host signals a change into this follower's lane (|alpha| = 1 in eq. (12)):
        safety is the lateral cost eq. (16); otherwise eq. (13) against the follower's vehicle ahead
        (the host counts as that vehicle while it is in front in the same lane, which callers arrange
        by passing the host as ``follower.ahead``).
    v_limit : v^max of eq. (19) [m/s]
    v_cap : physical speed bound of the predictions, eq. (23) (default ``v_limit``) [m/s]

    Returns (total cost, lateral safety term) with shape (..., n_f, n_t); the lateral term is
    the host's eq. (5) as well (eq. (16)), so the caller need not recompute it.
    """
    cap = v_limit if v_cap is None else v_cap
    traj = costs.predict_longitudinal(follower.car.x, follower.car.v, follower_accels[:, None], t[None, :], cap)
    hx, hv = np.asarray(host_x, dtype=float), np.asarray(host_v, dtype=float)
    return follower_costs_on_track(follower, hx, hv, traj, t, follower_accels, v_limit, config, engaged)


def best_responses_after(
    batch: FollowerBatch, host: "tuple[float, float, float, float]", t: FloatArray, grid: FloatArray, config: GameConfig, rows: "list[int] | None" = None
) -> FloatArray:
    """Best response eq. (22) [m/s^2] of the followers ``rows`` of ``batch`` (default: all) after the
    host commits to constant acceleration: the horizon average of :func:`follower_cost_batch_after`
    on the grid ``grid`` (n_a,), minimized with the tie rule :func:`~planners.game.ties.smallest_best_responses`.

    host : (X [m], v_x [m/s], a_x [m/s^2], speed bound [m/s]) of the host now; t : instants [s].
    The compiled kernel answers when it is in use and takes the batch; a row it cannot minimize
    (no cost within the tie bound of its minimum) sends the call to the reference, which raises.
    """
    fast = kernels.best_responses_after(batch, host, t, grid, config, _memo(batch))
    if fast is not None:
        picked = fast if rows is None else fast[rows]
        if not np.isnan(picked).any():
            return picked
    total, _, _ = follower_cost_batch_after(batch, host, t, grid, config)
    chosen = total if rows is None else total[rows]
    # the horizon average of eq. (22): numpy's mean is this sum over n_t, without its wrapper
    return smallest_best_responses(chosen.sum(axis=-1) / chosen.shape[-1], grid, config.tie_tolerance)


def best_responses_after_scenes(batch: FollowerBatch, hosts: FloatArray, scene: NDArray[np.int64], t: FloatArray, grid: FloatArray, config: GameConfig) -> FloatArray:
    """:func:`best_responses_after` of followers from K scenes in one call (the vector environment).

    Row j of ``batch`` belongs to scene ``scene[j]``, whose host now is ``hosts[scene[j]]`` = (X [m],
    v_x [m/s], a_x [m/s^2], speed bound [m/s]) (``hosts`` (K, 4)). Eq. (22) works per follower
    element: each host's track is predicted by the same eq. (23) evaluation as in
    :func:`follower_cost_batch_after`, each follower's cost elements by the same operations, so
    every response equals :func:`best_responses_after` of that scene's followers alone, bit for
    bit (either backend).
    """
    hosts = np.asarray(hosts, dtype=float).reshape(-1, 4)
    scene = np.asarray(scene, dtype=np.int64)
    fast = kernels.best_responses_after_scenes(batch, hosts, scene, t, grid, config, _memo(batch))
    if fast is not None and not np.isnan(fast).any():
        return fast
    q = batch.parts
    m = batch.x.size
    tt = np.asarray(t, dtype=float)[None, None, :]
    a = np.empty((m, np.asarray(grid).shape[-1], 1))
    a[:, :, 0] = grid
    fx, fv = costs.predict_longitudinal(_column(batch.x), _column(batch.v), a, tt, _column(batch.v_cap))
    column = hosts[:, :, None, None]  # (K, 4, 1, 1)
    hx, hv = costs.predict_longitudinal(column[:, 0], column[:, 1], column[:, 2], tt, column[:, 3])  # (K, 1, n_t)
    total = _batch_terms(q, fx, fv, hx[scene], hv[scene], tt, a, config)
    return smallest_best_responses(total.sum(axis=-1) / total.shape[-1], grid, config.tie_tolerance)


def follower_cost_now_rows(batch: FollowerBatch, host_x: FloatArray, host_v: FloatArray, accels: ArrayLike, config: GameConfig) -> FloatArray:
    """:func:`follower_cost_now` with each row's own host state (``host_x[j]``, ``host_v[j]``):
    followers of several scenes in one call, every element equal to :func:`follower_cost_now` of
    that row's scene alone."""
    a = np.asarray(accels, dtype=float)
    hx, hv = np.asarray(host_x, dtype=float), np.asarray(host_v, dtype=float)
    fast = kernels.costs_now_rows(batch, hx, hv, a, config, _memo(batch))
    if fast is not None:
        return fast
    q = batch.parts
    own = (np.where(q.has_leader, q.leader_x, np.inf), q.leader_v)
    total, _ = _follower_terms(hx, hv, np.asarray(batch.x, dtype=float), np.asarray(batch.v, dtype=float), own, q.engaged_now, a, np.asarray(batch.v_limit, dtype=float), q.weights, config.cost, lateral_wanted=False)
    return total if total.shape == a.shape else np.array(np.broadcast_to(total, a.shape))
