"""Which implementation evaluates the hot numeric paths: compiled kernels (numba) or numpy.

These paths of an environment cycle and of the host's step have a compiled kernel:

* every built-in follower's best response, eq. (22) on eq. (12)-(20) and (23): the horizon-averaged
  cost of each candidate acceleration and the tie rule
  (:func:`planners.game.followers.best_responses_after`);
* the followers' step costs that become their rewards (:func:`planners.game.followers.follower_cost_now`);
* stacked eq. (23) predictions (:func:`planners.costs.predict_rows`: the decision game's host grid
  and the followers' Phi^2, one call a decision, and the obstacles' predicted tracks of the MPC);
* the MPC's field and gradient, eq. (26)-(31) (:func:`planners.potential_field.combined_potential_and_gradient`,
  which packs what :func:`field_and_gradient` reads; this module imports nothing of it), with numpy still computing the exponentials (its exp may differ from the C library's in the last
  bit, so it stays numpy's).

Each has one public entry in its reference module, which asks this module and runs numpy when
the answer is None: callers never choose. The packing of a follower batch into the kernels' layout
is here (:func:`pack`). The numpy functions stay the reference. A kernel runs the same IEEE operations in the same order
(numpy's min/max rules, its pairwise horizon sum, no fast-math), so every finite result, and every
infinity, has the same bits; the tests compare them element by element. Two differences remain,
both outside finite arithmetic: a NaN may come out with the other sign bit (such a reward becomes
``NONFINITE_REWARD`` and such a response falls back to the reference, which raises), and the kernels
raise no floating-point warnings, whatever ``np.errstate`` says. The kernels take only what the
reference is documented to take: a batch whose fields are all float arrays of one shape (m,), one
shared 1-D grid and at most 128 horizon instants. Anything else runs on numpy.

Choosing: the environment variable ``STACKELBERG_KERNELS`` (``auto``, the default when it is unset
or empty, ``numba`` or ``numpy``; another value makes the import fail naming it), or
:func:`set_backend` / :func:`using` in code. ``auto`` takes numba when it can be imported and
otherwise numpy; ``numba`` insists (an ImportError names what is missing). The choice is one
setting per process: threads share it, and processes started by a pool or Ray read the environment
variable, not a choice made in code. The numbers are the same either way.

Cost: the kernels compile on first use and are cached on disk (numba's ``cache=True``, in
``__pycache__`` or ``NUMBA_CACHE_DIR``), about 2-3 s once per machine and version. After that a
process pays about 0.5 s once (importing numba, 0.15-0.25 s, and loading the kernels), which the
kernels earn back after a few thousand environment cycles; short jobs (``reproduce``) prefer numpy
(:func:`preferring`). If numba is present but the kernels cannot be loaded under ``auto``, numpy is
used and a RuntimeWarning says why.
"""

from __future__ import annotations

import importlib
import os
import warnings
from contextlib import contextmanager
from types import ModuleType
from typing import Iterator

import numpy as np

__all__ = ["BACKENDS", "ENV_VAR", "backend", "environment_choice", "set_backend", "using", "preferring", "pack"]

BACKENDS = ("auto", "numba", "numpy")
ENV_VAR = "STACKELBERG_KERNELS"

_UNRESOLVED = object()
_requested: str = "auto"
_chosen: bool = False  # the user named a backend (environment variable or set_backend)
_active: "ModuleType | None | object" = _UNRESOLVED  # the kernel module, None for numpy


def _check(name: object, source: str) -> str:
    if not isinstance(name, str) or name.strip().lower() not in BACKENDS:
        raise ValueError(f"{source} must be one of {', '.join(BACKENDS)}; got {name!r}")
    return name.strip().lower()


