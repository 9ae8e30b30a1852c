"""The local process pool that sweep, compare and reproduce run their work on: :func:`process_pool`.

Its processes die with the process that started them (:mod:`._pool_guard`, also after a
``kill -9``); a worker that dies abruptly raises :class:`WorkerDied`.
"""

from __future__ import annotations

import os
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Callable, Iterator, Sequence

__all__ = ["process_pool", "WorkerDied", "PRELOAD"]

# what the fork server imports once, so that each worker forks with the planners loaded
PRELOAD = ("stackelberg_env.experiments.sweep",)


class WorkerDied(ChildProcessError):
    """A pool process ended abruptly (killed, out of memory); the rows finished before are on disk.

    An ``OSError`` (``ChildProcessError``), so that a command that does not catch it itself (such as
    ``stackelberg-sim reproduce``) still prints it as one ``error:`` line; sweep and compare exit 1."""


def _one_line(text: object) -> str:
    return " ".join(str(text).split())


def process_pool(fn: Callable[[Any], Any], todo: "list[Any]", workers: int, preload: Sequence[str] = PRELOAD) -> Iterator[Any]:
    """``fn(item)`` for every item on a local pool of ``workers`` processes, yielded as each finishes.

    At most ``4 * workers`` items are in flight, so results stream out while the rest wait; an
    interrupt cancels what has not started. ``fn`` must be importable at module top level.
    The pool's processes die with this one (:mod:`._pool_guard`, also after a ``kill -9``);
    a worker that dies raises :class:`WorkerDied` here (what was yielded before stays valid).
    ``preload``: the modules the fork server imports once (default :data:`PRELOAD`).
    """
    import multiprocessing as mp

    from ._pool_guard import worker_guard

    if "forkserver" in mp.get_all_start_methods():
        ctx = mp.get_context("forkserver")
        # workers fork from a server that has imported the planners once
        ctx.set_forkserver_preload(list(preload))
    else:  # pragma: no cover - Windows
        ctx = mp.get_context("spawn")
    window = 4 * workers
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=worker_guard, initargs=(os.getpid(),)) as pool:
        pending: set = set()
        queue = iter(todo)
        try:
            while True:
                for p in queue:
                    pending.add(pool.submit(fn, p))
                    if len(pending) >= window:
                        break
                if not pending:
                    return
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for f in done:
                    try:
                        result = f.result()
                    except BrokenProcessPool as exc:
                        raise WorkerDied(f"a worker process died ({_one_line(exc)}); the runs finished before are kept, rerun the same command to continue") from None
                    yield result
        except BaseException:
            pool.shutdown(wait=False, cancel_futures=True)
            raise
