"""Which implementation evaluates the followers' costs: compiled kernels (numba) or numpy.

Two hot paths of an environment cycle have a compiled kernel:

* every built-in follower's best response, eq. (22) on eq. (12)-(20) and (23): the horizon-averaged
  cost of each candidate acceleration and the tie rule
  (:meth:`stackelberg_env.agents.followers.style.StyleFollowerPolicy.responses`);
* the followers' step costs that become their rewards (:func:`planners.stackelberg.follower_cost_now`).

The numpy functions stay the reference. A kernel runs the same IEEE operations in the same order
(numpy's min/max rules, its pairwise horizon sum, no fast-math), so both give the same bits; the
tests compare them element by element. What is kept is what the paper's costs are, not a faster
approximation of them.

Choosing: the environment variable ``STACKELBERG_KERNELS`` (``auto``, the default, ``numba`` or
``numpy``) at start-up, or :func:`set_backend` / :func:`using` in code. ``auto`` takes numba when
it can be imported and otherwise numpy; ``numba`` insists (an ImportError names what is missing).
The kernels compile on first use and are cached on disk (numba's ``cache=True``), so only the first
run on a machine pays the compilation; importing numba costs about 0.15 s once per process.
A cache directory that cannot be written is numba's own business (``NUMBA_CACHE_DIR``); if the
kernels cannot be loaded at all under ``auto``, numpy is used and a RuntimeWarning says why.
"""

from __future__ import annotations

import importlib
import os
import warnings
from contextlib import contextmanager
from types import ModuleType
from typing import Iterator

import numpy as np

__all__ = ["BACKENDS", "ENV_VAR", "backend", "set_backend", "using", "preferring"]

BACKENDS = ("auto", "numba", "numpy")
ENV_VAR = "STACKELBERG_KERNELS"

_UNRESOLVED = object()
_requested: str = "auto"
_chosen: bool = False  # the user named a backend (environment variable or set_backend)
_active: "ModuleType | None | object" = _UNRESOLVED  # the kernel module, None for numpy


def _check(name: object, source: str) -> str:
    if not isinstance(name, str) or name.lower() not in BACKENDS:
        raise ValueError(f"{source} must be one of {', '.join(BACKENDS)}; got {name!r}")
    return name.lower()


def set_backend(name: str | None) -> None:
    """Use ``name`` (``auto``, ``numba`` or ``numpy``) from now on; None goes back to ``STACKELBERG_KERNELS``."""
    global _requested, _active, _chosen
    if name is None:
        _requested, _chosen = _check(os.environ.get(ENV_VAR, "auto"), ENV_VAR), ENV_VAR in os.environ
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
    global _requested, _active
    if _chosen:
        yield backend()
        return
    before = _requested, _active
    _requested, _active = _check(name, "backend"), _UNRESOLVED
    try:
        yield backend()
    finally:
        _requested, _active = before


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
        warnings.warn(f"compiled follower kernels unavailable ({type(exc).__name__}: {exc}); using numpy", RuntimeWarning, stacklevel=3)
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


set_backend(None)


def best_responses_after(batch, host: "tuple[float, float, float, float]", t: np.ndarray, grid: np.ndarray, config) -> "np.ndarray | None":
    """Every follower's best response eq. (22) [m/s^2] of ``batch`` after the host commits, from the
    compiled kernel: the tie rule of ``smallest_best_responses`` applied to the horizon average of
    ``follower_cost_batch_after``, with NaN for a row without a finite minimum (where the reference
    raises). None when numpy is in use, ``grid`` is not one shared 1-D grid or the horizon has more
    than 128 instants (the caller then runs the reference). host : (X, v_x, a_x, speed bound) of the host now; t, grid : float arrays."""
    mod = compiled()
    if mod is None or grid.ndim != 1 or grid.dtype != np.float64 or t.dtype != np.float64 or t.ndim != 1 or t.size > mod.MAX_SAMPLES:
        return None
    rows, flags = batch.kernel_arrays
    return mod.best_responses_after(
        rows, flags, float(host[0]), float(host[1]), float(host[2]), float(host[3]),
        read_only(grid), read_only(t), cost_vector(config.cost), float(config.tie_tolerance),
    )


def costs_now(batch, host_x: float, host_v: float, accels: np.ndarray, config) -> "np.ndarray | None":
    """``follower_cost_now`` from the compiled kernel; None when numpy is in use or ``accels`` is
    not one float per follower (the caller then runs the reference)."""
    mod = compiled()
    if mod is None:
        return None
    rows, flags = batch.kernel_arrays
    if accels.shape != flags.shape or accels.dtype != np.float64:
        return None
    return mod.costs_now(rows, flags, float(host_x), float(host_v), read_only(accels), cost_vector(config.cost))


def read_only(a: np.ndarray) -> np.ndarray:
    """``a`` C-ordered and read-only (a read-only view when it is writable): the kernels are
    compiled once for read-only arrays, whose numba type differs from writable ones'."""
    a = np.ascontiguousarray(a)
    if a.flags.writeable:
        a = a.view()
        a.flags.writeable = False
    return a