def environment_choice() -> "str | None":
    """The backend ``STACKELBERG_KERNELS`` names now (None when it is unset or empty); another value
    is a ValueError naming the variable and the allowed values. Changes nothing: a command line
    calls it first, to refuse a bad value in one line before any work."""
    from_env = os.environ.get(ENV_VAR, "").strip()
    return _check(from_env, ENV_VAR) if from_env else None


def set_backend(name: str | None) -> None:
    """Use ``name`` (``auto``, ``numba`` or ``numpy``) from now on; None goes back to ``STACKELBERG_KERNELS``."""
    global _requested, _active, _chosen
    if name is None:
        from_env = environment_choice()
        _requested, _chosen = from_env or "auto", from_env is not None
    else:
        _requested, _chosen = _check(name, "backend"), True
    _active = _UNRESOLVED


def backend() -> str:
    """The implementation in use: ``"numba"`` or ``"numpy"``."""
    return "numpy" if compiled() is None else "numba"


@contextmanager
def using(name: str) -> Iterator[str]:
    """``with using("numpy"): ...`` runs the block on that backend, then restores the previous choice."""
    global _requested, _active, _chosen
    before = _requested, _active, _chosen
    set_backend(name)
    try:
        yield backend()
    finally:
        _requested, _active, _chosen = before


@contextmanager
def preferring(name: str) -> Iterator[str]:
    """Like :func:`using`, unless a backend was chosen (``STACKELBERG_KERNELS`` set, or
    :func:`set_backend` called): then that choice stands. For a job that knows which pays for it,
    e.g. ``reproduce``, too short to earn back numba's start-up."""
    global _requested, _active, _chosen
    preferred = _check(name, "backend")
    if _chosen:
        yield backend()
        return
    before = _requested, _active, _chosen
    _requested, _active = preferred, _UNRESOLVED
    try:
        yield backend()
    finally:  # a set_backend inside the block ends with it, as with using()
        _requested, _active, _chosen = before


def compiled() -> "ModuleType | None":
    """The compiled kernels, or None when numpy is to be used (resolved once per choice)."""
    global _active
    if _active is _UNRESOLVED:
        _active = _resolve(_requested)
    return _active  # type: ignore[return-value]


def _resolve(requested: str) -> "ModuleType | None":
    if requested == "numpy":
        return None
    try:
        kernels_module = importlib.import_module("planners._numba_kernels")
    except ImportError as exc:
        if requested == "numba":
            raise ImportError(f"{ENV_VAR}=numba (or set_backend('numba')) needs numba: {exc}") from exc
        return None
    except Exception as exc:  # numba present but the kernels cannot be set up (e.g. no cache locator)
        if requested == "numba":
            raise
        warnings.warn(f"compiled kernels unavailable ({type(exc).__name__}: {exc}); using numpy", RuntimeWarning, stacklevel=3)
        return None
    return kernels_module


_COST_VECTORS: dict[int, tuple[object, np.ndarray]] = {}


def cost_vector(p) -> np.ndarray:
    """CostParams as the kernels read them: (kappa_v_log, kappa_s_log, kappa_v_lat, kappa_s_lat,
    kappa_ax_ov, upsilon, l_v), kept per params object (which is frozen)."""
    kept = _COST_VECTORS.get(id(p))
    if kept is None or kept[0] is not p:
        if len(_COST_VECTORS) > 64:
            _COST_VECTORS.clear()
        vec = np.array([p.kappa_v_log, p.kappa_s_log, p.kappa_v_lat, p.kappa_s_lat, p.kappa_ax_ov, p.upsilon, p.l_v], dtype=float)
        vec.flags.writeable = False
        kept = _COST_VECTORS[id(p)] = (p, vec)
    return kept[1]



