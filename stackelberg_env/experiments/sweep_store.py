"""The files of a sweep folder: results.csv, timings.csv, spec.json, and the lock.

results.csv only grows by complete lines, each written with one ``os.write``
and fsync'ed; a trailing partial line (the process was killed mid-write) is cut
when the file is opened again. spec.json holds the spec's fingerprint; a
folder written by another spec is refused. An exclusive ``flock`` on DIR/.lock
keeps a second sweep from writing into the same folder (the OS releases it if
the process dies).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .sweep_spec import SweepSpec

__all__ = ["OUTCOME_COLUMNS", "TRAILING_COLUMNS", "TIMING_COLUMNS", "cell_text", "csv_line", "fsync_write", "AppendLog", "columns_of", "open_dir", "lock_dir", "load_results"]

# name -> kind, in results.csv order (after the axis columns)
OUTCOME_COLUMNS: dict[str, type] = {
    "n_lane_changes": int,
    "first_change_t": float,
    "first_change_dir": str,
    "x_end_last_change": float,
    "final_lane": int,
    "collision": bool,
    "off_road": bool,
    "min_gap_m": float,
    "min_ttc_s": float,
    "host_cost": float,
    "status": str,
}
TRAILING_COLUMNS: dict[str, type] = {"seed": int, "point": int}
TIMING_COLUMNS = ("point", "wall_s", "backend", "host", "pid")
_KIND_NAMES = {bool: "bool", int: "int", float: "float", str: "str"}
_KINDS = {v: k for k, v in _KIND_NAMES.items()}


def cell_text(value: Any) -> str:
    """Fixed text of a value, identical on every backend."""
    if value is None:
        return ""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return repr(round(float(value), 6)) if math.isfinite(value) else ""
    return str(value)


def csv_line(cells: Sequence[str]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(cells)
    return buf.getvalue()


def _parse(text: str, kind: type) -> Any:
    if text == "":
        return None
    if kind is bool:
        return text == "true"
    return kind(text)


def fsync_write(path: Path, data: str) -> None:
    """Replace ``path`` by ``data`` atomically (temporary file, fsync, rename, fsync of the folder)."""
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", encoding="utf-8", newline="") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    if hasattr(os, "O_DIRECTORY"):
        fd = os.open(path.parent, os.O_RDONLY | os.O_DIRECTORY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


class AppendLog:
    """A CSV file that only grows by complete, fsync'ed lines; a trailing partial line is cut on open."""

    def __init__(self, path: Path, columns: Sequence[str]) -> None:
        self.path, self.columns = path, list(columns)
        header = csv_line(self.columns)
        if not path.exists():
            fsync_write(path, header)
        raw = path.read_bytes()
        if not raw.startswith(header.encode()):
            raise ValueError(f"{path}: its header is not {','.join(self.columns)}; it is not this sweep's file (use a new --out)")
        complete = raw.rfind(b"\n") + 1
        if complete < len(raw):
            with open(path, "r+b") as fh:
                fh.truncate(complete)
                fh.flush()
                os.fsync(fh.fileno())
        self.fd = os.open(path, os.O_WRONLY | os.O_APPEND)

    def rows(self) -> list[list[str]]:
        with open(self.path, encoding="utf-8", newline="") as fh:
            rows = list(csv.reader(fh))[1:]
        for i, r in enumerate(rows, start=2):
            if len(r) != len(self.columns):
                raise ValueError(f"{self.path}: line {i} has {len(r)} fields, expected {len(self.columns)}; the file was edited by hand")
        return rows

    def append(self, cells: Sequence[str]) -> None:
        os.write(self.fd, csv_line(cells).encode("utf-8"))
        os.fsync(self.fd)

    def close(self) -> None:
        os.close(self.fd)


def columns_of(spec: SweepSpec) -> dict[str, type]:
    cols = {a.key: a.kind for a in spec.axes}
    cols.update(OUTCOME_COLUMNS)
    cols.update({k: v for k, v in TRAILING_COLUMNS.items() if k not in cols})
    return cols


def open_dir(spec: SweepSpec, out: Path) -> tuple[AppendLog, AppendLog, dict[str, type]]:
    """Create or reopen DIR; refuse a DIR written by a different spec."""
    columns = columns_of(spec)
    out.mkdir(parents=True, exist_ok=True)
    meta_path = out / "spec.json"
    fingerprint = spec.fingerprint()
    if meta_path.exists():
        try:
            meta = json.loads(meta_path.read_text())
            old = meta["fingerprint"]
        except (ValueError, KeyError, TypeError):
            raise ValueError(f"{meta_path} is unreadable; use a new --out") from None
        if old != fingerprint:
            raise ValueError(
                f"{out} holds the results of a different sweep spec (fingerprint {old[:12]} != {fingerprint[:12]}); "
                "use a new --out DIR, or delete the old one to start over"
            )
    else:
        if (out / "results.csv").exists():
            raise ValueError(f"{out} has a results.csv but no spec.json; use a new --out DIR")
        meta = {
            "fingerprint": fingerprint,
            "n_points": spec.n_points,
            "columns": [[k, _KIND_NAMES[v]] for k, v in columns.items()],
            "spec": spec.normalized(),
        }
        fsync_write(meta_path, json.dumps(meta, indent=2) + "\n")
    return AppendLog(out / "results.csv", list(columns)), AppendLog(out / "timings.csv", TIMING_COLUMNS), columns


def lock_dir(out: Path) -> int:
    """An exclusive lock on DIR/.lock (released by the OS if the process is killed); refuse a second writer."""
    fd = os.open(out / ".lock", os.O_RDWR | os.O_CREAT, 0o644)
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows: no lock
        return fd
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        raise ValueError(f"another sweep is writing to {out}; wait for it or use another --out") from None
    return fd


def load_results(out_dir: str | Path) -> list[dict[str, Any]]:
    """The rows of DIR/results.csv as dicts with typed values (None = empty cell), sorted by point.

    For a data frame: ``pandas.read_csv(DIR / "results.csv")`` or ``polars.read_csv(...)`` read it as is.
    """
    out = Path(out_dir)
    meta_path = out / "spec.json"
    if not meta_path.exists():
        raise ValueError(f"{out} is not a sweep folder (no spec.json)")
    kinds = {name: _KINDS[kind] for name, kind in json.loads(meta_path.read_text())["columns"]}
    with open(out / "results.csv", encoding="utf-8", newline="") as fh:
        reader = csv.DictReader(fh)
        rows = [{k: _parse(v, kinds[k]) for k, v in r.items()} for r in reader if None not in r and None not in r.values()]
    return sorted(rows, key=lambda r: r["point"])
