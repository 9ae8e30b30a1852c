"""The files of a sweep (or comparison) folder: results.csv, timings.csv, spec.json, and the lock.

results.csv only grows by complete lines, each written with one ``os.write`` (retried for a short write)
and fsync'ed; a trailing partial line (the process was killed mid-write) is cut
when the file is opened again. spec.json holds the spec's fingerprint; a
folder written by another spec is refused. An exclusive ``flock`` on DIR/.lock
keeps a second sweep from writing into the same folder (the OS releases it if
the process dies).

A folder that was edited or damaged is refused with one line naming the file
(and the line and column where it applies): a CSV line with the wrong number of
fields, a cell that is not of its column's kind (:func:`parse_cell`, also used by
compare.csv), a spec.json that is not JSON or lacks a key (:func:`read_meta`). A
failed write (a full disk) raises ``OSError`` naming the file.
"""

from __future__ import annotations

import csv
import errno
import io
import math
import os
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from stackelberg_env.strict_json import dumps, loads_strict, produced_by

from .sweep_spec import SweepSpec

__all__ = [
    "OUTCOME_COLUMNS", "TRAILING_COLUMNS", "TIMING_COLUMNS", "cell_text", "exact_text", "csv_line", "parse_cell", "fsync_write",
    "AppendLog", "columns_of", "open_dir", "lock_dir", "load_results", "read_meta", "out_folder",
]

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


def exact_text(value: Any) -> str:
    """Like :func:`cell_text`, but a float is written in full (``repr``, which reads back to the same
    float): the axis columns of results.csv record the value a point ran with, not a rounding of it."""
    if isinstance(value, (float, np.floating)) and not isinstance(value, bool) and math.isfinite(value):
        return repr(float(value))
    return cell_text(value)


def csv_line(cells: Sequence[str]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(cells)
    return buf.getvalue()


def parse_cell(text: str, kind: type, path: Any = "", line: int = 0, column: str = "") -> Any:
    """A results.csv / compare.csv cell as its column's kind (None for an empty cell).

    A cell that is not of that kind (``"one"`` in an int column, ``"yes"`` in a bool one) is a
    ValueError naming ``path``, the file's ``line`` (the header is line 1) and the ``column``.
    """
    if text == "":
        return None
    where = f"{path}: line {line}, column {column}: {text!r}"
    if kind is bool:
        if text not in ("true", "false"):
            raise ValueError(f"{where} is not true or false; the file was edited by hand")
        return text == "true"
    if kind is str:
        return text
    try:
        value = kind(text)
    except ValueError:
        raise ValueError(f"{where} is not {'an integer' if kind is int else 'a number'}; the file was edited by hand") from None
    if kind is float and not math.isfinite(value):
        raise ValueError(f"{where} is not a finite number; the file was edited by hand")
    return value


def _write_failed(path: Path, exc: OSError) -> OSError:
    """``exc`` again, naming the file it could not write (a full disk says so, not just ENOSPC)."""
    reason = exc.strerror or str(exc)
    if exc.errno == errno.ENOSPC:
        reason += "; free some space and rerun the same command to continue"
    return OSError(exc.errno, f"cannot write {path}: {reason}")


def fsync_write(path: Path, data: str) -> None:
    """Replace ``path`` by ``data`` atomically (temporary file, fsync, rename, fsync of the folder)."""
    tmp = path.with_name(path.name + ".tmp")
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        try:
            _write_all(fd, data.encode("utf-8"))
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, path)
    except OSError as exc:
        raise _write_failed(path, exc) from None
    if hasattr(os, "O_DIRECTORY"):
        fd = os.open(path.parent, os.O_RDONLY | os.O_DIRECTORY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _write_all(fd: int, data: bytes) -> None:
    """``os.write`` until all of ``data`` is written (a short write is retried, not lost)."""
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view):]


