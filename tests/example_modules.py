"""Import a script of ``examples/`` as a module (the scripts are not a package), for its tests."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

ROOT = Path(__file__).resolve().parents[1]


def load_example(relative: str) -> ModuleType:
    """The module of ``examples/<relative>`` (e.g. ``"case2_margin.py"``), executed afresh."""
    path = ROOT / "examples" / relative
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