def pack(batch, memo: "dict | None" = None) -> "tuple[np.ndarray, np.ndarray] | None":
    """A :class:`~planners.game.followers.FollowerBatch` as the compiled kernels take it:
    (rows (m, 11), engaged (m,)), C-ordered and read-only, the columns of :mod:`planners._numba_kernels`
    (the batch's nine value fields, then its own leader's speed with 0 and with inf for none).
    None when the fields are not all arrays of one shape (m,) (float, and bool for ``engaged``),
    which only the numpy reference takes. memo : a dict its owner keeps with a batch whose arrays
    cannot change; the packing is then made once."""
    if memo is not None and "kernel_rows" in memo:
        return memo["kernel_rows"]
    fields_in = (batch.x, batch.v, batch.safety, batch.comfort, batch.efficiency, batch.ahead_x, batch.ahead_v, batch.v_limit, batch.v_cap)
    shape = np.shape(batch.x)
    packed = None
    if len(shape) == 1 and all(isinstance(c, np.ndarray) and c.dtype == np.float64 and c.shape == shape for c in fields_in):
        if isinstance(batch.engaged, np.ndarray) and batch.engaged.dtype == np.bool_ and batch.engaged.shape == shape:
            has = np.isfinite(batch.ahead_x)
            v0 = np.where(has, batch.ahead_v, 0.0)
            rows = np.stack([*fields_in, v0, np.where(has, v0, np.inf)], axis=1)
            flags = batch.engaged.copy()
            rows.flags.writeable = False
            flags.flags.writeable = False
            packed = (rows, flags)
    if memo is not None:
        memo["kernel_rows"] = packed
    return packed


def _packed_for_grid(batch, memo: "dict | None", grid: np.ndarray, t: np.ndarray) -> "tuple | None":
    """(compiled module, rows, flags) for a best-response kernel over ``grid`` and instants ``t``;
    None when numpy is in use, ``grid`` / ``t`` are not what the kernels take, or the batch is not
    (:func:`pack`)."""
    mod = compiled()
    if mod is None or not _float_vector(grid) or not _float_vector(t) or t.size > mod.MAX_SAMPLES:
        return None
    arrays = pack(batch, memo)
    if arrays is None:
        return None
    return (mod,) + tuple(arrays)


def best_responses_after(batch, host: "tuple[float, float, float, float]", t: np.ndarray, grid: np.ndarray, config, memo: "dict | None" = None) -> "np.ndarray | None":
    """Every follower's best response eq. (22) [m/s^2] of ``batch`` after the host commits, from the
    compiled kernel: the tie rule of :func:`planners.game.ties.smallest_best_responses` applied to the
    horizon average of ``follower_cost_batch_after``, with NaN for a row with no cost within the tie
    bound of its minimum (a NaN minimum; the reference raises there). None when numpy is in use, when
    the batch or ``grid`` / ``t`` are not what the kernels take (module docstring). Called by
    :func:`planners.game.followers.best_responses_after`, which runs the reference otherwise.
    host : (X, v_x, a_x, speed bound) of the host now; memo : see :func:`pack`."""
    ready = _packed_for_grid(batch, memo, grid, t)
    if ready is None:
        return None
    mod, rows, flags = ready
    return mod.best_responses_after(
        rows, flags, float(host[0]), float(host[1]), float(host[2]), float(host[3]),
        read_only(grid), read_only(t), cost_vector(config.cost), float(config.tie_tolerance),
    )


def costs_now(batch, host_x: float, host_v: float, accels: np.ndarray, config, memo: "dict | None" = None) -> "np.ndarray | None":
    """``follower_cost_now`` from the compiled kernel; None when numpy is in use, the batch is not
    what the kernels take or ``accels`` is not one float per follower (the caller,
    :func:`planners.game.followers.follower_cost_now`, then runs the reference). memo : see :func:`pack`."""
    mod = compiled()
    if mod is None or not _float_vector(accels):
        return None
    arrays = pack(batch, memo)
    if arrays is None or accels.shape != arrays[1].shape:
        return None
    return mod.costs_now(arrays[0], arrays[1], float(host_x), float(host_v), read_only(accels), cost_vector(config.cost))