def _csv_lines(path: Path, complete_only: bool = False) -> list[list[str]]:
    """Every line of a CSV file as cells (header included); a file that is not UTF-8 text or not CSV
    (a NUL byte, say) is a ValueError naming it. ``complete_only``: leave out a trailing partial line."""
    try:
        text = path.read_text(encoding="utf-8")
        if complete_only:
            text = text[: text.rfind("\n") + 1]
        return list(csv.reader(io.StringIO(text, newline="")))
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: byte {exc.start} is not UTF-8 text; the file is damaged (use a new --out)") from None
    except csv.Error as exc:
        raise ValueError(f"{path}: not readable as CSV ({exc}); the file is damaged (use a new --out)") from None


def read_rows(path: Path, n_columns: int) -> list[list[str]]:
    """The data rows of a CSV file; a row with another number of fields names the file and its line."""
    rows = _csv_lines(path)[1:]
    for i, r in enumerate(rows, start=2):
        if len(r) != n_columns:
            raise ValueError(f"{path}: line {i} has {len(r)} fields, expected {n_columns}; the file was edited by hand")
    return rows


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
        return read_rows(self.path, len(self.columns))

    def typed_rows(self, kinds: Sequence[type]) -> list[list[Any]]:
        """The rows with each cell parsed as its column's kind (:func:`parse_cell`)."""
        return [
            [parse_cell(text, kind, self.path, line, name) for text, kind, name in zip(r, kinds, self.columns)]
            for line, r in enumerate(self.rows(), start=2)
        ]

    def append(self, cells: Sequence[str]) -> None:
        try:
            _write_all(self.fd, csv_line(cells).encode("utf-8"))
            os.fsync(self.fd)
        except OSError as exc:
            raise _write_failed(self.path, exc) from None

    def close(self) -> None:
        os.close(self.fd)


def columns_of(spec: SweepSpec) -> dict[str, type]:
    cols = {a.key: a.kind for a in spec.axes}
    cols.update(OUTCOME_COLUMNS)
    cols.update({k: v for k, v in TRAILING_COLUMNS.items() if k not in cols})
    return cols


