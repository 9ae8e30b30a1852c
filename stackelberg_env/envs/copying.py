"""Environments that can be pickled and deep-copied (a branching copy for search, SuperSuit's vector
envs), for the one part of them that cannot be by itself: the host planner's persistent Clarabel solver.

A :class:`planners.qp.ClarabelQP` keeps a ``clarabel.DefaultSolver``, its ``DefaultSettings`` and cones,
native objects that neither pickle nor copy. Registered here with :mod:`copyreg` (planners stay
free of the env's concerns), a copy keeps the QP's size, iteration cap and every other attribute and
starts without the native solver, which it builds again at its next solve from that solve's data.
Clarabel does not warm-start, so the copy's solves give the same bits as the original's (the
env tests check that a copy continues bit-identically under the same actions).
"""

from __future__ import annotations

import copyreg
from typing import Any

from planners.qp import ClarabelQP

__all__ = ["rebuild_clarabel_qp"]

_NATIVE = ("_settings", "_solver", "_cones")


def rebuild_clarabel_qp(n: int, max_iter: int, state: dict) -> ClarabelQP:
    """A ClarabelQP of ``n`` variables and ``max_iter`` iterations with ``state`` (its attributes
    but the native ones), its solver built at the next solve."""
    qp = ClarabelQP(n, max_iter=max_iter)
    qp.__dict__.update(state)
    return qp


def _reduce_clarabel_qp(qp: ClarabelQP) -> tuple[Any, tuple]:
    state = {k: v for k, v in qp.__dict__.items() if k not in _NATIVE}
    return rebuild_clarabel_qp, (qp.n, int(qp._settings.max_iter), state)


copyreg.pickle(ClarabelQP, _reduce_clarabel_qp)