def best_responses_after_scenes(batch, hosts: np.ndarray, scene: np.ndarray, t: np.ndarray, grid: np.ndarray, config, memo: "dict | None" = None) -> "np.ndarray | None":
    """:func:`best_responses_after` for followers of several scenes in one compiled call: row j of
    ``batch`` belongs to scene ``scene[j]`` (int64), whose host is ``hosts[scene[j]]`` = (X, v_x,
    a_x, speed bound) (float64 (K, 4)). None where :func:`best_responses_after` would be None (the
    caller, :func:`planners.game.followers.best_responses_after_scenes`, then runs the reference).
    memo : see :func:`pack`."""
    ready = _packed_for_grid(batch, memo, grid, t)
    if ready is None:
        return None
    mod, rows, flags = ready
    return mod.best_responses_after_scenes(
        rows, flags, read_only(np.asarray(scene, dtype=np.int64)), read_only(np.asarray(hosts, dtype=float)),
        read_only(grid), read_only(t), cost_vector(config.cost), float(config.tie_tolerance),
    )


def costs_now_rows(batch, host_x: np.ndarray, host_v: np.ndarray, accels: np.ndarray, config, memo: "dict | None" = None) -> "np.ndarray | None":
    """:func:`costs_now` with one host state per row (followers of several scenes); None as there.
    memo : see :func:`pack`."""
    mod = compiled()
    if mod is None or not (_float_vector(accels) and _float_vector(host_x) and _float_vector(host_v)):
        return None
    arrays = pack(batch, memo)
    if arrays is None or not (accels.shape == host_x.shape == host_v.shape == arrays[1].shape):
        return None
    return mod.costs_now_rows(arrays[0], arrays[1], read_only(host_x), read_only(host_v), read_only(accels), cost_vector(config.cost))


def _float_vector(a: object) -> bool:
    return isinstance(a, np.ndarray) and a.ndim == 1 and a.dtype == np.float64


def read_only(a: np.ndarray) -> np.ndarray:
    """``a`` C-ordered and read-only (a read-only view when it is writable): the kernels are
    compiled for read-only arrays, whose numba type differs from writable ones'."""
    a = np.ascontiguousarray(a)
    if a.flags.writeable:
        a = a.view()
        a.flags.writeable = False
    return a


def predict_rows(x0: np.ndarray, v0: np.ndarray, accels: np.ndarray, t: np.ndarray, v_max: float) -> "tuple[np.ndarray, np.ndarray] | None":
    """Eq. (23) of ``predict_longitudinal(x0[:, None], v0[:, None], accels[:, None], t[None, :], v_max)``
    from the compiled kernel, (X, v_x) of shape (n, n_t); None when numpy is in use or the inputs
    are not float vectors (x0, v0, accels of one length) and a number (the caller runs the reference)."""
    mod = compiled()
    if mod is None or not (_float_vector(x0) and _float_vector(v0) and _float_vector(accels) and _float_vector(t)):
        return None
    if not (x0.shape == v0.shape == accels.shape):
        return None
    return mod.predict_rows(read_only(x0), read_only(v0), read_only(accels), read_only(t), float(v_max))


def warm_up() -> float:
    """Load (or, the first time on a machine, compile) every kernel now rather than at its first use;
    returns the seconds it took (``time.perf_counter``), 0.0 on numpy. Benchmarks call it first, so
    that the one-time start-up is reported on its own instead of inside the first step timed."""
    import time

    start = time.perf_counter()
    mod = compiled()
    if mod is None:
        return 0.0
    rows = read_only(np.zeros((1, 11)))
    flags = read_only(np.zeros(1, dtype=bool))
    one, p = read_only(np.zeros(1)), read_only(np.ones(7))
    mod.best_responses_after_scenes(rows, flags, read_only(np.zeros(1, dtype=np.int64)), read_only(np.ones((1, 4))), one, read_only(np.ones(1)), p, 0.0)
    mod.costs_now_rows(rows, flags, one, one, one, p)
    mod.costs_now(rows, flags, 0.0, 0.0, one, p)
    mod.best_responses_after(rows, flags, 0.0, 0.0, 0.0, 1.0, one, read_only(np.ones(1)), p, 0.0)
    mod.predict_rows(one, one, one, one, 1.0)
    grid = read_only(np.ones((1, 1)))
    exps, _ = mod.vehicle_exponents(one, one, grid, grid, one, one, grid, 1e-12)
    mod.field_sums(one, one, mod.road_exponents(one, one, 1.0, 0.0, 0.0), one, one, grid, grid, exps, one, one, one, grid, True)
    return time.perf_counter() - start


