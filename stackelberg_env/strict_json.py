"""Strict JSON for everything the project writes.

Python's :mod:`json` writes ``NaN`` and ``Infinity`` by default, which no strict parser accepts.
Every JSON file or string the project produces goes through :func:`dumps` / :func:`write_json`:

* a non-finite float (``nan``, ``inf``, ``-inf``, numpy's included) is written as ``null``; the
  field's documentation says what ``null`` means there (for example ``min_gap_m`` is ``null``
  when no vehicle ever shared the host's lane, so there was no gap to measure);
* numpy scalars and arrays become plain numbers and lists, tuples become lists;
* the text is produced with ``allow_nan=False``, so anything that slipped through raises here
  instead of reaching a file;
* :func:`write_json` adds ``"produced_by"`` (the producing command and the package version) to a
  top-level object that does not have one, so a file found later says what wrote it.

:func:`loads_strict` is the parser the tests use: it refuses ``NaN``, ``Infinity`` and
``-Infinity``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

__all__ = ["dumps", "loads_strict", "produced_by", "sanitize", "write_json"]


def package_version() -> str:
    """The installed stackelberg-highway version (``"unknown"`` when it is not installed)."""
    try:
        from importlib.metadata import PackageNotFoundError, version
    except ImportError:  # pragma: no cover - Python 3.11 always has it
        return "unknown"
    try:
        return version("stackelberg-highway")
    except PackageNotFoundError:
        return "unknown"


def produced_by(command: str) -> str:
    """``"stackelberg-highway <version>: <command>"``, the value of a file's ``produced_by`` key."""
    return f"stackelberg-highway {package_version()}: {command}"


def sanitize(value: Any) -> Any:
    """``value`` with non-finite floats as ``None`` and numpy types as plain Python ones (recursive)."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, int):
        return value
    if isinstance(value, dict):
        return {(k if isinstance(k, str) else str(k)): sanitize(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [sanitize(v) for v in value]
    try:
        import numpy as np
    except ImportError:  # pragma: no cover - numpy is a dependency
        np = None
    if np is not None:
        if isinstance(value, np.bool_):
            return bool(value)
        if isinstance(value, np.integer):
            return int(value)
        if isinstance(value, np.floating):
            return sanitize(float(value))
        if isinstance(value, np.ndarray):
            return sanitize(value.tolist())
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"cannot write a {type(value).__name__} as JSON: {value!r}")


def dumps(value: Any, **kwargs: Any) -> str:
    """Strict JSON text of ``value`` (non-finite floats as ``null``; ``allow_nan=False``)."""
    kwargs.pop("allow_nan", None)
    return json.dumps(sanitize(value), allow_nan=False, **kwargs)


def _refuse_constant(name: str) -> Any:
    raise ValueError(f"not strict JSON: {name}")


def loads_strict(text: str) -> Any:
    """Parse ``text``, refusing ``NaN``, ``Infinity`` and ``-Infinity`` (a ``ValueError``)."""
    return json.loads(text, parse_constant=_refuse_constant)


def write_json(
    path: str | Path, value: Any, *, producer: str | None = None, indent: int | None = 2, provenance: "dict[str, Any] | None" = None
) -> Path:
    """Write ``value`` as strict JSON to ``path`` (with a trailing newline) and return the path.

    ``producer`` names the command that made the file; when given and ``value`` is a dict without a
    ``"produced_by"`` key, one is added first. ``provenance`` (a dict, e.g. from
    :func:`stackelberg_env.provenance.provenance`) is added as the ``"provenance"`` key of a dict
    ``value`` that does not have one (a non-dict ``value`` with ``provenance`` is a ValueError).
    """
    if producer is not None and isinstance(value, dict) and "produced_by" not in value:
        value = {"produced_by": produced_by(producer), **value}
    if provenance is not None:
        if not isinstance(value, dict):
            raise ValueError(f"write_json: provenance= needs a dict value (a JSON object), got {type(value).__name__}")
        if "provenance" not in value:
            value = {**value, "provenance": provenance}
    path = Path(path)
    path.write_text(dumps(value, indent=indent) + "\n")
    return path