def read_meta(path: Path, keys: Mapping[str, type]) -> dict[str, Any]:
    """A folder's spec.json as a dict, with each of ``keys`` present and of its type; ValueError names the file."""
    try:
        meta = loads_strict(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise ValueError(f"{path} is not text; use a new --out") from None
    except ValueError as exc:
        raise ValueError(f"{path} is not valid JSON ({' '.join(str(exc).split())}); use a new --out") from None
    if not isinstance(meta, dict):
        raise ValueError(f"{path} must hold a JSON object, it holds a {type(meta).__name__}; use a new --out")
    for key, kind in keys.items():
        if key not in meta:
            raise ValueError(f"{path} has no {key!r}; it was not written by this tool (use a new --out)")
        if not isinstance(meta[key], kind) or isinstance(meta[key], bool) and kind is not bool:
            raise ValueError(f"{path}: {key!r} must be a {_JSON_TYPES[kind]}, got {meta[key]!r}; use a new --out")
    return meta


_JSON_TYPES = {str: "string", int: "integer", list: "list", dict: "object", bool: "boolean", float: "number"}
_META_KEYS = {"fingerprint": str, "n_points": int, "columns": list}


def _column_kinds(meta: Mapping[str, Any], path: Path) -> dict[str, type]:
    """{column name: kind} of spec.json's ``columns`` ([[name, "int"], ...])."""
    kinds: dict[str, type] = {}
    for item in meta["columns"]:
        if not (isinstance(item, list) and len(item) == 2 and isinstance(item[0], str) and item[1] in _KINDS):
            raise ValueError(f"{path}: 'columns' must be [name, {'|'.join(_KINDS)}] pairs, got {item!r}; use a new --out")
        kinds[item[0]] = _KINDS[item[1]]
    return kinds


def _provenance(spec: SweepSpec) -> dict:
    """spec.json's provenance: versions, the base configs (a point's game./mpc. axes override them),
    the spec, the sampling seed (each point's episode seed is results.csv's ``seed`` column)."""
    from stackelberg_env.provenance import provenance

    seeds = {"sample_seed": spec.sample_seed if spec.sample_axes else None, "episode_seed": "per point: results.csv column 'seed'"}
    return provenance(scenario=spec.normalized(), seeds=seeds)


def open_dir(spec: SweepSpec, out: Path) -> tuple[AppendLog, AppendLog, dict[str, type]]:
    """Create or reopen DIR; refuse a DIR written by a different spec."""
    columns = columns_of(spec)
    out.mkdir(parents=True, exist_ok=True)
    meta_path = out / "spec.json"
    fingerprint = spec.fingerprint()
    if meta_path.exists():
        old = read_meta(meta_path, _META_KEYS)["fingerprint"]
        if old != fingerprint:
            raise ValueError(
                f"{out} holds the results of a different sweep spec (fingerprint {old[:12]} != {fingerprint[:12]}); "
                "use a new --out DIR, or delete the old one to start over"
            )
    else:
        if (out / "results.csv").exists():
            raise ValueError(f"{out} has a results.csv but no spec.json; use a new --out DIR")
        meta = {
            "produced_by": produced_by("stackelberg-sim sweep"),
            "fingerprint": fingerprint,
            "n_points": spec.n_points,
            "columns": [[k, _KIND_NAMES[v]] for k, v in columns.items()],
            "spec": spec.normalized(),
            "provenance": _provenance(spec),
        }
        fsync_write(meta_path, dumps(meta, indent=2) + "\n")
    return AppendLog(out / "results.csv", list(columns)), AppendLog(out / "timings.csv", TIMING_COLUMNS), columns


def lock_dir(out: Path) -> int:
    """An exclusive lock on DIR/.lock (released by the OS if the process is killed); refuse a second
    writer (a sweep or a comparison: both take this lock)."""
    fd = os.open(out / ".lock", os.O_RDWR | os.O_CREAT, 0o644)
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows: no lock
        return fd
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        raise ValueError(f"another sweep or comparison is writing to {out}; wait for it or use another --out") from None
    return fd


def out_folder(path: "str | Path", option: str, create: bool = True) -> Path:
    """``path`` as the output folder, created (unless ``create`` is False: only checked); refused
    (ValueError naming ``option``) before any work when it is empty (it would mean the current
    folder), a file, under a file, or not writable."""
    if str(path).strip() == "":
        raise ValueError(f"{option} must not be empty; give the folder to write into (e.g. {option.lstrip('-')}/run1)")
    p = Path(path)
    for parent in (p, *p.parents):
        if parent.exists() and not parent.is_dir():
            raise ValueError(f"{option} {p} is a file, not a folder" if parent == p else f"{option} {p} is under {parent}, which is a file, not a folder")
    if not create:
        return p
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"{option} {p}: cannot create it: {exc.strerror}") from None
    if not os.access(p, os.W_OK):
        raise ValueError(f"{option} {p} is not writable")
    return p


def load_results(out_dir: str | Path) -> list[dict[str, Any]]:
    """The rows of DIR/results.csv as dicts with typed values (None = empty cell), sorted by point.

    A trailing partial line (a killed run) is left out; any other malformed line or cell is a
    ValueError naming the file, line and column.
    For a data frame: ``pandas.read_csv(DIR / "results.csv")`` or ``polars.read_csv(...)`` read it as is.
    """
    out = Path(out_dir)
    meta_path = out / "spec.json"
    if not meta_path.exists():
        raise ValueError(f"{out} is not a sweep folder (no spec.json)")
    kinds = _column_kinds(read_meta(meta_path, _META_KEYS), meta_path)
    path = out / "results.csv"
    lines = _csv_lines(path, complete_only=True)
    if not lines or lines[0] != list(kinds):
        raise ValueError(f"{path}: its header is not {','.join(kinds)} (the columns of {meta_path}); use a new --out")
    rows = []
    for line, cells in enumerate(lines[1:], start=2):
        if len(cells) != len(kinds):
            raise ValueError(f"{path}: line {line} has {len(cells)} fields, expected {len(kinds)}; the file was edited by hand")
        rows.append({k: parse_cell(v, kind, path, line, k) for (k, kind), v in zip(kinds.items(), cells)})
    return sorted(rows, key=lambda r: r["point"])