def field_and_gradient(
    x: np.ndarray, y: np.ndarray, road: tuple, vehicles: "tuple[np.ndarray, ...] | None", unit_b: bool, s_eps: float
) -> "tuple[np.ndarray, np.ndarray, np.ndarray] | None":
    """The field and gradient of eq. (26)-(31) at T points from the compiled kernels, with numpy
    computing the exponentials; the compiled side of
    :func:`planners.potential_field.combined_potential_and_gradient`, which packs the arguments.

    road : (mark positions Y (L - 2,), line amplitudes (L,): marks then the two edges, road width,
        d^r, half the vehicle width W) of eq. (30)
    vehicles : None (no vehicles) or per-instant arrays (X, Y, v, c v of shape (m, T), then the
        amplitude a and 1 / (2 rho_X^2), 1 / (2 rho_Y^2) of shape (m, 1)) of eq. (26)-(29)
    unit_b : every vehicle's field shape has b = 1 (the kernels take s, not s**b)
    s_eps : the normalized distance below which xi is its limit 0 (the singular point)

    None when numpy is in use or the case is not the one the kernels take: points (T,), vehicles
    absent or (m, T) with unit_b, and no point within the singular radius of a vehicle; at least 2
    points, at most 128 road lines, and the vehicles' X, Y, v, c v as C-ordered (m, T) arrays (numpy
    sums other layouts in another order). The caller then runs the reference."""
    mod = compiled()
    if mod is None or not (_float_vector(x) and _float_vector(y)) or x.shape != y.shape:
        return None
    marks, amp, width, threshold, half_width = road
    if x.size < 2 or amp.size > mod.MAX_SAMPLES:
        return None  # numpy sums one instant's vehicles, or more than 128 lines, in another order
    # numpy's sum over the vehicles follows the arrays' memory order: only C-ordered (m, T)
    # arrays are summed one vehicle after the other, as the kernel does
    if vehicles is not None and (not unit_b or any(a.shape != (vehicles[0].shape[0], x.size) or not a.flags.c_contiguous for a in vehicles[:4])):
        return None
    x, y = read_only(x), read_only(y)
    road_exp = mod.road_exponents(y, read_only(marks), float(width), float(threshold), half_width)
    np.exp(road_exp, out=road_exp)
    if vehicles is not None:
        vx, vy, _, cv = (read_only(a) for a in vehicles[:4])
        v_amp, ax, ay = (read_only(c.reshape(-1)) for c in vehicles[4:])
        veh_exp, ok = mod.vehicle_exponents(x, y, vx, vy, ax, ay, cv, s_eps)
        if not ok:
            return None
        np.exp(veh_exp, out=veh_exp)
    else:
        v_amp = ax = ay = _EMPTY
        vx = vy = cv = veh_exp = _EMPTY_2D
    return mod.field_sums(x, y, road_exp, read_only(amp), read_only(marks), vx, vy, veh_exp, v_amp, ax, ay, cv, vehicles is not None)


_EMPTY = read_only(np.zeros(0))
_EMPTY_2D = np.zeros((0, 0))  # writable, as the vehicles' exponentials are (one compiled type)

set_backend(None)  # the choice of STACKELBERG_KERNELS, checked at import
