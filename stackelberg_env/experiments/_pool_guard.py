"""Pool processes end with the process that started the pool (Linux; elsewhere nothing is done).

A local pool forks its workers from multiprocessing's fork server, a child of the main process,
and the workers and the fork server hold the pipes of the call queue and of the resource tracker
themselves: after a ``kill -9`` of the main process none of them sees an end of file, so they would
run (or wait) on. Linux's ``prctl(PR_SET_PDEATHSIG, SIGKILL)`` asks the kernel to kill a process
when its parent ends:

* the fork server imports this module first (it is in the pool's preload list) and, when its parent
  is the process named by ``STACKELBERG_POOL_OWNER`` (set by :func:`~.sweep.process_pool` before it
  starts the server), asks for that signal: it dies with the main process;
* each worker runs :func:`worker_guard` as its initializer: it dies with the fork server, and a
  watchdog thread ends it when the owner is gone (a worker forked just as the owner died);
* the resource tracker then sees every writer of its pipe gone and exits by itself.

The signal is tied to the *thread* that started the child: :func:`~.sweep.process_pool` is called
from the thread that consumes it, and the fork server is restarted by multiprocessing if a thread
that started it has ended.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time

OWNER_ENV = "STACKELBERG_POOL_OWNER"
_PR_SET_PDEATHSIG = 1


def die_with_parent() -> None:
    """Ask Linux to SIGKILL this process when its parent ends; end at once if the parent already has."""
    if not sys.platform.startswith("linux"):
        return
    import ctypes

    parent = os.getppid()
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):  # pragma: no cover - no prctl: nothing to ask for
        return
    if os.getppid() != parent:  # the parent ended before the request was in place
        os._exit(1)


def _alive(pid: int) -> bool:
    """``pid`` runs (a zombie, killed but not yet reaped, does not)."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as fh:
            state = fh.read().rsplit(b")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state not in (b"Z", b"X")


def _owner() -> int | None:
    owner = os.environ.get(OWNER_ENV, "")
    return int(owner) if owner.isdigit() else None


def worker_guard() -> None:
    """A pool worker's initializer: die with the fork server (:func:`die_with_parent`), and, against
    the moment between the fork and that request, a watchdog thread that ends the worker once the
    pool's owner is gone (polled every 0.5 s)."""
    die_with_parent()
    owner = _owner()
    if owner is None or not sys.platform.startswith("linux"):
        return
    if not _alive(owner):
        os._exit(1)

    def watch() -> None:
        while _alive(owner):
            time.sleep(0.5)
        os.kill(os.getpid(), signal.SIGKILL)

    threading.Thread(target=watch, name="pool-owner-watchdog", daemon=True).start()


def _guard_fork_server() -> None:
    owner = _owner()
    if owner is not None and os.getppid() == owner:
        die_with_parent()


_guard_fork_server()
