"""Pool workers end with the process that started the pool, also after a ``kill -9`` of it.

A local pool forks its workers from multiprocessing's fork server, a child of the main process.
Each worker holds the pipes of the call queue, of the fork server's "alive" pipe and of the
resource tracker itself, so after a ``kill -9`` of the main process none of them sees an end of
file: the workers wait (or run) on, and so do the fork server and the tracker, which only end
when every holder of their pipes has. :func:`worker_guard` is each worker's initializer:

* a watchdog thread polls (every 0.5 s) whether the pool's owner still runs (a zombie, killed
  but not yet reaped, does not) and SIGKILLs the worker when it does not;
* on Linux the worker also asks for ``prctl(PR_SET_PDEATHSIG, SIGKILL)``: it dies with the fork
  server, should that die first.

With the workers gone the fork server reads the end of its "alive" pipe and exits, and then the
resource tracker does: nothing is left a second after the owner died.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time

_PR_SET_PDEATHSIG = 1
POLL_S = 0.5


def die_with_parent() -> None:
    """Linux: ask for SIGKILL when this process's parent ends; end at once if it already has."""
    if not sys.platform.startswith("linux"):
        return
    import ctypes

    parent = os.getppid()
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):  # pragma: no cover - no prctl: the watchdog still runs
        return
    if os.getppid() != parent:  # the parent ended before the request was in place
        os._exit(1)


def alive(pid: int) -> bool:
    """``pid`` runs (on Linux a zombie, killed but not yet reaped by its parent, does not)."""
    if sys.platform.startswith("linux"):
        try:
            with open(f"/proc/{pid}/stat", "rb") as fh:
                state = fh.read().rsplit(b")", 1)[1].split()[0]
        except (OSError, IndexError):
            return False
        return state not in (b"Z", b"X")
    try:  # pragma: no cover - macOS
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def worker_guard(owner: int) -> None:
    """A pool worker's initializer: end this worker once process ``owner`` (the pool's) is gone."""
    die_with_parent()
    if not alive(owner):
        os._exit(1)

    def watch() -> None:
        while alive(owner):
            time.sleep(POLL_S)
        os.kill(os.getpid(), signal.SIGKILL)

    threading.Thread(target=watch, name="pool-owner-watchdog", daemon=True).start()
