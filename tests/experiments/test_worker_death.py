"""Pool processes die with the sweep / compare process; a dead worker is one error line, finished rows kept."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

SPEC = 'base = "case1"\nduration_s = 4.0\n[grid]\n"V1.x" = [40, 45, 50, 55]\n"V2.x" = [-30, -40]\n'


def _children() -> dict[int, list[int]]:
    """{pid: child pids} of every process we can see (from /proc)."""
    tree: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            tree.setdefault(int(fields[1]), []).append(int(entry.name))
    return tree


def _descendants(pid: int) -> set[int]:
    tree, out, todo = _children(), set(), [pid]
    while todo:
        for c in tree.get(todo.pop(), []):
            out.add(c)
            todo.append(c)
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _start(tmp_path: Path, command: str) -> tuple[subprocess.Popen, Path]:
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    out = tmp_path / "out"
    if command == "sweep":
        argv = ["sweep", str(spec), "--out", str(out), "--workers", "2", "--quiet"]
    else:
        argv = ["compare", "--host-models", "stackelberg,mobil", "--scenes", "random:4", "--out", str(out), "--workers", "2", "--quiet"]
    code = "import sys; from stackelberg_env.cli import main; sys.exit(main(sys.argv[1:]))"
    proc = subprocess.Popen([sys.executable, "-c", code, *argv], stderr=subprocess.PIPE, text=True)
    return proc, out


def _wait_for_workers(proc: subprocess.Popen, n: int = 4, timeout: float = 60.0) -> set[int]:
    """Wait until the process has its forkserver, resource tracker and workers."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        kids = _descendants(proc.pid)
        if len(kids) >= n:
            return kids
        assert proc.poll() is None, proc.stderr.read()
        time.sleep(0.1)
    raise AssertionError(f"no pool appeared: {kids}")


@pytest.mark.slow
@pytest.mark.parametrize("command", ["sweep", "compare"])
def test_kill_9_of_the_main_process_leaves_no_process_behind(tmp_path, command):
    proc, _ = _start(tmp_path, command)
    kids = _wait_for_workers(proc)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    proc.stderr.close()
    deadline = time.monotonic() + 5.0
    while time.monotonic() < deadline and any(_alive(p) for p in kids):
        time.sleep(0.1)
    left = [p for p in kids if _alive(p)]
    for p in left:  # do not leave them running for the rest of the suite
        os.kill(p, signal.SIGKILL)
    assert left == [], f"still running 5 s after kill -9 of {proc.pid}: {left}"


@pytest.mark.slow
def test_a_killed_worker_is_one_error_line_and_the_rows_stay(tmp_path):
    proc, out = _start(tmp_path, "sweep")
    _wait_for_workers(proc)
    results = out / "results.csv"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not (results.exists() and results.read_bytes().count(b"\n") >= 2):
        time.sleep(0.05)
    tree = _children()
    forkserver = [p for p in tree.get(proc.pid, []) if b"forkserver" in Path(f"/proc/{p}/cmdline").read_bytes()]
    workers = [w for f in forkserver for w in tree.get(f, [])]
    assert workers, "no worker found"
    rows_before = results.read_bytes().count(b"\n") - 1
    os.kill(workers[0], signal.SIGKILL)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 1
    assert err.startswith("error: a worker process died") and err.count("\n") == 1 and "Traceback" not in err, err
    assert results.read_bytes().count(b"\n") - 1 >= rows_before >= 1


def _kill_self(item):
    os.kill(os.getpid(), signal.SIGKILL)


@pytest.mark.slow
def test_process_pool_reports_a_dead_worker_as_an_os_error():
    """Also for a command that does not catch it itself (reproduce): the CLI prints an OSError as one line."""
    from stackelberg_env.experiments.pool import WorkerDied, process_pool

    with pytest.raises(WorkerDied, match=r"^a worker process died \(") as caught:
        list(process_pool(_kill_self, [1, 2], 1))
    assert isinstance(caught.value, OSError)
